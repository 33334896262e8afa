// Ray casting without a hierarchy for small scenes. Any hit of a single ray: each ray is tested against every
// triangle, a block of 8 at a time (triangle_block.h: structure-of-arrays doubles, one AVX-512 register per
// coordinate). The arithmetic is the watertight test's, so the hits are those of the scalar linear scan
// (intersectLinear) bit for bit. The closest hit of a single ray: the packets' float prefilter turned round
// (one ray against 16 triangles in float lanes), then the double test of its candidates, the same hit.
//
// Packets of 16 rays: a float prefilter over the 16 rays at once (16 float lanes: one AVX-512 register)
// passes, per ray, the triangles the double test might hit; the double test then runs on those candidates
// only. The prefilter rejects a triangle only when an error bound proves the double test misses it, so the
// packet hits equal the single-ray ones bit for bit (the derivation is in flat_triangles.cpp). Scenes of more
// than kGroupSize triangles are filtered and tested a group of kGroupSize after another, in index order.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/ray.h"
#include "ref/geometry/triangle_block.h"
#include "ref/scene/scene.h"

namespace bdpm {

class FlatTriangles {
public:
    // Rays per packet: one float lane each.
    static constexpr int kPacketSize = 16;
    // Triangles per candidate mask (one uint64 per ray); larger scenes are scanned group after group.
    static constexpr size_t kGroupSize = 64;

    FlatTriangles() = default;
    explicit FlatTriangles(const std::vector<Triangle>& triangles);

    // Closest hit with t in (0, ray.tMax); ray.originTriangle is skipped; equal t: the lower index wins.
    bool intersect(const Ray& ray, Hit& hit) const;
    // True when any triangle is hit with t in (0, ray.tMax); ray.originTriangle is skipped.
    bool occluded(const Ray& ray) const;

    // The same for rays[0, count), count <= kPacketSize: found[k] = intersect(rays[k], hits[k]) bit for bit
    // (hits[k] untouched when found[k] = 0), occluded[k] = occluded(rays[k]).
    void intersectPacket(const Ray* rays, int count, Hit* hits, uint8_t* found) const;
    void occludedPacket(const Ray* rays, int count, uint8_t* occluded) const;

    // Statistics for the tests and the benchmark: candidates[k] = the number of triangles the prefilter of
    // closest-hit packets (anyHit: of any-hit packets, which also test beyond tMax) passes to the double test
    // for rays[k] (count <= kPacketSize), -1 when that ray takes the single-ray scan.
    void countCandidates(const Ray* rays, int count, int* candidates, bool anyHit) const;

private:
    // A triangle for the prefilter, from its vertices p_v = (vertex - centre_) * scale_ in double: each
    // edge's moment p_a x p_b and direction p_a - p_b, and per axis the largest and smallest float(p_v), in
    // float.
    struct FloatTriangle {
        float moment[3][3];
        float edge[3][3];
        float upper[3], lower[3];
    };
    struct PacketLanes;
    struct PacketHits;
    // kPacketSize triangles of floatTriangles_ in structure of arrays: the prefilter for one ray, a lane per
    // triangle.
    struct alignas(64) FloatTriangleLanes {
        float moment[3][3][kPacketSize] = {};
        float edge[3][3][kPacketSize] = {};
        float upper[3][kPacketSize] = {}, lower[3][kPacketSize] = {};
    };

    template <int Kz, bool AnyHit>
    bool scan(const Ray& ray, Hit& hit) const;
    // The closest hit of one ray: the prefilter over the triangles in lanes, then the double test of its
    // candidates (the scan when the ray is out of the prefilter's range); the scan's hit bit for bit.
    bool castSingle(const Ray& ray, Hit& hit) const;
    // One ray's prefilter inputs (those of a packet lane); false when the ray is out of the prefilter's
    // range.
    struct SingleRayInputs {
        float direction[3], moment[3];
        float originKz, sign, edgeBound, behindBound;
        bool positive;
    };
    bool prepareSingle(const Ray& ray, SingleRayInputs& inputs) const;
    template <int Kz>
    bool testSingleCandidates(const Ray& ray, const SingleRayInputs& inputs, Hit& hit) const;
    // The prefilter's per-ray inputs (BeyondTMax: also the bound of the test beyond tMax); false when no ray
    // of the packet can use it.
    template <bool BeyondTMax>
    bool prepareLanes(const Ray* rays, int count, PacketLanes& lanes) const;
    // Bit k of candidates[lane] is set unless the prefilter proves that the double test misses triangle
    // first + k (k < count <= kGroupSize) for that lane's ray, or it is the triangle the ray leaves.
    // BeyondTMax: also rejected when every hit lies beyond the ray's tMax.
    template <bool BeyondTMax>
    void candidateMasks(const PacketLanes& lanes, size_t first, size_t count, uint64_t* candidates) const;
    // The double test of the open rays (bits of open) of dominant axis Kz against their candidates in the
    // group from triangle first: updates each one's closest hit (AnyHit: marks any hit before tMax).
    template <int Kz, bool AnyHit>
    void testCandidates(const PacketLanes& lanes, const uint64_t* candidates, size_t first, uint32_t open,
                        PacketHits& best) const;
    template <bool AnyHit>
    void castPacket(const Ray* rays, int count, Hit* hits, uint8_t* found) const;

    std::vector<TriangleBlock> blocks_;
    // The packet path: the triangles for the double test of the candidates, and for the prefilter in a frame
    // centred on the scene, scaled by a power of two so that every float coordinate is at most radius_ <= 1.
    std::vector<Triangle> triangles_;
    std::vector<FloatTriangle> floatTriangles_;
    std::vector<FloatTriangleLanes> floatTriangleLanes_;
    Vec3 centre_;
    double scale_ = 1;
    double radius_ = 0;
    bool prefilter_ = false;  // false: the scene is out of the prefilter's range, packets loop the scan
};

}  // namespace bdpm
