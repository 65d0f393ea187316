#include "distributed.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include <omp.h>
#include <pt/motion.hpp>

#include <wq/run.hpp>

namespace pt::app {
namespace {

/// Renders items first_frame * height.. of `frames` frames (item = (frame - first_frame) * height +
/// row) with `settings` on every rank and hands each row, encoded at `precision`, to `sink` on rank 0.
void render_items(wq::Transport& transport, const Scene& scene, const RenderSettings& settings,
                  int first_frame, int frames, const wq::Options& options,
                  const wq::testing::Heterogeneity& heterogeneity, int threads, RowPrecision precision,
                  wq::RunReport& report, RenderCounts& counts, const RowSink& sink) {
    const auto width = static_cast<std::size_t>(settings.width);
    const auto height = static_cast<std::size_t>(settings.height);

    // A chunk's rows are shared by the rank's threads in pieces of a row, dynamically, so that even a
    // one-row chunk keeps every thread busy. Every piece is its own slot, so the order in which the
    // threads finish does not touch a bit of the result.
    validate(settings);  // nothing may throw inside the parallel region
    constexpr int kPiecePx = 32;
    const int pieces_per_row = threads > 1 ? (settings.width + kPiecePx - 1) / kPiecePx : 1;
    const int piece_width = threads > 1 ? kPiecePx : settings.width;
    // Rows at full precision are rendered a block at a time and encoded at once, so that what a
    // rank holds besides the encoded rows is one block: when rows travel as digests alone, libwq
    // hands a range body whole chunks (it sizes its calls by the result bytes), and a chunk of
    // full-precision rows could be tens of MB. About 1 MiB a block, and at least one row.
    constexpr std::size_t kBlockBytes = std::size_t{1} << 20;
    const std::size_t block_rows = std::max<std::size_t>(1, kBlockBytes / (width * sizeof(Vec3)));
    const auto render_chunk = [&](wq::Range items) {
        std::vector<std::vector<std::uint8_t>> encoded(items.count);
        std::vector<std::vector<Vec3>> block(std::min(items.count, block_rows), std::vector<Vec3>(width));
        // Integer counts: their sum does not depend on which thread rendered what.
        std::uint64_t samples = 0;
        std::uint64_t rays = 0;
        // A chunk may span frames: each frame's rows with that frame's scene and random numbers.
        for (std::size_t done = 0; done < items.count;) {
            const std::size_t first = items.first + done;
            const std::size_t rows = std::min({items.count - done, height - first % height, block_rows});
            RenderSettings frame_settings = settings;
            frame_settings.frame = first_frame + static_cast<int>(first / height);
            const std::optional<Scene> posed =
                scene.motions.empty() ? std::nullopt
                                      : std::optional<Scene>(scene_at_frame(scene, frame_settings.frame));
            const Scene& frame_scene = posed ? *posed : scene;
            const long pieces = static_cast<long>(rows) * pieces_per_row;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1) reduction(+ : samples, rays)
            for (long k = 0; k < pieces; ++k) {
                const auto slot = static_cast<std::size_t>(k / pieces_per_row);
                const int row = static_cast<int>((first + slot) % height);
                const int first_x = static_cast<int>(k % pieces_per_row) * piece_width;
                const int count = std::min(piece_width, settings.width - first_x);
                RenderCounts piece;
                render_pixels(
                    frame_scene, frame_settings, row, first_x,
                    std::span<Vec3>(block[slot])
                        .subspan(static_cast<std::size_t>(first_x), static_cast<std::size_t>(count)),
                    piece);
                samples += piece.samples;
                rays += piece.rays;
            }
            // Each row leaves the rank at the precision the output needs, with its full-precision digest.
            for (std::size_t slot = 0; slot < rows; ++slot)
                encoded[done + slot] = encode_row(block[slot], precision);
            done += rows;
        }
        counts += RenderCounts{samples, rays};  // chunks run one at a time on a rank's worker
        return encoded;
    };
    report = wq::map_to(transport, static_cast<std::size_t>(frames) * height,
                        wq::testing::with_heterogeneity(render_chunk, heterogeneity, transport.rank()), sink,
                        options);
}

}  // namespace

std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report) {
    RenderCounts counts;
    return render_distributed(transport, scene, settings, options, heterogeneity, threads, report, counts);
}

std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report, RenderCounts& counts) {
    std::optional<ImageAssembler> rows = render_distributed_rows(
        transport, scene, settings, options, heterogeneity, threads, RowPrecision::linear64, report, counts);
    if (!rows)
        return std::nullopt;
    return rows->linear();
}

std::optional<ImageAssembler> render_distributed_rows(wq::Transport& transport, const Scene& scene,
                                                      const RenderSettings& settings,
                                                      const wq::Options& options,
                                                      const wq::testing::Heterogeneity& heterogeneity,
                                                      int threads, RowPrecision precision,
                                                      wq::RunReport& report, RenderCounts& counts) {
    std::optional<ImageAssembler> image;
    if (transport.rank() == 0)
        image.emplace(settings.width, settings.height, precision);
    const auto store_row = [&](std::size_t row, std::vector<std::uint8_t>&& encoded) {
        image->add_row(static_cast<int>(row), encoded);
    };
    // One frame: settings.frame's.
    render_items(transport, scene, settings, settings.frame, 1, options, heterogeneity, threads, precision,
                 report, counts, store_row);
    return image;
}

void render_frames_distributed(wq::Transport& transport, const Scene& scene, const RenderSettings& settings,
                               int frames, const wq::Options& options,
                               const wq::testing::Heterogeneity& heterogeneity, int threads,
                               RowPrecision precision, wq::RunReport& report, RenderCounts& counts,
                               const RowSink& sink) {
    render_items(transport, scene, settings, 0, frames, options, heterogeneity, threads, precision, report,
                 counts, sink);
}

}  // namespace pt::app
