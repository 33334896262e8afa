// What a run will hold in memory at its peak, estimated from its settings before anything is allocated, and
// the limit it is checked against: so that a run the machine cannot hold is refused at once with the reason,
// instead of failing or swapping after minutes (paper_notes.md section 7, "Resource limits").
//
// The estimate is an upper bound of what the run touches (its resident memory): every part is what the code
// allocates and fills, sized from the same rules the code uses (the renderer's reserves, the grid's table
// size, vector doubling where a buffer grows), and bounded where it depends on the random paths (photons per
// light path, photons per query). tests/test_memory_estimate.cpp checks it against the measured peak of
// `bdpm` runs.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ref/io/json.h"
#include "ref/render/render_set.h"
#include "ref/scene/scene.h"

namespace bdpm {

struct MemoryPart {
    std::string name;
    double bytes = 0;
};

class MemoryEstimate {
public:
    // Adds bytes to the part called name (created on first use; parts keep their first order).
    void add(const std::string& name, double bytes);
    // Adds every part of other, scaled by times.
    void add(const MemoryEstimate& other, double times = 1);
    double total() const;
    double part(const std::string& name) const;  // 0 for a part never added
    const std::vector<MemoryPart>& parts() const { return parts_; }
    // "1.1 TiB (photons 563 GiB, photon grid 551 GiB, per-pixel state 73 MiB)": the total and its largest
    // parts.
    std::string describe(size_t largestParts = 3) const;

private:
    std::vector<MemoryPart> parts_;
};

// Part names, as the refusal message prints them.
namespace memory_part {
inline constexpr char kPhotons[] = "photons";               // the light jobs' photons and cell keys
inline constexpr char kPhotonGrid[] = "photon grid";        // the grid's sorted copy and its tables
inline constexpr char kPixelState[] = "per-pixel state";    // accumulators, variance batches, estimators
inline constexpr char kCameraBuffers[] = "camera buffers";  // per thread: the largest job's merge vertices
inline constexpr char kContributions[] = "contribution lists";  // per thread: one pixel's (i, F) pairs
inline constexpr char kCheckpoints[] = "checkpoints";           // render-set's images after 2^j iterations
inline constexpr char kRecords[] = "iteration records";         // per iteration, with their JSON
inline constexpr char kOutputs[] = "outputs";                   // the images and files written at the end
inline constexpr char kGeometry[] = "geometry";                 // the scene's triangles and the ray caster
inline constexpr char kAllocator[] = "allocator";               // what malloc keeps beyond the parts
inline constexpr char kRankMessages[] = "MPI messages";  // a render split over ranks: one round's iterations
}  // namespace memory_part

// The bound on the photons of one iteration: N_L / (1 - rho_max) on average at most. Where the renderer's
// reserve (BdpmRenderer::reservedPhotonsPerLightPath) covers it, the buffers keep the reserve's size; where
// it does not (rho_max > 0.875), a chunk that outgrows its reserve doubles, so twice the bound with the same
// margin.
double photonCapacityBound(const Scene& scene, uint32_t lightPathCount);
// Photons one grid query of radius R can find at most: the surface within the merge sphere, at most three
// planes through its centre (3 pi R^2), at the scene's largest photon density, and never more than all the
// photons. The largest density: first-generation photons at the surface nearest the light, N_L / (4 pi d^2)
// per unit area, and every later generation at most rho_max times the one before (a Lambert surface's
// irradiance is at most the largest exitance around it), so 1 / (1 - rho_max) times that in all.
double photonsPerQueryBound(const Scene& scene, uint32_t lightPathCount, double radius);

// Bytes of the scene's geometry (triangles, normals, the ray caster): kGeometryBytesPerTriangle per
// triangle, measured as 420 on a 327680-triangle icosphere.
constexpr double kGeometryBytesPerTriangle = 512;
// The allocator's allowance: kAllocatorShare of the other parts (freed temporaries it keeps, rounding of
// blocks) plus kAllocatorBytesPerThread per thread (each worker's first arena heap and stack).
constexpr double kAllocatorShare = 0.03;
constexpr double kAllocatorBytesPerThread = 1 << 20;
// Bytes one IterationRecord costs as JSON (a map of 16 keys) and its text: all that building and dumping it
// allocates, freed or not, was 7.4 KiB (tests/test_memory_estimate.cpp).
constexpr double kJsonBytesPerRecord = 8192;

// One BdpmRenderer (photons, grid, per-pixel accumulators, camera buffers) with threadCount threads.
MemoryEstimate rendererMemory(const Scene& scene, const RenderSettings& settings, int threadCount);
// `bdpm render` and `bdpm render-set`: every member's renderer, records and checkpoints at once, the
// geometry, and the outputs of one member at a time. Split over ranks > 1 MPI ranks, rank 0's (the
// largest): also every member's sums of all ranks and one round's messages from every rank.
MemoryEstimate renderSetMemory(const Scene& scene, const std::vector<RenderSetMember>& members,
                               int threadCount, int ranks = 1);
// `bdpm estimate`: the renderer, the per-pixel estimators (VarianceAccumulator), each thread's contribution
// list and the outputs, for totalIterations iterations in all (those resumed included).
MemoryEstimate estimateMemory(const Scene& scene, const RenderSettings& settings, int threadCount,
                              long long totalIterations);
// `bdpm timing`: one run's renderer at a time (the largest of runSettings), every run's per-pixel timers,
// the coefficient maps and the outputs.
MemoryEstimate timingMemory(const Scene& scene, const std::vector<RenderSettings>& runSettings,
                            int threadCount, int iterations);
// `bdpm reference`: the path tracer's per-pixel statistics and the outputs.
MemoryEstimate referenceMemory(const Scene& scene, int threadCount);

// The summaries' "memory" entry: {"estimate_bytes": total, "estimate_parts": {name: bytes}} (the peak
// resident bytes are added when the summary is written, writeSummary).
Json memoryEstimateJson(const MemoryEstimate& estimate);

// The memory a run may use, and where that number came from.
struct MemoryLimit {
    double bytes = 0;
    std::string source;  // what follows the number: "available (MemAvailable in /proc/meminfo)", "allowed by
                         // --max-memory"
};
// What this machine can give a new process now: MemAvailable of /proc/meminfo, or less where a cgroup limit
// (v2 memory.max, v1 memory.limit_in_bytes) less the cgroup's use is lower. Empty when neither is readable.
std::optional<MemoryLimit> machineMemoryLimit();
// "123", "64K", "512M", "16G", "1.5T" (binary units, case-insensitive, an optional trailing "B" or "iB"):
// bytes. Throws InputError naming option and the text.
double parseMemorySize(const std::string& text, const std::string& option);
// "512 MiB", "1.1 TiB", with three significant digits.
std::string formatBytes(double bytes);
// Throws InputError "memory: COMMAND needs about ... (largest parts), more than the ... (source); ..." when
// estimate exceeds limit.
void checkMemory(const MemoryEstimate& estimate, const MemoryLimit& limit, const std::string& command);

}  // namespace bdpm
