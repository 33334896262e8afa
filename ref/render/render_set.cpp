#include "ref/render/render_set.h"

#include <set>
#include <stdexcept>

namespace bdpm {

bool isCheckpointIteration(int iterationsDone) {
    return iterationsDone > 0 && (iterationsDone & (iterationsDone - 1)) == 0;
}

bool rendersInRotation(long long rotation, long long rotations, long long iterations) {
    return (rotation + 1) * iterations / rotations > rotation * iterations / rotations;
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
    checkpoint.mean = renderers_[m].accumulators().meanLuminance();
    checkpoints_[m].push_back(std::move(checkpoint));
}

void RenderSet::run(const std::function<bool()>& shouldStop, const std::function<void(int, int)>& onRotation) {
    for (int rotation = 0; rotation < rotations_ && !shouldStop(); ++rotation) {
        // One iteration of every member due in this rotation, always in the same order.
        for (size_t m = 0; m < members_.size(); ++m) {
            if (!rendersInRotation(rotation, rotations_, members_[m].iterations)) continue;
            records_[m].push_back(renderers_[m].renderIteration(iterationsDone(m)));
            if (isCheckpointIteration(iterationsDone(m))) takeCheckpoint(m);
        }
        onRotation(rotation + 1, rotations_);
    }
    // The final state is always a checkpoint.
    for (size_t m = 0; m < members_.size(); ++m)
        if (iterationsDone(m) > 0 &&
            (checkpoints_[m].empty() || checkpoints_[m].back().iterations != iterationsDone(m)))
            takeCheckpoint(m);
}

}  // namespace bdpm
