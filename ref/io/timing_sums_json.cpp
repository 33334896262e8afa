#include "ref/io/timing_sums_json.h"

#include <stdexcept>

#include "ref/core/error.h"

namespace bdpm {

void addTimingSums(Json& object, const TimingSums& sums) {
    object["t_L"] = sums.tL;
    object["Abar"] = sums.Abar;
    object["Bbar"] = sums.Bbar;
    object["hat_A_tC"] = sums.hatAtC;
    object["hat_A_tM"] = sums.hatAtM;
    object["hat_B_tC"] = sums.hatBtC;
    object["hat_B_tM"] = sums.hatBtM;
}

TimingSums timingSumsFromJson(const Json& object, const std::string& path) {
    TimingSums sums;
    try {
        sums.tL = object.at("t_L").number();
        sums.Abar = object.at("Abar").number();
        sums.Bbar = object.at("Bbar").number();
        sums.hatAtC = object.at("hat_A_tC").number();
        sums.hatAtM = object.at("hat_A_tM").number();
        sums.hatBtC = object.at("hat_B_tC").number();
        sums.hatBtM = object.at("hat_B_tM").number();
    } catch (const std::runtime_error& error) {
        throw InputError(path, 0, error.what());
    }
    try {
        validateTimingSums(sums);
    } catch (const InputError& error) {
        throw InputError(path, 0, error.what());
    }
    return sums;
}

}  // namespace bdpm
