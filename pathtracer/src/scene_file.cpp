// Scene files: JSON read by nlohmann-json, checked key by key, errors naming the file, line and key.
//
// nlohmann's DOM keeps no positions, so the text is read twice: once through its SAX interface, by
// LineIndex, which notes the line of every key and array element (and stops at the first syntax
// error, key given twice or number too large for a double, with its position), then into a DOM that
// SceneReader walks, asking LineIndex for the line of whatever it rejects.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <pt/obj_mesh.hpp>
#include <pt/scene_file.hpp>

namespace pt {
namespace {

using nlohmann::json;

/// The shortest text that reads back as `value` ("-1", "0.5", "1e+300").
std::string number_text(double value) {
    std::array<char, 32> buffer{};
    const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    return {buffer.data(), result.ptr};
}

/// `value` as JSON text for a message, cut short if long.
std::string value_text(const json& value) {
    std::string text = value.dump();
    constexpr std::size_t kLongest = 40;
    if (text.size() > kLongest) {
        text = text.substr(0, kLongest) + "...";
    }
    return text;
}

/// "Scene file 'NAME', line N: " (or without the line when there is none).
std::string prefix(const std::string& name, std::optional<int> line) {
    return "Scene file '" + name + "'" + (line ? ", line " + std::to_string(*line) : "") + ": ";
}

/// A char iterator that remembers, in a place shared with its copies, the furthest character any
/// copy has read: nlohmann's parser holds its own copy, and LineIndex asks where it has got to.
class CountingIterator {
public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char*;
    using reference = const char&;

    CountingIterator() = default;
    CountingIterator(const char* at, const char** furthest) : _at(at), _furthest(furthest) {}

    reference operator*() const {
        if (_furthest != nullptr && *_furthest < _at) {
            *_furthest = _at;
        }
        return *_at;
    }
    CountingIterator& operator++() {
        ++_at;
        return *this;
    }
    CountingIterator operator++(int) {
        CountingIterator before = *this;
        ++_at;
        return before;
    }
    bool operator==(const CountingIterator& other) const { return _at == other._at; }

private:
    const char* _at = nullptr;
    const char** _furthest = nullptr;
};

/// Deepest nesting of objects and lists a scene file may have: the format needs 5 (the file, triangles,
/// a triangle, its vertices, one vertex); the limit stops a file of brackets from growing the parser's
/// stacks.
constexpr std::size_t kMaxDepth = 16;

/// A nlohmann SAX handler that builds nothing but the line of each key ("spheres[2].radius") and
/// each array element ("spheres[2]"), as paths; throws SceneFileError at the first syntax error, key
/// given twice in one object, or number beyond a double.
///
/// The line of an event is that of the last character the parser read before it, not counting the
/// one it read last: a number ends only at the character after it, which may be a newline, while a
/// key, '{' or '[' ends at its own last character.
class LineIndex {
public:
    LineIndex(const std::string& text, const std::string& name) : _text(text), _name(name) {
        _furthest = text.data();
        const CountingIterator first(text.data(), &_furthest);
        const CountingIterator last(text.data() + text.size(), nullptr);
        json::sax_parse(first, last, this);
    }

    /// The line of `path`'s key or element; 1 for the whole file or a path not in it.
    int line_of(const std::string& path) const {
        const auto found = _lines.find(path);
        return found == _lines.end() ? 1 : found->second;
    }

    // The SAX interface (nlohmann/detail/input/json_sax.hpp).
    bool null() { return value(); }
    bool boolean(bool /*value*/) { return value(); }
    bool number_integer(json::number_integer_t /*value*/) { return value(); }
    bool number_unsigned(json::number_unsigned_t /*value*/) { return value(); }
    bool number_float(json::number_float_t /*value*/, const json::string_t& /*text*/) { return value(); }
    bool string(json::string_t& /*value*/) { return value(); }
    bool binary(json::binary_t& /*value*/) { return value(); }
    bool start_object(std::size_t /*elements*/) { return start_container(false); }
    bool end_object() { return end_container(); }
    bool start_array(std::size_t /*elements*/) { return start_container(true); }
    bool end_array() { return end_container(); }
    bool key(json::string_t& key) {
        Frame& frame = _frames.back();
        frame.key = key;
        const std::string path = member_path(frame);
        const int line = current_line();
        if (!frame.keys.insert(key).second) {
            throw SceneFileError(prefix(_name, line) + path + " is given twice (the first is on line " +
                                 std::to_string(line_of(path)) + ").");
        }
        _lines.emplace(path, line);
        return true;
    }
    bool parse_error(std::size_t position, const std::string& last_token,
                     const nlohmann::detail::exception& error) {
        // `position` counts characters read, the offending one included.
        const std::size_t at = position == 0 ? 0 : std::min(position - 1, _text.size());
        const std::size_t line_start = _text.rfind('\n', at == 0 ? 0 : at - 1);
        const std::size_t column = line_start == std::string::npos || at == 0 ? at + 1 : at - line_start;
        const int line =
            1 + static_cast<int>(std::count(_text.begin(), _text.begin() + static_cast<long>(at), '\n'));
        const std::string where = _frames.empty() ? "" : " in " + value_path();
        if (error.id == 406) {  // out_of_range.406: a number beyond the largest double
            throw SceneFileError(prefix(_name, line) + "the number " + last_token + where +
                                 " is too large for a double (at most about 1.8e308).");
        }
        const std::string what = error.what();
        const std::size_t dash = what.find(" - ");
        const std::string detail = dash == std::string::npos ? what : what.substr(dash + 3);
        throw SceneFileError("Scene file '" + _name + "', line " + std::to_string(line) + ", column " +
                             std::to_string(column) + ": syntax error" + where + ": " + detail + ".");
    }

private:
    struct Frame {
        std::string path;  // of the object or array
        bool array;
        std::size_t index;           // arrays: the next element's
        std::string key;             // objects: the member being read
        std::set<std::string> keys;  // objects: the keys seen so far
    };

    static std::string member_path(const Frame& frame) {
        return frame.path.empty() ? frame.key : frame.path + "." + frame.key;
    }

    /// The path of the value being read: a member's (whose line the key gave) or an element's.
    std::string value_path() const {
        if (_frames.empty()) {
            return "";
        }
        const Frame& frame = _frames.back();
        return frame.array ? frame.path + "[" + std::to_string(frame.index) + "]" : member_path(frame);
    }

    /// value_path(), noting the line of an array element as it starts.
    std::string element_path() {
        std::string path = value_path();
        if (!_frames.empty() && _frames.back().array) {
            _lines.emplace(path, current_line());
        }
        return path;
    }

    bool value() {
        element_path();
        if (!_frames.empty() && _frames.back().array) {
            ++_frames.back().index;
        }
        return true;
    }

    bool start_container(bool array) {
        std::string path = element_path();
        if (_frames.size() == kMaxDepth) {
            throw SceneFileError(prefix(_name, current_line()) + (path.empty() ? "the file" : path) +
                                 " is nested more than " + std::to_string(kMaxDepth) +
                                 " levels deep (a scene needs 5).");
        }
        _frames.push_back({std::move(path), array, 0, "", {}});
        return true;
    }

    bool end_container() {
        _frames.pop_back();
        if (!_frames.empty() && _frames.back().array) {
            ++_frames.back().index;
        }
        return true;
    }

    /// The line of the last character read but one (see the class comment); counted incrementally,
    /// as the parser only moves forward.
    int current_line() {
        const char* end = _furthest;  // the last character read, which does not count
        for (; _counted < end; ++_counted) {
            if (*_counted == '\n') {
                ++_line;
            }
        }
        return _line;
    }

    const std::string& _text;
    const std::string& _name;
    const char* _furthest = nullptr;
    const char* _counted = _text.data();
    int _line = 1;
    std::vector<Frame> _frames;
    std::map<std::string, int> _lines;
};

/// Walks the parsed file, checking every key and value; throws SceneFileError for the first problem.
class SceneReader {
public:
    SceneReader(const std::string& name, const LineIndex& lines)
        : _name(name), _lines(lines), _folder(std::filesystem::path(name).parent_path()) {}

    Scene read(const json& root) {
        if (!root.is_object()) {
            fail("", "the file must hold one JSON object {...}, not " + value_text(root));
        }
        check_keys(root, "", {"description", "camera", "spheres", "cylinders", "triangles", "meshes"});
        if (root.contains("description") && !root["description"].is_string()) {
            fail("description", "description must be a string, not " + value_text(root["description"]));
        }
        Scene scene;
        scene.camera = smallpt_camera();
        if (root.contains("camera")) {
            scene.camera = camera(root["camera"]);
        }
        if (!root.contains("spheres")) {
            fail("", "the scene has no \"spheres\" (a list of at least one sphere)");
        }
        const json& spheres = root["spheres"];
        if (!spheres.is_array()) {
            fail("spheres", "spheres must be a list [...] of spheres, not " + value_text(spheres));
        }
        if (spheres.empty()) {
            fail("spheres", "spheres is empty; a scene needs at least one sphere");
        }
        if (spheres.size() > kMaxSceneSpheres) {
            fail("spheres", "spheres holds " + std::to_string(spheres.size()) +
                                " spheres, more than the limit of " + std::to_string(kMaxSceneSpheres));
        }
        for (std::size_t i = 0; i < spheres.size(); ++i) {
            scene.spheres.push_back(sphere(spheres[i], "spheres[" + std::to_string(i) + "]"));
            if (spheres[i].contains("motion")) {
                const std::string path = "spheres[" + std::to_string(i) + "].motion";
                scene.motions.push_back({i, motion(spheres[i]["motion"], path, scene.spheres.back())});
            }
        }
        shapes(root, scene);
        bool lit = false;
        for (const Sphere& s : scene.spheres) {
            lit = lit || !is_black(s.emission);
        }
        if (!lit) {
            fail("spheres",
                 "no sphere of spheres emits light (every emission is 0), so the image would be black");
        }
        return scene;
    }

private:
    [[noreturn]] void fail(const std::string& path, const std::string& what) const {
        throw SceneFileError(prefix(_name, _lines.line_of(path)) + what + ".");
    }

    /// Fails on the first key of `object` (at `path`) not in `known`.
    void check_keys(const json& object, const std::string& path,
                    const std::vector<std::string>& known) const {
        for (const auto& [key, value] : object.items()) {
            bool found = false;
            for (const std::string& k : known) {
                found = found || k == key;
            }
            if (found) {
                continue;
            }
            std::string expected;
            for (std::size_t i = 0; i < known.size(); ++i) {
                expected += i == 0 ? "" : i + 1 == known.size() ? " or " : ", ";
                expected += known[i];
            }
            if (key == "color") {
                expected += "; colour is spelt with a u";
            }
            std::string full = path.empty() ? "" : path + ".";
            full += key;
            std::string what = "unknown key " + full;
            what += " (expected " + expected + ")";
            fail(full, what);
        }
    }

    double number(const json& value, const std::string& path) const {
        if (!value.is_number()) {
            fail(path, path + " must be a number, not " + value_text(value));
        }
        const double x = value.get<double>();
        if (!std::isfinite(x)) {  // the parser rejects overflow; kept in case a conversion produces one
            fail(path, path + " must be a finite number, not " + value_text(value));
        }
        return x;
    }

    Vec3 vec3(const json& value, const std::string& path) const {
        if (!value.is_array() || value.size() != 3) {
            fail(path, path + " must be a list of 3 numbers [x, y, z], not " + value_text(value));
        }
        std::array<double, 3> xyz{};
        for (std::size_t i = 0; i < 3; ++i) {
            if (!value[i].is_number()) {
                fail(path, path + " must be a list of 3 numbers [x, y, z], but element " + std::to_string(i) +
                               " is " + value_text(value[i]));
            }
            xyz[i] = number(value[i], path);
        }
        return {xyz[0], xyz[1], xyz[2]};
    }

    /// vec3() with every component in [low, high].
    Vec3 bounded_vec3(const json& value, const std::string& path, double low, double high,
                      const std::string& rule) const {
        const Vec3 v = vec3(value, path);
        for (const double x : {v.x, v.y, v.z}) {
            if (!(x >= low && x <= high)) {
                std::string what = path + " must have every component ";
                what += rule;
                fail(path, what + ", not " + number_text(x));
            }
        }
        return v;
    }

    static CameraPose smallpt_camera() { return cornell_box().camera; }

    CameraPose camera(const json& value) const {
        if (!value.is_object()) {
            fail("camera",
                 "camera must be an object {position, direction, film_scale}, not " + value_text(value));
        }
        check_keys(value, "camera", {"position", "direction", "film_scale"});
        CameraPose pose = smallpt_camera();
        const std::string extent =
            "between -" + number_text(kMaxSceneExtent) + " and " + number_text(kMaxSceneExtent);
        if (value.contains("position")) {
            pose.origin =
                bounded_vec3(value["position"], "camera.position", -kMaxSceneExtent, kMaxSceneExtent, extent);
        }
        if (value.contains("direction")) {
            const Vec3 d = bounded_vec3(value["direction"], "camera.direction", -kMaxSceneExtent,
                                        kMaxSceneExtent, extent);
            // The film's horizontal axis is world x (smallpt's camera has no up vector), so the view must
            // not lie along x; and a direction too short to normalise has none.
            const Vec3 n = normalize(d);
            if (!(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z)) ||
                !(std::sqrt(n.y * n.y + n.z * n.z) > 1e-6)) {
                fail("camera.direction",
                     "camera.direction must have a non-zero y or z component (the film's "
                     "horizontal axis is x), not " +
                         value_text(value["direction"]));
            }
            pose.direction = n;
        }
        if (value.contains("film_scale")) {
            pose.film_scale = number(value["film_scale"], "camera.film_scale");
            if (!(pose.film_scale > 0.0 && pose.film_scale <= kMaxFilmScale)) {
                fail("camera.film_scale", "camera.film_scale must be above 0 and at most " +
                                              number_text(kMaxFilmScale) + ", not " +
                                              number_text(pose.film_scale));
            }
        }
        return pose;
    }

    Sphere sphere(const json& value, const std::string& path) const {
        if (!value.is_object()) {
            fail(path, path + " must be an object {radius, position, ...}, not " + value_text(value));
        }
        check_keys(value, path, {"name", "radius", "position", "emission", "colour", "material", "motion"});
        for (const char* required : {"radius", "position"}) {
            if (!value.contains(required)) {
                fail(path, path + " has no \"" + required + "\" (every sphere needs radius and position)");
            }
        }
        if (value.contains("name") && !value["name"].is_string()) {
            fail(path + ".name", path + ".name must be a string, not " + value_text(value["name"]));
        }
        Sphere s;
        s.radius = number(value["radius"], path + ".radius");
        if (!(s.radius > 0.0 && s.radius <= kMaxSceneExtent)) {
            fail(path + ".radius", path + ".radius must be positive and at most " +
                                       number_text(kMaxSceneExtent) + ", not " + number_text(s.radius));
        }
        s.center =
            bounded_vec3(value["position"], path + ".position", -kMaxSceneExtent, kMaxSceneExtent,
                         "between -" + number_text(kMaxSceneExtent) + " and " + number_text(kMaxSceneExtent));
        if (value.contains("emission")) {
            s.emission = bounded_vec3(value["emission"], path + ".emission", 0.0, kMaxSceneEmission,
                                      "between 0 and " + number_text(kMaxSceneEmission));
        }
        std::tie(s.colour, s.material) = look(value, path);
        return s;
    }

    // Cylinders, triangles and meshes (docs/SCENES.md): kept apart from the spheres above.

    /// The cylinders, triangles and meshes of `root` into `scene`, and the hierarchy over its triangles.
    void shapes(const json& root, Scene& scene) const {
        for (const json& value : list(root, "cylinders", kMaxSceneCylinders)) {
            scene.cylinders.push_back(
                cylinder(value, "cylinders[" + std::to_string(scene.cylinders.size()) + "]"));
        }
        for (const json& value : list(root, "triangles", kMaxSceneTriangles)) {
            scene.triangles.push_back(
                triangle(value, "triangles[" + std::to_string(scene.triangles.size()) + "]"));
        }
        std::size_t m = 0;
        for (const json& value : list(root, "meshes", kMaxSceneMeshes)) {
            mesh(value, "meshes[" + std::to_string(m++) + "]", scene.triangles);
        }
        scene.build_bvh();
    }

    /// The list root[key], or an empty one if it is not there; fails if it is not a list or is too long.
    const json& list(const json& root, const std::string& key, std::size_t most) const {
        static const json kNone = json::array();
        if (!root.contains(key)) {
            return kNone;
        }
        const json& value = root[key];
        if (!value.is_array()) {
            fail(key, key + " must be a list [...], not " + value_text(value));
        }
        if (value.size() > most) {
            fail(key, key + " holds " + std::to_string(value.size()) + " entries, more than the limit of " +
                          std::to_string(most));
        }
        return value;
    }

    /// Checks what every shape shares: an object, with only `known` keys, `required` among them, no
    /// emission and a string name if any.
    void shape_object(const json& value, const std::string& path, const std::vector<std::string>& known,
                      const std::vector<std::string>& required) const {
        if (!value.is_object()) {
            fail(path, path + " must be an object {...}, not " + value_text(value));
        }
        if (value.contains("emission")) {
            fail(path + ".emission", path +
                                         ".emission is not allowed: only spheres emit light (cylinders, "
                                         "triangles and meshes do not)");
        }
        check_keys(value, path, known);
        for (const std::string& key : required) {
            if (!value.contains(key)) {
                std::string what = path + " has no \"";
                what += key;
                fail(path, what + "\"");
            }
        }
        if (value.contains("name") && !value["name"].is_string()) {
            fail(path + ".name", path + ".name must be a string, not " + value_text(value["name"]));
        }
    }

    /// A point with every coordinate within kMaxSceneExtent.
    Vec3 point(const json& value, const std::string& path) const {
        return bounded_vec3(
            value, path, -kMaxSceneExtent, kMaxSceneExtent,
            "between -" + number_text(kMaxSceneExtent) + " and " + number_text(kMaxSceneExtent));
    }

    /// A sphere's or another shape's colour (default black) and material (default diffuse).
    std::pair<Vec3, Material> look(const json& value, const std::string& path) const {
        Vec3 colour;
        if (value.contains("colour")) {
            colour = bounded_vec3(value["colour"], path + ".colour", 0.0, 1.0, "between 0 and 1");
        }
        Material material = Material::diffuse;
        if (value.contains("material")) {
            const json& m = value["material"];
            const std::string where = path + ".material";
            const std::string text = m.is_string() ? m.get<std::string>() : "";
            if (text == "diffuse") {
                material = Material::diffuse;
            } else if (text == "specular") {
                material = Material::specular;
            } else if (text == "glass") {
                material = Material::glass;
            } else if (!m.is_string()) {
                fail(where, where + R"( must be "diffuse", "specular" or "glass", not )" + value_text(m));
            } else {
                fail(where, "unknown " + where + " \"" + text + "\" (expected diffuse, specular or glass)");
            }
        }
        return {colour, material};
    }

    Cylinder cylinder(const json& value, const std::string& path) const {
        shape_object(value, path, {"name", "base", "top", "radius", "colour", "material"},
                     {"base", "top", "radius"});
        Cylinder c;
        c.base = point(value["base"], path + ".base");
        const Vec3 top = point(value["top"], path + ".top");
        c.radius = number(value["radius"], path + ".radius");
        if (!(c.radius > 0.0 && c.radius <= kMaxSceneExtent)) {
            fail(path + ".radius", path + ".radius must be positive and at most " +
                                       number_text(kMaxSceneExtent) + ", not " + number_text(c.radius));
        }
        c.height = length(top - c.base);
        // Ends that (nearly) coincide give no axis to speak of.
        if (!(c.height > 1e-9 * std::fmax(1.0, std::fmax(length(c.base), length(top))))) {
            fail(path + ".top",
                 path + ".top must differ from " + path + ".base (the cylinder has no height)");
        }
        c.axis = (top - c.base) * (1.0 / c.height);
        std::tie(c.colour, c.material) = look(value, path);
        return c;
    }

    Triangle triangle(const json& value, const std::string& path) const {
        shape_object(value, path, {"name", "vertices", "colour", "material"}, {"vertices"});
        const json& vertices = value["vertices"];
        const std::string where = path + ".vertices";
        if (!vertices.is_array() || vertices.size() != 3) {
            fail(where, where + " must be a list of 3 points [[x, y, z], [x, y, z], [x, y, z]], not " +
                            value_text(vertices));
        }
        std::array<Vec3, 3> v{};
        for (std::size_t k = 0; k < 3; ++k) {
            v[k] = point(vertices[k], where + "[" + std::to_string(k) + "]");
        }
        if (triangle_is_degenerate(v[0], v[1], v[2])) {
            fail(where, where + " make a degenerate triangle (two equal points, or three on a line)");
        }
        const auto [colour, material] = look(value, path);
        return make_triangle(v[0], v[1], v[2], colour, material);
    }

    /// "meshes[0].file 'x.obj': triangle 7", for messages.
    static std::string triangle_named(const std::string& where, const std::string& file, std::size_t number) {
        return where + " '" + file + "': triangle " + std::to_string(number);
    }

    /// A mesh's triangles, appended to `triangles` (which it may fill up to kMaxSceneTriangles).
    void mesh(const json& value, const std::string& path, std::vector<Triangle>& triangles) const {
        shape_object(value, path, {"name", "file", "scale", "translate", "colour", "material"}, {"file"});
        const std::string where = path + ".file";
        if (!value["file"].is_string() || value["file"].get<std::string>().empty()) {
            fail(where, where + " must be the name of an OBJ file, not " + value_text(value["file"]));
        }
        const std::string file = value["file"].get<std::string>();
        double scale = 1.0;
        if (value.contains("scale")) {
            scale = number(value["scale"], path + ".scale");
            if (!(scale > 0.0 && scale <= kMaxSceneExtent)) {
                fail(path + ".scale", path + ".scale must be positive and at most " +
                                          number_text(kMaxSceneExtent) + ", not " + number_text(scale));
            }
        }
        Vec3 translate;
        if (value.contains("translate")) {
            translate = point(value["translate"], path + ".translate");
        }
        const auto [colour, material] = look(value, path);
        ObjMesh obj;
        try {
            // Relative to the scene file's folder, so that a scene and its meshes move together.
            obj = load_obj_mesh(_folder / file, file, kMaxSceneTriangles - triangles.size());
        } catch (const ObjMeshError& e) {
            fail(where, where + " " + e.what());
        }
        std::size_t number = 0;
        for (const std::array<Vec3, 3>& t : obj.triangles) {
            ++number;
            std::array<Vec3, 3> v{};
            for (std::size_t k = 0; k < 3; ++k) {
                v[k] = t[k] * scale + translate;  // scaled about the OBJ's origin, then moved
                for (const double x : {v[k].x, v[k].y, v[k].z}) {
                    if (!(std::fabs(x) <= kMaxSceneExtent)) {
                        fail(where, triangle_named(where, file, number) + " lies beyond -" +
                                        number_text(kMaxSceneExtent) + " to " + number_text(kMaxSceneExtent) +
                                        " once scaled and moved");
                    }
                }
            }
            if (triangle_is_degenerate(v[0], v[1], v[2])) {
                fail(where, triangle_named(where, file, number) +
                                " is degenerate (two equal points, or three on a line)");
            }
            triangles.push_back(make_triangle(v[0], v[1], v[2], colour, material));
        }
    }

    /// A sphere's "motion" (docs/SCENES.md): {"type": "sine", "axis", "amplitude", "period", "phase"}.
    SineMotion motion(const json& value, const std::string& path, const Sphere& sphere) const {
        if (!value.is_object()) {
            fail(path, path + " must be an object {type, axis, amplitude, period, phase}, not " +
                           value_text(value));
        }
        check_keys(value, path, {"type", "axis", "amplitude", "period", "phase"});
        for (const char* required : {"type", "axis", "amplitude", "period"}) {
            if (!value.contains(required)) {
                fail(path, path + " has no \"" + required +
                               "\" (a motion needs type, axis, amplitude and period; phase is optional)");
            }
        }
        const json& type = value["type"];
        if (!type.is_string() || type.get<std::string>() != "sine") {
            fail(path + ".type", "unknown " + path + ".type " + value_text(type) + " (expected \"sine\")");
        }
        SineMotion m;
        m.axis = axis(value["axis"], path + ".axis");
        m.amplitude = number(value["amplitude"], path + ".amplitude");
        // The centre must stay within the limits a still sphere's centre has, at every frame.
        const Vec3 reach = m.axis * std::abs(m.amplitude);
        for (const auto& [centre, extent] :
             {std::pair{sphere.center.x, reach.x}, std::pair{sphere.center.y, reach.y},
              std::pair{sphere.center.z, reach.z}}) {
            if (!(std::abs(centre) + std::abs(extent) <= kMaxSceneExtent)) {
                fail(path + ".amplitude",
                     path + ".amplitude " + number_text(m.amplitude) + " would move the centre outside -" +
                         number_text(kMaxSceneExtent) + " to " + number_text(kMaxSceneExtent));
            }
        }
        m.period_frames = number(value["period"], path + ".period");
        if (!(m.period_frames > 0.0 && m.period_frames <= kMaxMotionPeriod)) {
            fail(path + ".period", path + ".period must be above 0 and at most " +
                                       number_text(kMaxMotionPeriod) + " frames, not " +
                                       number_text(m.period_frames));
        }
        if (value.contains("phase")) {
            m.phase_turns = number(value["phase"], path + ".phase");
            if (!(std::abs(m.phase_turns) <= kMaxMotionPeriod)) {
                fail(path + ".phase", path + ".phase must be between -" + number_text(kMaxMotionPeriod) +
                                          " and " + number_text(kMaxMotionPeriod) + " periods, not " +
                                          number_text(m.phase_turns));
            }
        }
        return m;
    }

    /// A motion's axis: "x", "y", "z" or a list [x, y, z] of non-zero length, normalised.
    Vec3 axis(const json& value, const std::string& path) const {
        if (value.is_string()) {
            const std::string name = value.get<std::string>();
            if (name == "x" || name == "y" || name == "z") {
                return {name == "x" ? 1.0 : 0.0, name == "y" ? 1.0 : 0.0, name == "z" ? 1.0 : 0.0};
            }
            fail(path, path + R"( must be "x", "y", "z" or a list [x, y, z], not )" + value_text(value));
        }
        const Vec3 d =
            bounded_vec3(value, path, -kMaxSceneExtent, kMaxSceneExtent,
                         "between -" + number_text(kMaxSceneExtent) + " and " + number_text(kMaxSceneExtent));
        const Vec3 n = normalize(d);
        if (!(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z))) {
            fail(path, path + " must have a non-zero length, not " + value_text(value));
        }
        return n;
    }

    const std::string& _name;
    const LineIndex& _lines;
    std::filesystem::path _folder;  // of the scene file: mesh files are relative to it
};

}  // namespace

Scene parse_scene(const std::string& text, const std::string& name) {
    const LineIndex lines(text, name);  // throws for syntax errors, repeated keys and overflow
    return SceneReader(name, lines).read(json::parse(text));
}

Scene load_scene(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
        throw SceneFileError(prefix(name, std::nullopt) + "it is a directory, not a file.");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        throw SceneFileError(prefix(name, std::nullopt) + "cannot be read (" +
                             (std::filesystem::exists(path, error) ? "permission denied or not a regular file"
                                                                   : "no such file") +
                             ").");
    }
    std::string text;
    std::array<char, 65536> buffer{};
    while (in.read(buffer.data(), buffer.size()) || in.gcount() > 0) {
        text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
        if (text.size() > kMaxSceneFileBytes) {
            throw SceneFileError(prefix(name, std::nullopt) + "is larger than the limit of " +
                                 std::to_string(kMaxSceneFileBytes) + " bytes.");
        }
    }
    if (in.bad()) {
        throw SceneFileError(prefix(name, std::nullopt) + "could not be read to its end.");
    }
    return parse_scene(text, name);
}

}  // namespace pt
