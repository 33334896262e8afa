// Ray casting sized to the scene: the flat SIMD scan below kFlatTriangleLimit triangles, the 8-wide BVH
// above. Both return the hits of the scalar reference (Bvh, intersectLinear) bit for bit, so the choice
// changes speed only. Arrays of rays: the flat scan casts them in packets of kPacketSize, the BVHs one by
// one.
#pragma once

#include <cstdint>
#include <vector>

#include "ref/geometry/flat_triangles.h"
#include "ref/geometry/wide_bvh.h"

namespace bdpm {

enum class RayCasterKind { Automatic, Flat, WideBvh, BinaryBvh };

class RayCaster {
public:
    // The crossover measured by `bdpm_bench bvh` (paper_notes.md, "Speed"): up to this many
    // triangles testing all of them beats the tree's traversal for single rays, which the default pipeline
    // casts (the wavefront's 16-ray packets would cross over near 352).
    static constexpr size_t kFlatTriangleLimit = 64;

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

    // The kind in use (never Automatic).
    RayCasterKind kind() const { return kind_; }
    // What Automatic means for a scene of triangleCount triangles on this build's SIMD width.
    static RayCasterKind automaticKind(size_t triangleCount);

private:
    RayCasterKind kind_ = RayCasterKind::BinaryBvh;
    FlatTriangles flat_;
    WideBvh wide_;
    Bvh binary_;  // kept only when it is the one in use
};

}  // namespace bdpm
