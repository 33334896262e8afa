// The region labels of an image: the object seen first through each pixel centre.
#pragma once

#include <vector>

#include "ref/scene/scene_geometry.h"

namespace bdpm {

// Object index of the first surface seen through each pixel centre (-1 where the ray escapes).
std::vector<int> firstHitObjects(const SceneGeometry& geometry);

}  // namespace bdpm
