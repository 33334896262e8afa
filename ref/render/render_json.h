// The renderer's settings and iteration records as JSON (render.json, coeffs.json), with the option names
// of its enums, so that every summary writes them alike.
#pragma once

#include <string>
#include <vector>

#include "ref/io/json.h"
#include "ref/render/bdpm_renderer.h"
#include "ref/scene/scene.h"

namespace bdpm {

// "shadow" or "photons" (--direct).
const char* directLightName(DirectLight directLight);
// "paper", "fractional" or "stochastic" (--rounding).
const char* roundingName(RoundingRule rule);
// "paths" or "wavefront" (--pipeline).
const char* pipelineName(RenderPipeline pipeline);
// The inverses; false for an unknown name.
bool directLightFromName(const std::string& name, DirectLight& directLight);
bool roundingFromName(const std::string& name, RoundingRule& rule);
bool pipelineFromName(const std::string& name, RenderPipeline& pipeline);

// One record per iteration: T_L, T_C, T_M, their CPU times, wall time and the ray and query counts
// (run_schema keys).
Json iterationRecordsJson(const std::vector<IterationRecord>& records);
Json iterationRecordJson(const IterationRecord& record);
// The parameters of a BDPM run (run_schema::runParameterKeys() without "options", which the command adds).
Json renderParametersJson(const Scene& scene, const RenderSettings& settings, int threads);

}  // namespace bdpm
