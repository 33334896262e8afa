// Synthetic timing data for the tests of the time sums and the per-pixel maps: known costs per pixel, and
// what a run with N_C(p) = k X(p) would measure.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/core/rng.h"
#include "ref/optimiser/optimiser.h"

namespace bdpm::test {

// A synthetic renderer's costs: t_C(p) per camera path, q(p) per grid query, t_M(p) per (camera, light) pair.
struct SyntheticCosts {
    std::vector<double> A, B, tC, q, tM;
};

inline SyntheticCosts syntheticCosts(int pixels, uint64_t seed) {
    SyntheticCosts costs;
    PathRng rng(seed, 0, RngRole::Test, 0);
    for (int p = 0; p < pixels; ++p) {
        costs.A.push_back(100 * rng.uniform());
        costs.B.push_back(rng.uniform());
        costs.tC.push_back(1e-6 * (1 + rng.uniform()));
        costs.q.push_back(2e-7 * (1 + rng.uniform()));
        costs.tM.push_back(1e-11 * (1 + rng.uniform()));
    }
    return costs;
}

// The times one run with N_C(p) = k X(p) measures in K iterations.
inline TimingRun syntheticRun(const SyntheticCosts& costs, const std::vector<double>& X, double k,
                              double lightPaths, double iterations) {
    TimingRun run;
    run.rayScale = k;
    run.lightPathCount = lightPaths;
    run.iterationCount = iterations;
    for (size_t p = 0; p < X.size(); ++p) {
        run.cameraTime += iterations * k * X[p] * costs.tC[p];
        run.mergeTime += iterations * k * X[p] * (costs.q[p] + lightPaths * costs.tM[p]);
    }
    run.lightTime = iterations * lightPaths * 3e-7;
    return run;
}

// sum_p X(p) t(p): a time sum such as hat(A t_C) computed directly from the maps.
inline double weightedSum(const std::vector<double>& X, const std::vector<double>& t) {
    double sum = 0;
    for (size_t p = 0; p < X.size(); ++p) sum += X[p] * t[p];
    return sum;
}

}  // namespace bdpm::test
