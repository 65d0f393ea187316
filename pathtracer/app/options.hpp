#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <pt/error.hpp>
#include <pt/render.hpp>

#include "output_pattern.hpp"

namespace pt::app {

/// A mistake in what the user asked for; the program prints what() and exits with status 2.
class UsageError : public pt::Error {
public:
    using pt::Error::Error;
};

/// Everything the command line asks for, validated.
struct Options {
    RenderSettings render;  ///< Image size and samples per pixel.
    std::optional<std::filesystem::path>
        scene;        ///< Scene file (docs/SCENES.md); none = the built-in Cornell box.
    int threads = 1;  ///< OpenMP threads for rendering, >= 1.
    std::optional<std::filesystem::path> output;  ///< Where to write the image; none = write no image.
    bool checksum = false;                        ///< Print "checksum: <hex>" on stdout.
    bool quiet = false;                           ///< Print nothing on stderr except errors.
    bool help = false;                            ///< Only print usage() and exit successfully.
    bool threads_given = false;                   ///< --threads was given (else shared among local ranks).

    // Distribution over MPI ranks with libwq (see docs/PATHTRACER.md).
    std::string strategy = "master_worker";  ///< "serial" or one of wq::strategy_names().
    std::string chunk;                       ///< master_worker's chunk policy; empty = libwq's default.
    int prefetch = 1;                        ///< master_worker's requests in flight, >= 0.
    int grain = 1;                           ///< static_block's rows per call of the renderer, >= 1.
    int group_size = 0;  ///< master_worker's groups (wq::Options::group_size); 0 or 1: one master.
    std::optional<std::filesystem::path> stats;  ///< Per-rank statistics as JSON.
    std::string slowdown;                ///< "R=F,..." injected heterogeneity, parsed with the rank count.
    double random_delay_s = 0.0;         ///< Random per-row delay up to this many seconds.
    std::uint64_t delay_seed = 1;        ///< Key of the random delays.
    std::uint64_t seed = 0x5eed;         ///< Seed of the random strategy's permutation and of victim choice.
    std::string coordinator = "auto";    ///< Where rank 0's coordinator runs (wq::CoordinatorMode name).
    std::string threading = "multiple";  ///< The MPI threading level asked for (wq::threading_names()).

    // Observability: files from what libwq records (wq/trace.hpp), progress on stderr.
    std::optional<std::filesystem::path> trace;  ///< Chrome trace of the run's chunks and messages.
    std::optional<std::filesystem::path> costs;  ///< "item,rank,seconds" per row as CSV.

    // Resume after a killed job (libwq's journal, Options::journal).
    std::optional<std::filesystem::path> checkpoint;  ///< Journal of delivered rows; none = no journal.
    bool resume = false;                              ///< Continue the render --checkpoint holds.
    double auto_budget = 0.01;           ///< --auto-budget: strategy auto's share of the run for choosing.
    double checkpoint_interval_s = 1.0;  ///< Hidden --checkpoint-interval: flush at most this late.

    // Stalled, slow and dead ranks (libwq's Options::reissue, Options::silent_rank_s).
    bool reissue = true;         ///< --reissue on|off: idle ranks render copies of rows others hold.
    double silent_rank_s = 1.0;  ///< --silent-rank SECONDS: end the render without a rank this silent.
    double left_behind_wait_s = 20.0;  ///< --left-behind-wait SECONDS: then end the job without it.
    /// Hidden --progress-interval: progress on stderr as plain lines at most this often, even when
    /// stderr is not a terminal or the render is short (for tests). None: a bar on a terminal, else a
    /// line every 2 s.
    std::optional<double> progress_interval_s;

    // Animation (docs/PATHTRACER.md, "Animation"): time is counted in frames, so a frame's picture never
    // depends on --fps. The frame rendered alone by --frame K is render.frame.
    std::optional<int> frames;                   ///< --frames N: frames 0..N-1 as one run of N x height rows.
    bool frame_given = false;                    ///< --frame K: render.frame = K alone, as a still.
    std::optional<OutputPattern> frame_output;   ///< --output of --frames (no --frame): each frame's file.
    std::optional<std::filesystem::path> video;  ///< --video FILE.mp4: the frames assembled by ffmpeg.
    double fps = 25.0;                           ///< --fps: the video's frame rate.

    /// True when the run renders an animation (--frames without --frame), not one image.
    [[nodiscard]] bool animated() const { return frames.has_value() && !frame_given; }
};

/// Parses and validates the command line. Throws UsageError (one sentence) for unknown or repeated
/// options, missing or malformed values, values out of range, options that need libwq with
/// --strategy serial, and two outputs naming one file. Does not touch the file system.
Options parse_options(int argc, const char* const* argv);

/// The --help text.
std::string usage();

/// Throws UsageError unless an image can be written at `path`: its extension names a known format,
/// it is not a directory, and its directory exists and is writable. Creates nothing.
void check_output_path(const std::filesystem::path& path);

/// Throws UsageError unless --checkpoint can be used as asked: with --resume the file must exist;
/// without, it must not exist or be empty (a render's rows are not thrown away unasked), and its
/// directory must be writable. Creates nothing.
void check_checkpoint(const std::filesystem::path& path, bool resume);

/// Throws UsageError unless a file can be created at `path` (its directory exists and is writable, it
/// is not a directory). Creates nothing.
void check_writable(const std::filesystem::path& path);

}  // namespace pt::app
