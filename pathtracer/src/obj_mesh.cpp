// Triangle meshes from Wavefront OBJ files, read by tinyobjloader; this file only checks what the
// loader lets through (unreadable numbers become 0, faces with bad indices only warn) and turns its
// messages into ours.

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <system_error>

#include <pt/obj_mesh.hpp>
#include <tiny_obj_loader.h>

namespace pt {
namespace {

std::string lowercase(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

/// `text` without its trailing newlines, dots and spaces.
std::string trimmed(std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == '.' || text.back() == ' ')) {
        text.pop_back();
    }
    return text;
}

/// Whether `token` is a finite number, all of it (an optional leading '+' allowed, as OBJ writers emit).
bool finite_number(std::string_view token) {
    if (!token.empty() && token.front() == '+') {
        token.remove_prefix(1);
    }
    double value = 0.0;
    const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
    return error == std::errc() && end == token.data() + token.size() && std::isfinite(value);
}

/// Fails on the first `v` statement whose x, y and z are not finite numbers: tinyobjloader reads
/// what it cannot parse as 0, which would be a silently wrong mesh.
void check_vertices(const std::string& text, const std::string& name) {
    std::istringstream in(text);
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        std::istringstream words(line);
        std::string word;
        if (!(words >> word) || word != "v") {
            continue;
        }
        for (const char* axis : {"x", "y", "z"}) {
            const bool missing = !(words >> word);
            if (missing || !finite_number(word)) {
                std::string what = "'" + name + "', line " + std::to_string(number) + ": the vertex's ";
                what += axis;
                what += missing ? " is missing" : " is not a finite number ('" + word + "')";
                throw ObjMeshError(what);
            }
        }
    }
}

}  // namespace

ObjMesh parse_obj_mesh(const std::string& text, const std::string& name, std::size_t max_triangles) {
    check_vertices(text, name);
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warning;
    std::string error;
    std::istringstream in(text);
    // No material reader: materials come from the scene file, and an OBJ file must not make the
    // renderer open other files.
    const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warning, &error, &in, nullptr, true);
    if (!ok || !error.empty()) {
        // The first line is the one that matters; it ends "line N.)" where tinyobjloader knows the line.
        const std::string first = trimmed(error.substr(0, error.find('\n')));
        std::smatch line;
        const bool has_line = std::regex_search(first, line, std::regex("line:? ([0-9]+)"));
        throw ObjMeshError("'" + name + "'" + (has_line ? ", line " + line[1].str() : "") +
                           ": tinyobjloader cannot read it (\"" + first + "\")");
    }
    const std::size_t vertices = attrib.vertices.size() / 3;
    ObjMesh mesh;
    std::size_t face = 0;
    for (const tinyobj::shape_t& shape : shapes) {
        std::size_t at = 0;
        for (const unsigned char count : shape.mesh.num_face_vertices) {
            ++face;
            if (count != 3) {  // triangulation leaves only triangles; kept in case it changes
                throw ObjMeshError("'" + name + "' has a face of " + std::to_string(count) +
                                   " vertices after triangulation (face " + std::to_string(face) + ")");
            }
            std::array<Vec3, 3> triangle{};
            for (std::size_t k = 0; k < 3; ++k) {
                const int v = shape.mesh.indices[at + k].vertex_index;
                if (v < 0 || static_cast<std::size_t>(v) >= vertices) {
                    throw ObjMeshError("'" + name + "': triangle " + std::to_string(face) +
                                       " refers to a vertex that does not exist (the file has " +
                                       std::to_string(vertices) + ")");
                }
                const auto i = 3 * static_cast<std::size_t>(v);
                triangle[k] = {attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]};
            }
            at += 3;
            if (mesh.triangles.size() == max_triangles) {
                throw ObjMeshError("'" + name + "' holds more than the limit of " +
                                   std::to_string(max_triangles) + " triangles");
            }
            mesh.triangles.push_back(triangle);
        }
    }
    // Of the loader's warnings, those about faces mean that faces were dropped or point nowhere (its
    // "line" is then the file's last); the others (materials, normals, texture coordinates, groups)
    // concern what is ignored anyway.
    const std::string lower = lowercase(warning);
    if (lower.find("face") != std::string::npos || lower.find("vertex ind") != std::string::npos) {
        throw ObjMeshError("'" + name + "': tinyobjloader cannot read it (\"" +
                           trimmed(warning.substr(0, warning.find('\n'))) + "\")");
    }
    if (mesh.triangles.empty()) {
        throw ObjMeshError("'" + name + "' holds no face (f statement), so no triangle");
    }
    return mesh;
}

ObjMesh load_obj_mesh(const std::filesystem::path& path, const std::string& name, std::size_t max_triangles) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
        throw ObjMeshError("'" + name + "' is a directory, not an OBJ file");
    }
    // A pipe or a device (/dev/stdin) could block or never end: only regular files are meshes.
    if (std::filesystem::exists(path, error) && !std::filesystem::is_regular_file(path, error)) {
        throw ObjMeshError("'" + name + "' is not a regular file");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw ObjMeshError("'" + name + "' cannot be read (" +
                           (std::filesystem::exists(path, error) ? "permission denied or not a regular file"
                                                                 : "no such file") +
                           ")");
    }
    std::string text;
    std::array<char, 65536> buffer{};
    while (in.read(buffer.data(), buffer.size()) || in.gcount() > 0) {
        text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
        if (text.size() > kMaxObjFileBytes) {
            throw ObjMeshError("'" + name + "' is larger than the limit of " +
                               std::to_string(kMaxObjFileBytes) + " bytes");
        }
    }
    if (in.bad()) {
        throw ObjMeshError("'" + name + "' could not be read to its end");
    }
    return parse_obj_mesh(text, name, max_triangles);
}

}  // namespace pt
