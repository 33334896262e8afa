// Several BDPM renders of one scene run interleaved, iteration by iteration, in a fixed rotation, so that a
// drift of the machine's speed hits all of them alike and their times can be compared (paper_notes.md
// 5.1, "Why one set"). A member with fewer iterations than the longest takes its iterations evenly
// spread over the rotations, so it too sees the whole run. Each member keeps its accumulators, its
// per-iteration records and checkpoints of its image after 1, 2, 4, ... iterations and after the last.
// Under MPI rotation r runs on rank r mod K, and rank 0 adds the ranks' iterations in rotation order, so
// that the accumulators, records and checkpoints are the bits of one process (paper_notes.md section 7,
// "Many machines").
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ref/distributed/ranks.h"
#include "ref/render/bdpm_renderer.h"

namespace bdpm {

struct RenderSetMember {
    std::string name;
    RenderSettings settings;
    int iterations = 0;     // K of this member
    std::string cameraMap;  // the file settings.cameraRays came from ("" for uniform rays), for the record
};

// A member's state after `iterations` of its iterations, for the error-against-time curves.
struct Checkpoint {
    int iterations = 0;
    double cpuSeconds = 0;     // cumulative thread CPU time of its phases (cpu_L + cpu_C + cpu_M)
    double phaseSeconds = 0;   // cumulative phase timers (T_L + T_C + T_M)
    double wallSeconds = 0;    // cumulative wall time of its iterations
    std::vector<double> mean;  // its image
};

// Checkpoints are taken after 2^j iterations (and after a member's last).
bool isCheckpointIteration(int iterationsDone);

// Whether a member of K iterations renders in rotation r of R (R = the largest K): floor((r+1)K/R) >
// floor(rK/R), so its iterations are spread evenly over the rotations.
bool rendersInRotation(long long rotation, long long rotations, long long iterations);
// The member's iteration that rotation r renders when rendersInRotation: floor(rK/R), the iterations it
// rendered in the rotations before.
int iterationInRotation(long long rotation, long long rotations, long long iterations);

class RenderSet {
public:
    // Throws std::invalid_argument (naming the member) for an empty set, a repeated name, iterations < 1 or
    // bad settings.
    RenderSet(const SceneGeometry& geometry, std::vector<RenderSetMember> members, ThreadPool& pool);

    // Renders every member's iterations in rotation. Before each rotation shouldStop() is asked; after each,
    // onRotation(rotations done, rotations) is called. With K ranks, rotation r runs on rank r mod K, rounds
    // of K rotations at a time: shouldStop() is asked before each round on every rank and the round is
    // skipped when any says yes. Rank 0 then holds the accumulators, records and checkpoints below, and is
    // the only rank that calls onRotation; the other ranks hold nothing.
    void run(const std::function<bool()>& shouldStop, const std::function<void(int, int)>& onRotation,
             const Ranks& ranks);

    size_t size() const { return members_.size(); }
    const RenderSetMember& member(size_t m) const { return members_[m]; }
    // Every iteration's sums of member m: its renderer's, or with several ranks those rank 0 added up.
    const PixelAccumulators& accumulators(size_t m) const;
    const std::vector<IterationRecord>& records(size_t m) const { return records_[m]; }
    int iterationsDone(size_t m) const { return static_cast<int>(records_[m].size()); }
    // Checkpoints in the order taken; after run() the last is the final state.
    const std::vector<Checkpoint>& checkpoints(size_t m) const { return checkpoints_[m]; }
    int rotations() const { return rotations_; }
    // Whether run stopped before the last rotation because shouldStop() said so (on any rank).
    bool stopped() const { return stopped_; }

private:
    void runOnRanks(const std::function<bool()>& shouldStop, const std::function<void(int, int)>& onRotation,
                    const Ranks& ranks);
    void takeCheckpoint(size_t m);
    void takeFinalCheckpoints();

    std::vector<RenderSetMember> members_;
    std::vector<BdpmRenderer> renderers_;
    std::vector<PixelAccumulators> merged_;  // rank 0's sums of every rank's iterations (several ranks only)
    std::vector<std::vector<IterationRecord>> records_;
    std::vector<std::vector<Checkpoint>> checkpoints_;
    int rotations_ = 0;
    bool stopped_ = false;
};

}  // namespace bdpm
