// The flat scan: edge functions of kLanes triangles per step, then the hit distance for the few that pass.
// The packet scan: a float prefilter over 16 rays, then the double test on each ray's candidates. A single
// ray's closest hit: the same prefilter with a lane per triangle, then the double test of the candidates.
#include "ref/geometry/flat_triangles.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#include "ref/geometry/triangle_block.h"
#include "ref/geometry/watertight.h"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace bdpm {

using namespace watertight;

// The packets' float prefilter.
//
// Why a rejection is exact. For a ray o + t d and a triangle p0 p1 p2 let A = p0 - o, B = p1 - o, C = p2 - o.
// In exact arithmetic the double test's edge functions (hitTriangle: the dominant axis kz as z, the ray
// sheared onto it) are u = P_u / d_kz, v = P_v / d_kz, w = P_w / d_kz with the triple products
// P_u = (C x B).d, P_v = (A x C).d, P_w = (B x A).d: expand cx by - cy bx with cx = C_kx - (d_kx / d_kz) C_kz
// and so on; (kx, ky, kz) is a cyclic permutation, so the cross products keep their signs. The common factor
// 1 / d_kz makes "mixed signs", the double test's rejection, independent of the frame. As
// (X - o) x (Y - o) = X x Y - (X - Y) x o, each is P = n.d - e.L for its edge (X, Y) = (p2, p1), (p0, p2),
// (p1, p0), with the edge's moment n = X x Y and direction e = X - Y (per triangle) and the ray's moment
// L = o x d (per ray): Pluecker coordinates, 6 products per edge and ray.
//
// The float frame: positions relative to the scene centre c0 times a power of two s, d times a power of two
// that brings ||d||_inf into [1, 2); the scalings are exact and positive, so they keep every sign. n and e
// are computed in double from p = fl(vertex - c0) s and rounded to float once; o_f = float(fl(o - c0) s), d_f
// = float(d 2^-e) and L~ = float(o_f x d_f) (the products of floats are exact in double: one rounding). With
// R = max |float(p_i)| (in [0.5, 1]), r = ||o_f||_inf, m = R + r, D = ||d_f||_inf and eps = 2^-24, to first
// order in eps (the double roundings, 2^-53 each, add far less):
// - inputs: |n_i| <= 2 R^2 and errs by <= 2 eps R^2, |e_i| <= 2 R and errs by <= 2 eps R, d_f by <= eps D;
//   |L_i| <= 2 r D and L~ errs by <= 6 eps r D (4 from o_f and d_f, 2 from its rounding).
// - n~.d_f errs by 12 eps R^2 D from its inputs and 16 eps R^2 D from its three products and two sums (terms
//   of at most 2 R^2 D); e~.L~ by 48 eps R r D and 32 eps R r D (terms of at most 4 R r D); the last
//   difference by eps (6 R^2 + 12 R r) D. On AVX-512 targets each dot product is one product and two fused
//   multiply-adds, each rounded once at its result (at most 2, 4, 6 R^2 D; 4, 8, 12 R r D): 12 eps R^2 D and
//   24 eps R r D instead of 16 and 32, so the bound below holds there too.
// So |P~ - P| <= 34 eps R^2 D + 92 eps R r D <= 46 eps m^2 D. A triangle is rejected when some P~ > E and
// some P~ < -E, with E = 2^-17 m^2 D = 128 eps m^2 D: a margin of more than 2x, which also covers the
// second-order terms and the rounding of E. Then the exact P have mixed signs with |P| > 82 eps m^2 D, so |u|
// > 82 eps m^2
// (|d_kz| = ||d||_inf): far above the double test's own error in its frame (below 1e-14 m^2: differences of
// at most 2 m, one product, one difference), so the double u, v, w have mixed signs too and the double test
// rejects.
//
// Behind the origin. The double test's hitDistance takes az = shearZ * fl(p0 - o)_kz, and a double
// subtraction has the exact sign of the true difference. When the three true differences all have the sign
// opposite to d_kz, every term of u az + v bz + w cz has the sign opposite to det's (u, v, w share det's sign
// when the sign test passes), so t = T / det <= 0 and the test rejects. In float, with q the vertex farthest
// along d_kz (the largest float(p_kz) for d_kz > 0, the smallest for d_kz < 0: the triangle's bounds, picked
// per lane by blends), sign(d_kz) fl(q - o_f,kz) < -E_z with E_z = 2^-22 m = 4 eps m proves it: rounding is
// monotone, so that difference is the largest of the three vertices' (times sign(d_kz)), and each errs by at
// most 2 eps m. (Monotone rounding and a subtraction that keeps the sign mean that these float differences
// never even have the wrong sign, at worst they are 0: E_z = 0 would do, and E_z is a margin that no test can
// show to be too small.)
//
// Beyond tMax (any-hit packets only: the shadow rays, whose one candidate is otherwise the surface behind the
// light). The double test computes t = (u az + v bz + w cz) / det with u, v, w of one sign and az = shearZ
// fl(p0 - o)_kz..., a weighted mean of az, bz, cz, so up to its roundings (a few 2^-53 of max |az|) t is at
// least the nearest vertex's (p - o)_kz / d_kz; it keeps the triangle only when t < tMax. In the float frame
// that distance is sign(d_kz) (q - o)_kz s with q the vertex nearest along d_kz (the other bound), and the
// float difference errs by at most 3 eps m (both inputs' roundings and the subtraction's). So a triangle is
// rejected when sign(d_kz) fl(q - o_f,kz) > B with B = float(tMax |d_kz| s (1 + 2^-20) + 2^-20 m) (float's
// rounding to nearest errs by 2^-24 of B): then the exact distance exceeds tMax |d_kz| s by more than 12
// eps m, far above the double test's own error, so its t >= tMax. A tMax of infinity gives B = infinity,
// and NaN never rejects. Closest-hit packets skip this test: the wavefront's closest-hit rays have no tMax,
// and the test costs them instructions for nothing. Neither test compares t with the best hit so far.
//
// Ranges. A ray takes the prefilter when its origin and direction are finite, ||d||_inf and the reach m / s
// (in scene units) lie in [1e-15, 1e15], so that the double test neither under- nor overflows and its error
// stays relative, and m <= 2^40 (origins within 2^40 scene radii). Then E >= 2^-19 and E_z >= 2^-23 are
// normal floats and nothing overflows (|P~| < 2^50). A conversion or product that underflows, gradually or to
// 0 under flush-to-zero, errs by at most 2^-126; carried by factors of at most 2 m D <= 2^42, a few dozen of
// them stay below 2^-78, far inside E's margin. Other rays, and every ray of a scene whose reach
// max ||vertex - c0||_inf is outside [1e-15, 1e15], take the single-ray scan.
//
// The candidates (the triangle a ray leaves never is one): each ray's are tested in double, in increasing
// index, keeping the strictly closer hit (so equal t keeps the lower index, as in the scan), by hitTriangle's
// arithmetic operation for operation, in registers whose lanes are the packet's rays of one dominant axis
// (testCandidates). A single ray (testSingleCandidates) takes the same inputs, computed by prepareSingle with
// prepareLanes' operations in scalar double, and the same float operations per (ray, triangle) pair with the
// triangles in lanes; so its candidates are a packet lane's, and hitTriangle tests them.

namespace {

constexpr double kMinMagnitude = 1e-15, kMaxMagnitude = 1e15;
constexpr double kMaxScaledReach = 0x1p40;
constexpr double kEdgeBoundFactor = 0x1p-17;    // E = 2^-17 m^2 D
constexpr double kBehindBoundFactor = 0x1p-22;  // E_z = 2^-22 m
constexpr double kBeyondMargin = 0x1p-20;       // B = float(tMax |d_kz| s (1 + 2^-20) + 2^-20 m)

bool inMagnitudeRange(double x) { return x >= kMinMagnitude && x <= kMaxMagnitude; }

// 2^-floor(log2 x) for a normal positive x: multiplying by it is exact and brings x into [1, 2).
double inversePowerOfTwo(double x) {
    uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const uint64_t biasedExponent = (bits >> 52) & 0x7ff;
    const uint64_t inverseBits = (2046 - biasedExponent) << 52;
    double inverse;
    std::memcpy(&inverse, &inverseBits, sizeof inverse);
    return inverse;
}

// One float lane per ray of a packet (GCC/Clang vector extension: one AVX-512 register, or two AVX2 / four
// SSE registers on narrower targets).
typedef float FloatV __attribute__((vector_size(FlatTriangles::kPacketSize * sizeof(float))));
typedef int32_t MaskV __attribute__((vector_size(FlatTriangles::kPacketSize * sizeof(int32_t))));

// The packet's per-ray set-up runs in double a register at a time (simd::DoubleV), rounding to float parts
// of a FloatV. (GCC scalarizes conditionals on vectors wider than the target's registers.)
typedef float FloatPart __attribute__((vector_size(simd::kVectorLanes * sizeof(float))));
typedef int32_t MaskPart __attribute__((vector_size(simd::kVectorLanes * sizeof(int32_t))));
typedef uint64_t UIntV __attribute__((vector_size(simd::kVectorLanes * sizeof(uint64_t))));
static_assert(FlatTriangles::kPacketSize % simd::kVectorLanes == 0, "a packet is whole registers");

// Vectors pass through references: a function returning one would change the ABI on narrower targets.
// Bit k set where lane k of a comparison's result is set (all ones): the portable loop over the lanes.
template <class Mask>
inline uint32_t laneBitsOfEveryLane(const Mask& mask) {
    uint32_t bits = 0;
    for (int lane = 0; lane < static_cast<int>(sizeof mask / sizeof mask[0]); ++lane)
        bits |= static_cast<uint32_t>(mask[lane] & 1) << lane;
    return bits;
}

// The same for float lanes (a ray or a triangle per lane) and for double lanes (a register of the set-up).
inline uint32_t laneBits(const MaskV& mask) {
#if defined(__AVX512F__)
    __m512i lanes;
    std::memcpy(&lanes, &mask, sizeof lanes);
    return _mm512_cmplt_epi32_mask(lanes, _mm512_setzero_si512());
#else
    return laneBitsOfEveryLane(mask);
#endif
}
inline uint32_t laneBits(const simd::IntV& mask) {
#if defined(__AVX512DQ__)
    static_assert(simd::kVectorLanes == 8, "one AVX-512 register");
    __m512i lanes;
    std::memcpy(&lanes, &mask, sizeof lanes);
    return _mm512_movepi64_mask(lanes);
#else
    return laneBitsOfEveryLane(mask);
#endif
}

#if defined(__AVX512F__)
// The rays rays[min(first + k, count - 1)], k < 8, as eight columns of eight doubles (origin, direction,
// tMax, and the word whose low half is originTriangle): a transpose in registers, which reads each ray once
// and writes no scalar that a register load would wait for.
inline void transposeRays(const Ray* rays, int first, int count, __m512d column[8]) {
    static_assert(sizeof(Ray) == 8 * sizeof(double) && offsetof(Ray, direction) == 3 * sizeof(double) &&
                      offsetof(Ray, tMax) == 6 * sizeof(double) &&
                      offsetof(Ray, originTriangle) == 7 * sizeof(double),
                  "a ray is eight doubles");
    static_assert(simd::kVectorLanes == 8, "one ray per double lane");
    __m512d row[8];
    for (int k = 0; k < 8; ++k) row[k] = _mm512_loadu_pd(&rays[std::min(first + k, count - 1)]);
    // Pairs of rows interleaved, then 128-bit lanes gathered twice: column j holds element j of each row.
    // (The zero-masking forms with every lane kept: GCC 12's unmasked ones warn of an uninitialized
    // pass-through.)
    __m512d pair[8], quad[8];
    for (int k = 0; k < 8; k += 2) {
        pair[k] = _mm512_maskz_unpacklo_pd(0xff, row[k], row[k + 1]);
        pair[k + 1] = _mm512_maskz_unpackhi_pd(0xff, row[k], row[k + 1]);
    }
    for (int half = 0; half < 8; half += 4)
        for (int k = 0; k < 2; ++k) {
            quad[half + 2 * k] = _mm512_maskz_shuffle_f64x2(0xff, pair[half + k], pair[half + k + 2], 0x88);
            quad[half + 2 * k + 1] =
                _mm512_maskz_shuffle_f64x2(0xff, pair[half + k], pair[half + k + 2], 0xdd);
        }
    // quad[0]: elements 0, 4 of rows 0-3; quad[1]: 2, 6; quad[2]: 1, 5; quad[3]: 3, 7; quad[4..7] rows 4-7.
    const int element[4][2] = {{0, 4}, {2, 6}, {1, 5}, {3, 7}};
    for (int k = 0; k < 4; ++k) {
        column[element[k][0]] = _mm512_maskz_shuffle_f64x2(0xff, quad[k], quad[k + 4], 0x88);
        column[element[k][1]] = _mm512_maskz_shuffle_f64x2(0xff, quad[k], quad[k + 4], 0xdd);
    }
}
#endif

template <class V, class T>
inline void loadLanes(const T* lanes, V& v) {
    std::memcpy(&v, lanes, sizeof v);
}
template <class V, class T>
inline void storeLanes(const V& v, T* lanes) {
    std::memcpy(lanes, &v, sizeof v);
}

// a * b + c in float lanes: fused (rounded once) on AVX-512 targets, a product and a sum elsewhere; the
// prefilter's error bound covers both (above).
inline void multiplyAdd(const FloatV& a, const FloatV& b, const FloatV& c, FloatV& result) {
#if defined(__AVX512F__)
    __m512 va, vb, vc;
    std::memcpy(&va, &a, sizeof va);
    std::memcpy(&vb, &b, sizeof vb);
    std::memcpy(&vc, &c, sizeof vc);
    const __m512 sum = _mm512_fmadd_ps(va, vb, vc);
    std::memcpy(&result, &sum, sizeof result);
#else
    result = a * b + c;
#endif
}

// P = n . d - e . L of one edge, each dot product a product and two multiply-adds, then their difference.
inline void edgeProduct(const FloatV (&n)[3], const FloatV (&e)[3], const FloatV (&d)[3],
                        const FloatV (&l)[3], FloatV& p) {
    FloatV nd = n[0] * d[0], el = e[0] * l[0];
    for (int axis = 1; axis < 3; ++axis) {
        multiplyAdd(n[axis], d[axis], nd, nd);
        multiplyAdd(e[axis], l[axis], el, el);
    }
    p = nd - el;
}

}  // namespace

FlatTriangles::FlatTriangles(const std::vector<Triangle>& triangles) : triangles_(triangles) {
    std::vector<uint32_t> order(triangles.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<uint32_t>(k);
    for (size_t first = 0; first < triangles.size(); first += TriangleBlock::kLanes)
        blocks_.push_back(packTriangles(triangles.data() + first, order.data() + first,
                                        std::min<size_t>(TriangleBlock::kLanes, triangles.size() - first)));
    // The prefilter's frame: centred on the bounds, scaled so that the farthest coordinate is in [0.5, 1).
    Bounds3 bounds;
    for (const Triangle& t : triangles) {
        for (const Vec3& p : {t.p0, t.p1, t.p2}) {
            if (!isFinite(p)) return;
            bounds.extend(p);
        }
    }
    if (triangles.empty()) return;
    centre_ = bounds.lower * 0.5 + bounds.upper * 0.5;
    double reach = 0;
    for (const Triangle& t : triangles)
        for (const Vec3& p : {t.p0, t.p1, t.p2}) reach = std::max(reach, maxComponent(absolute(p - centre_)));
    if (!inMagnitudeRange(reach)) return;
    scale_ = 0.5 * inversePowerOfTwo(reach);
    for (const Triangle& t : triangles) {
        // The double difference, then the exact scaling; one rounding to float for each stored value.
        const Vec3 p[3] = {(t.p0 - centre_) * scale_, (t.p1 - centre_) * scale_, (t.p2 - centre_) * scale_};
        FloatTriangle f;
        // The edges (p2, p1), (p0, p2), (p1, p0): moment n = a x b and direction e = a - b.
        const int edgeEnds[3][2] = {{2, 1}, {0, 2}, {1, 0}};
        for (int edge = 0; edge < 3; ++edge) {
            const Vec3& a = p[edgeEnds[edge][0]];
            const Vec3& b = p[edgeEnds[edge][1]];
            const Vec3 moment = cross(a, b), direction = a - b;
            for (int axis = 0; axis < 3; ++axis) {
                f.moment[edge][axis] = static_cast<float>(moment[axis]);
                f.edge[edge][axis] = static_cast<float>(direction[axis]);
            }
        }
        for (int axis = 0; axis < 3; ++axis) {
            float vertex[3];
            for (int v = 0; v < 3; ++v) {
                vertex[v] = static_cast<float>(p[v][axis]);
                radius_ = std::max(radius_, std::fabs(static_cast<double>(vertex[v])));
            }
            f.upper[axis] = std::max({vertex[0], vertex[1], vertex[2]});
            f.lower[axis] = std::min({vertex[0], vertex[1], vertex[2]});
        }
        floatTriangles_.push_back(f);
    }
    // The same values a lane per triangle; lanes past the last triangle stay 0 and are masked off.
    floatTriangleLanes_.resize((floatTriangles_.size() + kPacketSize - 1) / kPacketSize);
    for (size_t k = 0; k < floatTriangles_.size(); ++k) {
        const FloatTriangle& f = floatTriangles_[k];
        FloatTriangleLanes& lanes = floatTriangleLanes_[k / kPacketSize];
        const size_t lane = k % kPacketSize;
        for (int edge = 0; edge < 3; ++edge)
            for (int axis = 0; axis < 3; ++axis) {
                lanes.moment[edge][axis][lane] = f.moment[edge][axis];
                lanes.edge[edge][axis][lane] = f.edge[edge][axis];
            }
        for (int axis = 0; axis < 3; ++axis) {
            lanes.upper[axis][lane] = f.upper[axis];
            lanes.lower[axis][lane] = f.lower[axis];
        }
    }
    prefilter_ = true;
}

template <int Kz, bool AnyHit>
bool FlatTriangles::scan(const Ray& ray, Hit& hit) const {
    using namespace simd;
    const BlockRay<Kz> blockRay(ray);
    // Per lane: the closest hit among the triangles of that lane (strictly closer, so the earlier one, the
    // lower index, keeps a tie), its index and edge functions.
    DoubleV laneT = DoubleV{} + ray.tMax;
    IntV laneIndex = IntV{} + std::numeric_limits<int64_t>::max();
    DoubleV laneV{}, laneW{}, laneDet{};
    for (const TriangleBlock& block : blocks_) {
        for (int first = 0; first < TriangleBlock::kLanes; first += kVectorLanes) {
            DoubleV t, v, w, det;
            IntV index;
            const IntV closer = testLanes<Kz>(block, first, blockRay, t, v, w, det, index) & (t < laneT);
            if constexpr (AnyHit) {
                if (anyLane(closer)) return true;
            } else {
                laneT = closer ? t : laneT;
                laneIndex = closer ? index : laneIndex;
                laneV = closer ? v : laneV;
                laneW = closer ? w : laneW;
                laneDet = closer ? det : laneDet;
            }
        }
    }
    if constexpr (AnyHit) {
        return false;
    } else {
        // The closest lane; among equal t the lowest index (branch-free: the lanes are unpredictable).
        double bestT = laneT[0];
        for (int lane = 1; lane < kVectorLanes; ++lane) bestT = laneT[lane] < bestT ? laneT[lane] : bestT;
        int64_t bestIndex = std::numeric_limits<int64_t>::max();
        int bestLane = 0;
        for (int lane = 0; lane < kVectorLanes; ++lane) {
            const bool better = laneT[lane] == bestT && laneIndex[lane] < bestIndex;
            bestIndex = better ? laneIndex[lane] : bestIndex;
            bestLane = better ? lane : bestLane;
        }
        if (bestIndex == std::numeric_limits<int64_t>::max()) return false;
        // The record the scalar test would fill from the same edge functions.
        const EdgeFunctions e{0, laneV[bestLane], laneW[bestLane], laneDet[bestLane], laneT[bestLane]};
        fillHit(e, static_cast<uint32_t>(bestIndex), hit);
        return true;
    }
}

bool FlatTriangles::intersect(const Ray& ray, Hit& hit) const {
    if (blocks_.empty()) return false;
    return castSingle(ray, hit);
}

bool FlatTriangles::occluded(const Ray& ray) const {
    if (blocks_.empty()) return false;
    // Any hit: the scan, which leaves at the first block with a hit. The single-ray prefilter, which has no
    // test beyond tMax (the packets' has), kept the surface beyond the light as a candidate and cost more
    // (19.6 against 30.2 Mrays/s of shadow rays).
    Hit unused;
    return withDominantAxis(ray.direction,
                            [&](auto axis) { return scan<decltype(axis)::value, true>(ray, unused); });
}

// One lane per ray: the prefilter's inputs in the float frame (d_f, L~ = o_f x d_f, o_f's kz component,
// sign(d_kz), which axis kz is and whether d_kz > 0, E and E_z); the double test's (the origin,
// makeShearFrame's shear for the lane's own kz, tMax, the triangle the ray leaves); which lanes take the
// prefilter, by axis.
struct alignas(64) FlatTriangles::PacketLanes {
    float direction[3][kPacketSize];
    float moment[3][kPacketSize];
    float originKz[kPacketSize];
    float sign[kPacketSize];
    int32_t axisY[kPacketSize], axisZ[kPacketSize], positive[kPacketSize];
    float edgeBound[kPacketSize];
    float behindBound[kPacketSize];
    float beyondBound[kPacketSize];
    double origin[3][kPacketSize];
    double shear[3][kPacketSize];
    double tMax[kPacketSize];
    int64_t originTriangle[kPacketSize];
    uint32_t filtered;      // bit k: rays[k] takes the prefilter
    uint32_t axisLanes[3];  // bit k of axisLanes[kz]: rays[k] has dominant axis kz
};

// Each lane's closest hit so far, t starting at the ray's tMax (for any hit: whether it has one).
struct alignas(64) FlatTriangles::PacketHits {
    double t[kPacketSize], v[kPacketSize], w[kPacketSize], det[kPacketSize];
    int64_t index[kPacketSize];  // kNone: no hit yet
    static constexpr int64_t kNone = std::numeric_limits<int64_t>::max();
};

template <bool BeyondTMax>
bool FlatTriangles::prepareLanes(const Ray* rays, int count, PacketLanes& lanes) const {
    lanes.filtered = 0;
    lanes.axisLanes[0] = lanes.axisLanes[1] = lanes.axisLanes[2] = 0;
    if (!prefilter_ || count <= 0) return false;
    // A register of lanes at a time, branch-free (the lanes' dominant axes are unpredictable).
    using simd::DoubleV;
    using simd::IntV;
    const DoubleV zero{};
    const double inverseScale = 1 / scale_;
    for (int part = 0; part < kPacketSize; part += simd::kVectorLanes) {
        // One lane per ray; lanes past count repeat the last ray and are masked off at the end.
        DoubleV ox, oy, oz, dx, dy, dz;
#if defined(__AVX512F__)
        __m512d column[8];
        transposeRays(rays, part, count, column);
        std::memcpy(&ox, &column[0], sizeof ox);
        std::memcpy(&oy, &column[1], sizeof oy);
        std::memcpy(&oz, &column[2], sizeof oz);
        std::memcpy(&dx, &column[3], sizeof dx);
        std::memcpy(&dy, &column[4], sizeof dy);
        std::memcpy(&dz, &column[5], sizeof dz);
        storeLanes(ox, lanes.origin[0] + part);
        storeLanes(oy, lanes.origin[1] + part);
        storeLanes(oz, lanes.origin[2] + part);
        _mm512_store_pd(lanes.tMax + part, column[6]);
        _mm512_store_si512(lanes.originTriangle + part,
                           _mm512_and_si512(_mm512_castpd_si512(column[7]), _mm512_set1_epi64(0xffffffff)));
#else
        double direction[3][simd::kVectorLanes];
        for (int lane = 0; lane < simd::kVectorLanes; ++lane) {
            const Ray& ray = rays[std::min(part + lane, count - 1)];
            for (int axis = 0; axis < 3; ++axis) {
                lanes.origin[axis][part + lane] = ray.origin[axis];
                direction[axis][lane] = ray.direction[axis];
            }
            lanes.tMax[part + lane] = ray.tMax;
            lanes.originTriangle[part + lane] = ray.originTriangle;
        }
        loadLanes(lanes.origin[0] + part, ox);
        loadLanes(lanes.origin[1] + part, oy);
        loadLanes(lanes.origin[2] + part, oz);
        loadLanes(direction[0], dx);
        loadLanes(direction[1], dy);
        loadLanes(direction[2], dz);
#endif
        const DoubleV adx = dx < 0 ? -dx : dx, ady = dy < 0 ? -dy : dy, adz = dz < 0 ? -dz : dz;
        const DoubleV adxy = adx > ady ? adx : ady, directionMax = adxy > adz ? adxy : adz;
        // The float frame, first in double: the scalings by powers of two are exact (inversePowerOfTwo's
        // bits).
        const DoubleV directionScale = (DoubleV)((2046 - (((UIntV)directionMax >> 52) & 0x7ff)) << 52);
        DoubleV sox = (ox - centre_.x) * scale_, soy = (oy - centre_.y) * scale_,
                soz = (oz - centre_.z) * scale_;
        const DoubleV asox = sox < 0 ? -sox : sox, asoy = soy < 0 ? -soy : soy, asoz = soz < 0 ? -soz : soz;
        // The ranges; comparisons with NaN are false, so these also reject non-finite components.
        IntV valid = (adx <= kMaxMagnitude) & (ady <= kMaxMagnitude) & (adz <= kMaxMagnitude) &
                     (directionMax >= kMinMagnitude) & (asox <= kMaxScaledReach) & (asoy <= kMaxScaledReach) &
                     (asoz <= kMaxScaledReach);
        // Lanes out of range are zeroed before rounding to float, so that every conversion is in range.
        sox = valid ? sox : zero;
        soy = valid ? soy : zero;
        soz = valid ? soz : zero;
        const DoubleV sdx = valid ? dx * directionScale : zero, sdy = valid ? dy * directionScale : zero,
                      sdz = valid ? dz * directionScale : zero;
        const FloatPart fox = __builtin_convertvector(sox, FloatPart),
                        foy = __builtin_convertvector(soy, FloatPart),
                        foz = __builtin_convertvector(soz, FloatPart);
        const FloatPart fdx = __builtin_convertvector(sdx, FloatPart),
                        fdy = __builtin_convertvector(sdy, FloatPart),
                        fdz = __builtin_convertvector(sdz, FloatPart);
        storeLanes(fdx, lanes.direction[0] + part);
        storeLanes(fdy, lanes.direction[1] + part);
        storeLanes(fdz, lanes.direction[2] + part);
        // m = R + ||o_f||_inf and D = ||d_f||_inf from the float values (exact in double), then E and E_z.
        const DoubleV rox = __builtin_convertvector(fox, DoubleV),
                      roy = __builtin_convertvector(foy, DoubleV),
                      roz = __builtin_convertvector(foz, DoubleV);
        const DoubleV rdx = __builtin_convertvector(fdx, DoubleV),
                      rdy = __builtin_convertvector(fdy, DoubleV),
                      rdz = __builtin_convertvector(fdz, DoubleV);
        const DoubleV arox = rox < 0 ? -rox : rox, aroy = roy < 0 ? -roy : roy, aroz = roz < 0 ? -roz : roz;
        const DoubleV ardx = rdx < 0 ? -rdx : rdx, ardy = rdy < 0 ? -rdy : rdy, ardz = rdz < 0 ? -rdz : rdz;
        const DoubleV aroxy = arox > aroy ? arox : aroy, ardxy = ardx > ardy ? ardx : ardy;
        const DoubleV m = radius_ + (aroxy > aroz ? aroxy : aroz), d = ardxy > ardz ? ardxy : ardz;
        const DoubleV unscaledM = m * inverseScale;
        valid &= (m <= kMaxScaledReach) & (unscaledM >= kMinMagnitude) & (unscaledM <= kMaxMagnitude);
        const DoubleV validM = valid ? m : zero;
        storeLanes(__builtin_convertvector(kEdgeBoundFactor * validM * validM * d, FloatPart),
                   lanes.edgeBound + part);
        storeLanes(__builtin_convertvector(kBehindBoundFactor * validM, FloatPart), lanes.behindBound + part);
        // The dominant axis kz as watertight::dominantAxis picks it, the shear, the sign of d_kz (not 0 in
        // range) and the kz component of o_f.
        const IntV xFirst = adx >= ady;
        const IntV isX = xFirst & (adx >= adz), isY = ~xFirst & (ady >= adz), isZ = ~(isX | isY);
        const DoubleV dKx = isX ? dy : (isY ? dz : dx), dKy = isX ? dz : (isY ? dx : dy);
        const DoubleV dKz = isX ? dx : (isY ? dy : dz);
        // B for the test beyond tMax: tMax |d_kz| s, widened (an infinite tMax stays infinite).
        if constexpr (BeyondTMax) {
            DoubleV tMax;
            loadLanes(lanes.tMax + part, tMax);
            const DoubleV adKz = dKz < 0 ? -dKz : dKz;
            storeLanes(__builtin_convertvector(
                           tMax * adKz * scale_ * (1 + kBeyondMargin) + kBeyondMargin * validM, FloatPart),
                       lanes.beyondBound + part);
        }
        // makeShearFrame's arithmetic (out-of-range lanes may divide by 0: never read).
        const DoubleV shearZ = 1 / dKz;
        storeLanes(dKx * shearZ, lanes.shear[0] + part);
        storeLanes(dKy * shearZ, lanes.shear[1] + part);
        storeLanes(shearZ, lanes.shear[2] + part);
        const IntV positive = dKz > 0;
        storeLanes(__builtin_convertvector(positive ? zero + 1 : zero - 1, FloatPart), lanes.sign + part);
        storeLanes(__builtin_convertvector(isY, MaskPart), lanes.axisY + part);
        storeLanes(__builtin_convertvector(isZ, MaskPart), lanes.axisZ + part);
        storeLanes(__builtin_convertvector(positive, MaskPart), lanes.positive + part);
        storeLanes(__builtin_convertvector(isX ? rox : (isY ? roy : roz), FloatPart), lanes.originKz + part);
        // o_f x d_f: the products of floats are exact in double, so this rounds once, to float.
        storeLanes(__builtin_convertvector(roy * rdz - roz * rdy, FloatPart), lanes.moment[0] + part);
        storeLanes(__builtin_convertvector(roz * rdx - rox * rdz, FloatPart), lanes.moment[1] + part);
        storeLanes(__builtin_convertvector(rox * rdy - roy * rdx, FloatPart), lanes.moment[2] + part);
        // The masks without branches, which the unpredictable axes would mispredict.
        lanes.filtered |= laneBits(valid) << part;
        lanes.axisLanes[0] |= laneBits(valid & isX) << part;
        lanes.axisLanes[1] |= laneBits(valid & isY) << part;
        lanes.axisLanes[2] |= laneBits(valid & isZ) << part;
    }
    // Lanes past count are not rays.
    const uint32_t real = count >= kPacketSize ? (1u << kPacketSize) - 1 : (1u << count) - 1;
    lanes.filtered &= real;
    for (uint32_t& axisLanes : lanes.axisLanes) axisLanes &= real;
    return lanes.filtered != 0;
}

template <bool BeyondTMax>
void FlatTriangles::candidateMasks(const PacketLanes& lanes, size_t first, size_t count,
                                   uint64_t* candidates) const {
    FloatV dx, dy, dz, lx, ly, lz, originKz, sign, bound, behindBound, beyondBound;
    MaskV axisY, axisZ, positive;
    loadLanes(lanes.direction[0], dx);
    loadLanes(lanes.direction[1], dy);
    loadLanes(lanes.direction[2], dz);
    loadLanes(lanes.moment[0], lx);
    loadLanes(lanes.moment[1], ly);
    loadLanes(lanes.moment[2], lz);
    loadLanes(lanes.originKz, originKz);
    loadLanes(lanes.sign, sign);
    loadLanes(lanes.axisY, axisY);
    loadLanes(lanes.axisZ, axisZ);
    loadLanes(lanes.positive, positive);
    loadLanes(lanes.edgeBound, bound);
    loadLanes(lanes.behindBound, behindBound);
    if constexpr (BeyondTMax) loadLanes(lanes.beyondBound, beyondBound);
    const FloatV minusBound = -bound, minusBehindBound = -behindBound, zero{};
    const FloatV rayDirection[3] = {dx, dy, dz}, rayMoment[3] = {lx, ly, lz};
    // Bits 0-31 and 32-63 of the masks, one 32-bit lane per ray (the test written out in the loop: a function
    // returning a vector would change the ABI on narrower targets).
    MaskV half[2] = {};
    for (size_t part = 0; part < 2; ++part) {
        MaskV bits{};
        for (size_t k = 32 * part; k < std::min(count, 32 * part + 32); ++k) {
            const FloatTriangle& t = floatTriangles_[first + k];
            // P_u, P_v, P_w = n . d - e . (o x d) for the edges (p2, p1), (p0, p2), (p1, p0).
            FloatV p[3];
            for (int edge = 0; edge < 3; ++edge) {
                // x - 0 is x for every x (x + 0 is not for -0), so these are plain broadcasts.
                const FloatV n[3] = {t.moment[edge][0] - zero, t.moment[edge][1] - zero,
                                     t.moment[edge][2] - zero};
                const FloatV e[3] = {t.edge[edge][0] - zero, t.edge[edge][1] - zero, t.edge[edge][2] - zero};
                edgeProduct(n, e, rayDirection, rayMoment, p[edge]);
            }
            const MaskV above = (p[0] > bound) | (p[1] > bound) | (p[2] > bound);
            const MaskV below = (p[0] < minusBound) | (p[1] < minusBound) | (p[2] < minusBound);
            // Behind the origin along kz: the vertex farthest along the ray, its kz coordinate picked per
            // lane.
            const FloatV upper = axisZ ? t.upper[2] - zero : (axisY ? t.upper[1] - zero : t.upper[0] - zero);
            const FloatV lower = axisZ ? t.lower[2] - zero : (axisY ? t.lower[1] - zero : t.lower[0] - zero);
            const MaskV behind = ((positive ? upper : lower) - originKz) * sign < minusBehindBound;
            MaskV rejected = (above & below) | behind;
            // Beyond tMax: the vertex nearest along the ray.
            if constexpr (BeyondTMax)
                rejected |= ((positive ? lower : upper) - originKz) * sign > beyondBound;
            bits |= ~rejected & static_cast<int32_t>(1u << (k - 32 * part));
        }
        half[part] = bits;
    }
    // The triangle a ray leaves is never hit (the double test skips it), so it is no candidate either.
    for (int lane = 0; lane < kPacketSize; ++lane) {
        const uint64_t leaves = static_cast<uint64_t>(lanes.originTriangle[lane]) - first;
        const uint64_t leavesBit = leaves < count ? uint64_t(1) << leaves : 0;
        candidates[lane] = (static_cast<uint32_t>(half[0][lane]) |
                            static_cast<uint64_t>(static_cast<uint32_t>(half[1][lane])) << 32) &
                           ~leavesBit;
    }
}

template <int Kz, bool AnyHit>
void FlatTriangles::testCandidates(const PacketLanes& lanes, const uint64_t* candidates, size_t first,
                                   uint32_t open, PacketHits& best) const {
    using namespace simd;
    constexpr int kx = (Kz + 1) % 3, ky = (Kz + 2) % 3;
    for (int part = 0; part < kPacketSize; part += kVectorLanes) {
        const uint32_t partLanes = (open & lanes.axisLanes[Kz]) >> part & ((1u << kVectorLanes) - 1);
        if (partLanes == 0) continue;
        // The triangles that are a candidate for any of these rays, and each ray's own.
        uint64_t triangles = 0;
        IntV laneCandidates;
        for (int lane = 0; lane < kVectorLanes; ++lane) {
            const uint64_t own = candidates[part + lane] & (0 - static_cast<uint64_t>(partLanes >> lane & 1));
            laneCandidates[lane] = static_cast<int64_t>(own);
            triangles |= own;
        }
        DoubleV ox, oy, oz, sx, sy, sz, laneT, laneV, laneW, laneDet;
        IntV laneIndex;
        loadLanes(lanes.origin[kx] + part, ox);
        loadLanes(lanes.origin[ky] + part, oy);
        loadLanes(lanes.origin[Kz] + part, oz);
        loadLanes(lanes.shear[0] + part, sx);
        loadLanes(lanes.shear[1] + part, sy);
        loadLanes(lanes.shear[2] + part, sz);
        loadLanes(best.t + part, laneT);
        loadLanes(best.v + part, laneV);
        loadLanes(best.w + part, laneW);
        loadLanes(best.det + part, laneDet);
        loadLanes(best.index + part, laneIndex);
        // In increasing index, strictly closer only: equal t keeps the lower index.
        for (; triangles != 0; triangles &= triangles - 1) {
            const int k = __builtin_ctzll(triangles);
            const Triangle& triangle = triangles_[first + static_cast<size_t>(k)];
            // hitTriangle<Kz>'s arithmetic operation for operation, one triangle against these rays.
            DoubleV t, v, w, det;
            const IntV hit = shearedHitLanes(component<kx>(triangle.p0) - ox, component<ky>(triangle.p0) - oy,
                                             component<Kz>(triangle.p0) - oz, component<kx>(triangle.p1) - ox,
                                             component<ky>(triangle.p1) - oy, component<Kz>(triangle.p1) - oz,
                                             component<kx>(triangle.p2) - ox, component<ky>(triangle.p2) - oy,
                                             component<Kz>(triangle.p2) - oz, sx, sy, sz, t, v, w, det);
            const IntV index = IntV{} + static_cast<int64_t>(first + static_cast<size_t>(k));
            const IntV closer = ((laneCandidates >> k & 1) != 0) & hit & (t < laneT);
            laneIndex = closer ? index : laneIndex;
            if constexpr (!AnyHit) {
                laneT = closer ? t : laneT;
                laneV = closer ? v : laneV;
                laneW = closer ? w : laneW;
                laneDet = closer ? det : laneDet;
            }
        }
        storeLanes(laneT, best.t + part);
        storeLanes(laneV, best.v + part);
        storeLanes(laneW, best.w + part);
        storeLanes(laneDet, best.det + part);
        storeLanes(laneIndex, best.index + part);
    }
}

bool FlatTriangles::prepareSingle(const Ray& ray, SingleRayInputs& inputs) const {
    // prepareLanes' arithmetic for one lane, in scalar double (the same operations, so the same values).
    if (!prefilter_) return false;
    const Vec3& d = ray.direction;
    const double adx = std::fabs(d.x), ady = std::fabs(d.y), adz = std::fabs(d.z);
    const double directionMax = std::max({adx, ady, adz});
    // Comparisons with NaN are false, so these also reject non-finite components.
    if (!(adx <= kMaxMagnitude && ady <= kMaxMagnitude && adz <= kMaxMagnitude &&
          directionMax >= kMinMagnitude))
        return false;
    const Vec3 so = (ray.origin - centre_) * scale_;
    if (!(std::fabs(so.x) <= kMaxScaledReach && std::fabs(so.y) <= kMaxScaledReach &&
          std::fabs(so.z) <= kMaxScaledReach))
        return false;
    const Vec3 sd = d * inversePowerOfTwo(directionMax);
    const float fo[3] = {static_cast<float>(so.x), static_cast<float>(so.y), static_cast<float>(so.z)};
    const float fd[3] = {static_cast<float>(sd.x), static_cast<float>(sd.y), static_cast<float>(sd.z)};
    // m = R + ||o_f||_inf and D = ||d_f||_inf from the float values (exact in double), then E and E_z.
    const double m =
        radius_ + std::max({std::fabs(double(fo[0])), std::fabs(double(fo[1])), std::fabs(double(fo[2]))});
    const double dNorm =
        std::max({std::fabs(double(fd[0])), std::fabs(double(fd[1])), std::fabs(double(fd[2]))});
    const double unscaledM = m * (1 / scale_);
    if (!(m <= kMaxScaledReach && unscaledM >= kMinMagnitude && unscaledM <= kMaxMagnitude)) return false;
    inputs.edgeBound = static_cast<float>(kEdgeBoundFactor * m * m * dNorm);
    inputs.behindBound = static_cast<float>(kBehindBoundFactor * m);
    const int kz = dominantAxis(d);
    inputs.positive = d[kz] > 0;
    inputs.sign = inputs.positive ? 1.0f : -1.0f;
    inputs.originKz = fo[kz];
    // o_f x d_f: the products of floats are exact in double, so this rounds once, to float.
    const double ro[3] = {fo[0], fo[1], fo[2]}, rd[3] = {fd[0], fd[1], fd[2]};
    inputs.moment[0] = static_cast<float>(ro[1] * rd[2] - ro[2] * rd[1]);
    inputs.moment[1] = static_cast<float>(ro[2] * rd[0] - ro[0] * rd[2]);
    inputs.moment[2] = static_cast<float>(ro[0] * rd[1] - ro[1] * rd[0]);
    for (int axis = 0; axis < 3; ++axis) inputs.direction[axis] = fd[axis];
    return true;
}

template <int Kz>
bool FlatTriangles::testSingleCandidates(const Ray& ray, const SingleRayInputs& inputs, Hit& hit) const {
    // The ray's prefilter inputs, one value for every triangle lane.
    const FloatV zero{};
    const FloatV rayDirection[3] = {inputs.direction[0] - zero, inputs.direction[1] - zero,
                                    inputs.direction[2] - zero};
    const FloatV rayMoment[3] = {inputs.moment[0] - zero, inputs.moment[1] - zero, inputs.moment[2] - zero};
    const float originKz = inputs.originKz, sign = inputs.sign;
    const float bound = inputs.edgeBound, minusBound = -bound, minusBehindBound = -inputs.behindBound;
    const bool positive = inputs.positive;
    const ShearFrame frame = makeShearFrame<Kz>(ray);
    EdgeFunctions best{};
    best.t = ray.tMax;
    int64_t bestIndex = -1;
    for (size_t group = 0; group < floatTriangleLanes_.size(); ++group) {
        const FloatTriangleLanes& t = floatTriangleLanes_[group];
        FloatV m[3][3], e[3][3], farthest;
        for (int edge = 0; edge < 3; ++edge)
            for (int axis = 0; axis < 3; ++axis) {
                loadLanes(t.moment[edge][axis], m[edge][axis]);
                loadLanes(t.edge[edge][axis], e[edge][axis]);
            }
        loadLanes(positive ? t.upper[Kz] : t.lower[Kz], farthest);
        // candidateMasks' arithmetic operation for operation, a lane per triangle.
        FloatV p[3];
        for (int edge = 0; edge < 3; ++edge) edgeProduct(m[edge], e[edge], rayDirection, rayMoment, p[edge]);
        const MaskV above = (p[0] > bound) | (p[1] > bound) | (p[2] > bound);
        const MaskV below = (p[0] < minusBound) | (p[1] < minusBound) | (p[2] < minusBound);
        const MaskV behind = (farthest - originKz) * sign < minusBehindBound;
        const MaskV rejected = (above & below) | behind;
        uint32_t candidates = ~laneBits(rejected) & ((1u << kPacketSize) - 1);
        const size_t first = group * kPacketSize;
        const size_t count = std::min<size_t>(kPacketSize, triangles_.size() - first);
        candidates &= count >= kPacketSize ? ~0u : (1u << count) - 1;
        // The triangle the ray leaves is never hit (the double test skips it).
        const uint64_t leaves = static_cast<uint64_t>(ray.originTriangle) - first;
        if (leaves < count) candidates &= ~(1u << leaves);
        // In increasing index, strictly closer only: equal t keeps the lower index, as in the scan.
        for (; candidates != 0; candidates &= candidates - 1) {
            const size_t index = first + static_cast<size_t>(__builtin_ctz(candidates));
            EdgeFunctions edges;
            if (!hitTriangle<Kz>(frame, triangles_[index], edges) || !(edges.t < best.t)) continue;
            best = edges;
            bestIndex = static_cast<int64_t>(index);
        }
    }
    if (bestIndex < 0) return false;
    fillHit(best, static_cast<uint32_t>(bestIndex), hit);
    return true;
}

bool FlatTriangles::castSingle(const Ray& ray, Hit& hit) const {
    SingleRayInputs inputs;
    if (!prepareSingle(ray, inputs))
        return withDominantAxis(ray.direction,
                                [&](auto axis) { return scan<decltype(axis)::value, false>(ray, hit); });
    return withDominantAxis(ray.direction, [&](auto axis) {
        return testSingleCandidates<decltype(axis)::value>(ray, inputs, hit);
    });
}

template <bool AnyHit>
void FlatTriangles::castPacket(const Ray* rays, int count, Hit* hits, uint8_t* found) const {
    PacketLanes lanes;
    prepareLanes<AnyHit>(rays, count, lanes);
    // Rays out of the prefilter's range: the single-ray scan.
    for (int lane = 0; lane < count; ++lane) {
        if (lanes.filtered >> lane & 1) continue;
        if constexpr (AnyHit)
            found[lane] = occluded(rays[lane]);
        else
            found[lane] = intersect(rays[lane], hits[lane]);
    }
    if (lanes.filtered == 0) return;
    // Written a register at a time, as the double test reads them.
    PacketHits best;
    for (int part = 0; part < kPacketSize; part += simd::kVectorLanes) {
        simd::DoubleV tMax;
        loadLanes(lanes.tMax + part, tMax);
        storeLanes(tMax, best.t + part);
        const simd::DoubleV zero{};
        storeLanes(zero, best.v + part);
        storeLanes(zero, best.w + part);
        storeLanes(zero, best.det + part);
        storeLanes(simd::IntV{} + PacketHits::kNone, best.index + part);
    }
    // The lanes still searching: any-hit lanes leave after the group of their first hit.
    uint32_t open = lanes.filtered;
    for (size_t first = 0; first < triangles_.size() && open != 0; first += kGroupSize) {
        uint64_t candidates[kPacketSize];
        candidateMasks<AnyHit>(lanes, first, std::min(kGroupSize, triangles_.size() - first), candidates);
        // The rays of one dominant axis after another, so that the axis is a template argument.
        testCandidates<0, AnyHit>(lanes, candidates, first, open, best);
        testCandidates<1, AnyHit>(lanes, candidates, first, open, best);
        testCandidates<2, AnyHit>(lanes, candidates, first, open, best);
        if constexpr (AnyHit)
            for (int lane = 0; lane < kPacketSize; ++lane)
                if (best.index[lane] != PacketHits::kNone) open &= ~(1u << lane);
    }
    // The records the scalar test fills from the same edge functions: fillHit's arithmetic, a register at a
    // time (lanes without a hit divide by 0 and are not read).
    alignas(64) double b1[kPacketSize], b2[kPacketSize];
    if constexpr (!AnyHit) {
        for (int part = 0; part < kPacketSize; part += simd::kVectorLanes) {
            simd::DoubleV v, w, det;
            loadLanes(best.v + part, v);
            loadLanes(best.w + part, w);
            loadLanes(best.det + part, det);
            const simd::DoubleV inverseDet = 1 / det;
            storeLanes(v * inverseDet, b1 + part);
            storeLanes(w * inverseDet, b2 + part);
        }
    }
    for (int lane = 0; lane < count; ++lane) {
        if (!(lanes.filtered >> lane & 1)) continue;
        found[lane] = best.index[lane] != PacketHits::kNone;
        if constexpr (!AnyHit) {
            if (!found[lane]) continue;
            hits[lane].t = best.t[lane];
            hits[lane].triangle = static_cast<uint32_t>(best.index[lane]);
            hits[lane].b1 = b1[lane];
            hits[lane].b2 = b2[lane];
        }
    }
}

void FlatTriangles::intersectPacket(const Ray* rays, int count, Hit* hits, uint8_t* found) const {
    castPacket<false>(rays, count, hits, found);
}

void FlatTriangles::occludedPacket(const Ray* rays, int count, uint8_t* occluded) const {
    castPacket<true>(rays, count, nullptr, occluded);
}

void FlatTriangles::countCandidates(const Ray* rays, int count, int* candidates, bool anyHit) const {
    PacketLanes lanes;
    prepareLanes<true>(rays, count, lanes);
    for (int lane = 0; lane < count; ++lane) candidates[lane] = lanes.filtered >> lane & 1 ? 0 : -1;
    for (size_t first = 0; first < triangles_.size() && lanes.filtered != 0; first += kGroupSize) {
        uint64_t masks[kPacketSize];
        const size_t groupCount = std::min(kGroupSize, triangles_.size() - first);
        if (anyHit)
            candidateMasks<true>(lanes, first, groupCount, masks);
        else
            candidateMasks<false>(lanes, first, groupCount, masks);
        for (int lane = 0; lane < count; ++lane)
            if (lanes.filtered >> lane & 1) candidates[lane] += __builtin_popcountll(masks[lane]);
    }
}

}  // namespace bdpm
