// Ray casting sized to the scene and to the call: a single ray's closest hit takes the flat SIMD scan up to
// kFlatClosestHitLimit triangles, its any hit up to kFlatAnyHitLimit and the binary BVH up to
// kBinaryAnyHitLimit, and the 8-wide BVH above; arrays of rays take the flat scan's packets of kPacketSize up
// to kPacketFlatTriangleLimit, where the BVHs would cast them one by one. Every caster returns the hits of
// the scalar reference (Bvh, intersectLinear) bit for bit, so the choice changes speed only.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/flat_triangles.h"
#include "ref/geometry/wide_bvh.h"

namespace bdpm {

enum class RayCasterKind { Automatic, Flat, WideBvh, BinaryBvh };

class RayCaster {
public:
    // The crossovers measured by `bdpm_bench bvh` on the Cornell box subdivided (paper_notes.md, "Speed"),
    // for AVX-512 builds. A single ray's closest hit, which the default pipeline casts most: the flat scan's
    // float prefilter 1.49 and 1.12 times the wide BVH's rate at 127 and 256 triangles, 0.87 at 382.
    static constexpr size_t kFlatClosestHitLimit = 256;
    // A single ray's any hit (shadow rays): the flat scan ties the binary BVH at 22 triangles and loses to it
    // at 64 (1.00 against 1.28 times the wide BVH); the binary BVH stays ahead of the wide one up to 880
    // (1.24 at 511, 1.09 at 880).
    static constexpr size_t kFlatAnyHitLimit = 32;
    static constexpr size_t kBinaryAnyHitLimit = 512;
    // Arrays of rays in the wavefront's 16-ray packets: 1.37 times the wide BVH's rate at 256 triangles,
    // 0.97 at 382.
    static constexpr size_t kPacketFlatTriangleLimit = 256;
    // Builds with narrower registers: the binary BVH for every call up to this many triangles (the flat scan
    // loses to it there: SSE2 build, Cornell box, flat 5.6, wide 6.6, binary 19 Mrays/s), the wide BVH above.
    static constexpr size_t kNarrowBinaryLimit = 64;

    // Rays per packet of the flat scan's float prefilter.
    static constexpr int kPacketSize = FlatTriangles::kPacketSize;

    RayCaster() = default;
    explicit RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind = RayCasterKind::Automatic);

    bool intersect(const Ray& ray, Hit& hit) const {
        switch (closestHitKind_) {
            case RayCasterKind::Flat:
                return flat_.intersect(ray, hit);
            case RayCasterKind::WideBvh:
                return wide_.intersect(ray, hit);
            default:
                return binary_.intersect(ray, hit);
        }
    }
    bool occluded(const Ray& ray) const {
        switch (anyHitKind_) {
            case RayCasterKind::Flat:
                return flat_.occluded(ray);
            case RayCasterKind::WideBvh:
                return wide_.occluded(ray);
            default:
                return binary_.occluded(ray);
        }
    }

    // Closest hits of rays[0, count), any count; the same hits as intersect(rays[k], hits[k]) bit for bit.
    // found[k] = 1 when rays[k] hits (hits[k] is then filled), 0 otherwise (hits[k] untouched).
    void intersect(const Ray* rays, int count, Hit* hits, uint8_t* found) const;
    // occluded[k] = 1 when occluded(rays[k]).
    void occluded(const Ray* rays, int count, uint8_t* occluded) const;

    // The kinds in use for a single ray's closest hit, its any hit, and arrays of rays (never Automatic; each
    // the kind asked for unless it was Automatic). Arrays not cast as packets go one ray at a time through
    // the single rays' kinds.
    RayCasterKind closestHitKind() const { return closestHitKind_; }
    RayCasterKind anyHitKind() const { return anyHitKind_; }
    RayCasterKind arrayKind() const { return arrayKind_; }
    // What Automatic means for a scene of triangleCount triangles on this build's SIMD width.
    static RayCasterKind automaticClosestHitKind(size_t triangleCount);
    static RayCasterKind automaticAnyHitKind(size_t triangleCount);
    static RayCasterKind automaticArrayKind(size_t triangleCount);

private:
    RayCasterKind closestHitKind_ = RayCasterKind::BinaryBvh;
    RayCasterKind anyHitKind_ = RayCasterKind::BinaryBvh;
    RayCasterKind arrayKind_ = RayCasterKind::BinaryBvh;
    FlatTriangles flat_;
    WideBvh wide_;
    Bvh binary_;  // each structure built only when a kind in use needs it
};

}  // namespace bdpm
