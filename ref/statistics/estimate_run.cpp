#include "ref/statistics/estimate_run.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>

#include "ref/io/run_schema.h"
#include "ref/render/render_json.h"
#include "ref/statistics/decomposition_observer.h"

namespace bdpm {

long long runEstimate(BdpmRenderer& renderer, int threadCount, SavedEstimate& estimate,
                      const EstimatePlan& plan, RunMonitor& monitor, const Ranks& ranks,
                      const EstimateSaver& save) {
    const int size = ranks.size();
    const IterationShare share = iterationShare(plan.firstIteration, plan.requested, ranks.rank(), size);
    // Every rank has its first `common` iterations; a rank may have one more beyond them.
    const long long common = std::max(0LL, (plan.requested - plan.firstIteration) / size);

    // One rank sums into the estimate itself; several sum their own, added to rank 0's estimate on saving.
    const VarianceAccumulator& shape = estimate.accumulator;
    std::optional<VarianceAccumulator> own;
    if (size > 1) own.emplace(shape.width(), shape.height(), shape.lightPathCount(), shape.cameraPathCount());
    VarianceAccumulator& sums = own ? *own : estimate.accumulator;
    Json ownRecords = Json::array();
    Json& records = own ? ownRecords : estimate.iterationRecords;

    // Rank 0 saves the estimate with every rank's sums and records (the records in iteration order).
    const auto saveAll = [&](bool final, bool stopped) {
        if (size == 1) return save(estimate, final, stopped);
        const std::vector<std::string> states = ranks.gather(sums.toBytes());
        const std::vector<std::string> recordLists = ranks.gather(records.dump(0));
        if (!ranks.isRoot()) return;
        SavedEstimate merged = estimate;
        std::vector<Json> all;
        for (int r = 0; r < size; ++r) {
            const std::string source = "the sums of MPI rank " + std::to_string(r);
            merged.accumulator.merge(VarianceAccumulator::fromBytes(states[r], source));
            const Json rankRecords = parseJsonText(recordLists[r], source);
            for (const Json& record : rankRecords.items()) all.push_back(record);
        }
        std::stable_sort(all.begin(), all.end(), [](const Json& a, const Json& b) {
            return a.at(run_schema::key::kIteration).integer() < b.at(run_schema::key::kIteration).integer();
        });
        for (const Json& record : all) merged.iterationRecords.push(record);
        save(merged, final, stopped);
    };

    DecompositionObserver observer(sums, threadCount, sums.lightPathCount());
    monitor.begin("estimate", share.count);
    long long done = 0, sinceSave = 0;
    bool stopped = false;
    auto lastSave = std::chrono::steady_clock::now();
    for (long long k = 0; k < share.count; ++k) {
        // Stop only where every rank stops alike; a rank's one iteration beyond the common ones is finished.
        const bool shared = k < common;
        const bool stopHere = !monitor.advance(k);
        if (size == 1 ? stopHere : shared && ranks.any(stopHere)) {
            stopped = true;
            break;
        }
        const int iteration = static_cast<int>(share.first + k * share.stride);
        records.push(iterationRecordJson(renderer.renderIteration(iteration, &observer)));
        sums.finishIteration();
        ++done;
        sinceSave += size;  // every rank has rendered its k-th: size iterations in all
        if (!shared) continue;
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - lastSave).count();
        const bool dueHere =
            plan.checkpoints.due(static_cast<int>(std::min<long long>(sinceSave, 1 << 30)), seconds);
        // Rank 0's clock decides for every rank.
        if (!(size == 1 ? dueHere : ranks.broadcast(dueHere ? "1" : "0") == "1")) continue;
        saveAll(false, false);
        sinceSave = 0;
        lastSave = std::chrono::steady_clock::now();
    }
    monitor.end(done);
    saveAll(true, stopped);
    return done;
}

}  // namespace bdpm
