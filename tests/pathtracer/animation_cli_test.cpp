// pathtracer --frames as a user runs it, alone and under mpirun: frame K alone has the bits of frame
// K of the whole run for every strategy and rank count, one checksum line per frame in frame order,
// one file per frame from the --output pattern, rank 0 holding only the frames in flight, resuming a
// checkpoint, and --video through ffmpeg (checked with ffprobe).

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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

namespace {

using pt_test::lines;

const std::string kMoving = std::string(PT_SCENES_DIR) + "/cornell_moving.json";
const std::string kStill = std::string(PT_SCENES_DIR) + "/cornell.json";
constexpr int kFrames = 5;

/// A tiny animation of the moving box: `args` after its size and samples.
std::vector<std::string> tiny(std::vector<std::string> args) {
    std::vector<std::string> all = {"--width", "16", "--height", "10", "--spp", "4", "--threads", "1"};
    all.insert(all.end(), args.begin(), args.end());
    return all;
}

pt_test::Outcome run(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
    return pt_test::spawn_program(PATHTRACER_EXE, args, cwd);
}

/// mpirun -np `ranks` [prefix...] pathtracer args...
pt_test::Outcome mpirun(int ranks, const std::vector<std::string>& args, const std::filesystem::path& cwd,
                        const std::vector<std::string>& prefix = {}) {
    std::vector<std::string> command = {MPIEXEC_EXE,           "--oversubscribe", "--bind-to", "none",
                                        "--allow-run-as-root", "--timeout",       "120",       "-np",
                                        std::to_string(ranks)};
    command.insert(command.end(), prefix.begin(), prefix.end());
    command.emplace_back(PATHTRACER_EXE);
    command.insert(command.end(), args.begin(), args.end());
    return pt_test::spawn(command, cwd);
}

using pt_test::pathtracer_lines;

/// The checksum line of each frame of the moving box rendered alone (--frame K), serially.
const std::vector<std::string>& frames_alone() {
    static const std::vector<std::string> kLines = [] {
        const pt_test::TempDir dir;
        std::vector<std::string> result;
        for (int k = 0; k < kFrames; ++k) {
            const pt_test::Outcome outcome =
                run(tiny({"--scene", kMoving, "--frame", std::to_string(k), "--checksum", "--quiet"}),
                    dir.path());
            EXPECT_EQ(outcome.status, 0) << outcome.err;
            const std::vector<std::string> said = lines(outcome.out);
            EXPECT_EQ(said.size(), 1u) << outcome.out;
            result.push_back(said.empty() ? "" : said[0]);
        }
        return result;
    }();
    return kLines;
}

TEST(AnimationCli, the_frames_of_the_moving_box_differ_from_each_other) {
    const std::vector<std::string>& alone = frames_alone();
    for (std::size_t a = 0; a < alone.size(); ++a) {
        EXPECT_EQ(alone[a].rfind("checksum: ", 0), 0u) << alone[a];
        for (std::size_t b = a + 1; b < alone.size(); ++b) {
            EXPECT_NE(alone[a], alone[b]) << "frames " << a << " and " << b;
        }
    }
}

TEST(AnimationCli, serial_frames_print_one_checksum_per_frame_in_frame_order) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = run(tiny({"--scene", kMoving, "--frames", std::to_string(kFrames),
                                               "--checksum", "--quiet", "--strategy", "serial"}),
                                         dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(lines(outcome.out), frames_alone());
    EXPECT_EQ(dir.entries(), std::vector<std::string>{});  // --checksum alone writes no frame
}

/// (ranks, strategy)
class FrameAloneTest : public ::testing::TestWithParam<std::tuple<int, std::string>> {};

TEST_P(FrameAloneTest, frame_k_alone_has_the_bits_of_frame_k_of_the_whole_run) {
    const auto& [ranks, strategy] = GetParam();
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = mpirun(ranks,
                                            tiny({"--scene", kMoving, "--frames", std::to_string(kFrames),
                                                  "--checksum", "--quiet", "--strategy", strategy}),
                                            dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(lines(outcome.out), frames_alone()) << outcome.err;
}

INSTANTIATE_TEST_SUITE_P(AnimationCli, FrameAloneTest,
                         ::testing::Combine(::testing::Values(1, 2, 3),
                                            ::testing::Values("static_block", "static_cyclic", "random",
                                                              "master_worker", "work_stealing", "adaptive")),
                         [](const ::testing::TestParamInfo<std::tuple<int, std::string>>& param_info) {
                             return std::get<1>(param_info.param) + "_np" +
                                    std::to_string(std::get<0>(param_info.param));
                         });

TEST(AnimationCli, threads_sharing_rows_across_frame_boundaries_give_the_same_frames) {
    const pt_test::TempDir dir;
    // Chunks of 7 rows in frames of 10 rows straddle frame boundaries.
    const pt_test::Outcome outcome =
        mpirun(2,
               {"--width", "40", "--height", "10", "--spp", "4", "--threads", "2", "--scene", kMoving,
                "--frames", "3", "--checksum", "--quiet", "--chunk", "fixed:7"},
               dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    const std::vector<std::string> said = lines(outcome.out);
    ASSERT_EQ(said.size(), 3u) << outcome.out;
    for (int k = 0; k < 3; ++k) {
        const pt_test::Outcome alone =
            run({"--width", "40", "--height", "10", "--spp", "4", "--threads", "1", "--scene", kMoving,
                 "--frame", std::to_string(k), "--checksum", "--quiet"},
                dir.path());
        EXPECT_EQ(alone.out, said[static_cast<std::size_t>(k)] + "\n") << "frame " << k;
    }
}

TEST(AnimationCli, frame_0_is_the_still_image_and_the_ball_moves_the_later_frames) {
    const pt_test::TempDir dir;
    const auto checksums = [&](const std::vector<std::string>& args) {
        const pt_test::Outcome outcome = run(tiny(args), dir.path());
        EXPECT_EQ(outcome.status, 0) << outcome.err;
        return lines(outcome.out);
    };
    const std::vector<std::string> still = checksums({"--scene", kStill, "--checksum", "--quiet"});
    const std::vector<std::string> still_frames =
        checksums({"--scene", kStill, "--frames", "3", "--checksum", "--quiet"});
    const std::vector<std::string> moving_frames =
        checksums({"--scene", kMoving, "--frames", "3", "--checksum", "--quiet"});
    ASSERT_EQ(still.size(), 1u);
    ASSERT_EQ(still_frames.size(), 3u);
    ASSERT_EQ(moving_frames.size(), 3u);
    EXPECT_EQ(still_frames[0], still[0]);
    EXPECT_EQ(moving_frames[0], still[0]);
    // A still scene's frames differ by their noise only; the moving box's differ from those.
    EXPECT_NE(still_frames[1], still_frames[0]);
    EXPECT_NE(moving_frames[1], still_frames[1]);
    EXPECT_NE(moving_frames[2], still_frames[2]);
    // Rendering the moving scene without --frames shows its frame 0.
    EXPECT_EQ(checksums({"--scene", kMoving, "--checksum", "--quiet"}), still);
}

TEST(AnimationCli, the_output_pattern_writes_one_file_per_frame_with_that_frames_bits) {
    const pt_test::TempDir dir;
    std::filesystem::create_directory(dir.path() / "frames");
    const pt_test::Outcome outcome =
        mpirun(2, tiny({"--scene", kMoving, "--frames", "3", "--output", "frames/f%03d.ppm", "--quiet"}),
               dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(outcome.out, "");
    std::vector<std::string> written;
    for (const auto& entry : std::filesystem::directory_iterator(dir.path() / "frames")) {
        written.push_back(entry.path().filename().string());
    }
    std::sort(written.begin(), written.end());
    EXPECT_EQ(written, (std::vector<std::string>{"f000.ppm", "f001.ppm", "f002.ppm"}));  // no temporary left
    // Frame 1 alone, into --frames' pattern, writes only its own file, with the same bytes.
    const pt_test::Outcome alone =
        run(tiny({"--scene", kMoving, "--frames", "3", "--frame", "1", "--output", "g%02d.ppm", "--quiet"}),
            dir.path());
    EXPECT_EQ(alone.status, 0) << alone.err;
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "g01.ppm"));
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "g00.ppm"));
    EXPECT_EQ(pt_test::slurp(dir.path() / "g01.ppm"), pt_test::slurp(dir.path() / "frames/f001.ppm"));
    EXPECT_NE(pt_test::slurp(dir.path() / "frames/f000.ppm"), pt_test::slurp(dir.path() / "frames/f001.ppm"));
}

TEST(AnimationCli, space_padding_and_a_literal_percent_in_the_pattern) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        run(tiny({"--scene", kMoving, "--frames", "2", "--output", "a%%b%3d.png", "--quiet"}), dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    std::vector<std::string> entries = dir.entries();
    std::sort(entries.begin(), entries.end());
    EXPECT_EQ(entries, (std::vector<std::string>{"a%b  0.png", "a%b  1.png"}));
}

TEST(AnimationCli, frames_default_to_image_pattern_files) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = run(tiny({"--frames", "2"}), dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    std::vector<std::string> entries = dir.entries();
    std::sort(entries.begin(), entries.end());
    EXPECT_EQ(entries, (std::vector<std::string>{"image0000.png", "image0001.png"}));
    EXPECT_NE(outcome.err.find("wrote 'image%04d.png'"), std::string::npos) << outcome.err;
}

/// Rank 0's "frames_in_flight_max" from a --stats file.
std::size_t frames_in_flight_max(const std::filesystem::path& stats) {
    const nlohmann::json json = nlohmann::json::parse(pt_test::slurp(stats));
    EXPECT_EQ(json.at(0).at("rank"), 0);
    return json.at(0).at("frames_in_flight_max").get<std::size_t>();
}

TEST(AnimationCli, rank_0_holds_only_the_frames_in_flight) {
    constexpr int kMany = 12;
    for (const int ranks : {1, 2, 3}) {
        const pt_test::TempDir dir;
        // static_block: each rank renders a contiguous run of frames in order, so no more than its
        // current frame and the frame it shares with the rank before it are open at once.
        const pt_test::Outcome outcome =
            mpirun(ranks,
                   {"--width", "8", "--height", "6", "--spp", "4", "--threads", "1", "--scene", kMoving,
                    "--frames", std::to_string(kMany), "--strategy", "static_block", "--stats", "s.json",
                    "--output", "f%02d.png", "--quiet"},
                   dir.path());
        ASSERT_EQ(outcome.status, 0) << outcome.err;
        const std::size_t held = frames_in_flight_max(dir.path() / "s.json");
        EXPECT_GE(held, 1u);
        EXPECT_LE(held, static_cast<std::size_t>(2 * ranks)) << ranks << " ranks";
        if (ranks == 1) {
            EXPECT_EQ(held, 1u);  // one rank in item order: each frame is done before the next begins
        }
        const nlohmann::json json = nlohmann::json::parse(pt_test::slurp(dir.path() / "s.json"));
        EXPECT_EQ(json.at(0).at("frames"), kMany);
    }
    const pt_test::TempDir dir;
    const pt_test::Outcome serial =
        run({"--width", "8", "--height", "6", "--spp", "4", "--frames", "4", "--strategy", "serial",
             "--stats", "s.json", "--checksum", "--quiet"},
            dir.path());
    ASSERT_EQ(serial.status, 0) << serial.err;
    EXPECT_EQ(frames_in_flight_max(dir.path() / "s.json"), 1u);
}

TEST(AnimationCli, progress_counts_frames_too) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = run(
        tiny({"--scene", kMoving, "--frames", "3", "--checksum", "--progress-interval", "0"}), dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    std::vector<std::string> progress;
    for (const std::string& line : lines(outcome.err)) {
        if (pt_test::is_progress_line(line)) {
            progress.push_back(line);
        }
    }
    ASSERT_FALSE(progress.empty()) << outcome.err;
    EXPECT_EQ(progress.back().rfind("pathtracer: 3/3 frames, 30/30 rows (100%)", 0), 0u) << progress.back();
    EXPECT_NE(progress.front().find("/3 frames, "), std::string::npos) << progress.front();
    EXPECT_EQ(lines(outcome.out).size(), 3u);  // stdout holds only the checksums
}

TEST(AnimationCli, a_resumed_checkpoint_completes_the_frames_it_holds_and_renders_the_rest) {
    const pt_test::TempDir dir;
    const std::vector<std::string> args =
        tiny({"--scene", kMoving, "--frames", std::to_string(kFrames), "--checkpoint", "c.ckpt", "--checksum",
              "--quiet", "--output", "f%d.png", "--strategy", "work_stealing"});
    const pt_test::Outcome first = mpirun(2, args, dir.path());
    ASSERT_EQ(first.status, 0) << first.err;
    EXPECT_EQ(lines(first.out), frames_alone());
    // As if the job had been killed part way: half the journal, and no frames yet.
    const auto size = std::filesystem::file_size(dir.path() / "c.ckpt");
    std::filesystem::resize_file(dir.path() / "c.ckpt", size / 2);
    for (int k = 0; k < kFrames; ++k) {
        std::filesystem::remove(dir.path() / ("f" + std::to_string(k) + ".png"));
    }
    std::vector<std::string> resume = args;
    resume.insert(resume.end(), {"--resume", "--stats", "s.json"});
    const pt_test::Outcome second = mpirun(3, resume, dir.path());
    ASSERT_EQ(second.status, 0) << second.err;
    EXPECT_EQ(lines(second.out), frames_alone());
    for (int k = 0; k < kFrames; ++k) {
        EXPECT_TRUE(std::filesystem::exists(dir.path() / ("f" + std::to_string(k) + ".png"))) << k;
    }
    const nlohmann::json stats = nlohmann::json::parse(pt_test::slurp(dir.path() / "s.json"));
    const auto replayed = stats.at(0).at("replayed_items").get<std::size_t>();
    EXPECT_GT(replayed, 0u);
    EXPECT_LT(replayed, static_cast<std::size_t>(kFrames * 10));
    // A checkpoint of another number of frames is another render.
    std::vector<std::string> other = tiny(
        {"--scene", kMoving, "--frames", "4", "--checkpoint", "c.ckpt", "--checksum", "--quiet", "--resume"});
    const pt_test::Outcome refused = mpirun(2, other, dir.path());
    EXPECT_EQ(refused.status, 2) << refused.err;
    EXPECT_EQ(refused.out, "");
}

// --- Video ---------------------------------------------------------------------------------------

std::optional<std::string> program_on_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    std::string directories = path == nullptr ? "" : path;
    std::size_t start = 0;
    while (start < directories.size()) {
        const std::size_t end = std::min(directories.find(':', start), directories.size());
        const std::filesystem::path candidate =
            std::filesystem::path(directories.substr(start, end - start)) / name;
        if (::access(candidate.c_str(), X_OK) == 0) {
            return candidate.string();
        }
        start = end + 1;
    }
    return std::nullopt;
}

/// ffprobe's "key=value" lines for the video stream of `video`.
std::vector<std::string> probe(const std::filesystem::path& video) {
    const std::optional<std::string> ffprobe = program_on_path("ffprobe");
    EXPECT_TRUE(ffprobe.has_value()) << "ffprobe (Debian's ffmpeg) is not on PATH";
    if (!ffprobe) {
        return {};
    }
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        pt_test::spawn({*ffprobe, "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                        "stream=codec_name,width,height,pix_fmt,nb_read_frames,r_frame_rate", "-of",
                        "default=noprint_wrappers=1", video.string()},
                       dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    std::vector<std::string> result = lines(outcome.out);
    std::sort(result.begin(), result.end());
    return result;
}

/// Sets an environment variable for the life of the object.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const std::string& value) : _name(name) {
        if (const char* old = std::getenv(name)) {
            _old = old;
        }
        ::setenv(name, value.c_str(), 1);
    }
    ScopedEnv(const ScopedEnv&) = delete;
    ScopedEnv& operator=(const ScopedEnv&) = delete;
    ~ScopedEnv() {
        if (_old) {
            ::setenv(_name, _old->c_str(), 1);
        } else {
            ::unsetenv(_name);
        }
    }

private:
    const char* _name;
    std::optional<std::string> _old;
};

TEST(AnimationCli, video_is_h264_in_yuv420p_with_every_frame_and_leaves_no_temporary_behind) {
    const pt_test::TempDir dir;
    pt_test::use_own_session_directory();  // before TMPDIR moves: Open MPI's session folder stays out of it
    const pt_test::TempDir tmp;
    const ScopedEnv tmpdir("TMPDIR", tmp.path().string());
    const pt_test::Outcome outcome =
        mpirun(2,
               {"--width", "32", "--height", "24", "--spp", "4", "--threads", "1", "--scene", kMoving,
                "--frames", "6", "--video", "cornell.mp4", "--fps", "12", "--quiet"},
               dir.path());
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"cornell.mp4"});  // no frames, no partial video
    // The frames' scratch directory went (the test's own capture files live there too, hence the filter).
    for (const std::string& entry : tmp.entries()) {
        EXPECT_NE(entry.rfind("pathtracer-", 0), 0u) << entry;
    }
    EXPECT_EQ(probe(dir.path() / "cornell.mp4"),
              (std::vector<std::string>{"codec_name=h264", "height=24", "nb_read_frames=6", "pix_fmt=yuv420p",
                                        "r_frame_rate=12/1", "width=32"}));
}

TEST(AnimationCli, video_of_an_odd_size_is_padded_to_even_and_keeps_the_frames_asked_for) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        run({"--width", "33", "--height", "25", "--spp", "4", "--threads", "1", "--scene", kMoving,
             "--frames", "3", "--video", "v.mp4", "--output", "f%d.png", "--quiet"},
            dir.path());
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    std::vector<std::string> entries = dir.entries();
    std::sort(entries.begin(), entries.end());
    EXPECT_EQ(entries, (std::vector<std::string>{"f0.png", "f1.png", "f2.png", "v.mp4"}));
    EXPECT_EQ(probe(dir.path() / "v.mp4"),
              (std::vector<std::string>{"codec_name=h264", "height=26", "nb_read_frames=3", "pix_fmt=yuv420p",
                                        "r_frame_rate=25/1", "width=34"}));
}

TEST(AnimationCli, video_without_ffmpeg_on_path_is_refused_before_rendering_on_every_rank) {
    const pt_test::TempDir dir;
    const pt_test::TempDir empty_bin;
    const std::string sentence =
        "pathtracer: ffmpeg was not found on PATH; install Debian's ffmpeg or drop --video.";
    const std::vector<std::string> args =
        tiny({"--scene", kMoving, "--frames", "3", "--video", "v.mp4", "--output", "f%d.png", "--checksum"});
    {
        const ScopedEnv path("PATH", empty_bin.path().string());
        // Open MPI's singleton start looks for ssh on PATH although it starts nothing remote.
        const ScopedEnv agent("OMPI_MCA_plm_rsh_agent", "/bin/false");
        const pt_test::Outcome alone = run(args, dir.path());
        EXPECT_EQ(alone.status, 2) << alone.err;
        EXPECT_EQ(lines(alone.err), std::vector<std::string>{sentence});
        EXPECT_EQ(alone.out, "");
        EXPECT_EQ(dir.entries(), std::vector<std::string>{});
    }
    // mpirun puts its own directory (where ffmpeg is too) first on the ranks' PATH: env sets theirs.
    const pt_test::Outcome ranks =
        mpirun(2, args, dir.path(), {"/usr/bin/env", "PATH=" + empty_bin.path().string()});
    EXPECT_EQ(ranks.status, 2) << ranks.err;
    EXPECT_EQ(pathtracer_lines(ranks.err), std::vector<std::string>{sentence});
    EXPECT_EQ(ranks.out, "");
    EXPECT_EQ(dir.entries(), std::vector<std::string>{});
}

}  // namespace
