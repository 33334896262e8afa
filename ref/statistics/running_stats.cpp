#include "ref/statistics/running_stats.h"

#include <cmath>
#include <stdexcept>

namespace bdpm {

RunningStats RunningStats::fromState(int64_t count, double mean, double sumSquaredDeviations) {
    if (count < 0 || !std::isfinite(mean) || !std::isfinite(sumSquaredDeviations) ||
        sumSquaredDeviations < 0 || (count == 0 && (mean != 0 || sumSquaredDeviations != 0)))
        throw std::invalid_argument("RunningStats: impossible state");
    RunningStats stats;
    stats.count_ = count;
    stats.mean_ = mean;
    stats.m2_ = sumSquaredDeviations;
    return stats;
}

void RunningStats::merge(const RunningStats& other) {
    if (other.count_ == 0) return;
    if (count_ == 0) {
        *this = other;
        return;
    }
    // Chan et al.: M2 = M2_a + M2_b + delta^2 n_a n_b / n.
    const double countA = static_cast<double>(count_);
    const double countB = static_cast<double>(other.count_);
    const double total = countA + countB;
    const double delta = other.mean_ - mean_;
    mean_ += delta * (countB / total);
    m2_ += other.m2_ + delta * delta * (countA * countB / total);
    count_ += other.count_;
}

void WeightedRunningStats::merge(const WeightedRunningStats& other) {
    if (other.count_ == 0) return;
    if (count_ == 0) {
        *this = other;
        return;
    }
    // Chan et al. with weights: M2 = M2_a + M2_b + delta^2 W_a W_b / W.
    const double total = weightSum_ + other.weightSum_;
    const double delta = other.mean_ - mean_;
    mean_ += delta * (other.weightSum_ / total);
    m2_ += other.m2_ + delta * delta * (weightSum_ * other.weightSum_ / total);
    weightSum_ = total;
    count_ += other.count_;
}

double WeightedRunningStats::variancePerWeight() const {
    return count_ < 2 ? 0.0 : m2_ / static_cast<double>(count_ - 1);
}

double RunningStats::variance() const { return count_ < 2 ? 0.0 : m2_ / static_cast<double>(count_ - 1); }

double RunningStats::standardError() const {
    return count_ < 2 ? 0.0 : std::sqrt(variance() / static_cast<double>(count_));
}

}  // namespace bdpm
