// pathtracer: renders smallpt's Cornell box or a scene file, serially, with OpenMP, or over MPI ranks with
// any libwq strategy, and writes the image and/or its checksum. The image is bit-identical whichever way it
// was rendered.
//
// Exit status, the same on every rank: 0 on success, 2 for bad input (one sentence on stderr from
// rank 0, nothing written), 1 for any other failure.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <mpi.h>
#include <omp.h>
#include <pt/checksum.hpp>
#include <pt/error.hpp>
#include <pt/framebuffer.hpp>
#include <pt/image_io.hpp>
#include <pt/motion.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>
#include <pt/scene_file.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include <wq/auto_strategy.hpp>
#include <wq/chunk_policy.hpp>
#include <wq/loop_history.hpp>
#ifdef PT_WITH_SIM
#include <wq/sim_choose.hpp>
#endif
#include <wq/error.hpp>
#include <wq/left_behind.hpp>
#include <wq/mpi_threading.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/testing.hpp>

#include "distributed.hpp"
#include "frame_writer.hpp"
#include "image_assembler.hpp"
#include "observability.hpp"
#include "options.hpp"
#include "output_pattern.hpp"
#include "progress.hpp"
#include "row_codec.hpp"
#include "stats_json.hpp"
#include "video.hpp"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;
/// The image was written, but a rank the render ended without (--silent-rank) did not come back
/// within --left-behind-wait: the job is ended without it (docs/USING.md, "Stalled, slow and dead ranks").
constexpr int kExitLeftBehind = 3;
/// Seconds between progress lines when stderr is not a terminal.
constexpr double kProgressLineSeconds = 2.0;

void print_error(const std::string& message) { std::cerr << "pathtracer: " << message << '\n'; }

/// CPU time of this process so far (all threads), in seconds.
double process_cpu_s() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const auto seconds = [](const timeval& t) {
        return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
    };
    return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

/// libwq's messages as a sentence: capital first letter, full stop.
std::string as_sentence(std::string text) {
    if (!text.empty())
        text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
    if (!text.empty() && text.back() != '.')
        text += '.';
    return text;
}

/// Every rank learns every rank's problem (empty: none), so that all exit alike and rank 0 can say
/// what went wrong even when only another rank saw it.
std::vector<std::string> gather_problems(const boost::mpi::communicator& world, const std::string& mine) {
    std::vector<std::string> problems;
    boost::mpi::all_gather(world, mine, problems);
    return problems;
}

/// Rank 0 prints the first problem; returns true if there was one.
bool report_problems(const boost::mpi::communicator& world, const std::vector<std::string>& problems) {
    for (std::size_t rank = 0; rank < problems.size(); ++rank) {
        if (problems[rank].empty())
            continue;
        if (world.rank() == 0) {
            print_error(rank == 0 || problems[rank] == problems[0]
                            ? problems[rank]
                            : "rank " + std::to_string(rank) + ": " + problems[rank]);
        }
        return true;
    }
    return false;
}

/// The strategy for the summary line: with auto, what it chose ("auto: master_worker/gss").
std::string strategy_label(const pt::app::Options& options, const wq::RunReport& report) {
    if (report.chosen_strategy.empty())
        return options.strategy;
    return options.strategy + ": " + report.chosen_strategy +
           (report.chosen_chunk.empty() ? "" : "/" + report.chosen_chunk);
}

/// Ranks sharing this node, for the default thread count.
int ranks_on_this_node(const boost::mpi::communicator& world) {
    MPI_Comm node = MPI_COMM_NULL;
    MPI_Comm_split_type(MPI_Comm(world), MPI_COMM_TYPE_SHARED, world.rank(), MPI_INFO_NULL, &node);
    int size = 1;
    MPI_Comm_size(node, &size);
    MPI_Comm_free(&node);
    return size;
}

/// The precision the rows must travel at for what rank 0 writes: that of the still's --output, of the
/// frames' pattern, PNG frames for --video alone, or digests alone for --checksum without an image.
pt::app::RowPrecision row_precision_of(const pt::app::Options& options) {
    try {
        if (!options.animated())
            return pt::app::row_precision_for(options.output);
        if (options.frame_output)
            return pt::app::row_precision_for(options.frame_output->path(0));
        return options.video ? pt::app::RowPrecision::display8 : pt::app::RowPrecision::digest;
    } catch (const pt::ImageError& e) {
        throw pt::app::UsageError(e.what());
    }
}

/// libwq's options from the command line's; throws UsageError for what needs the rank count.
wq::Options wq_options(const pt::app::Options& options, int ranks) {
    wq::Options wq;
    if (options.strategy != "serial")
        wq.strategy = options.strategy;
    if (!options.chunk.empty())
        wq.chunk = options.chunk;
    wq.prefetch = options.prefetch;
    wq.grain = static_cast<std::size_t>(options.grain);
    wq.group_size = options.group_size;
    wq.seed = options.seed;
    wq.auto_budget = options.auto_budget;
    wq.coordinator = wq::parse_coordinator_mode(options.coordinator);
    wq.trace = options.trace.has_value();
    wq.record_costs = options.costs.has_value();
    wq.reissue = options.reissue;  // rows are pure functions of the scene and the pixel
    wq.silent_rank_s = options.silent_rank_s;
    if (options.checkpoint) {
        wq.journal = options.checkpoint->string();
        wq.resume = options.resume;
        wq.journal_flush_s = options.checkpoint_interval_s;
    }
    const int workers = wq.coordinator == wq::CoordinatorMode::dedicated ? ranks - 1 : ranks;
    try {
        if (workers < 1)
            throw wq::ConfigError("--coordinator dedicated needs at least 2 ranks (rank 0 renders nothing)");
        (void)wq.chunk.make(workers);
    } catch (const wq::ConfigError& e) {
        throw pt::app::UsageError(as_sentence(e.what()));
    }
    const pt::RenderSettings& s = options.render;
    // The kernel is left out: it changes no bit of the image, so ranks may differ in it.
    wq.fingerprint = std::to_string(s.width) + "x" + std::to_string(s.height) + " spp " +
                     std::to_string(s.spp) + (s.integrator == pt::Integrator::nee ? " nee" : " path");
    // Rows of another precision are other results: a checkpoint made for a PNG cannot finish a PFM.
    wq.fingerprint += " rows " + pt::app::to_string(row_precision_of(options));
    if (options.animated())
        wq.fingerprint += " frames " + std::to_string(*options.frames);
    else if (s.frame != 0)
        wq.fingerprint += " frame " + std::to_string(s.frame);
    return wq;
}

/// The injected heterogeneity of --slowdown, --random-delay and --delay-seed.
wq::testing::Heterogeneity heterogeneity_of(const pt::app::Options& options, int ranks) {
    wq::testing::Heterogeneity h;
    h.random_delay_s = options.random_delay_s;
    h.delay_seed = options.delay_seed;
    try {
        h.slowdown = wq::testing::parse_slowdown(options.slowdown, ranks);
        h.validate(ranks);
    } catch (const wq::ConfigError& e) {
        throw pt::app::UsageError(as_sentence(e.what()));
    }
    return h;
}

/// An animation's frames as rank 0 writes them: to --output's pattern, or for --video alone to a
/// scratch directory that goes when the run is over.
struct Animation {
    std::optional<pt::app::ScratchDirectory> scratch;
    std::optional<pt::app::FrameWriter> frames;
    std::optional<std::filesystem::path> ffmpeg;  // for --video, found before rendering
};

/// `path` as literal text of an output pattern.
std::string pattern_literal(const std::string& path) {
    std::string literal;
    for (const char c : path)
        literal += c == '%' ? std::string("%%") : std::string(1, c);
    return literal;
}

/// Rank 0's frame writer for options.frames frames, with a scratch directory if only --video wants them.
void start_animation(const pt::app::Options& options, Animation& animation) {
    std::optional<pt::app::OutputPattern> output = options.frame_output;
    if (!output && options.video) {
        animation.scratch.emplace();
        output.emplace(pattern_literal(animation.scratch->path().string()) + "/frame%06d.png");
    }
    animation.frames.emplace(options.render.width, options.render.height, *options.frames, std::move(output));
}

/// Writes what rank 0 was asked to write of an animation: the video, then as for a still.
void emit_animation_outputs(const pt::app::Options& options, const Animation& animation,
                            const wq::RunReport& report, const std::vector<pt::RenderCounts>& counts,
                            int ranks, int threads) {
    const pt::app::FrameWriter& frames = *animation.frames;
    if (options.video) {
        std::vector<std::filesystem::path> paths;
        for (int k = 0; k < *options.frames; ++k)
            paths.push_back(frames.output()->path(k));
        pt::app::make_video(*animation.ffmpeg, paths, options.fps, *options.video);
    }
    const pt::app::FrameStats frame_stats{frames.frames(), frames.frames_in_flight_max()};
    if (options.stats)
        pt::write_text_file(*options.stats, pt::app::stats_json(report, counts, frame_stats));
    if (options.trace)
        pt::write_text_file(*options.trace, pt::app::chrome_trace(report));
    if (options.costs)
        pt::write_text_file(*options.costs, pt::app::costs_csv(report));
    if (options.checksum) {
        for (const std::uint64_t sum : frames.checksums())
            std::cout << "checksum: " << pt::to_hex(sum) << '\n';
        std::cout << std::flush;
    }
    if (!options.quiet) {
        std::string wrote = "rendered";
        if (options.frame_output)
            wrote = "wrote '" + options.frame_output->text() + "'";
        if (options.video)
            wrote = (options.frame_output ? wrote + " and '" : std::string("made '")) +
                    options.video->string() + "'";
        const pt::RenderSettings& s = options.render;
        std::fprintf(
            stderr,
            "pathtracer: %s, %d frames of %dx%d at %d spp, %s on %d rank%s x %d thread%s, in %.3f s\n",
            wrote.c_str(), *options.frames, s.width, s.height, pt::effective_spp(s),
            strategy_label(options, report).c_str(), ranks, ranks == 1 ? "" : "s", threads,
            threads == 1 ? "" : "s", report.wall_s);
    }
}

/// A still at rank 0: the serial render's framebuffer, or the rows that came from the ranks.
struct StillImage {
    std::optional<pt::Framebuffer> rendered;         // --strategy serial
    std::optional<pt::app::ImageAssembler> arrived;  // any other strategy

    void write(const std::filesystem::path& path) const {
        if (rendered)
            pt::write_image(*rendered, path);
        else
            arrived->write(path);
    }
    [[nodiscard]] std::uint64_t checksum() const {
        return rendered ? pt::checksum(*rendered) : arrived->checksum();
    }
};

/// Writes what rank 0 was asked to write.
void emit_outputs(const pt::app::Options& options, const StillImage& image, const wq::RunReport& report,
                  const std::vector<pt::RenderCounts>& counts, int ranks, int threads) {
    if (options.output)
        image.write(*options.output);
    if (options.stats)
        pt::write_text_file(*options.stats, pt::app::stats_json(report, counts));
    if (options.trace)
        pt::write_text_file(*options.trace, pt::app::chrome_trace(report));
    if (options.costs)
        pt::write_text_file(*options.costs, pt::app::costs_csv(report));
    if (options.checksum)
        std::cout << "checksum: " << pt::to_hex(image.checksum()) << std::endl;
    if (!options.quiet) {
        const pt::RenderSettings& s = options.render;
        std::fprintf(stderr, "pathtracer: %s %dx%d at %d spp, %s on %d rank%s x %d thread%s, in %.3f s\n",
                     options.output ? ("wrote '" + options.output->string() + "',").c_str() : "rendered",
                     s.width, s.height, pt::effective_spp(s), strategy_label(options, report).c_str(), ranks,
                     ranks == 1 ? "" : "s", threads, threads == 1 ? "" : "s", report.wall_s);
    }
}

/// "rank 1", "ranks 1 and 3", "ranks 1, 2 and 5".
std::string rank_list(const std::vector<int>& ranks) {
    std::string text = ranks.size() == 1 ? "rank " : "ranks ";
    for (std::size_t i = 0; i < ranks.size(); ++i) {
        if (i > 0)
            text += i + 1 == ranks.size() ? " and " : ", ";
        text += std::to_string(ranks[i]);
    }
    return text;
}

/// After the outputs are written, on rank 0, when the render ended without some ranks: waits for
/// them to come back (so that MPI_Finalize, which waits for every rank, can end the job), up to
/// --left-behind-wait; then ends the job without them, exit status kExitLeftBehind.
int end_without_left_behind(const boost::mpi::communicator& world, wq::MpiTransport& transport,
                            const wq::RunReport& report, const pt::app::Options& options) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<int> missing = wq::wait_for_left_behind(
        transport, report, std::chrono::duration<double>(options.left_behind_wait_s));
    const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (missing.empty()) {
        if (!options.quiet) {
            std::cerr << "pathtracer: note: " << rank_list(report.left_behind) << " did not answer for "
                      << options.silent_rank_s
                      << " s once every row was in; the image was written without waiting for "
                      << (report.left_behind.size() == 1 ? "it" : "them") << ", which came back "
                      << std::lround(waited_s) << " s later.\n";
        }
        return 0;
    }
    std::cerr << "pathtracer: " << rank_list(missing) << " did not answer for " << options.silent_rank_s
              << " s once every row was in, nor in the " << options.left_behind_wait_s
              << " s after the image was written; the image is complete; ending the job without "
              << (missing.size() == 1 ? "it" : "them") << " (exit status " << kExitLeftBehind << ").\n";
    std::cerr.flush();
    world.abort(kExitLeftBehind);  // MPI_Finalize would wait for the missing ranks for ever
    return kExitLeftBehind;
}

int run(const boost::mpi::communicator& world, int argc, char** argv) {
    // Bad input: every rank parses the same command line, and all agree before anything runs.
    std::optional<pt::app::Options> parsed;
    wq::Options wq;
    wq::testing::Heterogeneity heterogeneity;
    pt::Scene scene;
    Animation animation;  // rank 0's, for --frames
    std::string problem;
    try {
        parsed = pt::app::parse_options(argc, argv);
        if (!parsed->help) {
            // Every rank reads the scene itself; the fingerprint makes sure they all read the same one.
            try {
                scene = parsed->scene ? pt::load_scene(*parsed->scene) : pt::cornell_box();
            } catch (const pt::SceneFileError& e) {
                throw pt::app::UsageError(e.what());
            }
            wq = wq_options(*parsed, world.size());
            wq.fingerprint += " scene " + pt::to_hex(pt::checksum(scene));
            heterogeneity = heterogeneity_of(*parsed, world.size());
            if (!heterogeneity.none())
                wq.fingerprint += " " + heterogeneity.describe();
            if (world.rank() == 0) {  // only rank 0 writes files
                if (parsed->output)
                    pt::app::check_output_path(*parsed->output);
                if (parsed->frame_output)
                    pt::app::check_output_path(parsed->frame_output->path(0));
                if (parsed->video) {
                    pt::app::check_writable(*parsed->video);
                    animation.ffmpeg = pt::app::require_ffmpeg();  // before anything is rendered
                }
                if (parsed->stats)
                    pt::app::check_writable(*parsed->stats);
                if (parsed->trace)
                    pt::app::check_writable(*parsed->trace);
                if (parsed->costs) {
                    // With auto, an existing cost file is the map the choice simulates; it is
                    // rewritten with this run's costs after the render.
                    if (parsed->strategy == wq::auto_strategy_name &&
                        std::filesystem::exists(*parsed->costs)) {
                        wq.loop = std::make_shared<wq::LoopHistory>();
                        wq.loop->costs = pt::app::read_costs_csv(*parsed->costs);
                    }
                    pt::app::check_writable(*parsed->costs);
                }
                if (parsed->checkpoint)
                    pt::app::check_checkpoint(*parsed->checkpoint, parsed->resume);
            }
        }
    } catch (const pt::app::UsageError& e) {
        problem = e.what();
    }
    if (report_problems(world, gather_problems(world, problem)))
        return kExitUsage;
    const pt::app::Options& options = *parsed;
    if (options.help) {
        if (world.rank() == 0)
            std::cout << pt::app::usage();
        return 0;
    }
    if (world.rank() == 0 && !options.quiet && options.render.spp % 4 != 0) {
        std::cerr << "pathtracer: note: --spp " << options.render.spp << " is rounded down to "
                  << pt::effective_spp(options.render) << " (2x2 sub-pixels, spp/4 samples each).\n";
    }
    // A still shows the scene at its frame (--frame K, else 0); an animation poses it frame by frame.
    if (!options.animated())
        scene = pt::scene_at_frame(scene, options.render.frame);
    if (options.animated() && world.rank() == 0)
        start_animation(options, animation);
    pt::app::FrameWriter* const frames = animation.frames ? &*animation.frames : nullptr;
    // Ranks on one node share its cores unless told otherwise.
    const int threads = options.threads_given ? options.threads
                                              : std::max(1, omp_get_num_procs() / ranks_on_this_node(world));

    StillImage image;
    std::optional<wq::MpiTransport> transport;  // kept after the render for ranks left behind
    wq::RunReport report;
    pt::RenderCounts counts;  // this rank's
    if (options.strategy == "serial") {
        // The reference: rank 0 alone renders with pt::render; other ranks have nothing to do.
        if (world.rank() == 0) {
            const auto start = std::chrono::steady_clock::now();
            const double cpu_at_start_s = process_cpu_s();
            if (frames != nullptr) {
                // Frame by frame: one frame in memory at a time.
                for (int k = 0; k < *options.frames; ++k) {
                    pt::RenderSettings settings = options.render;
                    settings.frame = k;
                    const pt::Framebuffer frame =
                        pt::render(pt::scene_at_frame(scene, k), settings, threads, counts);
                    for (int row = 0; row < frame.height(); ++row)
                        frames->add_row(
                            static_cast<std::size_t>(k) * static_cast<std::size_t>(frame.height()) +
                                static_cast<std::size_t>(row),
                            pt::app::encode_row(frame.row(row), frames->row_precision()));
                }
            } else {
                image.rendered = pt::render(scene, options.render, threads, counts);
            }
            wq::RankStats stats;
            stats.cpu_s = process_cpu_s() - cpu_at_start_s;
            stats.items = stats.chunks = static_cast<std::size_t>(options.render.height) *
                                         static_cast<std::size_t>(options.frames.value_or(1));
            stats.wall_s = stats.busy_s =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            report.ranks.push_back(stats);
            report.wall_s = stats.wall_s;
        }
    } else {
        // Progress on rank 0's stderr, driven by the rows arriving at its coordinator: a bar on a
        // terminal, else a line every few seconds (under mpirun stderr is a pipe, so lines).
        std::optional<pt::app::ProgressMeter> progress;
        if (world.rank() == 0 && !options.quiet) {
            const bool terminal = !options.progress_interval_s && ::isatty(STDERR_FILENO) == 1;
            progress.emplace(stderr, terminal, options.progress_interval_s.value_or(kProgressLineSeconds));
            // Runs on the coordinator, like the sink that completes frames: no race on frames_done().
            wq.on_progress = [&progress, frames](std::size_t done, std::size_t total) {
                progress->update(done, total,
                                 frames == nullptr ? std::nullopt
                                                   : std::optional(pt::app::FrameProgress{
                                                         frames->frames_done(), frames->frames()}));
            };
            wq.progress_interval_s = progress->update_interval_s();
        }
        try {
            transport.emplace(world);
            if (options.animated()) {
                pt::app::render_frames_distributed(
                    *transport, scene, options.render, *options.frames, wq, heterogeneity, threads,
                    row_precision_of(options), report, counts,
                    [frames](std::size_t item, std::vector<std::uint8_t>&& encoded) {
                        frames->add_row(item, encoded);
                    });
            } else {
                image.arrived =
                    pt::app::render_distributed_rows(*transport, scene, options.render, wq, heterogeneity,
                                                     threads, row_precision_of(options), report, counts);
            }
            if (progress)
                progress->finish();
        } catch (const wq::ConfigError& e) {
            if (world.rank() == 0)
                print_error(e.what());
            return kExitUsage;
        } catch (const wq::RemoteError& e) {
            if (progress)
                progress->finish();
            print_error(std::string("the render failed on ") + e.what());
            return kExitFailure;
        } catch (const wq::AbortedError&) {
            return kExitFailure;  // rank 0 says why
        }
    }
    // Every rank's samples and rays, for --stats (each rank reaches this line once the render is done;
    // every rank parsed the same command line, so all of them take part or none).
    std::vector<pt::RenderCounts> all_counts;
    if (options.strategy == "serial") {
        all_counts.push_back(counts);
    } else if (options.stats) {
        // Point to point rather than a gather: a rank the render ended without (--silent-rank) may
        // be stopped, and a collective would wait for it. Its counts are left at zero.
        constexpr int kCountsTag = 7301;
        const std::array<std::uint64_t, 2> mine{counts.samples, counts.rays};
        if (world.rank() != 0) {
            world.send(0, kCountsTag, mine.data(), static_cast<int>(mine.size()));  // small: eager
        } else {
            all_counts.assign(static_cast<std::size_t>(world.size()), pt::RenderCounts{});
            all_counts[0] = counts;
            const auto& left = report.left_behind;
            for (int rank = 1; rank < world.size(); ++rank) {
                if (std::find(left.begin(), left.end(), rank) != left.end())
                    continue;
                std::array<std::uint64_t, 2> theirs{};
                world.recv(rank, kCountsTag, theirs.data(), static_cast<int>(theirs.size()));
                all_counts[static_cast<std::size_t>(rank)] = {theirs[0], theirs[1]};
            }
        }
    }
    if (world.rank() == 0) {
        try {
            if (options.animated())
                emit_animation_outputs(options, animation, report, all_counts, world.size(), threads);
            else
                emit_outputs(options, image, report, all_counts, world.size(), threads);
        } catch (const pt::Error& e) {
            print_error(e.what());
            return kExitFailure;
        }
        if (!report.left_behind.empty())
            return end_without_left_behind(world, *transport, report, options);
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    // Full thread support unless --threading says otherwise: libwq then runs its coordinator on a
    // thread beside rank 0's worker (with less, between rank 0's rows). A bad level is reported by
    // the option parser below, once every rank can agree on the error.
    const auto level = wq::parse_threading(wq::threading_argument(argc, argv).value_or("multiple"),
                                           boost::mpi::threading::multiple);
    boost::mpi::environment env(argc, argv, level);
    const boost::mpi::communicator world;
#ifdef PT_WITH_SIM
    wq::sim::enable_auto_strategy();  // --strategy auto simulates its candidates with wq::sim
#endif
    try {
        return run(world, argc, argv);
    } catch (const std::bad_alloc&) {
        print_error("Not enough memory for an image of this size.");
    } catch (const std::exception& e) {
        print_error(e.what());
    }
    // A failure on one rank only must not leave the others waiting for it.
    if (world.size() > 1)
        env.abort(kExitFailure);
    return kExitFailure;
}
