#pragma once
// Internal: Config::stalls carried out. One daemon actor suspends each stalled rank's actor at its
// stall's start and resumes it at its end; a dead rank (an infinite stall) is suspended and made a
// daemon itself, so that SimGrid kills it once every rank that can still return has returned, and
// the simulation ends without it.

#include "world.hpp"

namespace wq::sim {

/// Starts the actor that carries out world.config().stalls (none if there are none); after every
/// rank's actor exists.
void start_stalls(World& world);

}  // namespace wq::sim
