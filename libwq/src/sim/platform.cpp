// The simulated machine: by default a star of one one-core host per rank, each on a private
// split-duplex link carrying half the one-way latency (so host to host is latency_s, over the two
// hosts' links), or the hosts of a SimGrid platform file in their declaration order.

#include "platform.hpp"

#include <algorithm>
#include <string>

#include <simgrid/kernel/routing/NetPoint.hpp>

#include "../util/splitmix64.hpp"

namespace sg4 = simgrid::s4u;

namespace wq::sim {

double speed_factor(const Config& config, int rank) {
    if (!config.host_speeds.empty())
        return config.host_speeds[static_cast<std::size_t>(rank)];
    const std::uint64_t bits =
        detail::splitmix64(config.seed ^ detail::splitmix64(static_cast<std::uint64_t>(rank)));
    const double u = static_cast<double>(bits >> 11U) * 0x1.0p-53;  // [0, 1)
    return 1.0 + config.speed_spread * (2.0 * u - 1.0);
}

namespace {

std::vector<sg4::Host*> default_cluster(const Config& config, int ranks) {
    sg4::NetZone* zone = sg4::create_star_zone("wq-cluster");
    std::vector<sg4::Host*> hosts;
    hosts.reserve(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r) {
        const std::string id = std::to_string(r);
        sg4::Host* host = zone->create_host("node-" + id, config.nominal_flops * speed_factor(config, r));
        sg4::Link* link = zone->create_split_duplex_link("link-" + id, config.bandwidth_Bps)
                              ->set_latency(config.latency_s / 2);
        // Up on sending, down on receiving; a host's messages to itself use no link (a memory copy,
        // charged by MessageCost alone).
        zone->add_route(host->get_netpoint(), nullptr, nullptr, nullptr,
                        {sg4::LinkInRoute(link, sg4::LinkInRoute::Direction::UP)}, true);
        hosts.push_back(host);
    }
    zone->seal();
    return hosts;
}

std::vector<sg4::Host*> file_hosts(const Config& config, int ranks) {
    sg4::Engine* engine = sg4::Engine::get_instance();
    engine->load_platform(config.platform_file);
    std::vector<sg4::Host*> all = engine->get_all_hosts();
    if (all.empty())
        throw SimulationError("the platform file " + config.platform_file + " declares no host");
    // get_all_hosts() is in hash order; the net points' ids follow the file's declaration order.
    std::sort(all.begin(), all.end(), [](const sg4::Host* a, const sg4::Host* b) {
        return a->get_netpoint()->id() < b->get_netpoint()->id();
    });
    std::vector<sg4::Host*> hosts;
    hosts.reserve(static_cast<std::size_t>(ranks));
    for (int r = 0; r < ranks; ++r)
        hosts.push_back(all[static_cast<std::size_t>(r) % all.size()]);
    return hosts;
}

}  // namespace

std::vector<sg4::Host*> build_platform(const Config& config, int ranks) {
    return config.platform_file.empty() ? default_cluster(config, ranks) : file_hosts(config, ranks);
}

}  // namespace wq::sim
