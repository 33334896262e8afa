#include "verify/statistics.h"

#include <algorithm>
#include <stdexcept>

namespace bdpm::verify {

double normalQuantile(double probability) {
    // Bisection on the exact CDF 0.5 erfc(-z / sqrt 2): slow but exact to 1e-12.
    double low = -40, high = 40;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (low + high);
        if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < probability)
            low = mid;
        else
            high = mid;
    }
    return 0.5 * (low + high);
}

double studentQuantile(double probability, double dof) {
    // Abramowitz & Stegun 26.7.5: t = z + g1/nu + g2/nu^2 + g3/nu^3 + g4/nu^4.
    const double z = normalQuantile(probability), nu = dof;
    if (nu >= 1e6) return z;
    const double z2 = z * z;
    const double g1 = z * (z2 + 1) / 4;
    const double g2 = z * ((5 * z2 + 16) * z2 + 3) / 96;
    const double g3 = z * (((3 * z2 + 19) * z2 + 17) * z2 - 15) / 384;
    const double g4 = z * ((((79 * z2 + 776) * z2 + 1482) * z2 - 1920) * z2 - 945) / 92160;
    return z + g1 / nu + g2 / (nu * nu) + g3 / (nu * nu * nu) + g4 / (nu * nu * nu * nu);
}

SampleSummary summarise(const std::vector<double>& values) {
    if (values.size() < 2) throw std::logic_error("summarise: needs at least 2 values");
    SampleSummary summary;
    const double n = static_cast<double>(values.size());
    for (double v : values) summary.mean += v / n;
    double squares = 0;
    for (double v : values) squares += (v - summary.mean) * (v - summary.mean);
    summary.stddev = std::sqrt(squares / (n - 1));
    summary.stderrOfMean = summary.stddev / std::sqrt(n);
    return summary;
}

double Replicated::standardError() const {
    if (leaveOut.size() < 2) return 0;
    const double n = static_cast<double>(leaveOut.size());
    double mean = 0;
    for (double v : leaveOut) mean += v / n;
    double squares = 0;
    for (double v : leaveOut) squares += (v - mean) * (v - mean);
    return std::sqrt((n - 1) / n * squares);
}

Replicated combineIndexed(const std::vector<Replicated>& inputs, size_t replicates,
                          const std::function<double(const std::vector<double>&, int)>& f) {
    for (const Replicated& input : inputs) {
        if (input.leaveOut.empty()) continue;
        if (replicates != 0 && input.leaveOut.size() != replicates)
            throw std::logic_error("combine: inputs with different numbers of replicates");
        replicates = input.leaveOut.size();
    }
    std::vector<double> arguments(inputs.size());
    for (size_t k = 0; k < inputs.size(); ++k) arguments[k] = inputs[k].value;
    Replicated result;
    result.value = f(arguments, -1);
    for (size_t b = 0; b < replicates; ++b) {
        for (size_t k = 0; k < inputs.size(); ++k)
            arguments[k] = inputs[k].leaveOut.empty() ? inputs[k].value : inputs[k].leaveOut[b];
        result.leaveOut.push_back(f(arguments, static_cast<int>(b)));
    }
    return result;
}

Replicated combine(const std::vector<Replicated>& inputs,
                   const std::function<double(const std::vector<double>&)>& f) {
    return combineIndexed(inputs, 0, [&f](const std::vector<double>& x, int) { return f(x); });
}

const char* verdictName(Verdict verdict) {
    switch (verdict) {
        case Verdict::Pass:
            return "PASS";
        case Verdict::Fail:
            return "FAIL";
        case Verdict::Undecided:
            return "UNDECIDED";
        case Verdict::Skip:
            return "SKIP";
    }
    return "";
}

Decision decide(const Estimate& estimate, const Band& band, double alpha) {
    Decision decision;
    decision.estimate = estimate;
    decision.cells = {estimate};
    decision.failT = studentQuantile(1 - alpha / 2, estimate.dof);
    const double s = estimate.standardError;
    decision.detectableBeyond = (decision.failT + kPowerZ) * s;
    decision.passableWithin = (kPassZ + kPowerZ) * s;
    const double x = estimate.value;
    if (!std::isfinite(x) || !std::isfinite(s)) return decision;  // undecided
    const double failLow = x - decision.failT * s, failHigh = x + decision.failT * s;
    if (failLow > band.upper || failHigh < band.lower)
        decision.verdict = Verdict::Fail;
    else if (x - kPassZ * s >= band.lower && x + kPassZ * s <= band.upper)
        decision.verdict = Verdict::Pass;
    return decision;
}

Decision decideEvery(const std::vector<Estimate>& cells, const Band& band, double alpha, size_t* worstCell) {
    Decision result;
    if (cells.empty()) return result;
    // Report the cell whose interval reaches furthest out of the band: among failing cells by the fail
    // interval, otherwise by the pass interval.
    const double cellAlpha = alpha / static_cast<double>(cells.size());
    bool anyFail = false, allPass = true;
    double worstReach = -INFINITY;
    for (size_t k = 0; k < cells.size(); ++k) {
        const Decision cell = decide(cells[k], band, cellAlpha);
        anyFail = anyFail || cell.verdict == Verdict::Fail;
        allPass = allPass && cell.verdict == Verdict::Pass;
    }
    for (size_t k = 0; k < cells.size(); ++k) {
        const Decision cell = decide(cells[k], band, cellAlpha);
        if (anyFail && cell.verdict != Verdict::Fail) continue;
        const double halfWidth = (anyFail ? -cell.failT : kPassZ) * cells[k].standardError;
        const double x = cells[k].value;
        double reach = std::max(x + halfWidth - band.upper, band.lower - (x - halfWidth));
        if (!std::isfinite(reach)) reach = INFINITY;
        if (reach >= worstReach) {
            worstReach = reach;
            result = cell;
            if (worstCell) *worstCell = k;
        }
    }
    result.verdict = anyFail ? Verdict::Fail : allPass ? Verdict::Pass : Verdict::Undecided;
    result.cells = cells;
    return result;
}

Estimate pooledMean(const std::vector<Estimate>& runs) {
    if (runs.empty()) throw std::logic_error("pooledMean: needs at least one estimate");
    const double n = static_cast<double>(runs.size());
    Estimate pooled;
    double squares = 0;
    pooled.dof = 0;
    for (const Estimate& run : runs) {
        pooled.value += run.value / n;
        squares += run.standardError * run.standardError;
        pooled.dof += run.dof;
    }
    pooled.standardError = std::sqrt(squares) / n;
    return pooled;
}

}  // namespace bdpm::verify
