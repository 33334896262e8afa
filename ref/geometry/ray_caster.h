// Ray casting sized to the scene and to the call: single rays take the flat SIMD scan up to
// kFlatTriangleLimit triangles and the 8-wide BVH above; arrays of rays take the flat scan's packets of
// kPacketSize up to kPacketFlatTriangleLimit, where the BVHs would cast them one by one. Every caster returns
// the hits of the scalar reference (Bvh, intersectLinear) bit for bit, so the choice changes speed only.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/flat_triangles.h"
#include "ref/geometry/wide_bvh.h"

namespace bdpm {

enum class RayCasterKind { Automatic, Flat, WideBvh, BinaryBvh };

class RayCaster {
public:
    // The crossovers measured by `bdpm_bench bvh` (paper_notes.md, "Speed"): up to this many triangles
    // testing all of them beats the tree's traversal for single rays, which the default pipeline casts...
    static constexpr size_t kFlatTriangleLimit = 64;
    // ...and for the wavefront's arrays of rays in 16-ray packets: 1.37 times the wide BVH's rate at 256
    // triangles, 0.97 at 382.
    static constexpr size_t kPacketFlatTriangleLimit = 256;

    // Rays per packet of the flat scan's float prefilter.
    static constexpr int kPacketSize = FlatTriangles::kPacketSize;

    RayCaster() = default;
    explicit RayCaster(const std::vector<Triangle>& triangles, RayCasterKind kind = RayCasterKind::Automatic);

    bool intersect(const Ray& ray, Hit& hit) const {
        switch (kind_) {
            case RayCasterKind::Flat:
                return flat_.intersect(ray, hit);
            case RayCasterKind::WideBvh:
                return wide_.intersect(ray, hit);
            default:
                return binary_.intersect(ray, hit);
        }
    }
    bool occluded(const Ray& ray) const {
        switch (kind_) {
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

    // The kinds in use for single rays and for arrays of rays (never Automatic; both the kind asked for
    // unless it was Automatic).
    RayCasterKind kind() const { return kind_; }
    RayCasterKind arrayKind() const { return arrayKind_; }
    // What Automatic means for a scene of triangleCount triangles on this build's SIMD width, for single
    // rays and for arrays of rays.
    static RayCasterKind automaticKind(size_t triangleCount);
    static RayCasterKind automaticArrayKind(size_t triangleCount);

private:
    RayCasterKind kind_ = RayCasterKind::BinaryBvh;
    RayCasterKind arrayKind_ = RayCasterKind::BinaryBvh;
    FlatTriangles flat_;
    WideBvh wide_;
    Bvh binary_;  // kept only when it is one in use
};

}  // namespace bdpm
