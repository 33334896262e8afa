// The formulas of the paper's sections 2-5 (paper_notes.md section 2), one function per formula.
// Pure: no rendering code, only the standard library, so the verifier can link this alone.
//
// Units: F in radiance; V, A, B, C in radiance^2; t_L in seconds per light path, t_C(p) in seconds per camera
// path, t_M(p) in seconds per (camera path, light path) pair; tau in seconds; sigma and every hat(X t_Y) in
// radiance^2 * seconds; N_L, N_C(p), n_C are counts (real here, rounded by ray_rounding.h).
//
// Conventions for degenerate inputs (each is tested):
// - a zero coefficient times an infinite ray factor counts 0 (a term that is absent costs nothing);
// - negative per-pixel estimates of A, B, C are clamped to 0 where a map is built, and counted;
// - a pixel with A = B = 0 (it sees nothing) gets N_C(p) = 0 from (5); the rounding rule decides its floor.
#pragma once

#include <cstddef>
#include <vector>

namespace bdpm {

// [Eq. (D)] Exact variance of one iteration's pixel estimate with N_L light and N_C camera paths.
double varianceExact(double V, double B, double C, double lightPathCount, double cameraPathCount);

// [Eq. (D')] The paper's form with the 1/N_L, 1/N_C corrections dropped: A/(N_L N_C) + B/N_C + C/N_L.
double variancePaper(double A, double B, double C, double lightPathCount, double cameraPathCount);

// [Eq. (D')] The cross term for which (D') is exact: A = V - B - C.
double crossTermExact(double V, double B, double C);

// [Eq. (4)] Variance without the light term C/N_L: (A/N_L + B)/N_C.
double varianceNoLightTerm(double A, double B, double lightPathCount, double cameraPathCount);

// [Eq. (1)] Figure of merit: the variance reached in a fixed time is proportional to sigma = D * tau.
double figureOfMerit(double variance, double iterationTime);

// [Eq. (2)] The three partial times of one iteration.
struct PartialTimes {
    double light = 0.0;   // tau_L = t_L N_L
    double camera = 0.0;  // tau_C = sum_p t_C(p) N_C(p)
    double merge = 0.0;   // tau_M = N_L sum_p t_M(p) N_C(p)
    double total() const { return light + camera + merge; }
};
PartialTimes partialTimes(double lightPathTime, double lightPathCount,
                          const std::vector<double>& cameraPathTime, const std::vector<double>& mergeTime,
                          const std::vector<double>& cameraPathCount);

// [Eq. (3)] sigma(p) = ((A/N_C + C)/N_L + B/N_C) * tau for one pixel, tau the iteration time (2).
// N_C(p) = 0 gives +inf unless A = B = 0 (a pixel without camera paths has no estimate).
double sigmaPixel(double A, double B, double C, double lightPathCount, double cameraPathCount,
                  double iterationTime);

// [Eqs. (2)-(3)] sigma(p) of every pixel for a given ray map and per-pixel times.
std::vector<double> sigmaMap(const std::vector<double>& A, const std::vector<double>& B,
                             const std::vector<double>& C, double lightPathCount,
                             const std::vector<double>& cameraPathCount, double lightPathTime,
                             const std::vector<double>& cameraPathTime, const std::vector<double>& mergeTime);

// [Eq. (5)] Camera rays of one pixel for homogeneous noise: n_C (A/N_L + B)/(Abar/N_L + Bbar).
// Abar = Bbar = 0 (no pixel sees anything) gives 0.
double cameraRaysPerPixel(double A, double B, double lightPathCount, double meanCameraRays, double Abar,
                          double Bbar);

// [Eq. (5)] The whole map. A, B are clamped to >= 0 per pixel first; Abar, Bbar are the clamped averages,
// so the map's mean is n_C exactly (unless every pixel has A = B = 0, then the map is 0). Throws InputError
// for a NaN or infinite coefficient (naming the pixel), N_L not finite and > 0, or n_C not finite and >= 0.
struct CameraRayMap {
    std::vector<double> rays;            // N_C(p), real
    double Abar = 0.0;                   // mean of max(A, 0)
    double Bbar = 0.0;                   // mean of max(B, 0)
    std::size_t negativePixelCount = 0;  // pixels where A < 0 or B < 0 was clamped
    std::size_t emptyPixelCount = 0;     // pixels with A = B = 0 after clamping: N_C(p) = 0
};
CameraRayMap cameraRayMap(const std::vector<double>& A, const std::vector<double>& B, double lightPathCount,
                          double meanCameraRays);

// [Eq. (5), exact variant] With C kept: N_C(p) = (A/N_L + B)/(D0 - C/N_L), D0 the root of mean N_C(p) = n_C,
// found by geometric bisection on w = D0 - max_p C(p)/N_L inside a proven bracket. A, B, C clamped to >= 0.
// Pixels with A = B = 0 get N_C(p) = 0; if they have C > 0 their noise C/N_L cannot be lowered by camera
// rays and may exceed D0 ("irreducible": the homogeneous solution breaks there). If every pixel has
// A = B = 0 the map is 0 and D0 = +inf. Throws InputError for a NaN or infinite coefficient, or N_L, n_C not
// finite and > 0.
struct ExactCameraRayMap {
    std::vector<double> rays;               // N_C(p), real
    double noiseLevel = 0.0;                // D0: the common D'(p) of every pixel with A/N_L + B > 0;
                                            // the map uses D0 - max C/N_L, which may be below one ulp of D0
    std::size_t negativePixelCount = 0;     // pixels where A, B or C < 0 was clamped
    std::size_t emptyPixelCount = 0;        // pixels with A = B = 0: N_C(p) = 0
    std::size_t irreduciblePixelCount = 0;  // empty pixels with C > 0
};
ExactCameraRayMap cameraRayMapWithLightTerm(const std::vector<double>& A, const std::vector<double>& B,
                                            const std::vector<double>& C, double lightPathCount,
                                            double meanCameraRays);

// The coefficient averages and time sums that (S) and (6)-(9) need; hat(X t_Y) = sum_p X(p) t_Y(p).
struct TimingSums {
    double tL = 0.0;      // t_L, seconds per light path
    double Abar = 0.0;    // mean of A over the Nx*Ny pixels, radiance^2
    double Bbar = 0.0;    // mean of B, radiance^2
    double hatAtC = 0.0;  // hat(A t_C), radiance^2 s
    double hatAtM = 0.0;  // hat(A t_M)
    double hatBtC = 0.0;  // hat(B t_C)
    double hatBtM = 0.0;  // hat(B t_M)
};

// Throws InputError unless every field is finite and >= 0.
void validateTimingSums(const TimingSums& sums);

// [Eq. (S)] sigma(N_L, n_C) = t_L (Abar + Bbar N_L)/n_C + hat(A t_C)/N_L + hat(B t_C) + hat(A t_M)
//                            + N_L hat(B t_M).
double sigmaOfRays(const TimingSums& sums, double lightPathCount, double meanCameraRays);

// [Eq. (6)] N_L*(n_C) = sqrt(hat(A t_C)/(t_L Bbar/n_C + hat(B t_M))); n_C = +inf allowed.
// hat(A t_C) = 0 gives 0 (sigma does not fall with N_L: the caller clamps to 1); a zero denominator
// with hat(A t_C) > 0 gives +inf.
double optimalLightPaths(const TimingSums& sums, double meanCameraRays);

// [Eq. (6), companion] sigma_min(n_C) = t_L Abar/n_C + hat(B t_C) + hat(A t_M)
//                                       + 2 sqrt(hat(A t_C) (t_L Bbar/n_C + hat(B t_M))).
double sigmaMin(const TimingSums& sums, double meanCameraRays);

// [Eq. (6), companion] sigma_min(n_C) - sigma_inf without cancellation:
// t_L Abar/n_C + 2 sqrt(hat(A t_C)) (t_L Bbar/n_C) / (sqrt(t_L Bbar/n_C + hat(B t_M)) + sqrt(hat(B t_M))).
double sigmaMinExcess(const TimingSums& sums, double meanCameraRays);

// [Eq. (6), limit n_C -> inf] sigma_inf = hat(B t_C) + hat(A t_M) + 2 sqrt(hat(A t_C) hat(B t_M)).
double sigmaInf(const TimingSums& sums);

// [Eq. (6), limit n_C -> inf] N_L,inf = sqrt(hat(A t_C)/hat(B t_M)); +inf if hat(B t_M) = 0 < hat(A t_C),
// 0 if hat(A t_C) = 0.
double lightPathsInf(const TimingSums& sums);

// [Eqs. (7)-(8)] The (n_C, N_L) with sigma_min(n_C) = (1 + eps) sigma_inf, cancellation-free.
// With a = t_L Abar, b = t_L Bbar, h = hat(A t_C), m = hat(B t_M), E = eps sigma_inf,
// P = a sqrt(m) + b sqrt(h), Q = P + hypot(P, sqrt(a b E)):
//   v = b E / Q,  1/n_C = E (v + 2 sqrt(m)) / Q,  N_L = sqrt(h) / (v + sqrt(m)),
// which is the v-form of paper_notes.md 2.5 multiplied through by b (so it also holds at b = 0).
// Defined answers: eps = 0 or sigma_inf = 0 -> n_C = +inf, N_L = N_L,inf; b = 0 -> n_C = a/E, N_L =
// sqrt(h/m); a = 0 and (b = 0 or h = 0) -> sigma_min does not depend on n_C: n_C = 0 (any n_C; the caller
// clamps up); h = 0 -> N_L = 0 (the caller clamps to 1). Throws InputError for eps < 0, inf or NaN, or
// invalid sums.
struct RaysForTolerance {
    double meanCameraRays = 0.0;  // n_C
    double lightPaths = 0.0;      // N_L = N_L*(n_C)
};
RaysForTolerance raysForTolerance(const TimingSums& sums, double eps);

// [Eq. (9)] tau = t_L N_L + n_C (hat(A t_C)/N_L + hat(A t_M) + hat(B t_C) + N_L hat(B t_M)) / (Abar/N_L +
// Bbar). Abar = Bbar = 0 gives t_L N_L (the map (5) is 0).
double iterationTime(const TimingSums& sums, double lightPathCount, double meanCameraRays);

}  // namespace bdpm
