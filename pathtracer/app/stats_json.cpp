#include "stats_json.hpp"

#include <nlohmann/json.hpp>

namespace pt::app {

std::string stats_json(const wq::RunReport& report, const std::vector<RenderCounts>& counts,
                       std::optional<FrameStats> frames) {
    nlohmann::json ranks = nlohmann::json::array();
    for (const wq::RankStats& r : report.ranks) {
        const auto i = static_cast<std::size_t>(r.rank);
        const RenderCounts c = i < counts.size() ? counts[i] : RenderCounts{};
        ranks.push_back({{"rank", r.rank},
                         {"items", r.items},
                         {"chunks", r.chunks},
                         {"busy_s", r.busy_s},
                         {"idle_s", r.idle_s},
                         {"messages", r.messages},
                         {"result_bytes", r.result_bytes},
                         {"largest_message_bytes", r.largest_message_bytes},
                         {"peak_rss_bytes", r.peak_rss_bytes},
                         {"wall_s", r.wall_s},
                         {"cpu_s", r.cpu_s},
                         {"samples", c.samples},
                         {"rays", c.rays},
                         {"reissued_items", r.reissued_items},
                         {"duplicate_items", r.duplicate_items}});
    }
    // Where rank 0's coordinator ran, and what it cost, with rank 0's entry.
    if (!ranks.empty()) {
        ranks[0]["coordinator"] = std::string(wq::coordinator_mode_name(report.coordinator));
        ranks[0]["coordinator_cpu_s"] = report.coordinator_cpu_s;
        ranks[0]["coordinator_thread_cpu_s"] = report.coordinator_thread_cpu_s;
        ranks[0]["replayed_items"] = report.replayed_items;  // rows taken from --checkpoint (--resume)
        ranks[0]["left_behind"] = report.left_behind;        // ranks the render ended without
        if (frames) {
            ranks[0]["frames"] = frames->frames;
            ranks[0]["frames_in_flight_max"] = frames->frames_in_flight_max;
        }
    }
    return ranks.dump(2) + "\n";
}

}  // namespace pt::app
