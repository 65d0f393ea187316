#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include <pt/error.hpp>
#include <pt/scene.hpp>

namespace pt {

/// A scene file that cannot be rendered. what() is one sentence that names the file and, when the
/// problem is in its text, the line and the key: "Scene file 'a.json', line 7: spheres[2].radius
/// must be positive, not -1."
class SceneFileError : public Error {
public:
    using Error::Error;
};

// Limits of a scene file (docs/SCENES.md). They keep every number far from where the intersection
// arithmetic loses its meaning (smallpt's "nothing hit" is 1e20; squares of 1e7 are 1e14) and the
// per-ray cost (every ray tests every sphere) and the file reasonable; a file beyond them is rejected,
// never clamped.

/// Most spheres a scene may hold.
inline constexpr std::size_t kMaxSceneSpheres = 1000;
/// Largest radius, and largest magnitude of any coordinate of a sphere's centre or the camera.
inline constexpr double kMaxSceneExtent = 1e7;
/// Largest component of a sphere's emission.
inline constexpr double kMaxSceneEmission = 1e6;
/// Largest film_scale of the camera (half the film's height at unit distance: 10 is about 169 degrees).
inline constexpr double kMaxFilmScale = 10.0;
/// Most cylinders a scene may hold.
inline constexpr std::size_t kMaxSceneCylinders = 1000;
/// Most triangles a scene may hold, those of its meshes included (a triangle takes 128 bytes).
inline constexpr std::size_t kMaxSceneTriangles = 200000;
/// Most meshes (OBJ files) a scene may name.
inline constexpr std::size_t kMaxSceneMeshes = 16;
/// Longest period of a sphere's motion, in frames, and largest magnitude of its phase, in periods.
inline constexpr double kMaxMotionPeriod = 1e9;
/// Largest scene file, in bytes.
inline constexpr std::size_t kMaxSceneFileBytes = std::size_t{4} << 20;

/// The scene described by the JSON text `text`, read from the file named `name` (used in messages
/// only). The format is in docs/SCENES.md: an object with an optional "description" string, an
/// optional "camera" {position, direction, film_scale} (smallpt's camera by default), "spheres",
/// a list of {name, radius, position, emission, colour, material, motion}, and optional lists
/// "cylinders" {name, base, top, radius, colour, material}, "triangles" {name, vertices, colour,
/// material} and "meshes" {name, file, scale, translate, colour, material}, whose OBJ file is read
/// relative to the folder of `name`. A motion is {type "sine", axis, amplitude, period (frames),
/// phase (periods)} and goes to Scene::motions. The scene's bounding volume hierarchy is built
/// (Scene::build_bvh()).
///
/// Throws SceneFileError, naming `name`, the line and the key, for a syntax error, a key given
/// twice, an unknown key or material, a missing key, a value of the wrong type or with the wrong
/// number of numbers, a number that overflows a double or is out of the limits above (a radius
/// must also be positive and a direction non-zero), no spheres, more than kMaxSceneSpheres, and a
/// scene without any emission (it would render black); for the other shapes, emission (only spheres
/// emit), a degenerate triangle, a cylinder without height, more than the limits above, and a mesh
/// file that cannot be read, is not valid OBJ (naming the OBJ's line when tinyobjloader gives it) or
/// holds no triangle.
///
/// Numbers are read as the nearest double and used as they are, except the camera direction, which
/// is normalised as smallpt normalises it; so pathtracer/scenes/cornell.json gives cornell_box()
/// bit for bit.
Scene parse_scene(const std::string& text, const std::string& name);

/// parse_scene() of the contents of the file at `path`. Throws SceneFileError naming the file when
/// it cannot be read or is larger than kMaxSceneFileBytes.
Scene load_scene(const std::filesystem::path& path);

}  // namespace pt
