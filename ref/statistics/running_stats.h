// Count, mean and sum of squared deviations of a stream of numbers (Welford), with the parallel
// merge of Chan, Golub and LeVeque, so that accumulators of disjoint streams combine to the whole.
#pragma once

#include <cstdint>

namespace bdpm {

class RunningStats {
public:
    RunningStats() = default;
    // Rebuilds an accumulator from a saved state; throws std::invalid_argument if the state is impossible.
    static RunningStats fromState(int64_t count, double mean, double sumSquaredDeviations);

    void add(double value);
    // Afterwards *this describes the union of both streams (order-independent up to rounding).
    void merge(const RunningStats& other);

    int64_t count() const { return count_; }
    double mean() const { return mean_; }
    // M2 = sum of (x - mean)^2.
    double sumSquaredDeviations() const { return m2_; }
    // Unbiased sample variance M2 / (n - 1); 0 for fewer than two values.
    double variance() const;
    // Standard error of the mean, sqrt(variance / n); 0 for fewer than two values.
    double standardError() const;

private:
    int64_t count_ = 0;
    double mean_ = 0;
    double m2_ = 0;
};

// Weighted mean and weighted sum of squared deviations (West 1979), for values x_k of weight w_k whose
// variance is v / w_k: a pixel's iteration estimate I_k averages N_k camera paths, so v is the variance per
// camera path whether N_k is fixed (the paper's rounding) or changes between iterations (fractional
// allocation). Values of weight 0 (no camera path) are skipped.
class WeightedRunningStats {
public:
    void add(double value, double weight);
    // Afterwards *this describes the union of both streams (order-independent up to rounding).
    void merge(const WeightedRunningStats& other);

    int64_t count() const { return count_; }  // values with weight > 0
    double weightSum() const { return weightSum_; }
    double mean() const { return mean_; }  // sum w x / sum w
    // M2 = sum of w (x - mean)^2.
    double sumWeightedSquaredDeviations() const { return m2_; }
    // Unbiased variance per unit weight M2 / (n - 1), E = v; 0 for fewer than two values.
    double variancePerWeight() const;

private:
    int64_t count_ = 0;
    double weightSum_ = 0;
    double mean_ = 0;
    double m2_ = 0;
};

// Inline: the renderer adds to three accumulators per pixel and iteration, and inlined their updates
// overlap.
inline void RunningStats::add(double value) {
    // Welford: the update uses the deviation from the old and the new mean, never x^2.
    ++count_;
    const double delta = value - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_ += delta * (value - mean_);
}

inline void WeightedRunningStats::add(double value, double weight) {
    if (!(weight > 0)) return;
    // West's update: like Welford's, with the weight in place of the count.
    ++count_;
    weightSum_ += weight;
    const double delta = value - mean_;
    mean_ += delta * (weight / weightSum_);
    m2_ += weight * delta * (value - mean_);
}

}  // namespace bdpm
