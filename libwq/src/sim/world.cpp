// The shared state of one simulation: ranks, their actors, the messages in flight, the time limit.

#include "world.hpp"

#include <string>

namespace sg4 = simgrid::s4u;

namespace wq::sim {
namespace {

World* current = nullptr;  // one SimGrid engine per process, so one world at a time

}  // namespace

World* active_world() noexcept { return current; }
void set_active_world(World* world) noexcept { current = world; }

World::World(const Config& config, int ranks) : _config(config), _ranks(static_cast<std::size_t>(ranks)) {}

World::~World() {
    // Messages nobody took (a run that ended with an error): SimGrid never frees a detached put's data.
    for (Envelope* envelope : _in_flight)
        delete envelope;
}

int World::current_rank() const {
    const auto pid = static_cast<std::size_t>(sg4::this_actor::get_pid());
    if (pid >= _rank_of_pid.size() || _rank_of_pid[pid] < 0)
        throw Error("wq::sim: called outside the actor of a simulated rank");
    return _rank_of_pid[pid];
}

void World::bind_actor(aid_t pid, int rank) {
    const auto index = static_cast<std::size_t>(pid);
    if (index >= _rank_of_pid.size())
        _rank_of_pid.resize(index + 1, -1);
    _rank_of_pid[index] = rank;
}

void World::pass(double seconds) {
    if (now_s() + seconds > _config.time_limit_s) {
        // Nothing a rank does could end the run now: stop every actor (they unwind), and let run()
        // report it.
        _timed_out = true;
        sg4::Actor::kill_all();
        sg4::this_actor::exit();
    }
    if (seconds > 0.0)
        sg4::this_actor::sleep_for(seconds);
}

bool World::wait_for_send(int rank_index, std::size_t box, std::uint64_t seen, double until_s) {
    SimRank& r = rank(rank_index);
    const std::unique_lock lock(*r.sent_mutex[box]);
    while (r.sends[box] == seen) {
        const double left_s = until_s - now_s();
        if (left_s <= 0.0)
            return false;
        (void)r.sent[box]->wait_for(lock, left_s);
    }
    return true;
}

Envelope* World::make_envelope(int source, int tag, Bytes payload) {
    auto envelope = std::make_unique<Envelope>(Envelope{source, tag, std::move(payload)});
    _in_flight.insert(envelope.get());
    return envelope.release();
}

std::unique_ptr<Envelope> World::take(Envelope* envelope) {
    _in_flight.erase(envelope);
    return std::unique_ptr<Envelope>(envelope);
}

}  // namespace wq::sim
