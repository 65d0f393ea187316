// wq::sim::run(): one SimGrid engine, the platform, one actor per rank with its SimTransport, and
// libwq's clock turned to simulated time while the engine runs.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <xbt/log.h>

#include <wq/detail/clock.hpp>
#include <wq/sim_transport.hpp>

#include "platform.hpp"
#include "stalls.hpp"
#include "world.hpp"

namespace sg4 = simgrid::s4u;

namespace wq::sim {
namespace {

// libwq's clock under simulation: SimGrid's clock, and waits that pass simulated time on the calling
// actor (wq/detail/clock.hpp). Plain functions, as the clock source holds function pointers.
std::chrono::nanoseconds simulated_now() {
    return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(sg4::Engine::get_clock() * 1e9)));
}
void simulated_sleep(std::chrono::nanoseconds length) {
    World& world = *active_world();
    world.pass(1e-9 * static_cast<double>(length.count()) + world.config().wait.sleep_overshoot_s);
}
void simulated_yield() {
    World& world = *active_world();
    world.pass(world.config().wait.yield_s);
}
constexpr detail::ClockSource kSimulatedClock{simulated_now, simulated_sleep, simulated_yield};

void validate(const Config& config, int ranks) {
    const auto check = [](bool ok, const std::string& what) {
        if (!ok)
            throw ConfigError("wq::sim: " + what);
    };
    check(ranks >= 1, "a simulation needs at least one rank, not " + std::to_string(ranks));
    check(config.latency_s >= 0.0 && std::isfinite(config.latency_s), "the latency must be >= 0 seconds");
    check(config.bandwidth_Bps > 0.0 && std::isfinite(config.bandwidth_Bps), "the bandwidth must be > 0");
    check(config.nominal_flops > 0.0 && std::isfinite(config.nominal_flops), "the nominal speed must be > 0");
    check(config.speed_spread >= 0.0 && config.speed_spread < 1.0, "the speed spread must be in [0, 1)");
    check(config.host_speeds.empty() || config.host_speeds.size() == static_cast<std::size_t>(ranks),
          "host_speeds needs one speed per rank (" + std::to_string(ranks) + "), not " +
              std::to_string(config.host_speeds.size()));
    for (const double speed : config.host_speeds)
        check(speed > 0.0 && std::isfinite(speed), "every host speed must be > 0 and finite");
    const MessageCost& m = config.message;
    check(m.send_s >= 0.0 && m.receive_s >= 0.0 && m.per_byte_s >= 0.0 && m.probe_s >= 0.0,
          "message costs must be >= 0");
    check(config.wait.yield_s > 0.0, "a yield must take some time (WaitCost::yield_s > 0)");
    check(config.wait.sleep_overshoot_s >= 0.0, "the sleep overshoot must be >= 0");
    check(config.time_limit_s > 0.0, "the time limit must be > 0");
    check(config.network == Network::sharing || config.platform_file.empty(),
          "the fifo network models the default cluster's host links; a platform file (" +
              config.platform_file + ") needs the sharing network");
    std::vector<std::vector<const Stall*>> stalls_of(static_cast<std::size_t>(std::max(ranks, 0)));
    for (const Stall& stall : config.stalls) {
        const std::string who = "the stall of rank " + std::to_string(stall.rank);
        check(stall.rank >= 0 && stall.rank < ranks, "a stall of rank " + std::to_string(stall.rank) +
                                                         ", which is not in a run of " +
                                                         std::to_string(ranks) + " ranks");
        check(stall.at_s >= 0.0 && std::isfinite(stall.at_s), who + " must start at a time >= 0");
        check(stall.duration_s > 0.0 && !std::isnan(stall.duration_s),
              who + " must last > 0 seconds (infinity: a dead rank)");
        check(stall.rank != 0 || std::isfinite(stall.duration_s),
              "rank 0 coordinates the run and cannot be dead (its stall must end)");
        for (const Stall* other : stalls_of[static_cast<std::size_t>(stall.rank)]) {
            const bool apart =
                stall.at_s >= other->at_s + other->duration_s || other->at_s >= stall.at_s + stall.duration_s;
            check(apart, "two stalls of rank " + std::to_string(stall.rank) + " overlap");
        }
        stalls_of[static_cast<std::size_t>(stall.rank)].push_back(&stall);
    }
    std::vector<bool> slowed(static_cast<std::size_t>(std::max(ranks, 0)), false);
    for (const Slowdown& slow : config.slowdowns) {
        check(slow.rank >= 0 && slow.rank < ranks, "a slowdown of rank " + std::to_string(slow.rank) +
                                                       ", which is not in a run of " + std::to_string(ranks) +
                                                       " ranks");
        check(slow.factor >= 1.0 && std::isfinite(slow.factor),
              "the slowdown of rank " + std::to_string(slow.rank) + " must be a factor >= 1");
        check(!slowed[static_cast<std::size_t>(slow.rank)],
              "rank " + std::to_string(slow.rank) + " is given two slowdowns");
        slowed[static_cast<std::size_t>(slow.rank)] = true;
    }
}

// The engine with libwq's settings: quiet logs (errors reach the caller as exceptions), and the
// network model without TCP corrections, so that a message takes latency + size / bandwidth.
// SimGrid's configuration is the process's and cannot change once its models exist: the first run
// applies it, later runs must ask for the same.
std::unique_ptr<sg4::Engine> make_engine(const Config& config) {
    static std::optional<std::vector<std::string>> applied;  // the settings of the process's first run
    std::vector<std::string> settings{"network/model:CM02", "network/crosstraffic:0"};
    settings.insert(settings.end(), config.simgrid_config.begin(), config.simgrid_config.end());
    if (applied && *applied != settings)
        throw SimulationError("wq::sim: SimGrid's settings cannot change between simulations in one process");
    xbt_log_control_set("root.thres:critical");
    // SimGrid reads the contexts/ settings (how actors run: on switched stacks or on threads of
    // their own) once, as the engine starts: those go on its command line, the rest after it.
    std::vector<std::string> words{"wq-sim"};
    if (!applied) {
        for (const std::string& item : settings) {
            if (item.starts_with("contexts/"))
                words.push_back("--cfg=" + item);
        }
    }
    std::vector<char*> argv;
    for (std::string& word : words)
        argv.push_back(word.data());
    argv.push_back(nullptr);
    int argc = static_cast<int>(words.size());
    std::unique_ptr<sg4::Engine> engine;
    try {
        engine = std::make_unique<sg4::Engine>(&argc, argv.data());
    } catch (const std::exception& e) {
        throw SimulationError(std::string("wq::sim: bad SimGrid setting: ") + e.what());
    }
    if (!applied) {
        for (const std::string& item : settings) {
            if (item.starts_with("contexts/"))
                continue;  // given to the engine above
            try {
                sg4::Engine::set_config(item);
            } catch (const std::exception& e) {
                throw SimulationError("wq::sim: bad SimGrid setting '" + item + "': " + e.what());
            }
        }
        applied = settings;
    }
    return engine;
}

// Restores real time however run() ends.
struct SimulatedTime {
    explicit SimulatedTime(World& world) {
        set_active_world(&world);
        detail::set_clock_source(&kSimulatedClock);
    }
    ~SimulatedTime() {
        detail::set_clock_source(nullptr);
        set_active_world(nullptr);
    }
    SimulatedTime(const SimulatedTime&) = delete;
    SimulatedTime& operator=(const SimulatedTime&) = delete;
};

}  // namespace

Result run(const Config& config, int ranks, const std::function<void(Transport&, int)>& rank_main) {
    validate(config, ranks);
    if (active_world() != nullptr)
        throw SimulationError("wq::sim::run: a simulation is already running in this process");
    static int serial = 0;  // mailbox names of one run never meet another run's
    // SimGrid 3.32 crashes loading a platform file into a process's second engine (seen here).
    if (serial > 0 && !config.platform_file.empty()) {
        throw SimulationError(
            "wq::sim: a platform file can only be loaded by the first simulation of a process");
    }
    const std::string prefix = "wq" + std::to_string(serial++) + "-";

    // The world outlives the engine: SimGrid may still hold its envelopes while it shuts down.
    World world(config, ranks);
    std::unique_ptr<sg4::Engine> engine = make_engine(config);
    std::vector<sg4::Host*> hosts;
    try {
        hosts = build_platform(config, ranks);
    } catch (const SimulationError&) {
        throw;
    } catch (const std::exception& e) {
        throw SimulationError("wq::sim: cannot build the platform: " + std::string(e.what()));
    }
    world.set_origin(sg4::Engine::get_clock());

    for (int r = 0; r < ranks; ++r) {
        SimRank& rank = world.rank(r);
        rank.host = hosts[static_cast<std::size_t>(r)];
        rank.result.rank = r;
        rank.result.host = rank.host->get_name();
        rank.result.host_flops = rank.host->get_speed();
        for (const Slowdown& slow : config.slowdowns) {
            if (slow.rank == r)
                rank.slowdown = slow.factor;
        }
        for (std::size_t box = 0; box < 2; ++box)
            rank.boxes[box] = sg4::Mailbox::by_name(prefix + std::to_string(r) + (box == 0 ? "-c" : "-w"));
        sg4::ActorPtr actor =
            sg4::Actor::create("rank-" + std::to_string(r), rank.host, [&world, &rank_main, r] {
                SimRank& self = world.rank(r);
                try {
                    SimTransport transport(world, r);
                    rank_main(transport, r);
                } catch (const simgrid::ForcefulKillException&) {
                    throw;  // the time limit stopped the run: let SimGrid unwind the actor
                } catch (...) {
                    self.failure = std::current_exception();
                }
                self.result.end_s = world.now_s();
                self.returned = true;
                for (simgrid::s4u::Mailbox* box : self.boxes)
                    box->set_receiver(nullptr);
            });
        world.bind_actor(actor->get_pid(), r);
        rank.actor = actor;
        // Messages flow to the rank as soon as they are sent, before it asks for them (eager).
        for (simgrid::s4u::Mailbox* box : rank.boxes)
            box->set_receiver(actor);
    }

    start_stalls(world);

    {
        const SimulatedTime simulated(world);
        engine->run();
    }
    for (int r = 0; r < ranks; ++r)
        world.rank(r).actor = nullptr;  // before the engine that made them goes
    if (world.timed_out()) {
        std::string waiting;  // who kept the run going: a protocol that never ends, or a dead rank's work
        for (int r = 0; r < ranks; ++r) {
            const SimRank& rank = world.rank(r);
            if (!rank.returned)
                waiting +=
                    (waiting.empty() ? "" : ", ") + std::to_string(r) + (rank.result.dead ? " (dead)" : "");
        }
        throw SimulationError("wq::sim: the run passed its time limit of " +
                              std::to_string(config.time_limit_s) + " simulated seconds; ranks " + waiting +
                              " had not returned");
    }
    Result result;
    for (int r = 0; r < ranks; ++r) {
        SimRank& rank = world.rank(r);
        if (rank.failure)
            std::rethrow_exception(rank.failure);
        if (!rank.result.dead)
            result.makespan_s = std::max(result.makespan_s, rank.result.end_s);
    }
    for (int r = 0; r < ranks; ++r) {
        SimRank& rank = world.rank(r);
        if (rank.result.dead)  // stopped from its death to the end
            rank.result.stalled_s = std::max(0.0, result.makespan_s - rank.result.end_s);
        result.ranks.push_back(rank.result);
    }
    return result;
}

void compute(double seconds_at_nominal_speed) {
    World* world = active_world();
    if (world == nullptr)
        throw Error("wq::sim::compute: called outside a simulation");
    if (!(seconds_at_nominal_speed > 0.0))
        return;
    SimRank& rank = world->rank(world->current_rank());
    RankResult& me = rank.result;
    const double start_s = world->now_s();
    const double stalled_before_s = me.stalled_s;
    sg4::this_actor::execute(seconds_at_nominal_speed * rank.slowdown * world->config().nominal_flops);
    // A stall in the middle of the item is not time spent computing.
    me.compute_s += world->now_s() - start_s - (me.stalled_s - stalled_before_s);
}

double now_s() {
    const World* world = active_world();
    if (world == nullptr)
        throw Error("wq::sim::now_s: called outside a simulation");
    return world->now_s();
}

}  // namespace wq::sim
