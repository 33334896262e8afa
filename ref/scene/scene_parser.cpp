#include "ref/scene/scene_parser.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <utility>
#include <vector>

#include "ref/core/error.h"
#include "ref/scene/scene_builders.h"

namespace bdpm {

namespace {

// A triangle is degenerate when twice its area is below this fraction of its longest edge squared
// (the sine of its smallest angle is below ~1e-10: no stable normal, no stable intersection).
constexpr double kDegenerateTolerance = 1e-10;
// A quad is planar when P3 lies within this fraction of its longest side or diagonal from the plane of P0 P1
// P2.
constexpr double kPlanarTolerance = 1e-6;
// The camera's up may not be within this angle (radians, as a sine) of the view direction.
constexpr double kParallelTolerance = 1e-6;
constexpr int kMaxResolution = 16384;

using Tokens = std::vector<std::string>;

// The words of one line, with the comment (from '#' to the end) removed.
Tokens splitLine(const std::string& line) {
    std::istringstream stream(line.substr(0, line.find('#')));
    Tokens tokens;
    for (std::string token; stream >> token;) tokens.push_back(token);
    return tokens;
}

std::string formatNumber(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.6g", value);
    return text;
}

bool isValidName(const std::string& name) {
    for (const char c : name)
        if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
    return true;
}

double longestEdge(const Vec3& a, const Vec3& b, const Vec3& c) {
    return std::sqrt(std::max({lengthSquared(b - a), lengthSquared(c - b), lengthSquared(a - c)}));
}

bool isDegenerate(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double edge = longestEdge(a, b, c);
    return length(cross(b - a, c - a)) <= kDegenerateTolerance * edge * edge;
}

// Reads the statements one line at a time into a Scene, then checks what must appear exactly once.
class SceneReader {
public:
    explicit SceneReader(const std::string& sourceName) : source_(sourceName) {
        scene_.sourcePath = sourceName;
    }

    void readLine(const std::string& line, int lineNumber) {
        line_ = lineNumber;
        const Tokens tokens = splitLine(line);
        if (tokens.empty()) return;
        const std::string& keyword = tokens[0];
        if (keyword == "object")
            readObject(tokens);
        else if (keyword == "triangle")
            readTriangle(tokens);
        else if (keyword == "quad")
            readQuad(tokens);
        else if (keyword == "box")
            readBox(tokens);
        else if (keyword == "sphere")
            readSphere(tokens);
        else if (keyword == "light")
            readLight(tokens);
        else if (keyword == "camera")
            readCamera(tokens);
        else if (keyword == "resolution")
            readResolution(tokens);
        else
            fail("unknown keyword '" + keyword + "'");
    }

    // Hands the scene over (the reader is done with it): moved, not copied, so a large mesh is held once.
    Scene finish() {
        line_ = 0;
        if (scene_.triangles.empty()) fail("empty scene (no triangle, quad, box or sphere)");
        if (lightLine_ == 0) fail("no light");
        if (cameraLine_ == 0) fail("no camera");
        if (resolutionLine_ == 0) fail("no resolution");
        std::vector<size_t> trianglesOfObject(scene_.objects.size(), 0);
        for (const Triangle& t : scene_.triangles) ++trianglesOfObject[t.objectIndex];
        for (size_t i = 0; i < scene_.objects.size(); ++i) {
            line_ = objectLines_[i];
            if (trianglesOfObject[i] == 0) fail("object '" + scene_.objects[i].name + "' has no geometry");
        }
        return std::move(scene_);
    }

private:
    [[noreturn]] void fail(const std::string& message) const { throw InputError(source_, line_, message); }

    // Checks the number of values after the keyword; usage names them for the message.
    void expectValues(const Tokens& tokens, size_t count, const std::string& usage) const {
        const size_t given = tokens.size() - 1;
        if (given != count)
            fail(tokens[0] + ": expected " + std::to_string(count) + " values (" + usage + "), got " +
                 std::to_string(given));
    }

    // The value at tokens[index] as a finite double; the whole token must be a number.
    double number(const Tokens& tokens, size_t index) const {
        const std::string& token = tokens[index];
        char* end = nullptr;
        const double value = std::strtod(token.c_str(), &end);
        const std::string where = tokens[0] + ": value " + std::to_string(index) + " '" + token + "'";
        if (end == token.c_str() || *end != '\0') fail(where + " is not a number");
        if (!std::isfinite(value)) fail(where + " is not finite");
        return value;
    }

    Vec3 point(const Tokens& tokens, size_t first) const {
        return {number(tokens, first), number(tokens, first + 1), number(tokens, first + 2)};
    }

    // The value at tokens[index] as an integer in [lowest, highest]; what names it for the message.
    int integer(const Tokens& tokens, size_t index, int lowest, int highest, const std::string& what) const {
        const double value = number(tokens, index);
        if (value != std::floor(value) || value < lowest || value > highest)
            fail(tokens[0] + ": " + what + " '" + tokens[index] + "' must be an integer in " +
                 std::to_string(lowest) + ".." + std::to_string(highest));
        return static_cast<int>(value);
    }

    // The values tokens[first, first + 3) as written, for messages.
    static std::string pointText(const Tokens& tokens, size_t first) {
        return "(" + tokens[first] + " " + tokens[first + 1] + " " + tokens[first + 2] + ")";
    }

    uint32_t currentObject(const Tokens& tokens) const {
        if (currentObject_ < 0) fail(tokens[0] + ": geometry before any 'object' line");
        return static_cast<uint32_t>(currentObject_);
    }

    void readObject(const Tokens& tokens) {
        expectValues(tokens, 3, "NAME albedo RHO");
        const std::string& name = tokens[1];
        if (!isValidName(name))
            fail("object: name '" + name + "' may use only letters, digits, '_', '-' and '.'");
        if (tokens[2] != "albedo") fail("object: expected 'albedo' after the name, got '" + tokens[2] + "'");
        const double albedo = number(tokens, 3);
        if (!(albedo >= 0.0 && albedo < 1.0)) fail("object: albedo '" + tokens[3] + "' must be in [0, 1)");
        const int existing = scene_.objectIndex(name);
        if (existing >= 0) {
            if (scene_.objects[existing].albedo != albedo)
                fail("object: '" + name + "' selected again with albedo '" + tokens[3] + "', but line " +
                     std::to_string(objectLines_[existing]) + " gave it albedo " +
                     formatNumber(scene_.objects[existing].albedo));
            currentObject_ = existing;
            return;
        }
        scene_.objects.push_back(SceneObject{name, albedo});
        objectLines_.push_back(line_);
        currentObject_ = static_cast<int>(scene_.objects.size() - 1);
    }

    void readTriangle(const Tokens& tokens) {
        expectValues(tokens, 9, "P0 P1 P2, 3 numbers each");
        const uint32_t object = currentObject(tokens);
        const Vec3 p0 = point(tokens, 1), p1 = point(tokens, 4), p2 = point(tokens, 7);
        if (isDegenerate(p0, p1, p2))
            fail("triangle: degenerate (zero area) " + pointText(tokens, 1) + " " + pointText(tokens, 4) +
                 " " + pointText(tokens, 7));
        scene_.triangles.push_back(Triangle{p0, p1, p2, object});
    }

    void readQuad(const Tokens& tokens) {
        expectValues(tokens, 12, "P0 P1 P2 P3 in boundary order, 3 numbers each");
        const uint32_t object = currentObject(tokens);
        const Vec3 p0 = point(tokens, 1), p1 = point(tokens, 4), p2 = point(tokens, 7),
                   p3 = point(tokens, 10);
        if (isDegenerate(p0, p1, p2) || isDegenerate(p0, p2, p3))
            fail("quad: degenerate (a half has zero area) " + pointText(tokens, 1) + " " +
                 pointText(tokens, 4) + " " + pointText(tokens, 7) + " " + pointText(tokens, 10));
        const Vec3 normal012 = cross(p1 - p0, p2 - p0), normal023 = cross(p2 - p0, p3 - p0);
        const double size = std::max(longestEdge(p0, p1, p2), longestEdge(p0, p2, p3));
        const double distance = std::fabs(dot(normalize(normal012), p3 - p0));
        if (distance > kPlanarTolerance * size)
            fail("quad: not planar, P3 " + pointText(tokens, 10) + " is " + formatNumber(distance) +
                 " from the plane of P0 P1 P2");
        if (dot(normal012, normal023) <= 0)
            fail("quad: points not in boundary order (self-intersecting), P3 " + pointText(tokens, 10) +
                 " is on the same side of the diagonal P0 P2 as P1 " + pointText(tokens, 4));
        appendQuad(scene_.triangles, p0, p1, p2, p3, object);
    }

    void readBox(const Tokens& tokens) {
        const size_t given = tokens.size() - 1;
        if (given != 6 && given != 8)
            fail("box: expected 6 or 8 values (CENTRE SIZE [rotate_y DEGREES]), got " +
                 std::to_string(given));
        const uint32_t object = currentObject(tokens);
        const Vec3 centre = point(tokens, 1), size = point(tokens, 4);
        for (int axis = 0; axis < 3; ++axis)
            if (size[axis] <= 0) fail("box: size '" + tokens[4 + axis] + "' must be > 0");
        double rotateYDegrees = 0;
        if (tokens.size() == 9) {
            if (tokens[7] != "rotate_y") fail("box: expected 'rotate_y' as value 7, got '" + tokens[7] + "'");
            rotateYDegrees = number(tokens, 8);
        }
        appendBox(scene_.triangles, centre, size, rotateYDegrees, object);
    }

    void readSphere(const Tokens& tokens) {
        expectValues(tokens, 5, "CENTRE RADIUS SUBDIVISIONS");
        const uint32_t object = currentObject(tokens);
        const Vec3 centre = point(tokens, 1);
        const double radius = number(tokens, 4);
        if (radius <= 0) fail("sphere: radius '" + tokens[4] + "' must be > 0");
        const int subdivisions = integer(tokens, 5, 0, kMaxIcosphereSubdivisions, "subdivisions");
        appendIcosphere(scene_.triangles, centre, radius, subdivisions, object);
    }

    // Rejects a second statement that must appear once; firstLine is 0 until the first one is read.
    void once(const Tokens& tokens, int firstLine) const {
        if (firstLine != 0)
            fail(tokens[0] + ": duplicate '" + tokens[0] + "' (first at line " + std::to_string(firstLine) +
                 ")");
    }

    void readLight(const Tokens& tokens) {
        once(tokens, lightLine_);
        expectValues(tokens, 4, "POSITION POWER");
        scene_.light.position = point(tokens, 1);
        scene_.light.power = number(tokens, 4);
        if (scene_.light.power <= 0) fail("light: power '" + tokens[4] + "' must be > 0");
        lightLine_ = line_;
    }

    void readCamera(const Tokens& tokens) {
        once(tokens, cameraLine_);
        expectValues(tokens, 10, "EYE LOOKAT UP FOVY_DEGREES");
        PinholeCamera& camera = scene_.camera;
        camera.eye = point(tokens, 1);
        camera.lookAt = point(tokens, 4);
        camera.up = point(tokens, 7);
        camera.fovYDegrees = number(tokens, 10);
        if (camera.eye == camera.lookAt) fail("camera: eye equals lookAt " + pointText(tokens, 1));
        if (camera.up == Vec3{0, 0, 0}) fail("camera: up " + pointText(tokens, 7) + " is the zero vector");
        const Vec3 view = normalize(camera.lookAt - camera.eye);
        if (length(cross(view, normalize(camera.up))) < kParallelTolerance)
            fail("camera: up " + pointText(tokens, 7) + " is parallel to the view direction");
        if (!(camera.fovYDegrees > 0 && camera.fovYDegrees < 180))
            fail("camera: fovY '" + tokens[10] + "' must be in (0, 180) degrees");
        cameraLine_ = line_;
    }

    void readResolution(const Tokens& tokens) {
        once(tokens, resolutionLine_);
        expectValues(tokens, 2, "WIDTH HEIGHT");
        scene_.camera.width = integer(tokens, 1, 1, kMaxResolution, "width");
        scene_.camera.height = integer(tokens, 2, 1, kMaxResolution, "height");
        resolutionLine_ = line_;
    }

    std::string source_;
    int line_ = 0;
    Scene scene_;
    int currentObject_ = -1;
    std::vector<int> objectLines_;  // line of each object's first statement
    int lightLine_ = 0, cameraLine_ = 0, resolutionLine_ = 0;
};

}  // namespace

Scene parseSceneText(const std::string& text, const std::string& sourceName) {
    SceneReader reader(sourceName);
    std::istringstream stream(text);
    int lineNumber = 0;
    for (std::string line; std::getline(stream, line);) reader.readLine(line, ++lineNumber);
    return reader.finish();
}

Scene parseSceneFile(const std::string& path) {
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) throw InputError(path, 0, std::string("cannot open (") + std::strerror(errno) + ")");
    std::string text;
    char buffer[1 << 16];
    size_t got = 0;
    while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) text.append(buffer, got);
    // A directory opens but fails on the first read.
    const bool readFailed = std::ferror(file) != 0;
    const int readErrno = errno;
    std::fclose(file);
    if (readFailed) throw InputError(path, 0, std::string("cannot open (") + std::strerror(readErrno) + ")");
    return parseSceneText(text, path);
}

}  // namespace bdpm
