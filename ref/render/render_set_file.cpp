#include "ref/render/render_set_file.h"

#include <cmath>

#include "ref/core/error.h"
#include "ref/io/camera_ray_map.h"
#include "ref/io/json.h"
#include "ref/io/run_schema.h"
#include "ref/render/render_json.h"

namespace bdpm {
namespace {

// A whole number in [minimum, maximum], or an InputError naming the member and the field.
double wholeNumber(const Json& member, const char* field, double minimum, double maximum,
                   const std::string& where) {
    const Json& value = member.at(field);
    if (!value.isNumber() || !(value.number() >= minimum && value.number() <= maximum) ||
        value.number() != std::floor(value.number()))
        throw InputError(where, 0,
                         std::string("'") + field + "' must be a whole number in [" +
                             std::to_string(static_cast<long long>(minimum)) + ", " +
                             std::to_string(static_cast<long long>(maximum)) + "], got " + value.dump(0));
    return value.number();
}

}  // namespace

std::vector<RenderSetMember> readRenderSetFile(const std::string& path, const Scene& scene,
                                               const RenderSettings& defaults, int defaultIterations,
                                               const std::string& defaultCameraMap) {
    const Json file = readJsonFile(path);
    if (!file.isObject() || !file.contains("members") || !file.at("members").isArray() ||
        file.at("members").size() == 0)
        throw InputError(path, 0, "needs a non-empty array 'members'");
    static const char* const kFields[] = {"name",     "light_paths", "camera_paths", "camera_map",
                                          "rounding", "seed",        "iterations",   "time_pixels"};
    std::vector<RenderSetMember> members;
    for (const Json& entry : file.at("members").items()) {
        const std::string where = path + ": member " + std::to_string(members.size());
        if (!entry.isObject() || !entry.contains("name") || !entry.at("name").isString())
            throw InputError(where, 0, "needs a string 'name'");
        for (const auto& field : entry.members()) {
            bool known = false;
            for (const char* name : kFields) known = known || field.first == name;
            if (!known) throw InputError(where, 0, "unknown field '" + field.first + "'");
        }
        RenderSetMember member;
        member.name = entry.at("name").string();
        member.settings = defaults;
        member.cameraMap = defaultCameraMap;
        member.iterations = entry.contains("iterations")
                                ? static_cast<int>(wholeNumber(entry, "iterations", 1, 1e8, where))
                                : defaultIterations;
        if (entry.contains("light_paths"))
            member.settings.lightPathCount =
                static_cast<uint32_t>(wholeNumber(entry, "light_paths", 1, 4294967295.0, where));
        if (entry.contains("camera_paths") && entry.contains("camera_map"))
            throw InputError(where, 0, "give 'camera_paths' or 'camera_map', not both");
        if (entry.contains("camera_map")) {
            if (!entry.at("camera_map").isString()) throw InputError(where, 0, "'camera_map' must be a path");
            member.cameraMap = entry.at("camera_map").string();
            member.settings.cameraRays =
                readCameraRayMap(member.cameraMap, run_schema::channel::kCameraRaysReal, scene.camera.width,
                                 scene.camera.height);
        } else if (entry.contains("camera_paths")) {
            member.cameraMap.clear();
            member.settings.cameraRays.assign(scene.pixelCount(),
                                              wholeNumber(entry, "camera_paths", 0, 1e6, where));
        }
        if (entry.contains("rounding")) {
            if (!entry.at("rounding").isString()) throw InputError(where, 0, "'rounding' must be a name");
            if (!roundingFromName(entry.at("rounding").string(), member.settings.rounding))
                throw InputError(where, 0,
                                 "rounding '" + entry.at("rounding").string() +
                                     "': expected paper, fractional or stochastic");
        }
        if (entry.contains("seed"))
            member.settings.seed =
                static_cast<uint64_t>(wholeNumber(entry, "seed", 0, 9007199254740991.0, where));
        if (entry.contains("time_pixels")) {
            if (entry.at("time_pixels").type() != Json::Type::Bool)
                throw InputError(where, 0, "'time_pixels' must be true or false");
            member.settings.timePixels = entry.at("time_pixels").boolean();
        }
        members.push_back(std::move(member));
    }
    return members;
}

}  // namespace bdpm
