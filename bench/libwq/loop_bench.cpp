// The loop interface's cost against wq::map's (issue 25), under mpirun at 2 ranks:
//   mpirun -np 2 --bind-to none build/bench/libwq/wq_loop_bench --benchmark_out=loop.json
// - BM_LoopOverhead_<api>/<case>: 20000 empty items through wq::for_each (api map), wq::Loop (loop),
//   the C API's wq_loop_* (c_loop) and wq_map (c_map); us_per_chunk as in overhead_bench.cpp (a
//   run's wall time on rank 0 over the chunks computed, so each run's fixed cost is included).
// - BM_LoopOverheadInterleaved/<case>: the same four, each iteration running all of them in turn
//   (the figures to compare: a machine that drifts over seconds shifts them alike).
// - BM_ResultsInterleaved/<strategy>: wq::map_to against wq::Loop with 8-byte results, in turn, both
//   re-issuing work: ms per run, their ratio, and the items copied a run.
// - BM_Skewed_<api>/<policy>: 4000 items that spin for mean 500 us, rising as 4 x^3 (the workload of
//   examples/fortran/skewed_loop.f90), through wq::map and wq::Loop: seconds of one run (the ideal
//   at 2 ranks is 1.0 s).
// Every rank runs the same fixed number of iterations; only rank 0 reports.

#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <benchmark/benchmark.h>
#include <boost/mpi/environment.hpp>

#include <wq/loop.hpp>
#include <wq/wq.h>
#include <wq/wq.hpp>

namespace {

constexpr std::size_t kEmptyItems = 20000;
constexpr std::size_t kSkewedItems = 4000;
constexpr double kSkewedMeanUs = 500.0;

enum class Api { map, loop, c_loop, c_map };

std::string_view api_name(Api api) {
    switch (api) {
        case Api::map:
            return "map";
        case Api::loop:
            return "loop";
        case Api::c_loop:
            return "c_loop";
        case Api::c_map:
            return "c_map";
    }
    return "?";
}

int empty_body(size_t, size_t, void*, void*) { return 0; }

// The chunks of every rank in a C report.
std::size_t chunks_of(const wq_report* report) {
    int ranks = 0;
    wq_report_ranks(report, &ranks);
    std::size_t chunks = 0;
    for (int r = 0; r < ranks; ++r) {
        wq_rank_stats stats;
        wq_report_rank(report, r, &stats);
        chunks += stats.chunks;
    }
    return chunks;
}

// One run of `items` items through `api`; `work(item)` is the item's computation. Returns the chunks.
template <class Work>
std::size_t run_once(Api api, wq::Transport& transport, std::size_t items, const wq::Options& options,
                     const wq_options* c_options, Work work) {
    std::size_t chunks = 0;
    const auto count_chunks = [&](const wq::RunReport& report) {
        for (const auto& rank : report.ranks)
            chunks += rank.chunks;
    };
    switch (api) {
        case Api::map:
            count_chunks(wq::for_each(
                transport, items, [&](std::size_t item) { work(item); }, options));
            break;
        case Api::loop: {
            wq::Loop loop;
            loop.begin(transport, items, options);
            while (auto range = loop.next()) {
                for (std::size_t item = range->first; item < range->end(); ++item)
                    work(item);
                loop.done(*range);
            }
            count_chunks(loop.finish());
            break;
        }
        case Api::c_loop: {
            wq_loop* loop = nullptr;
            wq_loop_begin(MPI_COMM_WORLD, items, 0, nullptr, c_options, &loop);
            size_t first = 0;
            size_t count = 0;
            while (wq_loop_next(loop, &first, &count) == WQ_OK && count > 0) {
                for (std::size_t item = first; item < first + count; ++item)
                    work(item);
                wq_loop_done(loop, first, count, nullptr);
            }
            wq_report* report = nullptr;
            wq_loop_finish(loop, &report);
            chunks += chunks_of(report);
            wq_report_destroy(report);
            wq_loop_destroy(loop);
            break;
        }
        case Api::c_map: {
            wq_report* report = nullptr;
            wq_map(MPI_COMM_WORLD, items, 0, empty_body, nullptr, nullptr, c_options, &report);
            chunks += chunks_of(report);
            wq_report_destroy(report);
            break;
        }
    }
    return chunks;
}

// The same run's options for the C++ calls and the C ones (prefetch 2, as overhead_bench.cpp).
struct OverheadOptions {
    OverheadOptions(const std::string& strategy, const std::string& chunk) {
        options.strategy = strategy;
        options.chunk = chunk;
        options.prefetch = 2;
        wq_options_create(&c_options);
        wq_options_set(c_options, "strategy", strategy.c_str());
        wq_options_set(c_options, "chunk", chunk.c_str());
        wq_options_set(c_options, "prefetch", "2");
    }
    ~OverheadOptions() { wq_options_destroy(c_options); }
    OverheadOptions(const OverheadOptions&) = delete;
    OverheadOptions& operator=(const OverheadOptions&) = delete;

    wq::Options options;
    wq_options* c_options = nullptr;
};

void run_overhead(benchmark::State& state, Api api, const std::string& strategy, const std::string& chunk) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    const OverheadOptions both(strategy, chunk);
    const wq::Options& options = both.options;
    const wq_options* c_options = both.c_options;
    std::size_t total_chunks = 0;
    double total_s = 0.0;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        total_chunks += run_once(api, transport, kEmptyItems, options, c_options, [](std::size_t) {});
        const double elapsed_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        state.SetIterationTime(elapsed_s);
        total_s += elapsed_s;
    }
    state.counters["us_per_chunk"] =
        total_chunks > 0 ? total_s * 1e6 / static_cast<double>(total_chunks) : 0.0;
}

// The four APIs side by side: every iteration runs each of them once, starting with a different one
// each time, so that a drift of the machine over a benchmark's seconds (run one after the other,
// BM_LoopOverhead_c_loop ran up to 1.9x slower than BM_LoopOverhead_loop with work_stealing, where the
// two interleaved in one program differ by under 5 %) falls on all of them alike. Counters: each API's
// us per chunk and the ratios the issue asks for, from the sums over the iterations.
void run_overhead_interleaved(benchmark::State& state, const std::string& strategy,
                              const std::string& chunk) {
    constexpr std::array kApis{Api::map, Api::loop, Api::c_loop, Api::c_map};
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    const OverheadOptions both(strategy, chunk);
    const wq::Options& options = both.options;
    const wq_options* c_options = both.c_options;
    std::array<double, kApis.size()> seconds{};
    std::array<std::size_t, kApis.size()> chunks{};
    std::size_t round = 0;
    for (auto _ : state) {
        const auto iteration_start = std::chrono::steady_clock::now();
        for (std::size_t k = 0; k < kApis.size(); ++k) {
            const std::size_t which = (round + k) % kApis.size();
            const auto start = std::chrono::steady_clock::now();
            chunks[which] +=
                run_once(kApis[which], transport, kEmptyItems, options, c_options, [](std::size_t) {});
            seconds[which] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        ++round;
        state.SetIterationTime(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - iteration_start).count());
    }
    std::array<double, kApis.size()> us_per_chunk{};
    for (std::size_t k = 0; k < kApis.size(); ++k) {
        us_per_chunk[k] = chunks[k] > 0 ? seconds[k] * 1e6 / static_cast<double>(chunks[k]) : 0.0;
        state.counters["us_per_chunk_" + std::string(api_name(kApis[k]))] = us_per_chunk[k];
        state.counters["ms_per_run_" + std::string(api_name(kApis[k]))] =
            round > 0 ? seconds[k] * 1e3 / static_cast<double>(round) : 0.0;
    }
    const auto ratio = [](double a, double b) {
        return b > 0.0 ? a / b : 0.0;
    };
    state.counters["loop_over_map"] = ratio(us_per_chunk[1], us_per_chunk[0]);
    state.counters["c_loop_over_loop"] = ratio(us_per_chunk[2], us_per_chunk[1]);
    state.counters["c_map_over_map"] = ratio(us_per_chunk[3], us_per_chunk[0]);
}

// With results: wq::map_to against a wq::Loop handing in the same 8-byte results, 20000 items, in
// turn in every iteration (which goes first alternates). Unlike the empty items above, both re-issue
// work (Options::reissue, on by default; a loop without results never does), so this is where the
// copies' cost shows: ms per run of each, their ratio, and the items each handed out as copies a run.
void run_results_interleaved(benchmark::State& state, const std::string& strategy) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::Options options;
    options.strategy = strategy;
    std::array<double, 2> seconds{};  // map, loop
    std::array<std::size_t, 2> copies{};
    std::size_t round = 0;
    const auto copies_of = [](const wq::RunReport& report) {
        std::size_t count = 0;
        for (const auto& rank : report.ranks)
            count += rank.reissued_items;
        return count;
    };
    std::vector<std::uint64_t> values;
    for (auto _ : state) {
        const auto iteration_start = std::chrono::steady_clock::now();
        for (std::size_t k = 0; k < 2; ++k) {
            const std::size_t which = (round + k) % 2;
            const auto start = std::chrono::steady_clock::now();
            if (which == 0) {
                copies[0] += copies_of(wq::map_to(
                    transport, kEmptyItems, [](std::size_t item) { return std::uint64_t{item}; },
                    [](std::size_t, std::uint64_t&&) {}, options));
            } else {
                wq::Loop loop;
                loop.begin(transport, kEmptyItems, sizeof(std::uint64_t), wq::LoopSink{}, options);
                while (auto range = loop.next()) {
                    values.resize(range->count);
                    for (std::size_t i = 0; i < range->count; ++i)
                        values[i] = range->first + i;
                    loop.done(*range, std::span<const std::uint64_t>(values));
                }
                copies[1] += copies_of(loop.finish());
            }
            seconds[which] += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        }
        ++round;
        state.SetIterationTime(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - iteration_start).count());
    }
    const double runs = round > 0 ? static_cast<double>(round) : 1.0;
    state.counters["ms_per_run_map"] = seconds[0] * 1e3 / runs;
    state.counters["ms_per_run_loop"] = seconds[1] * 1e3 / runs;
    state.counters["loop_over_map"] = seconds[0] > 0.0 ? seconds[1] / seconds[0] : 0.0;
    state.counters["copies_per_run_map"] = static_cast<double>(copies[0]) / runs;
    state.counters["copies_per_run_loop"] = static_cast<double>(copies[1]) / runs;
}

// Busy for `us` microseconds, as a computation would be.
void spin_us(double us) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double, std::micro>(us);
    while (std::chrono::steady_clock::now() < until) {
    }
}

double skewed_cost_us(std::size_t item) {
    const double x = (static_cast<double>(item) + 0.5) / static_cast<double>(kSkewedItems);
    return kSkewedMeanUs * 4.0 * x * x * x;
}

void run_skewed(benchmark::State& state, Api api, const std::string& chunk) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::Options options;
    options.chunk = chunk;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        (void)run_once(api, transport, kSkewedItems, options, nullptr,
                       [](std::size_t item) { spin_us(skewed_cost_us(item)); });
        state.SetIterationTime(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
    const boost::mpi::communicator world;
    struct Case {
        std::string strategy, chunk;
    };
    for (const Case& c : {Case{"master_worker", "ss"}, Case{"master_worker", "fac2"},
                          Case{"work_stealing", "ss"}, Case{"static_cyclic", "ss"}}) {
        for (const Api api : {Api::map, Api::loop, Api::c_loop, Api::c_map}) {
            const std::string name = "BM_LoopOverhead_" + std::string(api_name(api)) + "/" + c.strategy +
                                     (c.strategy == "master_worker" ? "/" + c.chunk : "");
            benchmark::RegisterBenchmark(
                name.c_str(),
                [c, api](benchmark::State& state) { run_overhead(state, api, c.strategy, c.chunk); })
                ->Iterations(20)
                ->UseManualTime()
                ->Unit(benchmark::kMillisecond);
        }
    }
    for (const Case& c : {Case{"master_worker", "ss"}, Case{"master_worker", "fac2"},
                          Case{"work_stealing", "ss"}, Case{"static_cyclic", "ss"}}) {
        const std::string name =
            "BM_LoopOverheadInterleaved/" + c.strategy + (c.strategy == "master_worker" ? "/" + c.chunk : "");
        benchmark::RegisterBenchmark(
            name.c_str(),
            [c](benchmark::State& state) { run_overhead_interleaved(state, c.strategy, c.chunk); })
            ->Iterations(20)
            ->UseManualTime()
            ->Unit(benchmark::kMillisecond);
    }
    for (const char* strategy : {"static_cyclic", "random", "static_block", "work_stealing"}) {
        const std::string name = "BM_ResultsInterleaved/" + std::string(strategy);
        benchmark::RegisterBenchmark(
            name.c_str(), [strategy](benchmark::State& state) { run_results_interleaved(state, strategy); })
            ->Iterations(20)
            ->UseManualTime()
            ->Unit(benchmark::kMillisecond);
    }
    for (const char* chunk : {"ss", "fac2", "af"}) {
        for (const Api api : {Api::map, Api::loop}) {
            const std::string name = "BM_Skewed_" + std::string(api_name(api)) + "/" + chunk;
            benchmark::RegisterBenchmark(
                name.c_str(), [chunk, api](benchmark::State& state) { run_skewed(state, api, chunk); })
                ->Iterations(1)
                ->UseManualTime()
                ->Unit(benchmark::kMillisecond);
        }
    }
    // Only rank 0 writes --benchmark_out (overhead_bench.cpp says why).
    std::vector<char*> args(argv, argv + argc);
    if (world.rank() != 0) {
        std::erase_if(args,
                      [](const char* arg) { return std::string_view(arg).starts_with("--benchmark_out"); });
    }
    int arg_count = static_cast<int>(args.size());
    args.push_back(nullptr);
    benchmark::Initialize(&arg_count, args.data());
    if (world.rank() == 0) {
        benchmark::RunSpecifiedBenchmarks();
    } else {
        class Silent final : public benchmark::BenchmarkReporter {
        public:
            bool ReportContext(const Context&) override { return true; }
            void ReportRuns(const std::vector<Run>&) override {}
        } silent;
        benchmark::RunSpecifiedBenchmarks(&silent);
    }
    benchmark::Shutdown();
    return 0;
}
