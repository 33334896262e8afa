// Embree's side of the comparison: the same triangles (rounded to float) and the same rays.
#include "bench/embree_rays.h"

#include <limits>

#ifdef BDPM_WITH_EMBREE
#include <embree3/rtcore.h>
#endif

namespace bdpm::bench {

#ifdef BDPM_WITH_EMBREE

struct EmbreeScene::State {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
};

EmbreeScene::EmbreeScene(const std::vector<Triangle>& triangles) : state_(new State) {
    state_->device = rtcNewDevice(nullptr);
    state_->scene = rtcNewScene(state_->device);
    RTCGeometry geometry = rtcNewGeometry(state_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * triangles.size()));
    unsigned* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), triangles.size()));
    for (size_t i = 0; i < triangles.size(); ++i) {
        const Vec3 corners[3] = {triangles[i].p0, triangles[i].p1, triangles[i].p2};
        for (int k = 0; k < 3; ++k) {
            for (int axis = 0; axis < 3; ++axis) vertices[9 * i + 3 * k + axis] = float(corners[k][axis]);
            indices[3 * i + k] = static_cast<unsigned>(3 * i + k);
        }
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(state_->scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcSetSceneBuildQuality(state_->scene, RTC_BUILD_QUALITY_HIGH);
    rtcCommitScene(state_->scene);
}

EmbreeScene::~EmbreeScene() {
    rtcReleaseScene(state_->scene);
    rtcReleaseDevice(state_->device);
}

bool EmbreeScene::available() { return true; }

namespace {

float farOf(const Ray& ray) {
    return ray.tMax > std::numeric_limits<float>::max() ? std::numeric_limits<float>::infinity()
                                                        : float(ray.tMax);
}

void fillRay(const Ray& in, RTCRay& out) {
    out.org_x = float(in.origin.x);
    out.org_y = float(in.origin.y);
    out.org_z = float(in.origin.z);
    out.dir_x = float(in.direction.x);
    out.dir_y = float(in.direction.y);
    out.dir_z = float(in.direction.z);
    out.tnear = 0;
    out.tfar = farOf(in);
    out.time = 0;
    out.mask = ~0u;
    out.id = 0;
    out.flags = 0;
}

template <class Ray16>
void fillRay16(const Ray& in, int lane, Ray16& out) {
    out.org_x[lane] = float(in.origin.x);
    out.org_y[lane] = float(in.origin.y);
    out.org_z[lane] = float(in.origin.z);
    out.dir_x[lane] = float(in.direction.x);
    out.dir_y[lane] = float(in.direction.y);
    out.dir_z[lane] = float(in.direction.z);
    out.tnear[lane] = 0;
    out.tfar[lane] = farOf(in);
    out.time[lane] = 0;
    out.mask[lane] = ~0u;
    out.id[lane] = 0;
    out.flags[lane] = 0;
}

}  // namespace

uint64_t EmbreeScene::intersect(const std::vector<Ray>& rays, int packet) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    uint64_t hits = 0;
    if (packet == 1) {
        for (const Ray& ray : rays) {
            RTCRayHit rayHit;
            fillRay(ray, rayHit.ray);
            rayHit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(state_->scene, &context, &rayHit);
            hits += rayHit.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        return hits;
    }
    for (size_t first = 0; first < rays.size(); first += 16) {
        alignas(64) RTCRayHit16 rayHit;
        alignas(64) int valid[16];
        for (int lane = 0; lane < 16; ++lane) {
            valid[lane] = first + lane < rays.size() ? -1 : 0;
            fillRay16(rays[std::min(first + lane, rays.size() - 1)], lane, rayHit.ray);
            rayHit.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, state_->scene, &context, &rayHit);
        for (int lane = 0; lane < 16; ++lane)
            hits += valid[lane] && rayHit.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
    }
    return hits;
}

uint64_t EmbreeScene::occluded(const std::vector<Ray>& rays, int packet) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    uint64_t hits = 0;
    if (packet == 1) {
        for (const Ray& in : rays) {
            RTCRay ray;
            fillRay(in, ray);
            rtcOccluded1(state_->scene, &context, &ray);
            hits += ray.tfar < 0;
        }
        return hits;
    }
    for (size_t first = 0; first < rays.size(); first += 16) {
        alignas(64) RTCRay16 ray;
        alignas(64) int valid[16];
        for (int lane = 0; lane < 16; ++lane) {
            valid[lane] = first + lane < rays.size() ? -1 : 0;
            fillRay16(rays[std::min(first + lane, rays.size() - 1)], lane, ray);
        }
        rtcOccluded16(valid, state_->scene, &context, &ray);
        for (int lane = 0; lane < 16; ++lane) hits += valid[lane] && ray.tfar[lane] < 0;
    }
    return hits;
}

#else

struct EmbreeScene::State {};
EmbreeScene::EmbreeScene(const std::vector<Triangle>&) {}
EmbreeScene::~EmbreeScene() = default;
bool EmbreeScene::available() { return false; }
uint64_t EmbreeScene::intersect(const std::vector<Ray>&, int) const { return 0; }
uint64_t EmbreeScene::occluded(const std::vector<Ray>&, int) const { return 0; }

#endif

}  // namespace bdpm::bench
