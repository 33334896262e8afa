#include "ref/cli/run_support.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ref/core/error.h"
#include "ref/io/output_folder_lock.h"
#include "ref/io/png_writer.h"

namespace bdpm::cli {
namespace {

std::atomic<bool> interruptFlag{false};

void onInterrupt(int) { interruptFlag = true; }

std::string formatSeconds(double seconds) {
    char text[32];
    if (seconds < 120)
        std::snprintf(text, sizeof text, "%.0fs", seconds);
    else
        std::snprintf(text, sizeof text, "%.0fm%02.0fs", std::floor(seconds / 60), std::fmod(seconds, 60));
    return text;
}

}  // namespace

void prepareOutputFolder(const std::string& dir) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error || !std::filesystem::is_directory(dir))
        throw InputError(dir + ": cannot create output folder" + (error ? " (" + error.message() + ")" : ""));
    const std::string probe = dir + "/.bdpm-write-probe-" + std::to_string(::getpid());
    std::ofstream out(probe);
    const bool writable = static_cast<bool>(out << "probe");
    out.close();
    std::remove(probe.c_str());
    if (!writable) throw InputError(dir + ": output folder is not writable");
    holdOutputFolderLock(dir);
}

void installInterruptHandler() {
    interruptFlag = false;
    std::signal(SIGINT, onInterrupt);
}

bool interrupted() { return interruptFlag; }

Progress::Progress(std::string label, long long total)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), lastPrint_(start_) {}

void Progress::update(long long done) {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - lastPrint_).count() < 1.0) return;
    lastPrint_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double remaining = done > 0 ? elapsed * static_cast<double>(total_ - done) / done : 0.0;
    std::fprintf(stderr, "%s: %lld/%lld iterations, %s elapsed, ~%s remaining\n", label_.c_str(), done,
                 total_, formatSeconds(elapsed).c_str(), formatSeconds(remaining).c_str());
}

void Progress::finish(long long done) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "%s: %lld/%lld iterations in %s%s\n", label_.c_str(), done, total_,
                 formatSeconds(elapsed).c_str(), done < total_ ? " (interrupted)" : "");
}

Json regionMeans(const Scene& scene, const std::vector<int>& objectOfPixel,
                 const std::vector<double>& values) {
    std::vector<double> sums(scene.objects.size(), 0.0);
    std::vector<long long> counts(scene.objects.size(), 0);
    for (size_t p = 0; p < values.size(); ++p) {
        if (objectOfPixel[p] < 0) continue;
        sums[objectOfPixel[p]] += values[p];
        ++counts[objectOfPixel[p]];
    }
    Json regions = Json::object();
    for (size_t k = 0; k < scene.objects.size(); ++k)
        if (counts[k] > 0) regions[scene.objects[k].name] = sums[k] / static_cast<double>(counts[k]);
    return regions;
}

double imageMean(const std::vector<double>& values) {
    double sum = 0;
    for (double value : values) sum += value;
    return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

void addChannel(ExrImage& image, const std::string& name, const std::vector<double>& values) {
    image.channels[name].assign(values.begin(), values.end());
}

void addRegionLabels(ExrImage& image, Json& summary, const Scene& scene,
                     const std::vector<int>& objectOfPixel) {
    image.channels["object_id"].assign(objectOfPixel.begin(), objectOfPixel.end());
    Json names = Json::array();
    for (const SceneObject& object : scene.objects) names.push(object.name);
    summary["objects"] = names;
    image.attributes["bdpm.objects"] = names.dump(0);
}

void writeRunOutputs(const std::string& dir, const std::string& name, const ExrImage& image,
                     const std::string& previewChannel, const Json& summary) {
    writeExr(dir + "/" + name + ".exr", image);
    writePng(dir + "/" + name + ".png", image.width, image.height, 1,
             toneMapPreview(image.channels.at(previewChannel)));
    writeFileAtomic(dir + "/" + name + ".json", summary.dump() + "\n");
}

}  // namespace bdpm::cli
