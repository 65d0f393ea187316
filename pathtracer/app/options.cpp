#include "options.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <iterator>
#include <optional>
#include <sstream>
#include <string_view>
#include <utility>

#include <boost/program_options.hpp>
#include <omp.h>
#include <pt/image_io.hpp>
#include <unistd.h>

#include <wq/auto_strategy.hpp>
#include <wq/error.hpp>
#include <wq/mpi_threading.hpp>
#include <wq/options.hpp>

namespace po = boost::program_options;

namespace pt::app {
namespace {

constexpr int kMaxThreads = 1024;

int default_threads() { return omp_get_num_procs(); }

po::options_description describe() {
    // Defaults live in Options/RenderSettings; here they are only shown.
    const RenderSettings defaults;
    const std::string width = "image width in pixels (default " + std::to_string(defaults.width) + ")";
    const std::string height = "image height in pixels (default " + std::to_string(defaults.height) + ")";
    const std::string spp =
        "samples per pixel, at least 4; rounded down to a multiple of 4, as each of the "
        "2x2 sub-pixels gets N/4 (default " +
        std::to_string(defaults.spp) + ")";
    const std::string threads =
        "rendering threads (default: all " + std::to_string(default_threads()) + " processors)";
    const char* const output =
        "image file, format by extension: .png, .ppm or .pfm (default image.png, or none with --checksum)";
    const char* const checksum =
        "print 'checksum: <16 hex digits>' (XXH64 of the linear framebuffer) on stdout";

    po::options_description description("Options");
    auto add = description.add_options();
    add("help", "print this help and exit");
    add("width", po::value<int>()->value_name("PX"), width.c_str());
    add("height", po::value<int>()->value_name("PX"), height.c_str());
    add("spp", po::value<int>()->value_name("N"), spp.c_str());
    add("threads", po::value<int>()->value_name("N"), threads.c_str());
    add("output", po::value<std::string>()->value_name("FILE"), output);
    add("checksum", checksum);
    add("scene", po::value<std::string>()->value_name("FILE.json"),
        "the scene to render, a JSON file of spheres and a camera (docs/SCENES.md; smallpt's scenes are in "
        "pathtracer/scenes/); default: smallpt's Cornell box, built in");
    add("integrator", po::value<std::string>()->value_name("NAME"),
        "path (smallpt's path tracing, the default) or nee (explicit light sampling at diffuse surfaces: "
        "the same image in expectation, with far less noise at equal time)");
    add("kernel", po::value<std::string>()->value_name("NAME"),
        "how path tracing runs: packet (several paths per SIMD register, the default) or scalar (one "
        "path at a time, for comparison); the image's bits are the same");
    add("strategy", po::value<std::string>()->value_name("NAME"),
        "how rows are spread over MPI ranks: serial, static_block, static_cyclic, random, master_worker, "
        "work_stealing, adaptive, or auto: chosen by simulating every strategy and chunk policy on the "
        "--costs file of an earlier run (which is then rewritten with this run's costs; without one, "
        "the default) (default master_worker)");
    add("auto-budget", po::value<double>()->value_name("FRACTION"),
        "with --strategy auto: the most time the choice may spend simulating, as a fraction of the "
        "render's predicted time (more than 0, at most 1; default 0.01)");
    add("chunk", po::value<std::string>()->value_name("POLICY"),
        "master_worker's chunk policy: ss, fixed:K, mfsc, gss, tss, fac2, wf:W0,W1,..., awf, awf-b, awf-c, "
        "awf-d, awf-e or af "
        "(default awf-c)");
    add("prefetch", po::value<int>()->value_name("N"),
        "chunk requests a master_worker worker keeps in flight while it computes (default 1)");
    add("group-size", po::value<int>()->value_name("G"),
        "master_worker: split the ranks into groups of G, each served by a sub-master on its first rank "
        "that takes batches of rows from rank 0 (for many ranks and small chunks, where one master "
        "saturates; default 0 or 1: one master)");
    add("grain", po::value<int>()->value_name("N"),
        "static_block: rows the renderer is given at a time (default 1)");
    add("seed", po::value<std::uint64_t>()->value_name("N"),
        "seed of the random strategy's permutation and of work_stealing's victim choice");
    add("coordinator", po::value<std::string>()->value_name("MODE"),
        "where rank 0's coordinator runs: auto (thread if MPI allows it, else inline), thread (beside rank "
        "0's worker), inline (on rank 0's thread between its rows) or dedicated (rank 0 renders nothing)");
    add("threading", po::value<std::string>()->value_name("LEVEL"),
        "the MPI threading level to ask for: multiple (default), serialized, funneled or single");
    add("stats", po::value<std::string>()->value_name("FILE.json"),
        "write one JSON object per rank: rank, items, chunks, busy_s, idle_s, messages, peak_rss_bytes, "
        "wall_s, samples, rays, reissued_items (copies of other ranks' rows it was given), duplicate_items "
        "(its rows that arrived after another copy and were dropped); rank 0's also replayed_items (rows "
        "taken from --checkpoint) and left_behind (ranks the render ended without, see --silent-rank)");
    add("slowdown", po::value<std::string>()->value_name("R=F,..."),
        "for experiments: rank R takes F times as long per row (e.g. 1=3)");
    add("random-delay", po::value<double>()->value_name("SECONDS"),
        "for experiments: after each row wait a random time up to SECONDS, the same for every strategy");
    add("delay-seed", po::value<std::uint64_t>()->value_name("N"), "key of --random-delay's random times");
    add("trace", po::value<std::string>()->value_name("FILE.json"),
        "write a Chrome trace of the run for Perfetto (ui.perfetto.dev) or chrome://tracing: one event per "
        "chunk of rows on each rank, plus requests, steals and reassignments (not with --strategy serial)");
    add("costs", po::value<std::string>()->value_name("FILE.csv"),
        "write 'item,rank,seconds': each row's render time and the rank that rendered it, sorted by row "
        "(with --frames, item = frame * height + row; not with --strategy serial); with --strategy auto, "
        "read it first if it exists: the cost map the choice simulates");
    add("checkpoint", po::value<std::string>()->value_name("FILE"),
        "journal every row as it arrives at rank 0 (flushed every second), so that a killed render can be "
        "continued with --resume; FILE must not exist yet (or be empty) unless --resume is given");
    add("resume",
        "continue the render in --checkpoint FILE: its rows are taken as they are and only the missing "
        "ones are rendered (with any strategy and rank count; the other options must be the same)");
    add("reissue", po::value<std::string>()->value_name("on|off"),
        "on (default): once every row is handed out, idle ranks render copies of rows other ranks still "
        "hold, and the first copy to reach rank 0 is kept, so a stopped, slow or dead rank costs only "
        "its own rows (the image's bits do not change); off: every row is rendered exactly once");
    add("silent-rank", po::value<double>()->value_name("SECONDS"),
        "once every row is in, rank 0 writes the image without waiting for a rank that has said nothing "
        "for SECONDS (default 1; more than 0, at most 86400)");
    add("left-behind-wait", po::value<double>()->value_name("SECONDS"),
        "after writing the image, how long rank 0 waits for ranks the render ended without (see "
        "--silent-rank) before it ends the whole job with exit status 3 (default 20; 0 to 86400)");
    add("frames", po::value<int>()->value_name("N"),
        "render an animation of N frames (1 to 100000) as one run of N x height rows, which the strategy "
        "balances across frames; the scene's moving spheres say where things are at each frame "
        "(docs/SCENES.md). --output is then a pattern with one integer conversion (frames/f%04d.png, "
        "default image%04d.png), --checksum prints one line per frame in frame order, and rank 0 writes "
        "each frame when its last row has arrived");
    add("frame", po::value<int>()->value_name("K"),
        "render frame K (0 to 99999) alone, as a still: the very bits of frame K of --frames; with --frames "
        "N, K must be below N and --output's pattern names the file");
    add("video", po::value<std::string>()->value_name("FILE.mp4"),
        "with --frames: assemble the frames into an H.264 video (yuv420p; an odd width or height gets one "
        "black column or row) with ffmpeg, which must be on PATH; without --output the frames go to a "
        "temporary directory, removed afterwards");
    add("fps", po::value<double>()->value_name("N"),
        "the frame rate of --video (default 25); changes no frame's picture");
    add("quiet",
        "print nothing on stderr except errors; otherwise rank 0 shows progress there (a bar on a terminal, "
        "else a line every 2 s)");
    return description;
}

/// Options that work but are not shown in --help.
po::options_description hidden() {
    po::options_description description("Hidden");
    description.add_options()("progress-interval", po::value<double>()->value_name("SECONDS"),
                              "progress as plain lines on stderr at most every SECONDS, even off a terminal")(
        "checkpoint-interval", po::value<double>()->value_name("SECONDS"),
        "flush --checkpoint at most SECONDS after a row arrives (default 1)");
    return description;
}

/// Boost's messages start in lower case and lack a full stop; make them a sentence.
// The placeholder of Boost.Program_options' error texts that argument `word` holds, if any. Boost
// 1.74 replaces a placeholder such as %value% by the argument until none is left, so an error about
// an argument that holds its own placeholder never ends (found by fuzz/options_fuzz.cpp).
std::optional<std::string_view> boost_placeholder_in(std::string_view word) {
    for (const std::string_view placeholder :
         {"%canonical_option%", "%option%", "%original_token%", "%value%", "%prefix%"}) {
        if (word.find(placeholder) != std::string_view::npos)
            return placeholder;
    }
    return std::nullopt;
}

std::string as_sentence(std::string message) {
    if (!message.empty() && message[0] >= 'a' && message[0] <= 'z') {
        message[0] = static_cast<char>(message[0] - 'a' + 'A');
    }
    return message + ". Run 'pathtracer --help' for usage.";
}

/// The file name given to option `name`, which must not be empty.
std::filesystem::path checked_path(const po::variables_map& vm, const char* name) {
    const std::string path = vm[name].as<std::string>();
    if (path.empty())
        throw UsageError("--" + std::string(name) + " needs a file name.");
    return path;
}

/// Two outputs naming one file would overwrite each other.
void check_distinct_outputs(const Options& options) {
    using Output = std::pair<const char*, const std::optional<std::filesystem::path>*>;
    const std::array<Output, 6> outputs = {
        Output{"--output", &options.output},         Output{"--stats", &options.stats},
        Output{"--trace", &options.trace},           Output{"--costs", &options.costs},
        Output{"--checkpoint", &options.checkpoint}, Output{"--video", &options.video}};
    for (std::size_t i = 0; i < outputs.size(); ++i) {
        for (std::size_t j = i + 1; j < outputs.size(); ++j) {
            const auto& a = *outputs[i].second;
            const auto& b = *outputs[j].second;
            if (a && b && a->lexically_normal() == b->lexically_normal()) {
                throw UsageError(std::string(outputs[i].first) + " and " + outputs[j].first +
                                 " name the same file '" + a->string() + "'.");
            }
        }
    }
}

/// The largest --group-size: far beyond any run's ranks, small enough for any int arithmetic.
constexpr int kMaxGroupSize = 1 << 20;

int checked_int(const po::variables_map& vm, const char* name, int fallback, int minimum, int maximum) {
    if (vm.count(name) == 0) {
        return fallback;
    }
    const int value = vm[name].as<int>();
    if (value < minimum || value > maximum) {
        throw UsageError("--" + std::string(name) + " must be between " + std::to_string(minimum) + " and " +
                         std::to_string(maximum) + ", not " + std::to_string(value) + ".");
    }
    return value;
}

/// --frames, --frame, --video and --fps.
void parse_animation(const po::variables_map& vm, Options& options) {
    if (vm.count("frames") != 0)
        options.frames = checked_int(vm, "frames", 1, 1, kMaxFrames);
    if (vm.count("frame") != 0) {
        options.frame_given = true;
        options.render.frame = checked_int(vm, "frame", 0, 0, kMaxFrames - 1);
        if (options.frames && options.render.frame >= *options.frames) {
            throw UsageError("--frame " + std::to_string(options.render.frame) +
                             " is not a frame of --frames " + std::to_string(*options.frames) +
                             " (they are 0 to " + std::to_string(*options.frames - 1) + ").");
        }
    }
    if (vm.count("video") != 0) {
        options.video = checked_path(vm, "video");
        if (!options.animated())
            throw UsageError(options.frame_given ? "--video makes a video of all frames; drop --frame K."
                                                 : "--video needs --frames N, the frames to make it of.");
        std::string extension = options.video->extension().string();
        std::transform(extension.begin(), extension.end(), extension.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        if (extension != ".mp4")
            throw UsageError("--video '" + options.video->string() + "' must end in .mp4 (H.264 in MP4).");
    }
    if (vm.count("fps") != 0) {
        if (!options.video)
            throw UsageError("--fps is the frame rate of --video, which is not given.");
        options.fps = vm["fps"].as<double>();
        if (!(options.fps > 0.0 && options.fps <= 1000.0))
            throw UsageError("--fps must be more than 0 and at most 1000.");
    }
}

}  // namespace

Options parse_options(int argc, const char* const* argv) {
    po::variables_map vm;
    try {
        // No prefix guessing: "--out" must not silently mean "--output".
        const int style = po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
        // No positional arguments: a stray word is an error, not silently ignored.
        const po::positional_options_description no_positionals;
        po::options_description all;
        all.add(describe()).add(hidden());
        po::store(
            po::command_line_parser(argc, argv).options(all).positional(no_positionals).style(style).run(),
            vm);
        po::notify(vm);
    } catch (const po::error& e) {
        // Only the error's text is at risk: such an argument is fine in a command line without errors.
        for (int i = 1; i < argc; ++i) {
            if (const auto placeholder = boost_placeholder_in(argv[i])) {
                throw UsageError("The command line is invalid, and its argument '" + std::string(argv[i]) +
                                 "' holds '" + std::string(*placeholder) +
                                 "', which the error message cannot quote; check the options and values.");
            }
        }
        throw UsageError(as_sentence(e.what()));
    }

    Options options;
    if (vm.count("help") != 0) {
        options.help = true;
        return options;
    }
    options.render.width = checked_int(vm, "width", options.render.width, 1, kMaxImageSide);
    options.render.height = checked_int(vm, "height", options.render.height, 1, kMaxImageSide);
    options.render.spp = checked_int(vm, "spp", options.render.spp, 4, 1 << 24);
    options.threads = checked_int(vm, "threads", default_threads(), 1, kMaxThreads);
    options.threads_given = vm.count("threads") != 0;
    if (vm.count("integrator") != 0) {
        const std::string name = vm["integrator"].as<std::string>();
        if (name != "path" && name != "nee")
            throw UsageError("Unknown --integrator '" + name + "' (expected path or nee).");
        options.render.integrator = name == "nee" ? Integrator::nee : Integrator::path;
    }
    if (vm.count("kernel") != 0) {
        const std::string name = vm["kernel"].as<std::string>();
        if (name != "packet" && name != "scalar")
            throw UsageError("Unknown --kernel '" + name + "' (expected packet or scalar).");
        options.render.kernel = name == "scalar" ? Kernel::scalar : Kernel::packet;
    }
    if (vm.count("strategy") != 0) {
        options.strategy = vm["strategy"].as<std::string>();
        bool known = options.strategy == "serial" || options.strategy == wq::auto_strategy_name;
        for (const auto& name : wq::strategy_names())
            known = known || name == options.strategy;
        if (!known) {
            std::string names = "serial";
            for (const auto& name : wq::strategy_names())
                names += ", " + name;
            names += ", auto";
            throw UsageError("Unknown --strategy '" + options.strategy + "' (expected one of: " + names +
                             ").");
        }
    }
    if (vm.count("chunk") != 0)
        options.chunk = vm["chunk"].as<std::string>();
    options.prefetch = checked_int(vm, "prefetch", options.prefetch, 0, 64);
    options.grain = checked_int(vm, "grain", options.grain, 1, kMaxImageSide);
    options.group_size = checked_int(vm, "group-size", options.group_size, 0, kMaxGroupSize);
    if (options.group_size > 1 && options.strategy != "master_worker" && options.strategy != "auto")
        throw UsageError("--group-size needs --strategy master_worker (or auto), whose master it splits.");
    if (vm.count("seed") != 0)
        options.seed = vm["seed"].as<std::uint64_t>();
    if (vm.count("coordinator") != 0) {
        options.coordinator = vm["coordinator"].as<std::string>();
        try {
            (void)wq::parse_coordinator_mode(options.coordinator);
        } catch (const wq::ConfigError&) {
            throw UsageError("Unknown --coordinator '" + options.coordinator +
                             "' (expected one of: auto, thread, inline, dedicated).");
        }
    }
    if (vm.count("threading") != 0) {
        options.threading = vm["threading"].as<std::string>();
        try {
            (void)wq::parse_threading(options.threading);
        } catch (const wq::ConfigError&) {
            throw UsageError("Unknown --threading '" + options.threading +
                             "' (expected one of: multiple, serialized, funneled, single).");
        }
    }
    if (vm.count("stats") != 0) {
        options.stats = vm["stats"].as<std::string>();
        if (options.stats->empty())
            throw UsageError("--stats needs a file name.");
    }
    if (vm.count("scene") != 0)
        options.scene = checked_path(vm, "scene");
    if (vm.count("slowdown") != 0)
        options.slowdown = vm["slowdown"].as<std::string>();
    if (vm.count("random-delay") != 0) {
        options.random_delay_s = vm["random-delay"].as<double>();
        if (!(options.random_delay_s >= 0.0 && options.random_delay_s <= 10.0)) {
            throw UsageError("--random-delay must be between 0 and 10 seconds.");
        }
    }
    if (vm.count("delay-seed") != 0)
        options.delay_seed = vm["delay-seed"].as<std::uint64_t>();
    if (vm.count("trace") != 0)
        options.trace = checked_path(vm, "trace");
    if (vm.count("costs") != 0)
        options.costs = checked_path(vm, "costs");
    if (options.strategy == "serial" && (options.trace || options.costs)) {
        throw UsageError(std::string(options.trace ? "--trace" : "--costs") +
                         " needs a libwq strategy; --strategy serial renders without one.");
    }
    if (vm.count("checkpoint") != 0)
        options.checkpoint = checked_path(vm, "checkpoint");
    options.resume = vm.count("resume") != 0;
    if (options.resume && !options.checkpoint)
        throw UsageError("--resume needs --checkpoint FILE, the render to continue.");
    if (options.strategy == "serial" && options.checkpoint)
        throw UsageError("--checkpoint needs a libwq strategy; --strategy serial renders without one.");
    if (vm.count("auto-budget") != 0) {
        if (options.strategy != wq::auto_strategy_name)
            throw UsageError("--auto-budget needs --strategy auto, whose simulations it limits.");
        options.auto_budget = vm["auto-budget"].as<double>();
        if (!(options.auto_budget > 0.0 && options.auto_budget <= 1.0))
            throw UsageError("--auto-budget must be more than 0 and at most 1.");
    }
    if (vm.count("checkpoint-interval") != 0) {
        options.checkpoint_interval_s = vm["checkpoint-interval"].as<double>();
        if (!(options.checkpoint_interval_s > 0.0 && options.checkpoint_interval_s <= 3600.0))
            throw UsageError("--checkpoint-interval must be more than 0 and at most 3600 seconds.");
    }
    if (vm.count("progress-interval") != 0) {
        options.progress_interval_s = vm["progress-interval"].as<double>();
        if (!(*options.progress_interval_s >= 0.0 && *options.progress_interval_s <= 3600.0)) {
            throw UsageError("--progress-interval must be between 0 and 3600 seconds.");
        }
    }
    if (vm.count("reissue") != 0) {
        const std::string value = vm["reissue"].as<std::string>();
        if (value != "on" && value != "off")
            throw UsageError("--reissue takes on or off, not '" + value + "'.");
        options.reissue = value == "on";
    }
    if (vm.count("silent-rank") != 0) {
        options.silent_rank_s = vm["silent-rank"].as<double>();
        if (!(options.silent_rank_s > 0.0 && options.silent_rank_s <= 86400.0))
            throw UsageError("--silent-rank must be more than 0 and at most 86400 seconds.");
    }
    if (vm.count("left-behind-wait") != 0) {
        options.left_behind_wait_s = vm["left-behind-wait"].as<double>();
        if (!(options.left_behind_wait_s >= 0.0 && options.left_behind_wait_s <= 86400.0))
            throw UsageError("--left-behind-wait must be from 0 to 86400 seconds.");
    }
    options.checksum = vm.count("checksum") != 0;
    options.quiet = vm.count("quiet") != 0;
    parse_animation(vm, options);
    if (vm.count("output") != 0) {
        const std::string output = vm["output"].as<std::string>();
        if (output.empty()) {
            throw UsageError("--output needs a file name.");
        }
        options.output = output;
    } else if (!options.checksum && !options.video) {
        options.output = options.frames ? "image%04d.png" : "image.png";
    }
    if (options.frames && options.output) {
        // --output is a pattern: one file per frame, or frame K's file with --frame K.
        OutputPattern pattern(options.output->string());
        if (options.frame_given) {
            options.output = pattern.path(options.render.frame);
        } else {
            options.frame_output = std::move(pattern);
            options.output.reset();
        }
    }
    check_distinct_outputs(options);
    return options;
}

std::string usage() {
    std::ostringstream text;
    text
        << "Usage: pathtracer [options]\n"
           "Renders a scene of spheres (smallpt's Cornell box unless --scene says otherwise) by Monte Carlo\n"
           "path tracing.\n\n"
        << describe();
    return text.str();
}

void check_output_path(const std::filesystem::path& path) {
    try {
        image_format_for(path);
    } catch (const ImageError& e) {
        throw UsageError(e.what());
    }
    check_writable(path);
}

void check_checkpoint(const std::filesystem::path& path, bool resume) {
    std::error_code error;
    const bool exists = std::filesystem::exists(path, error);
    if (resume) {
        if (!exists)
            throw UsageError("Cannot resume: the checkpoint '" + path.string() + "' does not exist.");
        if (std::filesystem::is_directory(path, error))
            throw UsageError("The checkpoint '" + path.string() + "' is a directory, not a file.");
    } else if (exists && !(std::filesystem::is_regular_file(path, error) &&
                           std::filesystem::file_size(path, error) == 0)) {
        throw UsageError("The checkpoint '" + path.string() +
                         "' exists: pass --resume to continue its render, or remove it to start again.");
    }
    check_writable(path);
}

void check_writable(const std::filesystem::path& path) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
        throw UsageError("The output '" + path.string() + "' is a directory, not a file name.");
    }
    const std::filesystem::path directory = path.parent_path().empty() ? "." : path.parent_path();
    if (!std::filesystem::is_directory(directory, error)) {
        throw UsageError("Cannot write '" + path.string() + "': the directory '" + directory.string() +
                         "' does not exist.");
    }
    if (::access(directory.c_str(), W_OK | X_OK) != 0) {
        throw UsageError("Cannot write '" + path.string() + "': the directory '" + directory.string() +
                         "' is not writable (" + std::strerror(errno) + ").");
    }
}

}  // namespace pt::app
