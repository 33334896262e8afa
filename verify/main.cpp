// bdpm-verify run | check | report: the experiment, the verdicts, the report.
#include <unistd.h>

#include <climits>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "ref/core/error.h"
#include "verify/claims.h"
#include "verify/experiment.h"
#include "verify/report.h"

namespace {

// Exit statuses of bdpm-verify.
constexpr int kExitFail = 1;
constexpr int kExitUndecided = 3;
constexpr int kExitInternalError = 4;

// The whole of text as a finite number >= 0, or an InputError naming the option.
double numberOption(const std::string& option, const std::string& text) {
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value) || value < 0)
        throw bdpm::InputError("command line", 0, option + " '" + text + "': expected a number >= 0");
    return value;
}

const char* kUsage =
    "usage: bdpm-verify run --profile {ci,default,paper} SCENE OUT [--seed S] [--bdpm PATH]\n"
    "                       [--direct shadow|photons] [--smooth R] [--smooth-tolerance K]\n"
    "                       [--pipeline paths|wavefront]\n"
    "       bdpm-verify check OUT [OUT2 ...]\n"
    "       bdpm-verify report OUT [OUT2 ...]\n"
    "check prints one line per sub-claim (PASS, FAIL, UNDECIDED or SKIP, the statistic, the band, the "
    "power)\n"
    "and exits 0 when every sub-claim is PASS or SKIP, 1 when one FAILs, 3 when none FAILs but one is\n"
    "UNDECIDED, 2 when an input is missing, malformed or not what its role says, 4 on an internal error.\n"
    "With several OUT (runs of one profile and scene with different seeds) each sub-claim is judged on\n"
    "their estimates pooled: the second look of paper_notes.md 5.2; report OUT OUT2 ... writes\n"
    "OUT/report.html with those pooled verdicts.\n";

// bdpm next to this executable unless --bdpm is given.
std::string defaultBdpm() {
    char path[PATH_MAX];
    const ssize_t length = readlink("/proc/self/exe", path, sizeof path - 1);
    if (length <= 0) return "bdpm";
    std::string self(path, static_cast<size_t>(length));
    return self.substr(0, self.rfind('/') + 1) + "bdpm";
}

int check(const std::vector<std::string>& outs) {
    const bdpm::verify::CheckResult result = bdpm::verify::evaluateClaims(outs);
    for (const bdpm::verify::ClaimResult& c : result.claims)
        std::cout << bdpm::verify::verdictName(c.verdict) << "  " << c.id
                  << (c.where.empty() ? "" : " " + c.where) << "  " << c.title
                  << "\n    statistic: " << c.statistic << "\n    band: " << c.band
                  << "\n    power: " << c.power << "\n    " << c.why << "\n";
    const int status = bdpm::verify::checkStatus(result);
    std::cout << (status == 0   ? "every claim PASS or SKIP"
                  : status == 1 ? "some claims FAIL"
                                : "no claim FAILs, some are UNDECIDED")
              << " (" << result.subClaims << " sub-claims, family false-alarm rate 0.01"
              << (outs.size() > 1 ? " at each look, at most " + std::to_string(outs.size()) +
                                        " x 0.01 over the " + std::to_string(outs.size()) + " looks"
                                  : std::string())
              << ")" << std::endl;
    return status == 0 ? 0 : status == 1 ? kExitFail : kExitUndecided;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        std::vector<std::string> args(argv + 1, argv + argc);
        if (args.empty() || args[0] == "--help" || args[0] == "-h") {
            std::cout << kUsage;
            return args.empty() ? bdpm::kExitInputError : 0;
        }
        const std::string command = args[0];
        std::string profile = "ci", bdpmPath = defaultBdpm(), direct, smooth, smoothTolerance, pipeline;
        unsigned seed = 1;
        std::vector<std::string> positional;
        for (size_t i = 1; i < args.size(); ++i) {
            auto value = [&]() {
                if (i + 1 >= args.size())
                    throw bdpm::InputError("command line", 0, args[i] + " needs a value");
                return args[++i];
            };
            if (args[i] == "--profile")
                profile = value();
            else if (args[i] == "--bdpm")
                bdpmPath = value();
            else if (args[i] == "--direct")
                direct = value();
            else if (args[i] == "--pipeline") {
                pipeline = value();
                if (pipeline != "paths" && pipeline != "wavefront")
                    throw bdpm::InputError("command line", 0,
                                           "--pipeline '" + pipeline + "': expected paths or wavefront");
            } else if (args[i] == "--smooth")
                smooth = value();
            else if (args[i] == "--smooth-tolerance")
                smoothTolerance = value();
            else if (args[i] == "--seed")
                seed = static_cast<unsigned>(numberOption("--seed", value()));
            else if (args[i].rfind("--", 0) == 0)
                throw bdpm::InputError("command line", 0, "unknown option " + args[i]);
            else
                positional.push_back(args[i]);
        }
        if (command == "run" && positional.size() == 2) {
            bdpm::verify::Profile chosen = bdpm::verify::profileByName(profile);
            if (!direct.empty()) chosen.direct = direct;
            if (!pipeline.empty()) chosen.pipeline = pipeline;
            if (!smooth.empty()) chosen.smoothRadius = static_cast<int>(numberOption("--smooth", smooth));
            if (!smoothTolerance.empty())
                chosen.smoothTolerance = numberOption("--smooth-tolerance", smoothTolerance);
            return bdpm::verify::runExperiment(chosen, positional[0], positional[1], bdpmPath, seed);
        }
        if (command == "check" && !positional.empty()) return check(positional);
        if (command == "report" && !positional.empty()) {
            bdpm::verify::writeReport(positional);
            std::cout << "bdpm-verify: wrote " << positional[0] << "/report.html" << std::endl;
            return 0;
        }
        std::cerr << kUsage;
        return bdpm::kExitInputError;
    } catch (const bdpm::InputError& e) {
        std::cerr << "bdpm-verify: input error: " << e.what() << std::endl;
        return bdpm::kExitInputError;
    } catch (const std::exception& e) {
        // Not the user's input: a bug of the verifier or a failure of the machine.
        std::cerr << "bdpm-verify: internal error: " << e.what() << std::endl;
        return kExitInternalError;
    }
}
