#pragma once
// The --stats file: one JSON object per rank.

#include <string>
#include <vector>

#include <pt/packet_integrator.hpp>

#include <wq/stats.hpp>

namespace pt::app {

/// The report as a JSON array with one object per rank: rank, items, chunks, busy_s, idle_s,
/// messages, peak_rss_bytes and wall_s (the render phase on that rank), and from `counts` (indexed by
/// rank) the camera samples and rays that rank traced.
std::string stats_json(const wq::RunReport& report, const std::vector<RenderCounts>& counts);

}  // namespace pt::app
