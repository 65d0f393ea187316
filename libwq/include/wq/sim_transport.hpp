#pragma once
/// @file
/// libwq in a discrete-event simulator: wq::SimTransport runs the very same strategy code over SimGrid
/// (S4U), each rank an actor on a host of a simulated platform, so that a strategy can be tried at
/// thousands of ranks on one core. Part of the optional library wq::sim (CMake option
/// WQ_WITH_SIMGRID), built only where SimGrid 3.32 or later is found.
/// @code
///   wq::sim::Config config;                       // a cluster of P one-core hosts, 10 us, 10 Gb/s
///   const wq::sim::Result result = wq::sim::run(config, 64, [&](wq::Transport& transport, int rank) {
///       wq::map(transport, 10000, [](std::size_t item) {
///           wq::sim::compute(1e-3);               // the item costs 1 ms at the nominal speed
///           return item;
///       });
///   });
///   std::printf("makespan %.6f s\n", result.makespan_s);
/// @endcode
///
/// What is simulated: the body's cost (wq::sim::compute(), on the rank's host, so host speeds
/// matter), every message's transfer through the platform's links with its real size in bytes, the
/// per-message CPU cost of sending and receiving (MessageCost, charged on the sending and the
/// receiving rank), and every wait of libwq: its clock (wq/detail/clock.hpp) reads simulated time and
/// its sleeps and yields pass simulated time (WaitCost), so no real time leaks into item timings, the
/// adaptive policies or the reports' wall times. What is not: the CPU time of libwq's own code
/// between messages (free in the simulation; MessageCost is where it is charged) and RankStats::cpu_s
/// and peak_rss_bytes, which stay the real process's.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <wq/error.hpp>
#include <wq/transport.hpp>

namespace wq {

namespace sim {

class World;
struct Envelope;

/// The CPU cost of one message, charged as simulated time on the actor that sends or receives it:
/// what an MPI library and libwq's encoding spend per message beyond the wire time. The defaults are
/// rough figures for Open MPI over shared memory on a 2-core virtual machine (a small message's round
/// trip 1.2-1.9 us, a copy at ~10 GB/s), meant to be fitted to measurements of MpiTransport.
struct MessageCost {
    double send_s = 1e-6;             ///< Per message sent, on the sender, before it leaves.
    double receive_s = 1e-6;          ///< Per message taken out of a mailbox, on the receiver.
    double per_byte_s = 1e-10;        ///< Per payload byte, on each of the two sides (copying, encoding).
    double probe_s = 0.0;             ///< Per look into an empty mailbox (MPI_Iprobe: 43-74 ns here).
    std::uint64_t header_bytes = 64;  ///< Added to the payload's size on the wire (envelope, tag).
};

/// How libwq's waits pass in simulated time (wq::detail::Clock's sleep_for() and yield()).
struct WaitCost {
    /// What one yield takes: libwq's back-off yields for the first microseconds of a wait, and
    /// under simulation a yield must let time pass or such a wait would never end.
    double yield_s = 1e-6;
    /// Added to every sleep: a real sleep wakes late (Linux's default timer slack is 50 us).
    double sleep_overshoot_s = 50e-6;
};

/// A rank that stops for a while, as a process under SIGSTOP or on a paused node: from `at_s` for
/// `duration_s` simulated seconds its actor is suspended, so it computes, sends and takes nothing (its
/// item in progress resumes where it stopped; messages sent to it still arrive in its mailboxes, as
/// into a stopped process's MPI buffers). An infinite duration is a dead rank: it never continues,
/// and the simulation ends without it once every other rank has returned.
struct Stall {
    int rank = 0;           ///< The rank that stops.
    double at_s = 0.0;      ///< When, in simulated seconds since the start; >= 0.
    double duration_s = 0;  ///< For how long; > 0, or infinity for a dead rank.
};

/// A rank whose items cost `factor` times more than at its host's speed (a rank that shares its core).
struct Slowdown {
    int rank = 0;         ///< The slow rank.
    double factor = 1.0;  ///< compute(s) takes s x factor on it; >= 1.
};

/// How messages cross the simulated network.
enum class Network {
    /// SimGrid's flows: the transfers in flight on a link share its bandwidth fairly (max-min), and
    /// every transfer's start and end re-solves that sharing. Faithful, and what SimGrid validates;
    /// but a link that thousands of transfers share at once (rank 0's, when every rank's results go
    /// there) makes each event cost in proportion to them.
    sharing,
    /// Each host link of the default cluster is a queue served at its bandwidth, one message after
    /// the other: a message leaves its sender's link when the ones before it have, crosses the
    /// latency, and ends on the receiver's link when those before it have ended. Alone on its path
    /// it takes latency + size / bandwidth, as with `sharing`; on a saturated link the bytes still
    /// drain at the link's bandwidth, first come first served instead of all at once. No SimGrid
    /// transfer is made, so the cost of an event no longer grows with the messages in flight. Only
    /// for the default cluster (no platform_file). docs/SIMULATION.md compares the two.
    fifo,
};

/// The simulated machine and the cost model of a run.
struct Config {
    /// A SimGrid platform file (XML). Empty: a cluster of one one-core host per rank built from the
    /// fields below. With a file, rank r runs on the r-th host in the file's order (modulo the host
    /// count: ranks then share hosts), and compute() charges seconds x nominal_flops on it. Only the
    /// first simulation of a process can load a file (SimGrid 3.32 crashes on a second).
    std::string platform_file;
    /// The default cluster's one-way latency between two hosts, in seconds (half on each host's link).
    double latency_s = 10e-6;
    /// The default cluster's bandwidth of each host's link, in bytes per second (10 Gb/s).
    double bandwidth_Bps = 1.25e9;
    /// How messages cross the network (Network says what each models).
    Network network = Network::sharing;
    /// The nominal host speed in flop/s: compute(s) executes s x nominal_flops on the rank's host.
    double nominal_flops = 1e9;
    /// The default cluster's spread of host speeds: host r runs at nominal_flops x (1 + spread x u_r)
    /// with u_r uniform in [-1, 1), drawn from `seed`; 0 (the default) gives identical hosts. [0, 1).
    double speed_spread = 0.0;
    /// The seed of the speed spread.
    std::uint64_t seed = 1;
    /// The default cluster's host speeds as factors of nominal_flops, one per rank (host r runs at
    /// nominal_flops x host_speeds[r]), each > 0 and finite; when not empty it replaces speed_spread.
    /// For a machine whose ranks' speeds were measured (strategy "auto", wq/sim_choose.hpp).
    std::vector<double> host_speeds;
    /// Per-message CPU costs.
    MessageCost message;
    /// The costs of libwq's waits.
    WaitCost wait;
    /// A run whose simulated time passes this many seconds is stopped with wq::sim::SimulationError
    /// (a protocol that never ends would otherwise wait forever in simulated time).
    double time_limit_s = 1e6;
    /// SimGrid configuration items ("name:value", as after --cfg=), applied after libwq's own:
    /// network/model:CM02 (plain latency + size / bandwidth, no TCP corrections) and quiet logs.
    std::vector<std::string> simgrid_config;
    /// Ranks that stop for a while or for good (at most one stall of a rank at a time: stalls of one
    /// rank must not overlap). Rank 0, which coordinates, may stall but not die.
    std::vector<Stall> stalls;
    /// Ranks whose items cost more (one entry per rank at most).
    std::vector<Slowdown> slowdowns;
};

/// What the simulator saw of one rank.
struct RankResult {
    int rank = 0;                         ///< The rank.
    std::string host;                     ///< The host it ran on.
    double host_flops = 0.0;              ///< That host's speed.
    double end_s = 0.0;                   ///< Simulated time at which the rank's function returned.
    double compute_s = 0.0;               ///< Simulated time in compute().
    double messaging_s = 0.0;             ///< Simulated time charged for its messages (MessageCost).
    std::uint64_t messages_sent = 0;      ///< Messages it sent.
    std::uint64_t bytes_sent = 0;         ///< Their payload bytes (without MessageCost::header_bytes).
    std::uint64_t messages_received = 0;  ///< Messages it took out of its mailboxes.
    std::uint64_t bytes_received = 0;     ///< Their payload bytes.
    double stalled_s = 0.0;               ///< Simulated time it spent stopped (Config::stalls).
    bool dead = false;                    ///< It died (an infinite stall) before its function returned.
};

/// What a simulation gave.
struct Result {
    /// The latest RankResult::end_s of a rank that returned: simulated time from start to end (dead
    /// ranks never return and do not count).
    double makespan_s = 0.0;
    std::vector<RankResult> ranks;  ///< Indexed by rank.
};

/// A simulation that could not be set up or run: a bad platform, a time limit reached.
class SimulationError : public Error {
public:
    using Error::Error;
};

/// Runs `rank_main(transport, rank)` for each of `ranks` >= 1 ranks as SimGrid actors, one per host,
/// each with its own SimTransport, until all have returned; returns what the simulator measured.
/// Within rank_main, libwq's clock is the simulated one. If rank functions throw, the lowest such
/// rank's exception is rethrown after the simulation has ended. Throws SimulationError if the
/// platform cannot be built or the time limit is reached, wq::ConfigError for invalid Config values.
/// SimGrid allows one simulation at a time in a process: call it from one thread, never from
/// inside rank_main. Simulated times of a second run in the same process can differ from the
/// first's in their last bits (SimGrid's clock goes on from where the first run stopped); runs in
/// separate processes give identical results.
Result run(const Config& config, int ranks, const std::function<void(Transport&, int)>& rank_main);

/// Inside rank_main: lets the calling rank compute for `seconds` at Config::nominal_flops, on its
/// host (a host twice as fast takes half as long). The body of a simulated item calls it.
void compute(double seconds_at_nominal_speed);

/// Inside rank_main: the current simulated time, in seconds since the start of the run.
[[nodiscard]] double now_s();

}  // namespace sim

/// The Transport of one simulated rank (made by wq::sim::run()). Each rank has two SimGrid mailboxes
/// (coordinator, worker) of which its actor is the permanent receiver, so messages flow as soon as
/// they are sent (eager, as MPI's small messages). A send is a detached put of the payload's size plus
/// MessageCost::header_bytes, after MessageCost::send_s + per_byte_s x size on the sender; the
/// transport owns the bytes until they are taken. SimGrid hands a mailbox's messages over in the
/// order they were sent, so per-sender FIFO holds (a large message still in flight at the head of a
/// mailbox holds back the ones behind it until it lands: head-of-line blocking of one transfer at
/// most). try_receive() takes a message only once its transfer has ended and passes no simulated time
/// but the receive cost (or MessageCost::probe_s when there is nothing); receive_for() looks with
/// libwq's back-off, as MpiTransport does, in simulated time. With Config::network fifo the messages
/// wait in the world's queues instead, each taken from the time its arrival was computed. One thread only:
/// supports_threads() is false, so rank 0's coordinator runs inline (or `dedicated`).
class SimTransport final : public Transport {
public:
    /// Rank `rank` of `world`; made by wq::sim::run() inside the rank's actor.
    SimTransport(sim::World& world, int rank);

    [[nodiscard]] int rank() const override { return _rank; }
    [[nodiscard]] int size() const override;
    [[nodiscard]] bool supports_threads() const override { return false; }
    void send(int dest, Mailbox box, int tag, Bytes payload) override;
    [[nodiscard]] std::optional<Message> try_receive(Mailbox box) override;
    [[nodiscard]] std::optional<Message> receive_for(Mailbox box, std::chrono::microseconds timeout) override;
    /// Nothing to wait for: a sent message is the network's at once (eager), the sender holds nothing.
    void flush() override {}
    /// Nothing to wait for, as flush().
    void wait_for_sends_below(std::size_t /*bytes*/) override {}
    [[nodiscard]] std::uint64_t messages_sent() const override;

private:
    // Network::fifo: queues `envelope` for `dest`'s mailbox `box` at its arrival time.
    void enqueue(int dest, std::size_t box, sim::Envelope* envelope, std::uint64_t wire_bytes);
    // The first message of mailbox `box` that has arrived in full, or null.
    [[nodiscard]] sim::Envelope* take_arrived(std::size_t box);

    sim::World& _world;
    int _rank;
};

}  // namespace wq
