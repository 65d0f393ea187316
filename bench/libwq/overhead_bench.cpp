// Scheduling overhead per chunk: wq::for_each over empty items, so that all the time is libwq's.
// Run under mpirun (the figures of the issue are for 2 ranks):
//   mpirun -np 2 --bind-to none build/bench/libwq/wq_overhead_bench --benchmark_out=overhead.json
// Every rank runs the same fixed number of iterations (collective calls must match); only rank 0
// reports. The time of an iteration is one wq::for_each on rank 0, measured here with a steady clock
// (UseManualTime); the counter us_per_chunk is the sum of those times divided by the sum of the chunks,
// in microseconds: a plain number, not a rate, so that Google Benchmark prints it as it is.

#include <chrono>
#include <string>
#include <string_view>
#include <vector>

#include <benchmark/benchmark.h>
#include <boost/mpi/environment.hpp>

#include <wq/wq.hpp>

namespace {

constexpr std::size_t items = 20000;

void run_overhead(benchmark::State& state, const std::string& strategy, const std::string& chunk,
                  int prefetch) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::Options options;
    options.strategy = strategy;
    options.chunk = chunk;
    options.prefetch = prefetch;
    std::size_t chunks = 0;
    std::size_t total_chunks = 0;
    double total_s = 0.0;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        const wq::RunReport report = wq::for_each(
            transport, items, [](std::size_t) {}, options);
        const double elapsed_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        state.SetIterationTime(elapsed_s);
        chunks = 0;
        for (const auto& rank : report.ranks)
            chunks += rank.chunks;
        total_chunks += chunks;
        total_s += elapsed_s;
    }
    state.counters["chunks"] = static_cast<double>(chunks);
    // Microseconds per chunk, computed here: no rate flags, so no unit is attached to it.
    state.counters["us_per_chunk"] =
        total_chunks > 0 ? total_s * 1e6 / static_cast<double>(total_chunks) : 0.0;
}

// What a generation of wq::expand() costs beyond its tasks: a chain of `generations` empty tasks,
// each spawning the next, is nothing but generations. us_per_generation is the time of one such run
// over its generations, in microseconds.
void run_expand_chain(benchmark::State& state, const std::string& strategy) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::Options options;
    options.strategy = strategy;
    constexpr int generations = 200;
    double total_s = 0.0;
    std::size_t total_generations = 0;
    for (auto _ : state) {
        const auto start = std::chrono::steady_clock::now();
        const auto tree = wq::expand(
            transport, std::vector<int>{0},
            [](const int& depth, wq::Spawner<int>& spawn) {
                if (depth + 1 < generations)
                    spawn(depth + 1);
                return depth;
            },
            options);
        const double elapsed_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        state.SetIterationTime(elapsed_s);
        total_s += elapsed_s;
        total_generations += tree.generations.size();
    }
    state.counters["us_per_generation"] =
        total_generations > 0 ? total_s * 1e6 / static_cast<double>(total_generations) : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
    const boost::mpi::communicator world;
    for (const auto& strategy : wq::strategy_names()) {
        std::vector<std::string> chunks = {"fixed:1"};
        if (strategy == "master_worker")
            chunks = {"ss", "fixed:16", "gss", "fac2"};
        for (const auto& chunk : chunks) {
            // Prefetch depth matters only to master_worker: more requests in flight hide more latency.
            for (int prefetch :
                 strategy == "master_worker" ? std::vector<int>{1, 2, 4} : std::vector<int>{1}) {
                std::string name = "BM_Overhead_" + strategy;
                if (strategy == "master_worker")
                    name += "/" + chunk + "/prefetch:" + std::to_string(prefetch);
                benchmark::RegisterBenchmark(name.c_str(),
                                             [strategy, chunk, prefetch](benchmark::State& state) {
                                                 run_overhead(state, strategy, chunk, prefetch);
                                             })
                    ->Iterations(20)
                    ->UseManualTime()
                    ->Unit(benchmark::kMillisecond);
            }
        }
    }
    for (const char* strategy : {"static_block", "master_worker", "work_stealing", "adaptive"}) {
        benchmark::RegisterBenchmark(
            (std::string("BM_ExpandGeneration_") + strategy).c_str(),
            [strategy](benchmark::State& state) { run_expand_chain(state, strategy); })
            ->Iterations(5)
            ->UseManualTime()
            ->Unit(benchmark::kMillisecond);
    }
    // Only rank 0 writes --benchmark_out: the other ranks' local reports (their own stats only) would
    // otherwise overwrite the same file with their counters.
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
        // The other ranks take part in every run but report nothing.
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
