// The scene after parsing: triangles tagged with their object, one isotropic point light, one pinhole camera.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "ref/core/vec3.h"

namespace bdpm {

// A named group of triangles with one gray Lambert albedo; the name labels noise regions.
struct SceneObject {
    std::string name;
    double albedo = 0.5;
};

struct Triangle {
    Vec3 p0, p1, p2;
    uint32_t objectIndex = 0;
};

// Isotropic point light; power is the total emitted flux Phi.
struct PointLight {
    Vec3 position;
    double power = 1.0;
};

// Pinhole camera. Pixel (0, 0) is the top-left pixel; fovY is the full vertical field of view.
struct PinholeCamera {
    Vec3 eye{0, 0, 0};
    Vec3 lookAt{0, 0, -1};
    Vec3 up{0, 1, 0};
    double fovYDegrees = 40.0;
    int width = 64;
    int height = 64;
};

struct Scene {
    std::string sourcePath;  // file it was read from, for messages
    std::vector<SceneObject> objects;
    std::vector<Triangle> triangles;
    PointLight light;
    PinholeCamera camera;

    Bounds3 bounds() const {
        Bounds3 b;
        for (const Triangle& t : triangles) {
            b.extend(t.p0);
            b.extend(t.p1);
            b.extend(t.p2);
        }
        return b;
    }
    // The paper's "scene size": the largest edge of the bounding box [paper_notes.md 1.1, reading].
    double sceneSize() const { return bounds().largestEdge(); }
    int pixelCount() const { return camera.width * camera.height; }
    // rho_max: what bounds the photons a light path leaves, 1 / (1 - rho_max) on average.
    double largestAlbedo() const {
        double largest = 0;
        for (const SceneObject& object : objects) largest = std::max(largest, object.albedo);
        return largest;
    }
    // The object names in index order: the region labels of every output.
    std::vector<std::string> objectNames() const {
        std::vector<std::string> names;
        for (const SceneObject& object : objects) names.push_back(object.name);
        return names;
    }
    int objectIndex(const std::string& name) const {
        for (size_t i = 0; i < objects.size(); ++i)
            if (objects[i].name == name) return static_cast<int>(i);
        return -1;
    }
};

// Applies p -> p * scale + offset to every triangle, the light and the camera (for far-from-origin tests).
inline void transformScene(Scene& scene, double scale, const Vec3& offset) {
    auto map = [&](const Vec3& p) { return p * scale + offset; };
    for (Triangle& t : scene.triangles) {
        t.p0 = map(t.p0);
        t.p1 = map(t.p1);
        t.p2 = map(t.p2);
    }
    scene.light.position = map(scene.light.position);
    scene.camera.eye = map(scene.camera.eye);
    scene.camera.lookAt = map(scene.camera.lookAt);
}

}  // namespace bdpm
