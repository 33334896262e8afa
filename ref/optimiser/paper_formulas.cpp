#include "ref/optimiser/paper_formulas.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ref/core/error.h"
#include "ref/optimiser/input_checks.h"

namespace bdpm {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// coefficient * factor, where an absent term (coefficient 0) contributes 0 even if the factor is infinite.
double scaled(double coefficient, double factor) { return coefficient == 0.0 ? 0.0 : coefficient * factor; }

void requireSameSize(std::size_t expected, std::size_t actual, const char* what) {
    if (expected != actual)
        throw InputError(std::string("paper_formulas: ") + what + " has " + std::to_string(actual) +
                         " pixels, expected " + std::to_string(expected));
}

void requirePositiveFinite(double value, const char* what) {
    input_checks::requirePositiveFinite("paper_formulas", value, what);
}

// A coefficient map may hold negative estimates (clamped where used) but not NaN or infinity.
void requireFiniteMap(const std::vector<double>& values, const char* what) {
    for (std::size_t p = 0; p < values.size(); ++p)
        if (!std::isfinite(values[p]))
            throw InputError(std::string("paper_formulas: ") + what + " is not finite at pixel " +
                             std::to_string(p) + ": " + std::to_string(values[p]));
}

}  // namespace

double varianceExact(double V, double B, double C, double lightPathCount, double cameraPathCount) {
    // [Eq. (D)] pairs with the same i and j give V, same i only B, same j only C, neither nothing.
    return V / (lightPathCount * cameraPathCount) + (1.0 - 1.0 / lightPathCount) * B / cameraPathCount +
           (1.0 - 1.0 / cameraPathCount) * C / lightPathCount;
}

double variancePaper(double A, double B, double C, double lightPathCount, double cameraPathCount) {
    // [Eq. (D')]
    return A / (lightPathCount * cameraPathCount) + B / cameraPathCount + C / lightPathCount;
}

double crossTermExact(double V, double B, double C) {
    // [Eq. (D')] with A = V - B - C the two forms agree for every N_L, N_C.
    return V - B - C;
}

double varianceNoLightTerm(double A, double B, double lightPathCount, double cameraPathCount) {
    // [Eq. (4)]
    return (A / lightPathCount + B) / cameraPathCount;
}

double figureOfMerit(double variance, double iterationTime) {
    // [Eq. (1)]
    return variance * iterationTime;
}

PartialTimes partialTimes(double lightPathTime, double lightPathCount,
                          const std::vector<double>& cameraPathTime, const std::vector<double>& mergeTime,
                          const std::vector<double>& cameraPathCount) {
    requireSameSize(cameraPathCount.size(), cameraPathTime.size(), "t_C");
    requireSameSize(cameraPathCount.size(), mergeTime.size(), "t_M");
    // [Eq. (2)]
    double cameraSum = 0.0;
    double mergeSum = 0.0;
    for (std::size_t p = 0; p < cameraPathCount.size(); ++p) {
        cameraSum += cameraPathTime[p] * cameraPathCount[p];
        mergeSum += mergeTime[p] * cameraPathCount[p];
    }
    PartialTimes times;
    times.light = lightPathTime * lightPathCount;
    times.camera = cameraSum;
    times.merge = lightPathCount * mergeSum;
    return times;
}

double sigmaPixel(double A, double B, double C, double lightPathCount, double cameraPathCount,
                  double iterationTime) {
    // [Eq. (3)] ((A/N_C + C)/N_L + B/N_C) * tau
    const double perCameraPath = 1.0 / cameraPathCount;
    const double variance = (scaled(A, perCameraPath) + C) / lightPathCount + scaled(B, perCameraPath);
    return variance * iterationTime;
}

std::vector<double> sigmaMap(const std::vector<double>& A, const std::vector<double>& B,
                             const std::vector<double>& C, double lightPathCount,
                             const std::vector<double>& cameraPathCount, double lightPathTime,
                             const std::vector<double>& cameraPathTime,
                             const std::vector<double>& mergeTime) {
    requireSameSize(A.size(), B.size(), "B");
    requireSameSize(A.size(), C.size(), "C");
    requireSameSize(A.size(), cameraPathCount.size(), "N_C");
    // [Eq. (2)] one iteration time shared by all pixels, then [Eq. (3)] per pixel.
    const double tau =
        partialTimes(lightPathTime, lightPathCount, cameraPathTime, mergeTime, cameraPathCount).total();
    std::vector<double> sigma(A.size());
    for (std::size_t p = 0; p < A.size(); ++p)
        sigma[p] = sigmaPixel(A[p], B[p], C[p], lightPathCount, cameraPathCount[p], tau);
    return sigma;
}

double cameraRaysPerPixel(double A, double B, double lightPathCount, double meanCameraRays, double Abar,
                          double Bbar) {
    // [Eq. (5)]
    const double denominator = Abar / lightPathCount + Bbar;
    if (denominator == 0.0) return 0.0;
    return meanCameraRays * (A / lightPathCount + B) / denominator;
}

CameraRayMap cameraRayMap(const std::vector<double>& A, const std::vector<double>& B, double lightPathCount,
                          double meanCameraRays) {
    requireSameSize(A.size(), B.size(), "B");
    if (A.empty()) throw InputError("paper_formulas: empty coefficient map");
    requireFiniteMap(A, "A");
    requireFiniteMap(B, "B");
    requirePositiveFinite(lightPathCount, "N_L");
    if (!(meanCameraRays >= 0.0) || !std::isfinite(meanCameraRays))
        throw InputError("paper_formulas: n_C must be finite and >= 0, got " +
                         std::to_string(meanCameraRays));
    CameraRayMap map;
    // Clamp negative estimates per pixel and average the clamped values.
    double sumA = 0.0;
    double sumB = 0.0;
    for (std::size_t p = 0; p < A.size(); ++p) {
        if (A[p] < 0.0 || B[p] < 0.0) ++map.negativePixelCount;
        const double a = std::max(A[p], 0.0);
        const double b = std::max(B[p], 0.0);
        if (a == 0.0 && b == 0.0) ++map.emptyPixelCount;
        sumA += a;
        sumB += b;
    }
    const double pixelCount = static_cast<double>(A.size());
    map.Abar = sumA / pixelCount;
    map.Bbar = sumB / pixelCount;
    map.rays.resize(A.size());
    for (std::size_t p = 0; p < A.size(); ++p)
        map.rays[p] = cameraRaysPerPixel(std::max(A[p], 0.0), std::max(B[p], 0.0), lightPathCount,
                                         meanCameraRays, map.Abar, map.Bbar);
    return map;
}

ExactCameraRayMap cameraRayMapWithLightTerm(const std::vector<double>& A, const std::vector<double>& B,
                                            const std::vector<double>& C, double lightPathCount,
                                            double meanCameraRays) {
    requireSameSize(A.size(), B.size(), "B");
    requireSameSize(A.size(), C.size(), "C");
    if (A.empty()) throw InputError("paper_formulas: empty coefficient map");
    requireFiniteMap(A, "A");
    requireFiniteMap(B, "B");
    requireFiniteMap(C, "C");
    requirePositiveFinite(lightPathCount, "N_L");
    requirePositiveFinite(meanCameraRays, "n_C");
    const std::size_t n = A.size();
    const double pixelCount = static_cast<double>(n);
    ExactCameraRayMap map;
    map.rays.assign(n, 0.0);

    // g(p) = A/N_L + B is what camera rays reduce, c(p) = C/N_L the floor they cannot.
    std::vector<double> reducible(n);
    std::vector<double> lightTerm(n);
    double reducibleSum = 0.0;
    double lightTermMax = -1.0;
    for (std::size_t p = 0; p < n; ++p) {
        if (A[p] < 0.0 || B[p] < 0.0 || C[p] < 0.0) ++map.negativePixelCount;
        reducible[p] = std::max(A[p], 0.0) / lightPathCount + std::max(B[p], 0.0);
        lightTerm[p] = std::max(C[p], 0.0) / lightPathCount;
        reducibleSum += reducible[p];
        if (reducible[p] == 0.0) {
            ++map.emptyPixelCount;
            if (lightTerm[p] > 0.0) ++map.irreduciblePixelCount;
        } else {
            lightTermMax = std::max(lightTermMax, lightTerm[p]);
        }
    }
    if (reducibleSum == 0.0) {
        map.noiseLevel = kInf;
        return map;
    }
    // The largest g among the pixels whose c is the maximum: it bounds the root from below.
    double reducibleAtMax = 0.0;
    std::vector<double> gap(n);
    for (std::size_t p = 0; p < n; ++p) {
        gap[p] = lightTermMax - lightTerm[p];
        if (reducible[p] > 0.0 && lightTerm[p] == lightTermMax)
            reducibleAtMax = std::max(reducibleAtMax, reducible[p]);
    }
    // Mean N_C(p) as a function of w = D0 - max c; decreasing from +inf (w -> 0) to 0.
    auto meanRays = [&](double w) {
        double sum = 0.0;
        for (std::size_t p = 0; p < n; ++p)
            if (reducible[p] > 0.0) sum += reducible[p] / (w + gap[p]);
        return sum / pixelCount;
    };
    // Bracket: meanRays(lo) >= n_C because g_q/(N w) and Gbar/(w + max c) are lower bounds of meanRays(w);
    // meanRays(hi) <= n_C because Gbar/w is an upper bound.
    const double reducibleMean = reducibleSum / pixelCount;
    double hi = reducibleMean / meanCameraRays;
    double lo = std::max(reducibleAtMax / (pixelCount * meanCameraRays), hi - lightTermMax);
    // Geometric bisection: the bracket may span many decades; it stops when lo and hi are adjacent doubles.
    for (int step = 0; step < 400; ++step) {
        const double mid = std::sqrt(lo) * std::sqrt(hi);
        if (!(mid > lo && mid < hi)) break;
        if (meanRays(mid) > meanCameraRays)
            lo = mid;
        else
            hi = mid;
    }
    const double w = (meanRays(lo) - meanCameraRays < meanCameraRays - meanRays(hi)) ? lo : hi;
    map.noiseLevel = w + lightTermMax;
    for (std::size_t p = 0; p < n; ++p)
        if (reducible[p] > 0.0) map.rays[p] = reducible[p] / (w + gap[p]);
    return map;
}

void validateTimingSums(const TimingSums& sums) {
    const double fields[] = {sums.tL,     sums.Abar,   sums.Bbar,  sums.hatAtC,
                             sums.hatAtM, sums.hatBtC, sums.hatBtM};
    const char* names[] = {"t_L", "Abar", "Bbar", "hat(A t_C)", "hat(A t_M)", "hat(B t_C)", "hat(B t_M)"};
    for (int k = 0; k < 7; ++k)
        if (!(fields[k] >= 0.0) || !std::isfinite(fields[k]))
            throw InputError(std::string("paper_formulas: ") + names[k] + " must be finite and >= 0, got " +
                             std::to_string(fields[k]));
}

double sigmaOfRays(const TimingSums& sums, double lightPathCount, double meanCameraRays) {
    // [Eq. (S)]
    const double perCameraRay = 1.0 / meanCameraRays;
    return scaled(sums.tL * sums.Abar, perCameraRay) +
           scaled(sums.tL * sums.Bbar * lightPathCount, perCameraRay) +
           scaled(sums.hatAtC, 1.0 / lightPathCount) + sums.hatBtC + sums.hatAtM +
           scaled(sums.hatBtM, lightPathCount);
}

double optimalLightPaths(const TimingSums& sums, double meanCameraRays) {
    // [Eq. (6)]
    if (sums.hatAtC == 0.0) return 0.0;
    const double denominator = scaled(sums.tL * sums.Bbar, 1.0 / meanCameraRays) + sums.hatBtM;
    if (denominator == 0.0) return kInf;
    return std::sqrt(sums.hatAtC) / std::sqrt(denominator);
}

double sigmaMin(const TimingSums& sums, double meanCameraRays) {
    // [Eq. (6), companion]
    const double perCameraRay = 1.0 / meanCameraRays;
    const double lightRayTerm = scaled(sums.tL * sums.Bbar, perCameraRay) + sums.hatBtM;
    return scaled(sums.tL * sums.Abar, perCameraRay) + sums.hatBtC + sums.hatAtM +
           2.0 * std::sqrt(sums.hatAtC) * std::sqrt(lightRayTerm);
}

double sigmaMinExcess(const TimingSums& sums, double meanCameraRays) {
    // [Eq. (6), companion] sqrt(x + m) - sqrt(m) = x / (sqrt(x + m) + sqrt(m)) with x = t_L Bbar/n_C.
    const double perCameraRay = 1.0 / meanCameraRays;
    const double x = scaled(sums.tL * sums.Bbar, perCameraRay);
    const double rootDifference = x == 0.0 ? 0.0 : x / (std::sqrt(x + sums.hatBtM) + std::sqrt(sums.hatBtM));
    return scaled(sums.tL * sums.Abar, perCameraRay) + 2.0 * std::sqrt(sums.hatAtC) * rootDifference;
}

double sigmaInf(const TimingSums& sums) {
    // [Eq. (6), limit]
    return sums.hatBtC + sums.hatAtM + 2.0 * std::sqrt(sums.hatAtC) * std::sqrt(sums.hatBtM);
}

double lightPathsInf(const TimingSums& sums) {
    // [Eq. (6), limit]
    if (sums.hatAtC == 0.0) return 0.0;
    if (sums.hatBtM == 0.0) return kInf;
    return std::sqrt(sums.hatAtC) / std::sqrt(sums.hatBtM);
}

RaysForTolerance raysForTolerance(const TimingSums& sums, double eps) {
    validateTimingSums(sums);
    if (!(eps >= 0.0) || !std::isfinite(eps))
        throw InputError("paper_formulas: eps must be finite and >= 0, got " + std::to_string(eps));
    const double a = sums.tL * sums.Abar;
    const double b = sums.tL * sums.Bbar;
    const double h = sums.hatAtC;
    const double m = sums.hatBtM;
    RaysForTolerance rays;
    // sigma_min does not depend on n_C at all: every n_C reaches the limit.
    if (a == 0.0 && (b == 0.0 || h == 0.0)) {
        rays.meanCameraRays = 0.0;
        rays.lightPaths = lightPathsInf(sums);
        return rays;
    }
    const double excess = eps * sigmaInf(sums);
    // Only the limit n_C -> inf reaches sigma_inf itself.
    if (excess == 0.0) {
        rays.meanCameraRays = kInf;
        rays.lightPaths = lightPathsInf(sums);
        return rays;
    }
    // No light-ray term in (6): the excess is a/n_C alone and N_L* = N_L,inf.
    if (b == 0.0) {
        rays.meanCameraRays = a / excess;
        rays.lightPaths = lightPathsInf(sums);
        return rays;
    }
    // [Eqs. (7)-(8)] positive root of a v^2 + 2 P v - b E = 0 in v = sqrt(b/n_C + m) - sqrt(m), in the
    // form b E / (P + sqrt(P^2 + a b E)) that has no subtraction.
    const double sqrtM = std::sqrt(m);
    const double P = a * sqrtM + b * std::sqrt(h);
    const double Q = P + std::hypot(P, std::sqrt(a) * std::sqrt(b) * std::sqrt(excess));
    const double v = b * excess / Q;
    // [Eq. (8)] n_C = b / (v (v + 2 sqrt m)) = Q / (E (v + 2 sqrt m)).
    rays.meanCameraRays = Q / (excess * (v + 2.0 * sqrtM));
    // [Eq. (7)] N_L = sqrt(h) / sqrt(b/n_C + m) = sqrt(h) / (v + sqrt m).
    rays.lightPaths = std::sqrt(h) / (v + sqrtM);
    return rays;
}

double iterationTime(const TimingSums& sums, double lightPathCount, double meanCameraRays) {
    // [Eq. (9)]
    const double perLightPath = 1.0 / lightPathCount;
    const double denominator = sums.Abar * perLightPath + sums.Bbar;
    const double lightTime = sums.tL * lightPathCount;
    if (denominator == 0.0) return lightTime;
    const double numerator =
        sums.hatAtC * perLightPath + sums.hatAtM + sums.hatBtC + sums.hatBtM * lightPathCount;
    return lightTime + meanCameraRays * numerator / denominator;
}

}  // namespace bdpm
