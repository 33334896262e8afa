#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>

#include "ref/camera/first_hit_objects.h"
#include "ref/cli/commands.h"
#include "ref/cli/run_support.h"
#include "ref/core/error.h"
#include "ref/distributed/ranks.h"
#include "ref/io/run_outputs.h"
#include "ref/io/run_schema.h"
#include "ref/render/path_tracer.h"
#include "ref/render/render_json.h"
#include "ref/render/render_outputs.h"
#include "ref/render/render_set_file.h"

namespace bdpm::cli {

using namespace run_schema;

namespace {

// Writes member m of a render set into dir: render.exr/.png/.json and checkpoints.exr.
void writeRenderFolder(const std::string& dir, const Scene& scene, const std::vector<int>& objectOfPixel,
                       const RenderSet& set, size_t m, int threads, const Json& options, const Json& memory) {
    const RenderSettings& settings = set.member(m).settings;
    ExrImage image = renderImage(scene, settings, set.accumulators(m), set.iterationsDone(m), objectOfPixel);
    const auto values = [&](const char* name) {
        return std::vector<double>(image.channels.at(name).begin(), image.channels.at(name).end());
    };
    const std::vector<double> mean = values(channel::kMean), variance = values(channel::kVariance);
    Json summary = Json::object();
    summary[key::kCommand] = "render";
    summary[key::kMemberName] = set.member(m).name;
    summary[key::kParameters] = renderParametersJson(scene, settings, threads);
    summary[key::kParameters][key::kOptions] = options;
    summary[key::kCameraMap] = set.member(m).cameraMap;
    summary[key::kIterationsRequested] = set.member(m).iterations;
    summary[key::kIterationsDone] = set.iterationsDone(m);
    summary[key::kInterrupted] = interrupted() || set.stopped();
    summary[key::kIterationRecords] = iterationRecordsJson(set.records(m));
    summary[key::kCheckpoints] = checkpointsJson(set.checkpoints(m));
    summary[key::kMeanLuminance] = imageMean(mean);
    summary[key::kMeanVariance] = imageMean(variance);
    summary[key::kMeanCameraRaysUsed] = imageMean(values(channel::kCameraPaths));
    summary[key::kRegionMeanLuminance] = regionMeans(scene.objectNames(), objectOfPixel, mean);
    summary[key::kRegionMeanVariance] = regionMeans(scene.objectNames(), objectOfPixel, variance);
    summary[key::kMemory] = memory;
    if (Ranks::world().size() > 1) summary[key::kRanks] = Ranks::world().size();
    addRegionLabels(image, summary, scene.objectNames(), objectOfPixel);
    writeRunOutputs(dir, file::kRenderExr, file::kRenderPng, file::kRenderJson, image, channel::kMean,
                    summary);
    writeExr(dir + "/" + file::kCheckpointsExr, checkpointImage(scene, set.checkpoints(m)));
}

// Renders the set with progress on stderr and Ctrl-C between rotations, then writes member m into folder(m);
// memory is the set's memory estimate for the summaries. Under MPI the ranks split the rotations and rank 0
// alone prints and writes.
int renderAndWrite(SceneRun& run, std::vector<RenderSetMember> members, const Json& options,
                   const Json& memory, const std::string& label,
                   const std::function<std::string(size_t)>& folder) {
    const Ranks& ranks = Ranks::world();
    RenderSet set(run.geometry, std::move(members), run.pool);
    if (ranks.isRoot() && ranks.size() > 1)
        std::fprintf(stderr, "%s: %d MPI ranks, iteration i on rank i mod %d\n", label.c_str(), ranks.size(),
                     ranks.size());
    Progress progress(label, set.rotations());
    int rotationsDone = 0;
    set.run([] { return interrupted(); },
            [&](int done, int) {
                rotationsDone = done;
                progress.update(done);
            },
            ranks);
    if (!ranks.isRoot()) return exitStatus(set.stopped());
    progress.finish(rotationsDone);
    const std::vector<int> objectOfPixel = firstHitObjects(run.geometry);
    for (size_t m = 0; m < set.size(); ++m) {
        prepareOutputFolder(folder(m));
        writeRenderFolder(folder(m), run.scene, objectOfPixel, set, m, run.threads, options, memory);
        std::fprintf(stderr, "%s: wrote %s/%s, %s, %s, %s\n", label.c_str(), folder(m).c_str(),
                     file::kRenderExr, file::kRenderPng, file::kRenderJson, file::kCheckpointsExr);
    }
    return exitStatus(set.stopped());
}

}  // namespace

int renderCommand(const std::vector<std::string>& argv) {
    Arguments args(
        "render",
        "bdpm render SCENE --out DIR [--iterations K] [--light-paths N] "
        "[--camera-paths N | --camera-map FILE.exr [--camera-map-channel NAME]] [--radius F] [--bdd D] "
        "[--direct shadow|photons] [--seed S] [--threads T] [--rounding paper|fractional|stochastic] "
        "[--time-pixels]",
        bdpmRenderOptions("16", "10000", "4"));
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    RenderSetMember member{"render", renderSettingsFrom(args, scene),
                           static_cast<int>(args.integer("iterations", 1)),
                           args.given("camera-map") ? args.text("camera-map") : ""};
    const MemoryEstimate memory =
        renderSetMemory(scene, {member}, threadCountFrom(args), Ranks::world().size());
    checkMemoryFor(args, memory, "bdpm render");
    SceneRun run(args, scene);
    return renderAndWrite(run, {member}, optionsJson(args), memoryEstimateJson(memory), "render",
                          [&](size_t) { return run.outDir; });
}

int renderSetCommand(const std::vector<std::string>& argv) {
    std::vector<OptionSpec> options = bdpmRenderOptions("16", "10000", "4");
    options.push_back({"set", "", "JSON file listing the members (required; see bdpm render-set --help)"});
    Arguments args(
        "render-set",
        "bdpm render-set SCENE --set FILE.json --out DIR [--iterations K] [render options]\n"
        "  renders every member of FILE.json iteration by iteration in a fixed rotation, so that\n"
        "  their times are comparable, into DIR/NAME/ (render.exr, render.json, checkpoints.exr).\n"
        "  FILE.json: {\"members\": [{\"name\": N, \"light_paths\": L, \"camera_map\": EXR |\n"
        "  \"camera_paths\": C, \"rounding\": R, \"seed\": S, \"iterations\": K,\n"
        "  \"time_pixels\": B}, ...]}; missing fields take the options' values. A member with\n"
        "  fewer iterations than the longest spreads them evenly over the rotations.",
        options);
    if (!args.parseOrPrintHelp(argv)) return 0;
    args.require({"set"});
    const Scene scene = sceneFrom(args);
    std::vector<RenderSetMember> members =
        readRenderSetFile(args.text("set"), scene, renderSettingsFrom(args, scene),
                          static_cast<int>(args.integer("iterations", 1)),
                          args.given("camera-map") ? args.text("camera-map") : "");
    const MemoryEstimate memory = renderSetMemory(scene, members, threadCountFrom(args));
    checkMemoryFor(args, memory, "bdpm render-set");
    SceneRun run(args, scene);
    std::vector<std::string> names;
    for (const RenderSetMember& member : members) names.push_back(member.name);
    return renderAndWrite(run, std::move(members), optionsJson(args), memoryEstimateJson(memory),
                          "render-set", [&](size_t m) { return run.outDir + "/" + names[m]; });
}

int referenceCommand(const std::vector<std::string>& argv) {
    Arguments args("reference", "bdpm reference SCENE --out DIR [--samples N] [--seed S] [--threads T]",
                   {{"out", "", "output folder (required)"},
                    {"samples", "256", "paths per pixel"},
                    {"seed", "1", "random seed"},
                    {"threads", "0", "worker threads (0 = all cores)"},
                    maxMemoryOption()});
    if (!args.parseOrPrintHelp(argv)) return 0;
    const Scene scene = sceneFrom(args);
    const int samples = static_cast<int>(args.integer("samples", 1));
    const uint64_t seed = static_cast<uint64_t>(args.integer("seed", 0));
    const MemoryEstimate memory = referenceMemory(scene, threadCountFrom(args));
    checkMemoryFor(args, memory, "bdpm reference");
    SceneRun run(args, scene);

    // Path-trace in passes so that progress and Ctrl-C are responsive.
    PathTracer tracer(run.geometry, seed, run.pool);
    constexpr int kSamplesPerPass = 8;
    Progress progress("reference", samples);
    uint64_t rays = 0;
    while (tracer.samplesTaken() < samples && !interrupted()) {
        rays += tracer.renderPass(std::min(kSamplesPerPass, samples - tracer.samplesTaken())).rays;
        progress.update(tracer.samplesTaken());
    }
    progress.finish(tracer.samplesTaken());

    const int pixelCount = scene.pixelCount();
    std::vector<double> mean(pixelCount), variance(pixelCount), stderrOfMean(pixelCount),
        sampleCount(pixelCount);
    for (int p = 0; p < pixelCount; ++p) {
        const RunningStats& pixel = tracer.pixels()[p];
        mean[p] = pixel.mean();
        variance[p] = pixel.variance();
        stderrOfMean[p] = pixel.standardError();
        sampleCount[p] = static_cast<double>(pixel.count());
    }
    ExrImage image;
    image.width = scene.camera.width;
    image.height = scene.camera.height;
    addChannel(image, channel::kMean, mean);
    addChannel(image, channel::kVariance, variance);
    addChannel(image, channel::kMeanStderr, stderrOfMean);
    addChannel(image, channel::kSamples, sampleCount);
    Json summary = Json::object();
    summary[key::kCommand] = "reference";
    summary[key::kScene] = scene.sourcePath;
    summary[key::kSamplesRequested] = samples;
    summary[key::kSamplesDone] = tracer.samplesTaken();
    summary[key::kSeed] = seed;
    summary[key::kThreads] = run.threads;
    summary[key::kRayCount] = rays;
    summary[key::kInterrupted] = interrupted();
    summary[key::kMeanLuminance] = imageMean(mean);
    const std::vector<int> objectOfPixel = firstHitObjects(run.geometry);
    summary[key::kRegionMeanLuminance] = regionMeans(scene.objectNames(), objectOfPixel, mean);
    summary[key::kMemory] = memoryEstimateJson(memory);
    addRegionLabels(image, summary, scene.objectNames(), objectOfPixel);
    writeRunOutputs(run.outDir, file::kReferenceExr, file::kReferencePng, file::kReferenceJson, image,
                    channel::kMean, summary);
    std::fprintf(stderr, "reference: wrote %s/%s, %s, %s\n", run.outDir.c_str(), file::kReferenceExr,
                 file::kReferencePng, file::kReferenceJson);
    return exitStatus();
}

}  // namespace bdpm::cli
