#pragma once
// The --stats file: one JSON object per rank.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <pt/packet_integrator.hpp>

#include <wq/stats.hpp>

namespace pt::app {

/// What --stats says of an animation.
struct FrameStats {
    std::size_t frames = 0;                ///< Frames rendered.
    std::size_t frames_in_flight_max = 0;  ///< The most frames rank 0 held at once.
};

/// The report as a JSON array with one object per rank: rank, items, chunks, busy_s, idle_s,
/// messages, peak_rss_bytes and wall_s (the render phase on that rank), and from `counts` (indexed by
/// rank) the camera samples and rays that rank traced. For an animation, rank 0's entry also gives
/// `frames` and `frames_in_flight_max`, the most frames rank 0 held at once.
std::string stats_json(const wq::RunReport& report, const std::vector<RenderCounts>& counts,
                       std::optional<FrameStats> frames = std::nullopt);

}  // namespace pt::app
