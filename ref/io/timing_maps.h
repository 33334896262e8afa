// timing.exr's per-pixel times (written by `bdpm timing`) as the objectives beyond the paper read them.
#pragma once

#include <string>
#include <vector>

#include "ref/io/exr_io.h"
#include "ref/io/json.h"
#include "ref/optimiser/pixel_times.h"

namespace bdpm {

struct TimingMaps {
    int width = 0;
    int height = 0;
    std::vector<double> cameraTime;  // t_C(p), seconds per camera path (the per-query merge cost included)
    std::vector<double> mergeTime;   // t_M(p), seconds per (camera path, light path) pair
    std::vector<double> timedPaths;  // camera paths the A- and B-runs traced through p: N_C_A + N_C_B
};

// Channels t_C, t_M, N_C_A, N_C_B of path. Times may be negative (single pixels are noisy, see
// `bdpm timing`); path counts must be >= 0. Throws InputError naming path, channel and pixel on a missing
// channel or a non-finite or invalid value, and on a size other than expectedWidth x expectedHeight.
TimingMaps readTimingMaps(const std::string& path, int expectedWidth, int expectedHeight);

// k_A and k_B of timing.json: the timing runs traced k_A A(p) (then k_B B(p)) camera paths through p per
// iteration. Throws InputError naming path when a key is missing or not finite and > 0.
struct TimingRayScales {
    double kA = 0.0;
    double kB = 0.0;
};
TimingRayScales rayScalesFromJson(const Json& timing, const std::string& path);

// timing.exr in the folder of timingJsonPath.
std::string timingMapsBeside(const std::string& timingJsonPath);

// The per-pixel times the objectives use: the maps of timingMapsPath made robust within the objects of
// coeffs (robustPixelTimes, [Eq. (T1)]), then scaled to the sums measured in timing (scaleToTimingSums,
// [Eq. (T2)]) with its k_A, k_B and the maps A, B the timing runs used. Throws InputError naming the file.
PixelTimes objectivePixelTimes(const std::string& timingMapsPath, const Json& timing,
                               const std::string& timingPath, const ExrImage& coeffs,
                               const std::string& coeffsPath, const std::vector<double>& A,
                               const std::vector<double>& B, const TimingSums& sums);

}  // namespace bdpm
