#pragma once
// Rendering over MPI ranks with libwq: the image's rows are libwq's items, a chunk of rows is rendered
// by the rank's OpenMP threads, and the rows stream to rank 0, which alone holds the framebuffer.

#include <optional>

#include <pt/framebuffer.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>

#include <wq/options.hpp>
#include <wq/stats.hpp>
#include <wq/testing.hpp>
#include <wq/transport.hpp>

namespace pt::app {

/// Renders `settings` on every rank of `transport` with the libwq strategy of `options`; each rank
/// uses `threads` OpenMP threads and is made as slow as `heterogeneity` says. Collective. Rank 0
/// returns the image, the other ranks nothing; `report` receives the run's statistics. Throws what
/// wq::map_to() throws.
std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report);

/// render_distributed(), adding the camera samples and rays this rank traced to `counts`.
std::optional<Framebuffer> render_distributed(wq::Transport& transport, const Scene& scene,
                                              const RenderSettings& settings, const wq::Options& options,
                                              const wq::testing::Heterogeneity& heterogeneity, int threads,
                                              wq::RunReport& report, RenderCounts& counts);

}  // namespace pt::app
