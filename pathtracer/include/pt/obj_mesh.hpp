#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <pt/error.hpp>
#include <pt/vec3.hpp>

namespace pt {

/// A Wavefront OBJ file that cannot be used as a mesh. what() is a clause naming the OBJ file and,
/// when tinyobjloader gives it, its line ("'box.obj', line 12: ..."), without a final period, for the
/// scene reader to put in its sentence.
class ObjMeshError : public Error {
public:
    using Error::Error;
};

/// Largest OBJ file, in bytes.
inline constexpr std::size_t kMaxObjFileBytes = std::size_t{32} << 20;

/// The triangles of an OBJ file, each as its three vertex positions, in the file's order (a polygon
/// becomes a fan of triangles in place).
struct ObjMesh {
    std::vector<std::array<Vec3, 3>>
        triangles;  ///< Vertices of each triangle, counter-clockwise as in the file.
};

/// The triangles of the OBJ text `text`, read from the file named `name` (used in messages only), by
/// tinyobjloader (double precision, polygons triangulated).
///
/// Only vertex positions (`v`) and faces (`f`) are used; normals, texture coordinates, groups,
/// smoothing and materials are ignored (the scene file gives one colour and material per mesh).
/// Throws ObjMeshError for: a `v` statement whose first three values are not finite numbers (which
/// tinyobjloader would read as 0), an error tinyobjloader reports (a face index of 0, for one), a
/// face with fewer than 3 vertices or a vertex index beyond the vertices, no face at all, and more
/// than `max_triangles` triangles.
ObjMesh parse_obj_mesh(const std::string& text, const std::string& name, std::size_t max_triangles);

/// parse_obj_mesh() of the contents of the file at `path`, named as `name` in messages. Throws
/// ObjMeshError when it is not a regular file (a directory, a pipe, a device), cannot be read or is
/// larger than kMaxObjFileBytes.
ObjMesh load_obj_mesh(const std::filesystem::path& path, const std::string& name, std::size_t max_triangles);

}  // namespace pt
