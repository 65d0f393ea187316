// Stalled and dead ranks (Config::stalls): a rank stopped as a process under SIGSTOP is, by
// suspending its actor, so that its activity in progress (an item, a wait) stops where it is and
// goes on where it stopped.

#include "stalls.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sg4 = simgrid::s4u;

namespace wq::sim {
namespace {

struct StallEvent {
    double at_s = 0.0;
    int rank = 0;
    bool stop = true;  // false: the rank goes on
    bool dead = false;
};

std::vector<StallEvent> events_of(const std::vector<Stall>& stalls) {
    std::vector<StallEvent> events;
    for (const Stall& stall : stalls) {
        const bool dead = std::isinf(stall.duration_s);
        events.push_back({stall.at_s, stall.rank, true, dead});
        if (!dead)
            events.push_back({stall.at_s + stall.duration_s, stall.rank, false, false});
    }
    // A rank's end of one stall comes before the start of its next at the same time (stable order:
    // a stop and a go of different ranks at one time keep the order they were given in).
    std::stable_sort(events.begin(), events.end(), [](const StallEvent& a, const StallEvent& b) {
        if (a.at_s != b.at_s)
            return a.at_s < b.at_s;
        return !a.stop && b.stop;
    });
    return events;
}

}  // namespace

void start_stalls(World& world) {
    if (world.config().stalls.empty())
        return;
    sg4::Host* host = world.rank(0).host;
    sg4::ActorPtr controller = sg4::Actor::create("wq-stalls", host, [&world] {
        std::vector<double> stopped_at(static_cast<std::size_t>(world.size()), -1.0);
        for (const StallEvent& event : events_of(world.config().stalls)) {
            if (event.at_s > world.now_s())
                sg4::this_actor::sleep_for(event.at_s - world.now_s());
            SimRank& rank = world.rank(event.rank);
            double& since = stopped_at[static_cast<std::size_t>(event.rank)];
            if (rank.returned)
                continue;  // it finished before the stall
            if (event.stop) {
                rank.actor->suspend();
                since = world.now_s();
                if (event.dead) {
                    rank.result.dead = true;
                    rank.result.end_s = since;
                    rank.actor->daemonize();  // killed once the ranks that can return have returned
                }
            } else if (since >= 0.0) {
                rank.result.stalled_s += world.now_s() - since;
                since = -1.0;
                rank.actor->resume();
                // What was sent to it meanwhile (a stopped process's kernel takes it in): SimGrid
                // would have suspended those transfers for good, so they were held, and start now,
                // from this actor's host (rank 0's), in the order they were sent. They arrive a
                // transfer time after the stall's end instead of at it.
                for (const SimRank::Held& held : rank.held_while_stalled)
                    rank.boxes[held.box]->put_init(held.envelope, held.wire_bytes)->detach();
                rank.held_while_stalled.clear();
                // Wake its waits so that it looks into its mailboxes again, as a continued process's
                // poll does.
                for (const simgrid::s4u::ConditionVariablePtr& sent : rank.sent) {
                    if (sent)
                        sent->notify_all();
                }
            }
        }
    });
    // It must not keep the simulation going once the ranks are done, nor count as one of them.
    controller->daemonize();
}

}  // namespace wq::sim
