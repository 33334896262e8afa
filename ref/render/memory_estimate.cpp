#include "ref/render/memory_estimate.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "ref/core/error.h"
#include "ref/core/vec3.h"
#include "ref/io/run_schema.h"
#include "ref/photon/photon_grid.h"
#include "ref/statistics/variance_decomposition.h"

namespace bdpm {
namespace {

using namespace memory_part;

// Distance from p to triangle (a, b, c): the closest point by its Voronoi region (Ericson, Real-Time
// Collision Detection, 5.1.5).
double distanceToTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return length(p - a);
    const Vec3 bp = p - b;
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return length(p - b);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return length(p - (a + ab * (d1 / (d1 - d3))));
    const Vec3 cp = p - c;
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return length(p - c);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return length(p - (a + ac * (d2 / (d2 - d6))));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
        return length(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
    const double denominator = 1 / (va + vb + vc);
    return length(p - (a + ab * (vb * denominator) + ac * (vc * denominator)));
}

double pixelCount(const Scene& scene) { return static_cast<double>(scene.pixelCount()); }

// Merge vertices per camera path: x_{BDD+1} alone when the direct light comes by shadow rays, else x_1 ..
// x_{BDD+1}.
double mergesPerPath(const RenderSettings& settings) {
    return settings.directLight == DirectLight::NextEvent ? 1.0 : settings.diffuseDepth + 1.0;
}

double largestCameraRays(const RenderSettings& settings) {
    double largest = 1;
    for (double rays : settings.cameraRays) largest = std::max(largest, std::ceil(rays));
    return largest;
}

// Checkpoints of a member of K iterations: after 2^j <= K iterations and after the last.
double checkpointCount(int iterations) {
    int count = 0;
    for (int done = 1; done <= iterations; ++done) count += isCheckpointIteration(done);
    return count + (isCheckpointIteration(iterations) ? 0 : 1);
}

// The records of K iterations: the vector (which may double) and their JSON.
double recordBytes(long long iterations, double jsonCopies) {
    return static_cast<double>(iterations) * (2 * sizeof(IterationRecord) + jsonCopies * kJsonBytesPerRecord);
}

// An image of `channels` float channels held once and once more encoded (EXR's compression is at worst the
// raw size).
double imageBytes(const Scene& scene, size_t channels) {
    return 2.0 * pixelCount(scene) * static_cast<double>(channels) * sizeof(float);
}

// PixelAccumulators per pixel: the sums, counts, statistics, variance batches and per-pixel timers.
double accumulatorBytesPerPixel() {
    return 3 * sizeof(double) + sizeof(uint64_t) + sizeof(RunningStats) +
           (1 + run_schema::kVarianceBatches) * sizeof(WeightedRunningStats);
}

// What the allocator adds to the parts: a first heap per worker thread and the freed temporaries it keeps.
void addAllocatorAllowance(MemoryEstimate& estimate, int threadCount) {
    estimate.add(kAllocator,
                 kAllocatorShare * estimate.total() + kAllocatorBytesPerThread * std::max(1, threadCount));
}

double geometryBytes(const Scene& scene) {
    return kGeometryBytesPerTriangle * static_cast<double>(scene.triangles.size());
}

// Reads the first number of a file ("max" or a number of 2^62 and more: no limit).
std::optional<double> readLimitFile(const std::string& path) {
    std::ifstream file(path);
    std::string word;
    if (!(file >> word) || word == "max") return std::nullopt;
    errno = 0;
    char* end = nullptr;
    const double value = std::strtod(word.c_str(), &end);
    if (errno != 0 || end == word.c_str() || !(value >= 0) || value >= 0x1p62) return std::nullopt;
    return value;
}

// The cgroup memory limit less its use, from /proc/self/cgroup: v2 ("0::PATH", memory.max and
// memory.current) or v1 (the "memory" hierarchy, memory.limit_in_bytes and memory.usage_in_bytes), under the
// usual mount points; a container sees its own cgroup at the mount's root.
std::optional<MemoryLimit> cgroupMemoryLimit() {
    std::ifstream cgroups("/proc/self/cgroup");
    std::optional<MemoryLimit> lowest;
    for (std::string line; std::getline(cgroups, line);) {
        const size_t first = line.find(':'), second = line.find(':', first + 1);
        if (first == std::string::npos || second == std::string::npos) continue;
        const std::string controllers = line.substr(first + 1, second - first - 1);
        const std::string path = line.substr(second + 1);
        std::vector<std::string> folders;
        std::string limitName, usageName;
        if (line.compare(0, first, "0") == 0 && controllers.empty()) {
            folders = {"/sys/fs/cgroup" + path, "/sys/fs/cgroup/unified" + path, "/sys/fs/cgroup"};
            limitName = "memory.max";
            usageName = "memory.current";
        } else if (("," + controllers + ",").find(",memory,") != std::string::npos) {
            folders = {"/sys/fs/cgroup/memory" + path, "/sys/fs/cgroup/memory"};
            limitName = "memory.limit_in_bytes";
            usageName = "memory.usage_in_bytes";
        } else {
            continue;
        }
        for (const std::string& folder : folders) {
            const std::string limitPath = folder + "/" + limitName;
            if (!std::ifstream(limitPath)) continue;
            const std::optional<double> limit = readLimitFile(limitPath);
            if (limit) {
                const double used = readLimitFile(folder + "/" + usageName).value_or(0.0);
                const double free = std::max(0.0, *limit - used);
                if (!lowest || free < lowest->bytes)
                    lowest = MemoryLimit{free, "available (the cgroup limit " + limitPath + " less its use)"};
            }
            break;
        }
    }
    return lowest;
}

}  // namespace

void MemoryEstimate::add(const std::string& name, double bytes) {
    for (MemoryPart& part : parts_)
        if (part.name == name) {
            part.bytes += bytes;
            return;
        }
    parts_.push_back({name, bytes});
}

void MemoryEstimate::add(const MemoryEstimate& other, double times) {
    for (const MemoryPart& part : other.parts_) add(part.name, times * part.bytes);
}

double MemoryEstimate::total() const {
    double sum = 0;
    for (const MemoryPart& part : parts_) sum += part.bytes;
    return sum;
}

double MemoryEstimate::part(const std::string& name) const {
    for (const MemoryPart& part : parts_)
        if (part.name == name) return part.bytes;
    return 0;
}

std::string MemoryEstimate::describe(size_t largestParts) const {
    std::vector<MemoryPart> sorted = parts_;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const MemoryPart& a, const MemoryPart& b) { return a.bytes > b.bytes; });
    std::string text = formatBytes(total()) + " (";
    for (size_t k = 0; k < std::min(largestParts, sorted.size()); ++k)
        text += (k ? ", " : "") + sorted[k].name + " " + formatBytes(sorted[k].bytes);
    return text + (sorted.size() > largestParts ? ", ...)" : ")");
}

double photonCapacityBound(const Scene& scene, uint32_t lightPathCount) {
    const double meanBound = 1.0 / (1.0 - scene.largestAlbedo());
    const double reserved = BdpmRenderer::reservedPhotonsPerLightPath(scene);
    const double perPath = BdpmRenderer::kPhotonMargin * meanBound <= reserved
                               ? reserved
                               : 2 * BdpmRenderer::kPhotonMargin * meanBound;
    return perPath * static_cast<double>(lightPathCount);
}

double photonsPerQueryBound(const Scene& scene, uint32_t lightPathCount, double radius) {
    double nearest = INFINITY;
    for (const Triangle& triangle : scene.triangles)
        nearest = std::min(nearest,
                           distanceToTriangle(scene.light.position, triangle.p0, triangle.p1, triangle.p2));
    const double allPhotons = photonCapacityBound(scene, lightPathCount);
    if (!(nearest > 0)) return allPhotons;
    const double density =
        static_cast<double>(lightPathCount) / (4 * kPi * nearest * nearest) / (1.0 - scene.largestAlbedo());
    return std::min(allPhotons, density * 3 * kPi * radius * radius);
}

MemoryEstimate rendererMemory(const Scene& scene, const RenderSettings& settings, int threadCount) {
    MemoryEstimate estimate;
    const double threads = std::max(1, threadCount);
    const double photons = photonCapacityBound(scene, settings.lightPathCount);
    // The light jobs' photons and their cell keys.
    estimate.add(kPhotons, photons * (sizeof(Photon) + sizeof(uint32_t)));
    // The sorted copy, the build's scratch (each photon's bucket and sort entry) and the bucket starts.
    const double table = static_cast<double>(PhotonGrid::tableSizeFor(static_cast<size_t>(photons)));
    estimate.add(kPhotonGrid, photons * (PhotonGrid::kBytesPerPhoton + PhotonGrid::kSortBytesPerPhoton) +
                                  table * sizeof(uint32_t));
    // PixelAccumulators, N_C(p) held by the settings of the command and of the renderer, and its rounding.
    estimate.add(kPixelState,
                 pixelCount(scene) * (accumulatorBytesPerPixel() + 2 * sizeof(double) + sizeof(int)));
    const int jobPixels = BdpmRenderer::pixelsPerJob(settings.timePixels);
    const double pathsPerJob =
        static_cast<double>(BdpmRenderer::largestJobCameraPaths(settings.cameraRays, jobPixels));
    // Per path of a job: its merges, merge end and direct light; per pixel: N_C and the two ray counts. The
    // wavefront adds each path's pixel and index in the pixel, and its state of at most kWavefrontPaths
    // paths.
    const bool wavefront = settings.pipeline == RenderPipeline::Wavefront;
    const double perPath = mergesPerPath(settings) * sizeof(MergeVertex) + sizeof(uint32_t) + sizeof(double) +
                           (wavefront ? 2 * sizeof(uint32_t) : 0);
    using Job = CameraJob;
    // With the bounce's lanes: a path's index, its stream, and 12 coordinates.
    const double perWavefrontPath = 2 * sizeof(Job::ActivePath) + 3 * sizeof(Ray) + sizeof(SurfacePoint) +
                                    2 * sizeof(uint8_t) + sizeof(Job::PendingShadow) + sizeof(uint32_t) +
                                    (settings.diffuseDepth + 1) * sizeof(Job::PendingMerge) +
                                    sizeof(uint32_t) + 2 * sizeof(uint64_t) + 12 * sizeof(double);
    const double wavefrontPaths =
        wavefront ? std::min(pathsPerJob, static_cast<double>(kWavefrontPaths)) : 0.0;
    estimate.add(kCameraBuffers, threads * (pathsPerJob * perPath + wavefrontPaths * perWavefrontPath +
                                            jobPixels * 3 * sizeof(int)));
    return estimate;
}

MemoryEstimate renderSetMemory(const Scene& scene, const std::vector<RenderSetMember>& members,
                               int threadCount, int ranks) {
    MemoryEstimate estimate;
    estimate.add(kGeometry, geometryBytes(scene));
    double largestOutput = 0;
    for (const RenderSetMember& member : members) {
        estimate.add(rendererMemory(scene, member.settings, threadCount));
        if (ranks > 1) {
            // Rank 0's sums of every rank's iterations, and the member's part of a round's messages: this
            // rank's, every rank's gathered and split (twice), one read back. A part is the sums, counts
            // and estimates (and the timers) of every pixel, and a record.
            estimate.add(kPixelState, pixelCount(scene) * accumulatorBytesPerPixel());
            const double part = pixelCount(scene) * sizeof(double) * (member.settings.timePixels ? 5 : 3) +
                                sizeof(IterationRecord);
            estimate.add(kRankMessages, (2.0 * ranks + 2) * part);
        }
        estimate.add(kRecords, recordBytes(member.iterations, 1));
        // Each checkpoint's image, and checkpoints.exr's float channels.
        estimate.add(kCheckpoints, checkpointCount(member.iterations) * pixelCount(scene) *
                                       (sizeof(double) + 2 * sizeof(float)));
        // render.exr and the double images it is made from (about 16 per pixel), written a member at a time.
        largestOutput = std::max(
            largestOutput, imageBytes(scene, run_schema::renderChannels(member.settings.timePixels).size()) +
                               16 * sizeof(double) * pixelCount(scene));
    }
    estimate.add(kOutputs, largestOutput);
    addAllocatorAllowance(estimate, threadCount);
    return estimate;
}

MemoryEstimate estimateMemory(const Scene& scene, const RenderSettings& settings, int threadCount,
                              long long totalIterations) {
    MemoryEstimate estimate = rendererMemory(scene, settings, threadCount);
    estimate.add(kGeometry, geometryBytes(scene));
    const double pixels = pixelCount(scene);
    const double stateBytes = static_cast<double>(VarianceAccumulator::fileBytes(
        static_cast<uint64_t>(scene.camera.width), static_cast<uint64_t>(scene.camera.height)));
    // VarianceAccumulator and one iteration's terms per pixel.
    estimate.add(kPixelState, pixels * (sizeof(PixelVarianceStats) + sizeof(VarianceTerms)));
    // Each thread's list of one pixel's (i, F) pairs, which doubles as it grows, and its per-camera-path
    // sums.
    const double pathsPerPixel = largestCameraRays(settings);
    const double radius = settings.radiusFraction * scene.sceneSize();
    const double pairs = pathsPerPixel * mergesPerPath(settings) *
                         photonsPerQueryBound(scene, settings.lightPathCount, radius);
    estimate.add(kContributions,
                 std::max(1, threadCount) * (2 * pairs * PixelPairCollector::kContributionBytes +
                                             4 * pathsPerPixel * sizeof(double)));
    // The records and their JSON twice (the list and the summary holding it).
    estimate.add(kRecords, recordBytes(totalIterations, 2));
    // coeffs.state (read when resuming, written at each checkpoint), coeffs.exr's channels with the double
    // maps they come from (which may double as they grow), the object ids.
    estimate.add(kOutputs, 2 * stateBytes + imageBytes(scene, run_schema::coefficientChannels().size()) +
                               pixels * (24 * sizeof(double) + sizeof(int)));
    addAllocatorAllowance(estimate, threadCount);
    return estimate;
}

MemoryEstimate timingMemory(const Scene& scene, const std::vector<RenderSettings>& runSettings,
                            int threadCount, int iterations) {
    MemoryEstimate estimate;
    MemoryEstimate largest;
    for (const RenderSettings& settings : runSettings) {
        const MemoryEstimate run = rendererMemory(scene, settings, threadCount);
        if (run.total() > largest.total()) largest = run;
    }
    estimate.add(largest);
    estimate.add(kGeometry, geometryBytes(scene));
    const double pixels = pixelCount(scene);
    // Each run's per-pixel timers and paths (3 doubles), held twice.
    estimate.add(kPixelState, 2.0 * static_cast<double>(runSettings.size()) * pixels * 3 * sizeof(double));
    estimate.add(kRecords,
                 static_cast<double>(runSettings.size()) * iterations * 2 * sizeof(IterationRecord));
    // coeffs.exr read, the maps A, B, C and their smoothing, the per-pixel times and timing.exr.
    estimate.add(kOutputs, imageBytes(scene, run_schema::coefficientChannels().size()) +
                               imageBytes(scene, run_schema::timingChannels().size()) +
                               pixels * 16 * sizeof(double));
    addAllocatorAllowance(estimate, threadCount);
    return estimate;
}

MemoryEstimate referenceMemory(const Scene& scene, int threadCount) {
    MemoryEstimate estimate;
    estimate.add(kGeometry, geometryBytes(scene));
    const double pixels = pixelCount(scene);
    estimate.add(kPixelState, pixels * sizeof(RunningStats));
    estimate.add(kOutputs, imageBytes(scene, run_schema::referenceChannels().size()) +
                               pixels * (4 * sizeof(double) + sizeof(int)));
    addAllocatorAllowance(estimate, threadCount);
    return estimate;
}

Json memoryEstimateJson(const MemoryEstimate& estimate) {
    Json memory = Json::object();
    memory[run_schema::key::kMemoryEstimateBytes] = estimate.total();
    Json& parts = memory[run_schema::key::kMemoryEstimateParts];
    parts = Json::object();
    for (const MemoryPart& part : estimate.parts()) parts[part.name] = part.bytes;
    return memory;
}

std::optional<MemoryLimit> machineMemoryLimit() {
    std::optional<MemoryLimit> limit;
    std::ifstream meminfo("/proc/meminfo");
    for (std::string line; std::getline(meminfo, line);) {
        std::istringstream words(line);
        std::string name, unit;
        double kibibytes = 0;
        if (words >> name >> kibibytes >> unit && name == "MemAvailable:" && unit == "kB")
            limit = MemoryLimit{kibibytes * 1024, "available (MemAvailable in /proc/meminfo)"};
    }
    const std::optional<MemoryLimit> cgroup = cgroupMemoryLimit();
    if (cgroup && (!limit || cgroup->bytes < limit->bytes)) limit = cgroup;
    return limit;
}

double parseMemorySize(const std::string& text, const std::string& option) {
    const auto refuse = [&] {
        return InputError("command line: " + option + " '" + text +
                          "': expected bytes, or a number with K, M, G or T (binary units)");
    };
    errno = 0;
    char* end = nullptr;
    const double number = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || errno == ERANGE || !std::isfinite(number) || !(number > 0))
        throw refuse();
    std::string unit(end);
    for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    if (unit.size() == 3 && unit.compare(1, 2, "IB") == 0) unit.resize(1);
    if (unit.size() == 2 && unit[1] == 'B') unit.resize(1);
    const std::string units = "KMGT";
    if (unit.empty() || unit == "B") return number;
    const size_t power = units.find(unit);
    if (unit.size() != 1 || power == std::string::npos) throw refuse();
    return number * std::pow(1024.0, static_cast<double>(power + 1));
}

std::string formatBytes(double bytes) {
    const char* const units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB"};
    int unit = 0;
    while (bytes >= 1024 && unit < 5) {
        bytes /= 1024;
        ++unit;
    }
    char text[32];
    std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.3g %s", bytes, units[unit]);
    return text;
}

void checkMemory(const MemoryEstimate& estimate, const MemoryLimit& limit, const std::string& command) {
    if (estimate.total() <= limit.bytes) return;
    throw InputError("memory: " + command + " needs about " + estimate.describe() + ", more than the " +
                     formatBytes(limit.bytes) + " " + limit.source +
                     ": lower --light-paths, the camera paths or the resolution, or set --max-memory");
}

}  // namespace bdpm
