// The `bdpm` commands. Each returns the process exit status; InputError means status 2.
#pragma once

#include <string>
#include <vector>

#include "ref/cli/arguments.h"
#include "ref/io/json.h"
#include "ref/render/bdpm_renderer.h"
#include "ref/render/render_outputs.h"
#include "ref/scene/scene.h"

namespace bdpm::cli {

int renderCommand(const std::vector<std::string>& args);
int referenceCommand(const std::vector<std::string>& args);
int estimateCommand(const std::vector<std::string>& args);
int mergeCommand(const std::vector<std::string>& args);
int predictCommand(const std::vector<std::string>& args);
int timingCommand(const std::vector<std::string>& args);
int optimiseCommand(const std::vector<std::string>& args);
int renderSetCommand(const std::vector<std::string>& args);

// Options shared by every command that renders with BDPM (render, estimate, timing).
std::vector<OptionSpec> bdpmRenderOptions(const std::string& defaultIterations,
                                          const std::string& defaultLightPaths,
                                          const std::string& defaultCameraPaths);
// The render options other than the camera rays (N_L, R, BDD, direct light, seed, rounding, per-pixel
// timers).
RenderSettings renderSettingsFrom(const Arguments& args);
// The same with the camera-ray map from --camera-map, or a uniform --camera-paths.
RenderSettings renderSettingsFrom(const Arguments& args, const Scene& scene);
// Reads a real N_C(p) map from an EXR (channel N_C_real, else N_C); checks its size against the scene.
std::vector<double> readCameraRayMap(const std::string& path, const Scene& scene);
int threadCountFrom(const Arguments& args);

// Runs iterations [firstIteration, firstIteration + count) with progress and Ctrl-C; returns the records.
std::vector<IterationRecord> runIterations(BdpmRenderer& renderer, int firstIteration, int count,
                                           const std::string& label,
                                           ContributionObserver* observer = nullptr);
// Parameters and settings common to every summary.
Json runParametersJson(const Arguments& args, const Scene& scene, const RenderSettings& settings,
                       double radius, int threads);

}  // namespace bdpm::cli
