// Reader of the line-based scene format described in scenes/README.md.
#pragma once

#include <string>

#include "ref/scene/scene.h"

namespace bdpm {

// Throws InputError("FILE:LINE: what was wrong (value)") on any malformed, unknown or missing input.
Scene parseSceneFile(const std::string& path);
Scene parseSceneText(const std::string& text, const std::string& sourceName);

}  // namespace bdpm
