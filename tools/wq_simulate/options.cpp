// wq_simulate's command line (Boost.Program_options, as the path tracer's).

#include "options.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <string_view>

#include <boost/program_options.hpp>

#include <wq/auto_strategy.hpp>
#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>
#include <wq/strategy.hpp>

#include "item_costs.hpp"

namespace po = boost::program_options;

namespace wq_simulate {
namespace {

po::options_description describe() {
    po::options_description description(
        "wq_simulate: libwq's strategies over SimGrid, on simulated ranks and hosts.\nOptions");
    auto add = description.add_options();
    add("help", "print this help and exit");
    add("ranks", po::value<int>()->value_name("P"), "simulated ranks, one per host (1 to 65536; default 4)");
    add("strategy", po::value<std::string>()->value_name("NAME"),
        "static_block, static_cyclic, random, master_worker, work_stealing, adaptive, or auto: a first "
        "run of the default records the costs, strategy auto chooses on them (speeds estimated from "
        "the map), the choice runs, and its makespan is compared with the prediction (default "
        "master_worker)");
    add("chunk", po::value<std::string>()->value_name("POLICY"),
        "master_worker's chunk policy: ss, fixed:K, mfsc, gss, tss, fac2, wf:W0,W1,..., awf, awf-b, awf-c, "
        "awf-d, awf-e or af "
        "(default awf-c)");
    add("prefetch", po::value<int>()->value_name("N"), "master_worker's requests in flight (default 1)");
    add("grain", po::value<int>()->value_name("N"), "static_block's items per call (default 1)");
    add("group-size", po::value<int>()->value_name("G"),
        "master_worker: groups of G ranks, each served by a sub-master on its first rank, which takes "
        "batches from rank 0 (0 or 1: one master, the default)");
    add("coordinator", po::value<std::string>()->value_name("MODE"),
        "auto or inline (rank 0 coordinates between its items; the simulated transport has one thread) or "
        "dedicated (rank 0 only coordinates); default auto");
    add("costs", po::value<std::string>()->value_name("FILE.csv"),
        "the items' costs from the path tracer's --costs output (item,rank,seconds: one item per line)");
    add("cost-model", po::value<std::string>()->value_name("MODEL"),
        "instead of --costs: uniform:MEAN, normal:MEAN,SD (cut at 0), exponential:MEAN (seconds), or "
        "measured-rows:FILE (a --costs file's rows, each split into --tiles items); default uniform:0.001");
    add("items", po::value<std::size_t>()->value_name("N"), "items of a drawn cost model (default 100000)");
    add("tiles", po::value<int>()->value_name("T"), "measured-rows: items per row (default 1)");
    add("seed", po::value<std::uint64_t>()->value_name("N"),
        "seed of the cost model's draws, the random strategy and work_stealing's victims (default 1)");
    add("result-bytes", po::value<std::size_t>()->value_name("B"),
        "bytes of each item's result (default 1536: a 64-pixel tile of three doubles; 24 x width for an "
        "image row)");
    add("platform", po::value<std::string>()->value_name("FILE.xml"),
        "a SimGrid platform file; rank r runs on its r-th host (default: a cluster of P one-core hosts, "
        "10 us latency, 10 Gb/s links)");
    add("speed-spread", po::value<double>()->value_name("S"),
        "default cluster: host speeds uniform in [1-S, 1+S) times nominal (0 <= S < 1; default 0)");
    add("speed-seed", po::value<std::uint64_t>()->value_name("N"), "seed of --speed-spread (default 1)");
    add("latency", po::value<double>()->value_name("SECONDS"),
        "default cluster: one-way latency (default 1e-05)");
    add("bandwidth", po::value<double>()->value_name("BYTES/S"),
        "default cluster: link bandwidth (default 1.25e9)");
    add("network", po::value<std::string>()->value_name("sharing|fifo"),
        "default cluster: how messages cross the links: sharing (SimGrid's fair sharing, the default) "
        "or fifo (each host link a queue served at its bandwidth; far faster with thousands of "
        "messages in flight, docs/SIMULATION.md compares them)");
    add("send-overhead", po::value<double>()->value_name("SECONDS"),
        "CPU time per message sent (default 1e-06)");
    add("receive-overhead", po::value<double>()->value_name("SECONDS"),
        "CPU time per message received (default 1e-06)");
    add("per-byte", po::value<double>()->value_name("SECONDS"),
        "CPU time per payload byte on each side (default 1e-10)");
    add("sleep-overshoot", po::value<double>()->value_name("SECONDS"),
        "how late a sleep of libwq's back-off wakes (default 5e-05)");
    add("time-limit", po::value<double>()->value_name("SECONDS"),
        "stop a run that passes this simulated time (default 1e6)");
    add("cfg", po::value<std::vector<std::string>>()->value_name("NAME:VALUE"),
        "a SimGrid setting (as its --cfg=; repeatable), e.g. network/model:LV08 (default CM02)");
    add("stall", po::value<std::vector<std::string>>()->value_name("RANK:AT:DURATION"),
        "rank RANK stops (computes, sends and receives nothing) from AT for DURATION simulated seconds; "
        "DURATION inf: the rank dies at AT (repeatable; rank 0 may stall but not die)");
    add("slow", po::value<std::vector<std::string>>()->value_name("RANK:FACTOR"),
        "rank RANK's items cost FACTOR >= 1 times more (repeatable, once per rank)");
    add("reissue", po::value<std::string>()->value_name("on|off"),
        "re-issue of outstanding work to idle ranks (Options::reissue; default on)");
    add("silent-rank-s", po::value<double>()->value_name("SECONDS"),
        "once every result is in, end the run without ranks silent this long (Options::silent_rank_s, "
        "simulated; default 2)");
    add("json", "print one JSON object with the results on stdout instead of text");
    add("ranks-csv", po::value<std::string>()->value_name("FILE.csv"),
        "also write one line per rank: its end, compute and messaging times (simulated s), messages "
        "sent and received, the items and chunks it computed, and its time from go to done");
    return description;
}

// Boost 1.74 replaces a placeholder in its error texts by the argument until none is left, so an
// argument holding one would never end its error message (the path tracer's fuzzer found it).
void refuse_placeholders(int argc, const char* const* argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view word = argv[i];
        for (const std::string_view placeholder :
             {"%canonical_option%", "%option%", "%original_token%", "%value%", "%prefix%"}) {
            if (word.find(placeholder) != std::string_view::npos)
                throw UsageError("the argument '" + std::string(word) + "' is not valid.");
        }
    }
}

template <class T>
T get(const po::variables_map& vm, const char* name, T fallback) {
    return vm.count(name) != 0 ? vm[name].as<T>() : fallback;
}

double seconds(const po::variables_map& vm, const char* name, double fallback) {
    const double value = get(vm, name, fallback);
    if (!std::isfinite(value) || value < 0.0)
        throw UsageError(std::string("--") + name + " must be a number >= 0.");
    return value;
}

// A number of a --stall or --slow value: the whole field, finite unless `infinite_ok` allows "inf".
double parse_field(std::string_view text, const std::string& option, const std::string& value,
                   bool infinite_ok) {
    if (infinite_ok && text == "inf")
        return std::numeric_limits<double>::infinity();
    double number = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), number);
    if (text.empty() || error != std::errc{} || end != text.data() + text.size() || !std::isfinite(number))
        throw UsageError("--" + option + " " + value + ": '" + std::string(text) + "' is not a number.");
    return number;
}

int parse_rank(std::string_view text, const std::string& option, const std::string& value, int ranks) {
    int rank = -1;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), rank);
    if (text.empty() || error != std::errc{} || end != text.data() + text.size() || rank < 0 ||
        rank >= ranks) {
        throw UsageError("--" + option + " " + value + ": the rank must be from 0 to " +
                         std::to_string(ranks - 1) + ", not '" + std::string(text) + "'.");
    }
    return rank;
}

std::vector<std::string_view> fields_of(std::string_view text) {
    std::vector<std::string_view> fields;
    for (;;) {
        const auto at = text.find(':');
        fields.push_back(text.substr(0, at));
        if (at == std::string_view::npos)
            return fields;
        text.remove_prefix(at + 1);
    }
}

std::vector<wq::sim::Stall> parse_stalls(const std::vector<std::string>& values, int ranks) {
    std::vector<wq::sim::Stall> stalls;
    for (const std::string& value : values) {
        const std::vector<std::string_view> fields = fields_of(value);
        if (fields.size() != 3)
            throw UsageError("--stall " + value + " is not RANK:AT:DURATION (e.g. 3:0.5:inf).");
        wq::sim::Stall stall;
        stall.rank = parse_rank(fields[0], "stall", value, ranks);
        stall.at_s = parse_field(fields[1], "stall", value, false);
        stall.duration_s = parse_field(fields[2], "stall", value, true);
        if (stall.at_s < 0.0)
            throw UsageError("--stall " + value + ": the stall must start at a time >= 0.");
        if (!(stall.duration_s > 0.0))
            throw UsageError("--stall " + value +
                             ": the stall must last more than 0 seconds (inf: the rank dies).");
        if (stall.rank == 0 && std::isinf(stall.duration_s))
            throw UsageError("--stall " + value +
                             ": rank 0 coordinates the run and cannot die (give it a finite stall).");
        for (const wq::sim::Stall& other : stalls) {
            if (other.rank == stall.rank && stall.at_s < other.at_s + other.duration_s &&
                other.at_s < stall.at_s + stall.duration_s) {
                throw UsageError("--stall " + value + " overlaps another stall of rank " +
                                 std::to_string(stall.rank) + ".");
            }
        }
        stalls.push_back(stall);
    }
    return stalls;
}

std::vector<wq::sim::Slowdown> parse_slowdowns(const std::vector<std::string>& values, int ranks) {
    std::vector<wq::sim::Slowdown> slowdowns;
    for (const std::string& value : values) {
        const std::vector<std::string_view> fields = fields_of(value);
        if (fields.size() != 2)
            throw UsageError("--slow " + value + " is not RANK:FACTOR (e.g. 1:20).");
        wq::sim::Slowdown slow;
        slow.rank = parse_rank(fields[0], "slow", value, ranks);
        slow.factor = parse_field(fields[1], "slow", value, false);
        if (!(slow.factor >= 1.0))
            throw UsageError("--slow " + value + ": the factor must be at least 1.");
        for (const wq::sim::Slowdown& other : slowdowns) {
            if (other.rank == slow.rank)
                throw UsageError("--slow " + value + ": rank " + std::to_string(slow.rank) +
                                 " is slowed twice.");
        }
        slowdowns.push_back(slow);
    }
    return slowdowns;
}

}  // namespace

std::optional<Options> parse_options(int argc, const char* const* argv) {
    refuse_placeholders(argc, argv);
    const po::options_description description = describe();
    po::variables_map vm;
    try {
        po::store(po::command_line_parser(argc, argv).options(description).run(), vm);
        po::notify(vm);
    } catch (const po::error& e) {
        std::string text = e.what();
        if (!text.empty())
            text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
        throw UsageError(text + ".");
    }
    if (vm.count("help") != 0) {
        std::cout << description << '\n';
        return std::nullopt;
    }
    Options options;
    options.ranks = get(vm, "ranks", options.ranks);
    if (options.ranks < 1 || options.ranks > 65536)
        throw UsageError("--ranks must be from 1 to 65536.");
    options.strategy = get(vm, "strategy", options.strategy);
    options.chunk = get(vm, "chunk", options.chunk);
    options.coordinator = get(vm, "coordinator", options.coordinator);
    options.seed = get(vm, "seed", options.seed);
    try {
        options.wq.strategy = options.strategy == wq::auto_strategy_name
                                  ? wq::Strategy(options.strategy)
                                  : wq::Strategy(wq::parse_strategy(options.strategy));
        options.wq.coordinator = wq::parse_coordinator_mode(options.coordinator);
        (void)wq::make_chunk_policy(options.chunk, options.ranks);
    } catch (const wq::ConfigError& e) {
        throw UsageError(e.what());
    }
    options.wq.chunk = options.chunk;
    options.wq.prefetch = get(vm, "prefetch", options.wq.prefetch);
    if (options.wq.prefetch < 0)
        throw UsageError("--prefetch must be >= 0.");
    const int grain = get(vm, "grain", 1);
    if (grain < 1)
        throw UsageError("--grain must be >= 1.");
    options.wq.grain = static_cast<std::size_t>(grain);
    options.wq.group_size = get(vm, "group-size", 0);
    if (options.wq.group_size < 0)
        throw UsageError("--group-size must be >= 0.");
    if (options.wq.group_size > 1 && options.wq.strategy != wq::StrategyKind::master_worker &&
        !options.wq.strategy.is_auto())
        throw UsageError("--group-size needs --strategy master_worker (or auto), whose master it splits.");
    options.wq.seed = options.seed;
    if (options.wq.coordinator == wq::CoordinatorMode::dedicated && options.ranks < 2)
        throw UsageError("--coordinator dedicated needs at least 2 ranks.");

    if (vm.count("costs") != 0 && vm.count("cost-model") != 0)
        throw UsageError("give --costs or --cost-model, not both.");
    if (vm.count("costs") != 0)
        options.costs_file = vm["costs"].as<std::string>();
    options.cost_model = get(vm, "cost-model", options.cost_model);
    if ((options.costs_file || is_measured_rows(options.cost_model)) && vm.count("items") != 0)
        throw UsageError("--items is for drawn cost models; a cost file says how many items there are.");
    options.items = get(vm, "items", options.items);
    if (options.items > (std::size_t{1} << 32U))
        throw UsageError("--items must be at most 2^32.");
    options.tiles = get(vm, "tiles", options.tiles);
    if (options.tiles < 1 || options.tiles > 65536)
        throw UsageError("--tiles must be from 1 to 65536.");
    if (options.tiles != 1 && !is_measured_rows(options.cost_model))
        throw UsageError("--tiles goes with --cost-model measured-rows:FILE.");
    options.result_bytes = get(vm, "result-bytes", options.result_bytes);
    if (options.result_bytes > (std::size_t{1} << 26U))
        throw UsageError("--result-bytes must be at most 64 MiB.");

    wq::sim::Config& sim = options.sim;
    if (vm.count("platform") != 0) {
        sim.platform_file = vm["platform"].as<std::string>();
        if (options.wq.strategy.is_auto())
            throw UsageError(
                "--strategy auto simulates several runs, and only the first simulation of a "
                "process can load --platform; use the default cluster.");
        std::error_code error;
        if (!std::filesystem::is_regular_file(sim.platform_file, error))
            throw UsageError("the platform file " + sim.platform_file + " is not a readable file.");
        for (const char* cluster_only : {"speed-spread", "latency", "bandwidth", "network"}) {
            if (vm.count(cluster_only) != 0)
                throw UsageError(std::string("--") + cluster_only +
                                 " is for the default cluster, not with --platform.");
        }
    }
    sim.speed_spread = get(vm, "speed-spread", sim.speed_spread);
    if (!(sim.speed_spread >= 0.0 && sim.speed_spread < 1.0))
        throw UsageError("--speed-spread must be at least 0 and below 1.");
    sim.seed = get(vm, "speed-seed", sim.seed);
    sim.latency_s = seconds(vm, "latency", sim.latency_s);
    sim.bandwidth_Bps = get(vm, "bandwidth", sim.bandwidth_Bps);
    if (!(sim.bandwidth_Bps > 0.0 && std::isfinite(sim.bandwidth_Bps)))
        throw UsageError("--bandwidth must be a number of bytes per second above 0.");
    const std::string network = get(vm, "network", std::string("sharing"));
    if (network == "fifo")
        sim.network = wq::sim::Network::fifo;
    else if (network != "sharing")
        throw UsageError("--network is '" + network + "'; expected sharing or fifo.");
    sim.message.send_s = seconds(vm, "send-overhead", sim.message.send_s);
    sim.message.receive_s = seconds(vm, "receive-overhead", sim.message.receive_s);
    sim.message.per_byte_s = seconds(vm, "per-byte", sim.message.per_byte_s);
    sim.wait.sleep_overshoot_s = seconds(vm, "sleep-overshoot", sim.wait.sleep_overshoot_s);
    sim.time_limit_s = get(vm, "time-limit", sim.time_limit_s);
    if (!(sim.time_limit_s > 0.0))
        throw UsageError("--time-limit must be above 0 seconds.");
    if (vm.count("cfg") != 0)
        sim.simgrid_config = vm["cfg"].as<std::vector<std::string>>();
    if (vm.count("stall") != 0)
        sim.stalls = parse_stalls(vm["stall"].as<std::vector<std::string>>(), options.ranks);
    if (vm.count("slow") != 0)
        sim.slowdowns = parse_slowdowns(vm["slow"].as<std::vector<std::string>>(), options.ranks);
    const std::string reissue = get(vm, "reissue", std::string("on"));
    if (reissue != "on" && reissue != "off")
        throw UsageError("--reissue must be on or off, not '" + reissue + "'.");
    options.wq.reissue = reissue == "on";
    options.wq.silent_rank_s = get(vm, "silent-rank-s", options.wq.silent_rank_s);
    if (!(options.wq.silent_rank_s > 0.0 && std::isfinite(options.wq.silent_rank_s)))
        throw UsageError("--silent-rank-s must be a number of seconds above 0.");
    options.json = vm.count("json") != 0;
    if (vm.count("ranks-csv") != 0)
        options.ranks_csv = vm["ranks-csv"].as<std::string>();
    return options;
}

}  // namespace wq_simulate
