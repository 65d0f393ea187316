#include "distributed.hpp"

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include <omp.h>

#include <wq/run.hpp>

namespace pt::app {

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
    const auto width = static_cast<std::size_t>(settings.width);
    std::optional<Framebuffer> image;
    if (transport.rank() == 0)
        image.emplace(settings.width, settings.height);

    // A chunk's rows are shared by the rank's threads in pieces of a row, dynamically, so that even a
    // one-row chunk keeps every thread busy. Every piece is its own slot, so the order in which the
    // threads finish does not touch a bit of the result.
    validate(settings);  // nothing may throw inside the parallel region
    constexpr int piece_px = 32;
    const int pieces_per_row = threads > 1 ? (settings.width + piece_px - 1) / piece_px : 1;
    const int piece_width = threads > 1 ? piece_px : settings.width;
    const auto render_chunk = [&](wq::Range rows) {
        std::vector<std::vector<Vec3>> out(rows.count, std::vector<Vec3>(width));
        const long pieces = static_cast<long>(rows.count) * pieces_per_row;
        // Integer counts: their sum does not depend on which thread rendered what.
        std::uint64_t samples = 0;
        std::uint64_t rays = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1) reduction(+ : samples, rays)
        for (long k = 0; k < pieces; ++k) {
            const auto row = static_cast<std::size_t>(k / pieces_per_row);
            const int first_x = static_cast<int>(k % pieces_per_row) * piece_width;
            const int count = std::min(piece_width, settings.width - first_x);
            RenderCounts piece;
            render_pixels(scene, settings, static_cast<int>(rows.first + row), first_x,
                          std::span<Vec3>(out[row]).subspan(static_cast<std::size_t>(first_x),
                                                            static_cast<std::size_t>(count)),
                          piece);
            samples += piece.samples;
            rays += piece.rays;
        }
        counts += RenderCounts{samples, rays};  // chunks run one at a time on a rank's worker
        return out;
    };
    const auto store_row = [&](std::size_t row, std::vector<Vec3>&& pixels) {
        std::copy(pixels.begin(), pixels.end(), image->row(static_cast<int>(row)).begin());
    };
    report = wq::map_to(transport, static_cast<std::size_t>(settings.height),
                        wq::testing::with_heterogeneity(render_chunk, heterogeneity, transport.rank()),
                        store_row, options);
    return image;
}

}  // namespace pt::app
