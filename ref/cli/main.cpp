// bdpm: the BDPM reference renderer and the paper's pipeline, one command per step.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "ref/cli/commands.h"
#include "ref/core/error.h"
#include "ref/distributed/ranks.h"

namespace {

const char* kUsage =
    "usage: bdpm COMMAND [options]   (bdpm COMMAND --help lists its options)\n"
    "commands:\n"
    "  render SCENE --out DIR      BDPM render: render.exr, render.png, render.json\n"
    "  render-set SCENE --set FILE --out DIR   several renders interleaved iteration by iteration\n"
    "  reference SCENE --out DIR   path-traced ground truth: reference.exr, .png, .json\n"
    "  estimate SCENE --out DIR    per-pixel V, B, C: coeffs.exr, coeffs.json, coeffs.state\n"
    "  merge DIR1 DIR2 --out DIR   merge estimates made with different seeds\n"
    "  predict --coeffs FILE --out DIR --light-paths N (--camera-paths N | --camera-map FILE)\n"
    "                              predicted one-iteration variance: predicted.exr\n"
    "  timing SCENE --coeffs FILE --out DIR   time sums of the paper's section 5: timing.json, timing.exr\n"
    "  optimize --coeffs FILE --timing FILE --eps E --out DIR   optimal N_L, n_C, N_C(p): "
    "optimal.exr/.json\n"
    "  query FILE.json KEY [KEY...]   one value of a summary, for scripts\n";

// The status of a command that ended in an error; under MPI every rank ends with it, since the others would
// wait for the failed one forever.
int failed(int status) {
    if (bdpm::Ranks::world().size() > 1) bdpm::Ranks::world().abort(status);
    return status;
}

}  // namespace

int main(int argc, char** argv) {
    const bdpm::RanksSession ranks(argc, argv);
    const std::vector<std::string> args(argv + std::min(argc, 2), argv + argc);
    const std::string command = argc >= 2 ? argv[1] : "";
    try {
        // The estimate's and the render's iterations split over MPI ranks, and timing measures every rank's
        // machine; any other command run K times would write one folder K times.
        if (bdpm::Ranks::world().size() > 1 && command != "estimate" && command != "render" &&
            command != "timing")
            throw bdpm::InputError(
                "command line: under mpirun only bdpm estimate and bdpm render split their iterations over "
                "ranks, and bdpm timing measures each rank; run bdpm " +
                command + " as one process (paper_notes.md section 7)");
        if (command == "render") return bdpm::cli::renderCommand(args);
        if (command == "render-set") return bdpm::cli::renderSetCommand(args);
        if (command == "reference") return bdpm::cli::referenceCommand(args);
        if (command == "estimate") return bdpm::cli::estimateCommand(args);
        if (command == "merge") return bdpm::cli::mergeCommand(args);
        if (command == "predict") return bdpm::cli::predictCommand(args);
        if (command == "timing") return bdpm::cli::timingCommand(args);
        if (command == "optimize") return bdpm::cli::optimiseCommand(args);
        if (command == "query") return bdpm::cli::queryCommand(args);
        if (command == "--help" || command == "-h" || command == "help") {
            std::cout << kUsage;
            return 0;
        }
        std::fprintf(stderr, "bdpm: %s (bdpm --help lists the commands)\n",
                     command.empty() ? "no command given" : ("unknown command '" + command + "'").c_str());
        return bdpm::kExitInputError;
    } catch (const bdpm::InputError& error) {
        std::fprintf(stderr, "bdpm: %s\n", error.what());
        return failed(bdpm::kExitInputError);
    } catch (const std::invalid_argument& error) {
        std::fprintf(stderr, "bdpm: %s\n", error.what());
        return failed(bdpm::kExitInputError);
    } catch (const std::exception& error) {
        std::fprintf(stderr, "bdpm: error: %s\n", error.what());
        return failed(1);
    }
}
