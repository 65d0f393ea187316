#pragma once
// Rendering over MPI ranks with libwq: the image's rows (of every frame, for an animation) are libwq's
// items, a chunk of rows is rendered by the rank's OpenMP threads, and the rows stream to rank 0,
// which alone holds the image (or the frames in flight). A row travels as row_codec.hpp encodes it:
// its digest and its pixels at the precision the output needs.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <pt/framebuffer.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>

#include <wq/options.hpp>
#include <wq/stats.hpp>
#include <wq/testing.hpp>
#include <wq/transport.hpp>

#include "image_assembler.hpp"
#include "row_codec.hpp"

namespace pt::app {

/// Renders `settings` on every rank of `transport` with the libwq strategy of `options`; each rank
/// uses `threads` OpenMP threads and is made as slow as `heterogeneity` says. Collective. Rank 0
/// returns the image, bit for bit the serial render's (rows travel at RowPrecision::linear64), the
/// other ranks nothing; `report` receives the run's statistics. Throws what wq::map_to() throws.
std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report);

/// render_distributed(), adding the camera samples and rays this rank traced to `counts`.
std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report, RenderCounts& counts);

/// render_distributed() with rows travelling at `precision`: rank 0 returns the image as it can
/// be made from them (its checksum always that of the full-precision image), the other ranks nothing.
std::optional<ImageAssembler> render_distributed_rows(wq::Transport& transport, const Scene& scene,
                                                      const RenderSettings& settings,
                                                      const wq::Options& options,
                                                      const wq::testing::Heterogeneity& heterogeneity,
                                                      int threads, RowPrecision precision,
                                                      wq::RunReport& report, RenderCounts& counts);

/// Where rank 0 puts each row of an animation as it arrives: `item` is frame * height + row, `encoded`
/// the row as encode_row() made it.
using RowSink = std::function<void(std::size_t item, std::vector<std::uint8_t>&& encoded)>;

/// Renders frames 0..frames-1 of `scene` (posed for each frame by scene_at_frame(), with
/// RenderSettings::frame set to it; settings.frame itself is ignored) as one run of frames x height
/// items, item = frame * height + row, so that the strategy balances across frames. Collective. Rank
/// 0's `sink` receives every row once, encoded at `precision`, in no particular order; `report` the
/// run's statistics; this
/// rank's samples and rays are added to `counts`. Every pixel has the bits render_row() gives it for
/// that frame alone. Throws what wq::map_to() throws.
void render_frames_distributed(wq::Transport& transport, const Scene& scene, const RenderSettings& settings,
                               int frames, const wq::Options& options,
                               const wq::testing::Heterogeneity& heterogeneity, int threads,
                               RowPrecision precision, wq::RunReport& report, RenderCounts& counts,
                               const RowSink& sink);

}  // namespace pt::app
