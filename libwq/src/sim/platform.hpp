#pragma once
// Internal: the simulated machine of a run: the default cluster, or a SimGrid platform file.

#include <vector>

#include <simgrid/s4u.hpp>

#include <wq/sim_transport.hpp>

namespace wq::sim {

/// Builds the platform of `config` into the engine (which must exist and have none yet) and returns
/// the host of each of `ranks` ranks. Throws SimulationError if a file has no hosts.
std::vector<simgrid::s4u::Host*> build_platform(const Config& config, int ranks);

/// The speed factor of host `rank` of the default cluster: Config::host_speeds[rank] if given, else
/// 1 + spread x u, u uniform in [-1, 1) drawn from (seed, rank).
double speed_factor(const Config& config, int rank);

}  // namespace wq::sim
