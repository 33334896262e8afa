#include "ref/camera/first_hit_objects.h"

#include "ref/camera/pinhole.h"

namespace bdpm {

std::vector<int> firstHitObjects(const SceneGeometry& geometry) {
    const PinholeCamera& camera = geometry.scene().camera;
    const PinholeModel model(camera);
    std::vector<int> objects(geometry.scene().pixelCount(), -1);
    for (int pixel = 0; pixel < geometry.scene().pixelCount(); ++pixel) {
        SurfacePoint surface;
        const Ray ray = model.generateRay(pixel % camera.width + 0.5, pixel / camera.width + 0.5);
        if (geometry.intersect(ray, surface)) objects[pixel] = static_cast<int>(surface.objectIndex);
    }
    return objects;
}

}  // namespace bdpm
