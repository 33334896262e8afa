#include "ref/render/render_set.h"

#include <set>
#include <stdexcept>
#include <string>

#include "ref/distributed/message.h"
#include "ref/render/iteration_pixels.h"

namespace bdpm {

bool isCheckpointIteration(int iterationsDone) {
    return iterationsDone > 0 && (iterationsDone & (iterationsDone - 1)) == 0;
}

bool rendersInRotation(long long rotation, long long rotations, long long iterations) {
    return (rotation + 1) * iterations / rotations > rotation * iterations / rotations;
}

int iterationInRotation(long long rotation, long long rotations, long long iterations) {
    return static_cast<int>(rotation * iterations / rotations);
}

RenderSet::RenderSet(const SceneGeometry& geometry, std::vector<RenderSetMember> members, ThreadPool& pool)
    : members_(std::move(members)) {
    if (members_.empty()) throw std::invalid_argument("render set: no members");
    std::set<std::string> names;
    for (const RenderSetMember& member : members_) {
        if (member.name.empty() || !names.insert(member.name).second)
            throw std::invalid_argument("render set: member name '" + member.name + "' is empty or repeated");
        if (member.iterations < 1)
            throw std::invalid_argument("render set member '" + member.name + "': iterations must be >= 1");
        rotations_ = std::max(rotations_, member.iterations);
    }
    renderers_.reserve(members_.size());
    for (const RenderSetMember& member : members_) {
        try {
            renderers_.emplace_back(geometry, member.settings, pool);
        } catch (const std::invalid_argument& error) {
            throw std::invalid_argument("render set member '" + member.name + "': " + error.what());
        }
    }
    records_.resize(members_.size());
    checkpoints_.resize(members_.size());
}

void RenderSet::takeCheckpoint(size_t m) {
    Checkpoint checkpoint;
    checkpoint.iterations = iterationsDone(m);
    for (const IterationRecord& record : records_[m]) {
        checkpoint.cpuSeconds += record.lightCpuSeconds + record.cameraCpuSeconds + record.mergeCpuSeconds;
        checkpoint.phaseSeconds += record.lightSeconds + record.cameraSeconds + record.mergeSeconds;
        checkpoint.wallSeconds += record.wallSeconds;
    }
    checkpoint.mean = accumulators(m).meanLuminance();
    checkpoints_[m].push_back(std::move(checkpoint));
}

const PixelAccumulators& RenderSet::accumulators(size_t m) const {
    return merged_.empty() ? renderers_[m].accumulators() : merged_[m];
}

void RenderSet::run(const std::function<bool()>& shouldStop, const std::function<void(int, int)>& onRotation,
                    const Ranks& ranks) {
    if (ranks.size() > 1) return runOnRanks(shouldStop, onRotation, ranks);
    for (int rotation = 0; rotation < rotations_; ++rotation) {
        if (shouldStop()) {
            stopped_ = true;
            break;
        }
        // One iteration of every member due in this rotation, always in the same order.
        for (size_t m = 0; m < members_.size(); ++m) {
            if (!rendersInRotation(rotation, rotations_, members_[m].iterations)) continue;
            records_[m].push_back(renderers_[m].renderIteration(iterationsDone(m)));
            if (isCheckpointIteration(iterationsDone(m))) takeCheckpoint(m);
        }
        onRotation(rotation + 1, rotations_);
    }
    takeFinalCheckpoints();
}

void RenderSet::runOnRanks(const std::function<bool()>& shouldStop,
                           const std::function<void(int, int)>& onRotation, const Ranks& ranks) {
    const int size = ranks.size();
    const size_t pixelCount = renderers_.front().accumulators().pathLuminanceSum.size();
    // Rank 0 adds every rank's iterations into sums of its own; each renderer holds one iteration at a time.
    if (ranks.isRoot()) merged_.resize(members_.size());
    for (PixelAccumulators& sums : merged_) sums.reset(static_cast<int>(pixelCount));
    for (long long round = 0; round < rotations_; round += size) {
        // Every rank stops before the same round, so that what is written is rotations [0, round).
        if (ranks.any(shouldStop())) {
            stopped_ = true;
            break;
        }
        // This rank's rotation of the round: each due member's iteration record and part, taken out of its
        // renderer so that the next iteration starts from empty accumulators.
        MessageWriter mine;
        const long long rotation = round + ranks.rank();
        for (size_t m = 0; rotation < rotations_ && m < members_.size(); ++m) {
            if (!rendersInRotation(rotation, rotations_, members_[m].iterations)) continue;
            const int iteration = iterationInRotation(rotation, rotations_, members_[m].iterations);
            mine.put(renderers_[m].renderIteration(iteration));
            writeIterationPixels(mine, takeIterationPixels(renderers_[m].mutableAccumulators(), iteration,
                                                           members_[m].settings.timePixels));
        }
        const std::vector<std::string> parts = ranks.gather(mine.bytes());
        // Rank 0 adds the round's rotations in rotation order, the order of one process.
        for (long long r = 0; r < static_cast<long long>(parts.size()) && round + r < rotations_; ++r) {
            MessageReader message(parts[static_cast<size_t>(r)],
                                  "the iterations of MPI rank " + std::to_string(r));
            for (size_t m = 0; m < members_.size(); ++m) {
                if (!rendersInRotation(round + r, rotations_, members_[m].iterations)) continue;
                records_[m].push_back(message.get<IterationRecord>());
                const IterationPixels part =
                    readIterationPixels(message, pixelCount, members_[m].settings.timePixels);
                if (part.iteration != iterationsDone(m) - 1 || records_[m].back().iteration != part.iteration)
                    throw std::logic_error("render set member '" + members_[m].name + "': MPI rank " +
                                           std::to_string(r) + " sent iteration " +
                                           std::to_string(part.iteration) + " where " +
                                           std::to_string(iterationsDone(m) - 1) + " was due");
                addIterationPixels(merged_[m], part);
                if (isCheckpointIteration(iterationsDone(m))) takeCheckpoint(m);
            }
            if (!message.atEnd())
                throw std::logic_error("MPI rank " + std::to_string(r) + " sent more than its iterations");
            onRotation(static_cast<int>(round + r + 1), rotations_);
        }
    }
    if (ranks.isRoot()) takeFinalCheckpoints();
}

void RenderSet::takeFinalCheckpoints() {
    // The final state is always a checkpoint.
    for (size_t m = 0; m < members_.size(); ++m)
        if (iterationsDone(m) > 0 &&
            (checkpoints_[m].empty() || checkpoints_[m].back().iterations != iterationsDone(m)))
            takeCheckpoint(m);
}

}  // namespace bdpm
