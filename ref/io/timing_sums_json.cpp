#include "ref/io/timing_sums_json.h"

#include <stdexcept>

#include "ref/core/error.h"
#include "ref/io/run_schema.h"

namespace bdpm {

void addTimingSums(Json& object, const TimingSums& sums) {
    object[run_schema::key::kLightPathTime] = sums.tL;
    object[run_schema::key::kAbar] = sums.Abar;
    object[run_schema::key::kBbar] = sums.Bbar;
    object[run_schema::key::kHatAtC] = sums.hatAtC;
    object[run_schema::key::kHatAtM] = sums.hatAtM;
    object[run_schema::key::kHatBtC] = sums.hatBtC;
    object[run_schema::key::kHatBtM] = sums.hatBtM;
}

TimingSums timingSumsFromJson(const Json& object, const std::string& path) {
    TimingSums sums;
    try {
        sums.tL = object.at(run_schema::key::kLightPathTime).number();
        sums.Abar = object.at(run_schema::key::kAbar).number();
        sums.Bbar = object.at(run_schema::key::kBbar).number();
        sums.hatAtC = object.at(run_schema::key::kHatAtC).number();
        sums.hatAtM = object.at(run_schema::key::kHatAtM).number();
        sums.hatBtC = object.at(run_schema::key::kHatBtC).number();
        sums.hatBtM = object.at(run_schema::key::kHatBtM).number();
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
