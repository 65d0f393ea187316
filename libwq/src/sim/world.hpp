#pragma once
// Internal: the shared state of one simulation (wq/sim_transport.hpp): the configuration, each rank's
// host and mailboxes, what the simulator counts per rank, and the messages in flight, which the world
// owns until a receiver takes them (or the simulation ends).

#include <array>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include <simgrid/s4u.hpp>

#include <wq/sim_transport.hpp>

namespace wq::sim {

/// A message on its way: what SimGrid carries from the sender's put to the receiver's get.
struct Envelope {
    int source = -1;
    int tag = 0;
    Bytes payload;
};

/// Network::fifo: a message that ends on its receiver's link at `at_s` (world time).
struct Arrival {
    double at_s = 0.0;
    Envelope* envelope = nullptr;
};

/// One rank of the simulation.
struct SimRank {
    simgrid::s4u::Host* host = nullptr;
    std::array<simgrid::s4u::Mailbox*, 2> boxes{};  // indexed by wq::Mailbox
    std::array<std::size_t, 2> queued{};            // messages sent to each mailbox and not yet taken
    std::array<std::uint64_t, 2> sends{};           // messages ever sent to each mailbox
    // Network::fifo: each mailbox's messages by arrival time (not SimGrid's mailboxes), and when
    // the host link's two directions are free again.
    std::array<std::deque<Arrival>, 2> arrivals;
    double up_free_s = 0.0;
    double down_free_s = 0.0;
    // Signalled on every send to the mailbox; made by the rank's SimTransport (inside its actor).
    std::array<simgrid::s4u::ConditionVariablePtr, 2> sent;
    std::array<simgrid::s4u::MutexPtr, 2> sent_mutex;
    RankResult result;
    std::exception_ptr failure;
    simgrid::s4u::ActorPtr actor;  // its actor, for Config::stalls to suspend and resume
    // Network::sharing: the messages sent to it while it is suspended, sent on when it goes on.
    // SimGrid suspends a transfer that starts while its receiver is suspended, and resuming the
    // receiver does not resume it (found as a rank that never saw those messages; stalls.cpp).
    struct Held {
        std::size_t box = 0;
        Envelope* envelope = nullptr;
        std::uint64_t wire_bytes = 0;
    };
    std::vector<Held> held_while_stalled;
    double slowdown = 1.0;         // Config::slowdowns: compute(s) takes s x slowdown on it
    bool returned = false;         // its function has returned (a stall that comes later is moot)
};

class World {
public:
    World(const Config& config, int ranks);
    ~World();
    World(const World&) = delete;
    World& operator=(const World&) = delete;

    [[nodiscard]] const Config& config() const noexcept { return _config; }
    [[nodiscard]] int size() const noexcept { return static_cast<int>(_ranks.size()); }
    [[nodiscard]] SimRank& rank(int r) { return _ranks[static_cast<std::size_t>(r)]; }

    /// The rank of the calling actor (set by run() when it starts the actor).
    [[nodiscard]] int current_rank() const;
    void bind_actor(aid_t pid, int rank);

    /// Simulated seconds since the world's start.
    [[nodiscard]] double now_s() const { return simgrid::s4u::Engine::get_clock() - _origin_s; }
    void set_origin(double origin_s) { _origin_s = origin_s; }

    /// Lets `seconds` of simulated time pass on the calling actor; stops the simulation if that
    /// passes Config::time_limit_s.
    void pass(double seconds);

    /// Waits until a message is sent to `box` of `rank` (the calling actor's), that is until
    /// SimRank::sends passes `seen`, or simulated time reaches `until_s`; true if one was.
    bool wait_for_send(int rank, std::size_t box, std::uint64_t seen, double until_s);

    /// A new message in flight, owned by the world until take() or the end.
    Envelope* make_envelope(int source, int tag, Bytes payload);
    /// The receiver takes a message's ownership.
    std::unique_ptr<Envelope> take(Envelope* envelope);

    /// Set once the time limit was reached (the simulation was stopped).
    [[nodiscard]] bool timed_out() const noexcept { return _timed_out; }

private:
    Config _config;
    std::vector<SimRank> _ranks;
    std::vector<int> _rank_of_pid;
    std::unordered_set<Envelope*> _in_flight;
    double _origin_s = 0.0;
    bool _timed_out = false;
};

/// The world of the simulation in progress (one at a time per process), or null.
World* active_world() noexcept;
void set_active_world(World* world) noexcept;

}  // namespace wq::sim
