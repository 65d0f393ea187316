// pathtracer --scene FILE as a user runs it: a bad scene file gives status 2 and one sentence naming
// the file, the line and the key, and writes nothing, alone and under mpirun; the shipped Cornell box
// file renders the built-in box's bits; ranks given different scenes are told apart.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spawn.hpp"
#include "test_dir.hpp"

#ifndef PATHTRACER_EXE
#error "PATHTRACER_EXE must name the pathtracer binary"
#endif
#ifndef MPIEXEC_EXE
#error "MPIEXEC_EXE must name mpiexec"
#endif
#ifndef PT_SCENES_DIR
#error "PT_SCENES_DIR must name pathtracer/scenes"
#endif
#ifndef PT_BAD_SCENES_DIR
#error "PT_BAD_SCENES_DIR must name tests/pathtracer/bad_scenes"
#endif

namespace {

const std::string kScenes = PT_SCENES_DIR;
const std::string kBadScenes = PT_BAD_SCENES_DIR;

/// A small render: a bad file wrongly accepted would still finish at once.
std::vector<std::string> small(std::vector<std::string> args) {
    std::vector<std::string> all = {"--width", "8", "--height", "6", "--spp", "4", "--threads", "1"};
    all.insert(all.end(), args.begin(), args.end());
    return all;
}

pt_test::Outcome run(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
    return pt_test::spawn_program(PATHTRACER_EXE, args, cwd);
}

pt_test::Outcome mpirun(const std::vector<std::vector<std::string>>& blocks,
                        const std::filesystem::path& cwd) {
    std::vector<std::string> command = {MPIEXEC_EXE,           "--oversubscribe", "--bind-to", "none",
                                        "--allow-run-as-root", "--timeout",       "60"};
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        if (b != 0) {
            command.emplace_back(":");
        }
        command.insert(command.end(), blocks[b].begin(), blocks[b].end());
    }
    return pt_test::spawn(command, cwd);
}

using pt_test::pathtracer_lines;

struct BadScene {
    const char* name;
    std::string file;  ///< in bad_scenes/, or a path as given ("{dir}": the test's working directory)
    int line;          ///< the line the message must name; 0: none (the file cannot be read at all)
    std::string key;   ///< what the message must also name
};

std::ostream& operator<<(std::ostream& os, const BadScene& c) { return os << c.name; }

std::string path_of(const BadScene& c, const std::filesystem::path& dir) {
    if (c.file.rfind("{dir}", 0) == 0) {
        return dir.string() + c.file.substr(5);
    }
    return kBadScenes + "/" + c.file;
}

/// Checks one sentence naming the file, line and key; exit status 2; nothing written.
void expect_rejected(const pt_test::Outcome& outcome, const BadScene& c, const std::string& file,
                     const pt_test::TempDir& dir, const std::vector<std::string>& said) {
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    EXPECT_EQ(outcome.out, "");
    ASSERT_EQ(said.size(), 1u) << outcome.err;
    const std::string& message = said[0];
    EXPECT_NE(message.find("Scene file '" + file + "'"), std::string::npos) << message;
    if (c.line > 0) {
        // "line N:", or "line N, column M:" for a syntax error.
        const std::string line = "', line " + std::to_string(c.line);
        EXPECT_TRUE(message.find(line + ":") != std::string::npos ||
                    message.find(line + ", column ") != std::string::npos)
            << message;
    } else {
        EXPECT_EQ(message.find(", line "), std::string::npos) << message;
    }
    EXPECT_NE(message.find(c.key), std::string::npos) << message;
    EXPECT_EQ(message.back(), '.') << message;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{}) << "left behind by " << c.name;
}

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, one_sentence_naming_file_line_and_key_status_2_and_no_image) {
    const pt_test::TempDir dir;
    const std::string file = path_of(GetParam(), dir.path());
    const pt_test::Outcome outcome =
        run(small({"--scene", file, "--output", (dir.path() / "image.png").string()}), dir.path());
    const std::vector<std::string> err = pt_test::lines(outcome.err);
    expect_rejected(outcome, GetParam(), file, dir, err);
}

INSTANTIATE_TEST_SUITE_P(
    SceneCli, BadSceneTest,
    ::testing::Values(
        BadScene{"missing_file", "no_such_scene.json", 0, "no such file"},
        BadScene{"directory", "{dir}", 0, "is a directory"},
        BadScene{"syntax_error", "syntax_error.json", 5, "syntax error in spheres[2]"},
        BadScene{"nan_literal", "nan_literal.json", 4, "spheres[1].radius"},
        BadScene{"empty_file", "empty_file.json", 1, "syntax error"},
        BadScene{"not_an_object", "not_an_object.json", 1, "one JSON object"},
        BadScene{"unknown_key", "unknown_key.json", 5, "spheres[1].color"},
        BadScene{"unknown_top_level_key", "unknown_top_level_key.json", 5, "unknown key lights"},
        BadScene{"unknown_material", "unknown_material.json", 5, "spheres[1].material \"metal\""},
        BadScene{"too_few_values", "wrong_count.json", 6, "spheres[1].position must be a list of 3 numbers"},
        BadScene{"too_many_values", "too_many_values.json", 3,
                 "spheres[0].emission must be a list of 3 numbers"},
        BadScene{"not_a_number", "not_a_number.json", 5, "spheres[1].radius must be a number"},
        BadScene{"negative_radius", "negative_radius.json", 5, "spheres[1].radius must be positive"},
        BadScene{"zero_radius", "zero_radius.json", 3, "spheres[0].radius must be positive"},
        BadScene{"missing_radius", "missing_radius.json", 4, "spheres[1] has no \"radius\""},
        BadScene{"infinite_number", "infinite_number.json", 5, "1e999 in spheres[1].position"},
        BadScene{"infinite_number_at_line_end", "infinite_number_at_line_end.json", 5, "spheres[1].radius"},
        BadScene{"no_emitter", "no_emitter.json", 3, "no sphere of spheres emits light"},
        BadScene{"empty_scene", "empty_scene.json", 3, "spheres is empty"},
        BadScene{"no_spheres", "no_spheres_key.json", 1, "no \"spheres\""},
        BadScene{"too_many_spheres", "too_many_spheres.json", 3, "more than the limit of 1000"},
        BadScene{"huge_radius", "huge_radius.json", 5,
                 "spheres[1].radius must be positive and at most 1e+07"},
        BadScene{"huge_coordinate", "huge_coordinate.json", 5, "spheres[1].position"},
        BadScene{"colour_above_one", "colour_above_one.json", 5, "spheres[1].colour"},
        BadScene{"negative_emission", "negative_emission.json", 4, "spheres[0].emission"},
        BadScene{"duplicate_key", "duplicate_key.json", 4, "spheres[0].radius is given twice"},
        BadScene{"camera_along_x", "camera_along_x.json", 3, "camera.direction"},
        BadScene{"zero_film_scale", "zero_film_scale.json", 3, "camera.film_scale"},
        // Meshes (OBJ files beside the scene), triangles and cylinders.
        BadScene{"mesh_missing_file", "mesh_missing_file.json", 7,
                 "meshes[0].file 'no_such_mesh.obj' cannot be read (no such file)"},
        BadScene{"mesh_directory", "mesh_directory.json", 6, "meshes[0].file '.' is a directory"},
        BadScene{"mesh_zero_index", "mesh_zero_index.json", 6,
                 "meshes[0].file 'zero_index.obj', line 5: tinyobjloader cannot read it"},
        BadScene{"mesh_bad_number", "mesh_bad_number.json", 6,
                 "meshes[0].file 'bad_number.obj', line 2: the vertex's y is not a finite number"},
        BadScene{"mesh_no_faces", "mesh_no_faces.json", 6, "meshes[0].file 'no_faces.obj' holds no face"},
        BadScene{
            "mesh_index_out_of_range", "mesh_index_out_of_range.json", 6,
            "meshes[0].file 'index_out_of_range.obj': triangle 2 refers to a vertex that does not exist"},
        BadScene{"mesh_negative_scale", "mesh_negative_scale.json", 7, "meshes[0].scale must be positive"},
        BadScene{"mesh_beyond_extent", "mesh_beyond_extent.json", 6,
                 "meshes[0].file 'one_triangle.obj': triangle 1 lies beyond"},
        BadScene{"mesh_emission", "mesh_emission.json", 6,
                 "meshes[0].emission is not allowed: only spheres emit light"},
        BadScene{"triangle_emission", "triangle_emission.json", 7, "triangles[0].emission is not allowed"},
        BadScene{"degenerate_triangle", "degenerate_triangle.json", 6,
                 "triangles[0].vertices make a degenerate triangle"},
        BadScene{"triangle_two_vertices", "triangle_two_vertices.json", 6,
                 "triangles[0].vertices must be a list of 3 points"},
        BadScene{"cylinder_zero_radius", "cylinder_zero_radius.json", 6,
                 "cylinders[0].radius must be positive"},
        BadScene{"cylinder_no_height", "cylinder_no_height.json", 6,
                 "cylinders[0].top must differ from cylinders[0].base"},
        BadScene{"cylinder_unknown_key", "cylinder_unknown_key.json", 6, "unknown key cylinders[0].color"},
        BadScene{"cylinder_huge_coordinate", "cylinder_huge_coordinate.json", 6,
                 "cylinders[0].top must have every component between"},
        // A sphere's motion (animation, --frames).
        BadScene{"motion_nan_period", "motion_nan_period.json", 5,
                 "syntax error in spheres[1].motion.period"},
        BadScene{"motion_infinite_amplitude", "motion_infinite_amplitude.json", 5,
                 "1e999 in spheres[1].motion.amplitude"},
        BadScene{"motion_zero_period", "motion_zero_period.json", 5,
                 "spheres[1].motion.period must be above 0"},
        BadScene{"motion_unknown_type", "motion_unknown_type.json", 5,
                 "unknown spheres[1].motion.type \"circle\""},
        BadScene{"motion_unknown_key", "motion_unknown_key.json", 5, "unknown key spheres[1].motion.speed"},
        BadScene{"motion_zero_axis", "motion_zero_axis.json", 5,
                 "spheres[1].motion.axis must have a non-zero length"},
        BadScene{"motion_bad_axis_name", "motion_bad_axis_name.json", 5,
                 "spheres[1].motion.axis must be \"x\""},
        BadScene{"motion_missing_period", "motion_missing_period.json", 5,
                 "spheres[1].motion has no \"period\""},
        BadScene{"motion_not_an_object", "motion_not_an_object.json", 5,
                 "spheres[1].motion must be an object"},
        BadScene{"motion_beyond_extent", "motion_beyond_extent.json", 5,
                 "spheres[1].motion.amplitude 2e+07 would move the centre outside"}),
    [](const ::testing::TestParamInfo<BadScene>& param_info) { return std::string(param_info.param.name); });

TEST(SceneCli, a_bad_scene_under_mpirun_stops_every_rank_with_status_2) {
    const pt_test::TempDir dir;
    const BadScene c{"negative_radius", "negative_radius.json", 5, "spheres[1].radius must be positive"};
    const std::string file = path_of(c, dir.path());
    std::vector<std::string> block = {"-np", "2", PATHTRACER_EXE};
    for (const std::string& a : small({"--scene", file, "--output", (dir.path() / "image.png").string()})) {
        block.push_back(a);
    }
    const pt_test::Outcome outcome = mpirun({block}, dir.path());
    expect_rejected(outcome, c, file, dir, pathtracer_lines(outcome.err));
}

std::string checksum_line(const std::vector<std::string>& args) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = run(args, dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{});
    return outcome.out;
}

TEST(SceneCli, the_shipped_cornell_box_file_renders_the_built_in_boxs_bits) {
    for (const char* integrator : {"path", "nee"}) {
        const std::vector<std::string> args = {"--width",      "48",      "--height",   "36",
                                               "--spp",        "8",       "--checksum", "--quiet",
                                               "--integrator", integrator};
        std::vector<std::string> with_file = args;
        with_file.insert(with_file.end(), {"--scene", kScenes + "/cornell.json"});
        const std::string built_in = checksum_line(args);
        EXPECT_EQ(built_in.rfind("checksum: ", 0), 0u) << built_in;
        EXPECT_EQ(checksum_line(with_file), built_in) << integrator;
    }
}

TEST(SceneCli, the_readmes_checksum_holds_for_the_built_in_box_and_for_cornell_json) {
    const std::vector<std::string> args = {"--width", "256", "--height",   "192",
                                           "--spp",   "64",  "--checksum", "--quiet"};
    std::vector<std::string> with_file = args;
    with_file.insert(with_file.end(), {"--scene", kScenes + "/cornell.json"});
    EXPECT_EQ(checksum_line(args), "checksum: f1fddd1ce1cc2bbc\n");
    EXPECT_EQ(checksum_line(with_file), "checksum: f1fddd1ce1cc2bbc\n");
}

TEST(SceneCli, another_scene_gives_another_image) {
    const std::vector<std::string> args = {"--width", "16", "--height",   "12",
                                           "--spp",   "4",  "--checksum", "--quiet"};
    std::vector<std::string> sky = args;
    sky.insert(sky.end(), {"--scene", kScenes + "/sky.json"});
    EXPECT_NE(checksum_line(sky), checksum_line(args));
}

TEST(SceneCli, ranks_given_different_scenes_are_told_apart) {
    const pt_test::TempDir dir;
    const auto block = [](const std::string& scene) {
        std::vector<std::string> b = {"-np", "1", PATHTRACER_EXE};
        for (const std::string& a : small({"--checksum", "--scene", scene})) {
            b.push_back(a);
        }
        return b;
    };
    const pt_test::Outcome outcome =
        mpirun({block(kScenes + "/cornell.json"), block(kScenes + "/forest.json")}, dir.path());
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    const auto said = pathtracer_lines(outcome.err);
    ASSERT_EQ(said.size(), 1u) << outcome.err;
    EXPECT_NE(said[0].find("different configurations"), std::string::npos) << said[0];
    EXPECT_EQ(outcome.out, "");
    EXPECT_EQ(dir.entries(), std::vector<std::string>{});
}

}  // namespace
