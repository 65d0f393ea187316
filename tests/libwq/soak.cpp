// The soak: many seeded in-process runs with every strategy, chunk policy and coordinator placement,
// random item counts (0..5000), rank counts (1..32), message sizes, prefetch depths, master_worker's
// group sizes and per-item delays. Each run must deliver every item exactly once, each result to its
// own slot with the value its item computes, count every item in the report, and end: a watchdog ends
// the program with the run's parameters if a run takes longer than --watchdog seconds. Run k's
// parameters come from (--seed, k) alone, so a failing run is repeated with --first k --runs 1.
//
//   wq_soak [--runs 10000] [--seed 1] [--first 0] [--watchdog 120] [--max-ranks 32] [--max-items 5000]
//
// Exit status 0: every run right; 1: a run was wrong or hung (what and which on stderr); 2: bad usage.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <wq/wq.hpp>

namespace {

// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014):
// a run's random choices, from (seed, run, draw) alone.
std::uint64_t mix(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31U);
}

class Draws {
public:
    Draws(std::uint64_t seed, std::uint64_t run) : _state(mix(seed ^ mix(run))) {}
    std::uint64_t next() { return _state = mix(_state); }
    // Uniform in lo..hi (inclusive).
    std::size_t between(std::size_t lo, std::size_t hi) {
        return lo + static_cast<std::size_t>(next() % (hi - lo + 1));
    }

private:
    std::uint64_t _state;
};

struct RunSpec {
    std::uint64_t run = 0;
    int ranks = 1;
    std::size_t items = 0;
    std::string strategy;
    std::string chunk;
    int prefetch = 1;
    wq::CoordinatorMode mode = wq::CoordinatorMode::automatic;
    bool threads = true;  // the transport allows two threads (else the coordinator runs inline)
    std::size_t max_message_bytes = 1 << 20;
    std::size_t grain = 1;
    bool range_body = false;
    std::uint64_t delay_key = 0;
    int delay_permille = 0;  // items that sleep, per thousand
    int max_delay_us = 0;
    int group_size = 0;  // master_worker's Options::group_size
    bool reissue = true;  // Options::reissue

    [[nodiscard]] std::string describe() const {
        return "run " + std::to_string(run) + ": " + std::to_string(ranks) + " ranks, " +
               std::to_string(items) + " items, " + strategy + " " + chunk + ", prefetch " +
               std::to_string(prefetch) + ", coordinator " + std::string(wq::coordinator_mode_name(mode)) +
               (threads ? "" : " (one thread)") + ", messages " + std::to_string(max_message_bytes) +
               " B, grain " + std::to_string(grain) + (range_body ? ", range body" : ", item body") +
               ", delays " + std::to_string(delay_permille) + "/1000 up to " + std::to_string(max_delay_us) +
               " us" + (group_size > 1 ? ", groups of " + std::to_string(group_size) : "") +
               (reissue ? ", reissue" : ", no reissue");
    }
};

RunSpec draw_run(std::uint64_t seed, std::uint64_t run, int max_ranks, std::size_t max_items) {
    Draws d(seed, run);
    RunSpec s;
    s.run = run;
    s.ranks = static_cast<int>(d.between(1, static_cast<std::size_t>(max_ranks)));
    // Small counts (0, 1, fewer items than ranks) are where the edge cases are: a quarter of the runs.
    s.items = d.between(0, 3) == 0 ? d.between(0, 40) : d.between(0, max_items);
    const auto strategies = wq::strategy_names();
    s.strategy = strategies[d.between(0, strategies.size() - 1)];
    const int workers_if_dedicated = s.ranks - 1;
    switch (d.between(0, 5)) {
        case 0:
            s.mode = wq::CoordinatorMode::automatic;
            break;
        case 1:
            s.mode = wq::CoordinatorMode::thread;
            break;
        case 2:
            s.mode = wq::CoordinatorMode::inline_;
            break;
        case 3:
            s.mode = wq::CoordinatorMode::automatic;
            s.threads = false;  // MPI below THREAD_MULTIPLE: inline, and enforced by the transport
            break;
        default:
            s.mode = s.ranks >= 2 ? wq::CoordinatorMode::dedicated : wq::CoordinatorMode::automatic;
    }
    const int workers = s.mode == wq::CoordinatorMode::dedicated ? workers_if_dedicated : s.ranks;
    const char* fixed[] = {"ss", "gss", "tss", "fac2", "awf-b", "awf-c", "af"};
    switch (d.between(0, 8)) {
        case 0:
            s.chunk = "fixed:" + std::to_string(d.between(1, 64));
            break;
        case 1: {
            s.chunk = "wf:";
            for (int w = 0; w < workers; ++w)
                s.chunk += (w == 0 ? "" : ",") + std::to_string(d.between(1, 4));
            break;
        }
        default:
            s.chunk = fixed[d.between(0, 6)];
    }
    s.prefetch = static_cast<int>(d.between(0, 3));
    s.max_message_bytes = std::size_t{1} << d.between(10, 20);
    s.grain = d.between(1, 4) == 1 ? d.between(1, 50) : 1;
    s.range_body = d.between(0, 2) == 0;
    s.delay_key = d.next();
    s.delay_permille = static_cast<int>(d.between(0, 3) == 0 ? d.between(0, 50) : 0);
    s.max_delay_us = static_cast<int>(d.between(0, 300));
    // Half of master_worker's runs in groups of 2-5, drawn from the delays' key so that every other
    // parameter of a run stays what the same seed drew before groups existed.
    if (s.strategy == "master_worker" && mix(s.delay_key ^ 0x9e0f5ULL) % 2 == 0)
        s.group_size = 2 + static_cast<int>(mix(s.delay_key ^ 0x6a09ULL) % 4);
    // Re-issue of outstanding work in three runs of four, drawn the same way.
    s.reissue = mix(s.delay_key ^ 0x7e155ULL) % 4 != 0;
    return s;
}

// What item `i` computes: a function of the item alone, so a result in the wrong slot shows.
std::uint64_t value_of(std::size_t item) { return mix(item * 0x2545f4914f6cdd1dULL + 17); }

// Checks one run; returns what was wrong, or nothing.
std::string soak_one(const RunSpec& spec) {
    std::vector<std::atomic<int>> computed(spec.items);
    std::vector<int> delivered(spec.items, 0);
    std::vector<std::uint64_t> slots(spec.items, 0);
    std::size_t reported = 0;
    std::string problem;
    wq::Options options;
    options.strategy = spec.strategy;
    options.chunk = spec.chunk;
    options.prefetch = spec.prefetch;
    options.coordinator = spec.mode;
    options.max_message_bytes = spec.max_message_bytes;
    options.grain = spec.grain;
    options.seed = spec.run;
    options.group_size = spec.group_size;
    options.reissue = spec.reissue;
    const auto delay = [&](std::size_t item) {
        const std::uint64_t h = mix(spec.delay_key ^ item);
        if (spec.delay_permille > 0 && static_cast<int>(h % 1000) < spec.delay_permille)
            std::this_thread::sleep_for(
                std::chrono::microseconds((h >> 20U) % static_cast<std::uint64_t>(spec.max_delay_us + 1)));
    };
    const auto item_body = [&](std::size_t item) {
        computed[item].fetch_add(1, std::memory_order_relaxed);
        delay(item);
        return value_of(item);
    };
    const auto range_body = [&](wq::Range range) {
        std::vector<std::uint64_t> out;
        out.reserve(range.count);
        for (std::size_t item = range.first; item < range.end(); ++item)
            out.push_back(item_body(item));
        return out;
    };
    try {
        wq::run_in_process(
            spec.ranks,
            [&](wq::Transport& transport) {
                const auto sink = [&](std::size_t item,
                                      std::uint64_t&& value) {  // rank 0, one call at a time
                    ++delivered[item];
                    slots[item] = value;
                };
                const wq::RunReport report =
                    spec.range_body ? wq::map_to(transport, spec.items, range_body, sink, options)
                                    : wq::map_to(transport, spec.items, item_body, sink, options);
                if (transport.rank() == 0) {
                    for (const auto& rank : report.ranks)
                        reported += rank.items - rank.duplicate_items;  // each item delivered once
                }
            },
            spec.threads);
    } catch (const std::exception& e) {
        return std::string("the run threw: ") + e.what();
    }
    for (std::size_t item = 0; item < spec.items; ++item) {
        // With re-issue an item may be computed twice (delivered once); without, exactly once.
        if (spec.reissue ? computed[item].load() < 1 : computed[item].load() != 1)
            return "item " + std::to_string(item) + " was computed " + std::to_string(computed[item].load()) +
                   " times";
        if (delivered[item] != 1)
            return "item " + std::to_string(item) + " was delivered " + std::to_string(delivered[item]) +
                   " times";
        if (slots[item] != value_of(item))
            return "item " + std::to_string(item) + "'s slot holds another item's result";
    }
    if (reported != spec.items)
        return "the report counts " + std::to_string(reported) + " items of " + std::to_string(spec.items);
    return problem;
}

[[noreturn]] void usage(const std::string& why) {
    std::fprintf(stderr,
                 "wq_soak: %s\nusage: wq_soak [--runs N] [--seed S] [--first K] [--watchdog SECONDS] "
                 "[--max-ranks P] [--max-items N]\n",
                 why.c_str());
    std::exit(2);
}

std::uint64_t number(const char* flag, const char* text) {
    try {
        std::size_t used = 0;
        const std::uint64_t value = std::stoull(text, &used);
        if (used != std::string(text).size())
            throw std::invalid_argument(text);
        return value;
    } catch (const std::exception&) {
        usage(std::string(flag) + " needs a non-negative integer, not '" + text + "'");
    }
}

}  // namespace

int main(int argc, char** argv) {
    std::uint64_t runs = 10000;
    std::uint64_t seed = 1;
    std::uint64_t first = 0;
    std::uint64_t watchdog_s = 120;
    std::uint64_t max_ranks = 32;
    std::uint64_t max_items = 5000;
    for (int i = 1; i < argc; ++i) {
        const std::string flag = argv[i];
        if (i + 1 >= argc)
            usage(flag + " needs a value");
        const std::uint64_t value = number(flag.c_str(), argv[++i]);
        if (flag == "--runs")
            runs = value;
        else if (flag == "--seed")
            seed = value;
        else if (flag == "--first")
            first = value;
        else if (flag == "--watchdog")
            watchdog_s = value;
        else if (flag == "--max-ranks")
            max_ranks = value;
        else if (flag == "--max-items")
            max_items = value;
        else
            usage("unknown option " + flag);
    }
    if (max_ranks < 1 || max_ranks > 64)
        usage("--max-ranks must be from 1 to 64");
    if (watchdog_s < 1)
        usage("--watchdog must be at least 1 second");

    // The watchdog: a run that does not end in time is a hang; say which and stop everything.
    std::mutex mutex;
    std::condition_variable progress;
    std::uint64_t current = first;
    bool finished = false;
    std::string current_spec;
    std::thread watchdog([&] {
        std::unique_lock lock(mutex);
        while (!finished) {
            const std::uint64_t watched = current;
            if (!progress.wait_for(lock, std::chrono::seconds(watchdog_s),
                                   [&] { return finished || current != watched; })) {
                std::fprintf(stderr, "wq_soak: HANG: %s did not end within %llu s\n", current_spec.c_str(),
                             static_cast<unsigned long long>(watchdog_s));
                std::fflush(stderr);
                std::_Exit(1);
            }
        }
    });

    const auto start = std::chrono::steady_clock::now();
    std::uint64_t items = 0;
    std::uint64_t by_strategy[6] = {};
    const auto names = wq::strategy_names();
    int status = 0;
    for (std::uint64_t run = first; run < first + runs; ++run) {
        const RunSpec spec = draw_run(seed, run, static_cast<int>(max_ranks), max_items);
        {
            const std::lock_guard lock(mutex);
            current = run;
            current_spec = spec.describe();
        }
        progress.notify_all();
        const std::string problem = soak_one(spec);
        if (!problem.empty()) {
            std::fprintf(stderr, "wq_soak: FAILED: %s: %s (seed %llu)\n", spec.describe().c_str(),
                         problem.c_str(), static_cast<unsigned long long>(seed));
            status = 1;
            break;
        }
        items += spec.items;
        for (std::size_t k = 0; k < names.size(); ++k)
            by_strategy[k] += names[k] == spec.strategy ? 1 : 0;
    }
    {
        const std::lock_guard lock(mutex);
        finished = true;
    }
    progress.notify_all();
    watchdog.join();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("wq_soak: %s: runs %llu..%llu (seed %llu), %llu items in all, %.1f s; runs per strategy:",
                status == 0 ? "all right" : "stopped at a failure", static_cast<unsigned long long>(first),
                static_cast<unsigned long long>(first + runs - 1), static_cast<unsigned long long>(seed),
                static_cast<unsigned long long>(items), seconds);
    for (std::size_t k = 0; k < names.size(); ++k)
        std::printf(" %s %llu", names[k].c_str(), static_cast<unsigned long long>(by_strategy[k]));
    std::printf("\n");
    return status;
}
