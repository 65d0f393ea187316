// Scene files (pt/scene_file.hpp): the shipped scenes load, cornell.json is the built-in box bit for
// bit, every shipped scene renders the same bits with both kernels (and its checksum is pinned), and
// errors name the file, the line and the key.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <pt/checksum.hpp>
#include <pt/light_sampling.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>
#include <pt/scene_file.hpp>

#ifndef PT_SCENES_DIR
#error "PT_SCENES_DIR must name pathtracer/scenes"
#endif

namespace {

const std::filesystem::path kScenes = PT_SCENES_DIR;

/// Bitwise equality of two doubles (so that -0.0 and 0.0 differ, as they would in a checksum).
bool same_bits(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

bool same_bits(const pt::Vec3& a, const pt::Vec3& b) {
    return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z);
}

/// The message of the SceneFileError that parse_scene(text, "t.json") throws, or "" if it throws none.
std::string error_of(const std::string& text) {
    try {
        (void)pt::parse_scene(text, "t.json");
    } catch (const pt::SceneFileError& e) {
        return e.what();
    }
    return "";
}

const char* const kLight = R"({"radius": 600, "position": [50, 681.33, 81.6], "emission": [12, 12, 12]})";

TEST(SceneFileTest, cornell_json_is_the_built_in_box_bit_for_bit) {
    const pt::Scene file = pt::load_scene(kScenes / "cornell.json");
    const pt::Scene built_in = pt::cornell_box();
    ASSERT_EQ(file.spheres.size(), built_in.spheres.size());
    for (std::size_t i = 0; i < file.spheres.size(); ++i) {
        const pt::Sphere& a = file.spheres[i];
        const pt::Sphere& b = built_in.spheres[i];
        EXPECT_TRUE(same_bits(a.radius, b.radius)) << i;
        EXPECT_TRUE(same_bits(a.center, b.center)) << i;
        EXPECT_TRUE(same_bits(a.emission, b.emission)) << i;
        EXPECT_TRUE(same_bits(a.colour, b.colour)) << i;
        EXPECT_EQ(a.material, b.material) << i;
    }
    EXPECT_TRUE(same_bits(file.camera.origin, built_in.camera.origin));
    EXPECT_TRUE(same_bits(file.camera.direction, built_in.camera.direction));
    EXPECT_TRUE(same_bits(file.camera.film_scale, built_in.camera.film_scale));
    EXPECT_EQ(pt::checksum(file), pt::checksum(built_in));
}

struct Shipped {
    const char* name;
    std::size_t spheres;
    std::size_t emitters;
    const char* path_checksum;  ///< 32x24 at 4 spp, --integrator path
    const char* nee_checksum;   ///< the same with --integrator nee
};

// The shipped scenes, with their checksums at the test size (both kernels give them). A change
// here means a scene file, the loader or the renderer changed: update only when that was the intent.
const std::vector<Shipped> kShipped = {
    {"cornell", 9, 1, "fd959e68fbcb9302", "cc8d69d1579b0239"},
    {"sky", 9, 4, "dc7fffa10aeb161c", "f98a4e50d11db778"},
    {"nightsky", 12, 5, "614cf0a3f3bd9193", "eb9ca19e8dac8e23"},
    {"island", 7, 3, "84fc0909ba16b677", "e7981dfbdf9cb281"},
    {"vista", 24, 2, "b1f167ae6c4980ee", "059ef338dd063c96"},
    {"overlap", 3, 1, "fdfd9d80a870fe86", "fdfd9d80a870fe86"},
    {"wada", 7, 1, "c5505c617f45f82e", "6c43316f312a8d7c"},
    {"wada2", 5, 3, "8c65a2a24627d3e5", "8c65a2a24627d3e5"},
    {"forest", 13, 1, "287244ee7fb20eb7", "bd29ed3a0ba87c01"},
    {"shapes", 7, 1, "4bbe6a3ccd5ca6cd", "948e8a22f5b9d294"},  // also 2 cylinders and 772 triangles
};

TEST(SceneFileTest, every_shipped_scene_loads_with_its_spheres_and_lights) {
    for (const Shipped& s : kShipped) {
        const pt::Scene scene = pt::load_scene(kScenes / (std::string(s.name) + ".json"));
        EXPECT_EQ(scene.spheres.size(), s.spheres) << s.name;
        EXPECT_EQ(pt::find_emitters(scene).size(), s.emitters) << s.name;
        // smallpt's camera: extraScenes.txt gives none of its own.
        EXPECT_TRUE(same_bits(scene.camera.origin, pt::cornell_box().camera.origin)) << s.name;
        EXPECT_TRUE(same_bits(scene.camera.direction, pt::cornell_box().camera.direction)) << s.name;
    }
}

TEST(SceneFileTest, every_shipped_scene_renders_the_same_bits_with_both_kernels_and_both_integrators) {
    for (const Shipped& s : kShipped) {
        const pt::Scene scene = pt::load_scene(kScenes / (std::string(s.name) + ".json"));
        for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
            const std::string what =
                std::string(s.name) + (integrator == pt::Integrator::nee ? " nee" : " path");
            pt::RenderSettings settings{32, 24, 4};
            settings.integrator = integrator;
            settings.kernel = pt::Kernel::scalar;
            const pt::Framebuffer scalar = pt::render(scene, settings, 2);
            settings.kernel = pt::Kernel::packet;
            const pt::Framebuffer packet = pt::render(scene, settings, 2);
            ASSERT_EQ(scalar.size(), packet.size());
            EXPECT_EQ(std::memcmp(scalar.data(), packet.data(), scalar.size() * sizeof(pt::Vec3)), 0) << what;
            EXPECT_EQ(pt::to_hex(pt::checksum(packet)),
                      integrator == pt::Integrator::nee ? s.nee_checksum : s.path_checksum)
                << what;
            // No NaN or infinity anywhere, and some light: the scene is not rendered black.
            double sum = 0.0;
            for (std::size_t i = 0; i < packet.size(); ++i) {
                const pt::Vec3& p = packet.data()[i];
                ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) << what;
                sum += p.x + p.y + p.z;
            }
            EXPECT_GT(sum, 0.0) << what;
        }
    }
}

TEST(SceneFileTest, defaults_are_smallpts_camera_a_black_diffuse_sphere_and_no_emission) {
    const pt::Scene scene =
        pt::parse_scene(R"({"spheres": [{"radius": 2, "position": [1, 2, 3], "emission": [1, 1, 1]},
                                                            {"radius": 1e5, "position": [0, -100000, 0]}]})",
                        "t.json");
    ASSERT_EQ(scene.spheres.size(), 2u);
    const pt::Sphere& s = scene.spheres[1];
    EXPECT_EQ(s.radius, 1e5);  // an integer in the file is the same double
    EXPECT_EQ(s.center.y, -1e5);
    EXPECT_TRUE(pt::is_black(s.emission));
    EXPECT_TRUE(pt::is_black(s.colour));
    EXPECT_EQ(s.material, pt::Material::diffuse);
    EXPECT_TRUE(same_bits(scene.camera.origin, pt::cornell_box().camera.origin));
    EXPECT_TRUE(same_bits(scene.camera.direction, pt::cornell_box().camera.direction));
    EXPECT_EQ(scene.camera.film_scale, 0.5135);
}

TEST(SceneFileTest, the_camera_direction_is_normalised_and_the_other_numbers_kept_exactly) {
    const pt::Scene scene = pt::parse_scene(
        R"({"camera": {"position": [1, 2, 3], "direction": [0, 3, 4], "film_scale": 0.25},
            "spheres": [{"radius": 0.1, "position": [0.1, 0.2, 0.3], "emission": [0.7, 0, 1e6],
                         "colour": [1, 0.5, 0], "material": "glass"}]})",
        "t.json");
    EXPECT_TRUE(same_bits(scene.camera.direction, pt::normalize(pt::Vec3{0.0, 3.0, 4.0})));
    EXPECT_DOUBLE_EQ(scene.camera.direction.z, 0.8);
    EXPECT_EQ(scene.camera.film_scale, 0.25);
    const pt::Sphere& s = scene.spheres[0];
    EXPECT_EQ(s.center.x, 0.1);
    EXPECT_EQ(s.center.z, 0.3);
    EXPECT_EQ(s.emission.z, 1e6);
    EXPECT_EQ(s.material, pt::Material::glass);
}

TEST(SceneFileTest, the_limits_are_inclusive) {
    const std::string at_limit = std::string(R"({"spheres": [)") + kLight +
                                 R"(, {"radius": 1e7, "position": [-1e7, 1e7, 0], "colour": [1, 1, 1]}]})";
    EXPECT_EQ(error_of(at_limit), "");
    const std::string beyond = std::string(R"({"spheres": [)") + kLight +
                               R"(, {"radius": 10000000.000000002, "position": [0, 0, 0]}]})";
    EXPECT_NE(error_of(beyond).find("spheres[1].radius"), std::string::npos) << error_of(beyond);

    std::string many = R"({"spheres": [)" + std::string(kLight);
    for (std::size_t i = 1; i < pt::kMaxSceneSpheres; ++i) {
        many += R"(, {"radius": 1, "position": [0, 0, 0]})";
    }
    EXPECT_EQ(error_of(many + "]}"), "");
    const std::string one_more = many + R"(, {"radius": 1, "position": [0, 0, 0]}]})";
    EXPECT_NE(error_of(one_more).find("more than the limit of 1000"), std::string::npos)
        << error_of(one_more);
}

TEST(SceneFileTest, errors_name_the_file_the_line_and_the_key) {
    struct Case {
        std::string text;
        std::string expected_start;  ///< the message's beginning: file and line
        std::string key;
    };
    // '|' stands for a line break.
    const auto text = [](std::string t) {
        std::replace(t.begin(), t.end(), '|', '\n');
        return t;
    };
    const std::string light = std::string(kLight) + ",|";
    const std::vector<Case> cases = {
        // A key's line is its own, also when its value is on the next line...
        {text(R"({"spheres": [|)" + light + R"({"position": [0, 0, 0],| "radius":| -2}]})"),
         "Scene file 't.json', line 4: ", "spheres[1].radius"},
        // ...and a number that ends a line belongs to that line, not the next.
        {text(R"({"spheres": [|)" + light + R"({"position": [0, 0, 0], "radius":|1e999|}]})"),
         "Scene file 't.json', line 4: ", "spheres[1].radius"},
        {text(R"({|"spheres": [|)" + light + R"({"position": [0, 0], "radius": 1}]})"),
         "Scene file 't.json', line 4: ", "spheres[1].position"},
        {text(R"({"spheres": [)" + light +
              R"(|| {"radius": 1, "position": [0, 0, 0], "material": "wood"}]})"),
         "Scene file 't.json', line 4: ", "spheres[1].material"},
        {text(R"({"spheres": [)" + light + R"({"radius": 1,|"radius": 2, "position": [0, 0, 0]}]})"),
         "Scene file 't.json', line 3: ", "spheres[1].radius"},
        {text(R"({"spheres": [)" + light + R"({"radius": 1, "position": [0, 0, 0], "shine": 1}]})"),
         "Scene file 't.json', line 2: ", "spheres[1].shine"},
        {text(R"({||"camera": {"direction": [0, 0, 0]}, "spheres": [)" + std::string(kLight) + "]}"),
         "Scene file 't.json', line 3: ", "camera.direction"},
        {text(R"({"spheres": [|)" + light + R"({"radius": 1 "position": [0, 0, 0]}]})"),
         "Scene file 't.json', line 3, column ", "spheres[1]"},
        {text(R"({"spheres": [|{"radius": 1, "position": [0, 0, 0]}]})"),
         "Scene file 't.json', line 1: ", "spheres"},
        {text(R"({"spheres": [|)" + light + R"({"radius": [[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]}]})"),
         "Scene file 't.json', line 3: ", "is nested more than 16 levels deep"},
    };
    for (const Case& c : cases) {
        const std::string message = error_of(c.text);
        EXPECT_EQ(message.rfind(c.expected_start, 0), 0u) << c.text << "\n" << message;
        EXPECT_NE(message.find(c.key), std::string::npos) << c.text << "\n" << message;
        EXPECT_EQ(message.back(), '.') << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
}

TEST(SceneFileTest, a_missing_file_is_named_without_a_line) {
    try {
        (void)pt::load_scene("no/such/scene.json");
        FAIL() << "no error";
    } catch (const pt::SceneFileError& e) {
        EXPECT_EQ(std::string(e.what()), "Scene file 'no/such/scene.json': cannot be read (no such file).");
    }
}

}  // namespace
