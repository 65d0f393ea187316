// A worker's memory is bounded by libwq's options, not by the image: under mpirun -np 2 the peak
// resident set of rank 1 (which renders but holds no framebuffer) grows by less than 8 MB from
// 256x192 to 2048x1536 (a 64 times larger image, 75 MB of pixels on rank 0), for every strategy and
// every chunk policy with default options. Without pieces, FAC2's first chunk of 2048x1536 alone is
// 384 rows, 19 MB of results held and sent at once.

#include <cstdio>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "spawn.hpp"
#include "test_dir.hpp"

#ifndef PATHTRACER_EXE
#error "PATHTRACER_EXE must name the pathtracer binary"
#endif
#ifndef MPIEXEC_EXE
#error "MPIEXEC_EXE must name mpiexec"
#endif

namespace {

constexpr double kMaxGrowthBytes = 8e6;

struct Case {
    std::string strategy;
    std::string chunk;  // "" for the default
};

void PrintTo(const Case& c, std::ostream* out) {
    *out << c.strategy << (c.chunk.empty() ? "" : "/" + c.chunk);
}

std::vector<Case> all_cases() {
    std::vector<Case> cases;
    for (const char* strategy : {"static_block", "static_cyclic", "random", "work_stealing", "adaptive"})
        cases.push_back({strategy, ""});
    for (const char* chunk : {"", "ss", "fixed:4", "gss", "tss", "fac2", "wf:1,2", "awf-b", "awf-c", "af"})
        cases.push_back({"master_worker", chunk});
    return cases;
}

// Rank 1's peak RSS rendering a width x height image at 4 spp (the least) on 2 ranks, 1 thread each.
double worker_peak_rss(const Case& c, int width, int height) {
    const pt_test::TempDir dir;
    std::vector<std::string> command = {
        MPIEXEC_EXE, "--oversubscribe", "--bind-to", "none", "--allow-run-as-root", "--timeout", "300", "-np",
        "2",         PATHTRACER_EXE};
    command.insert(command.end(), {"--width", std::to_string(width), "--height", std::to_string(height),
                                   "--spp", "4", "--threads", "1", "--checksum", "--quiet", "--strategy",
                                   c.strategy, "--stats", "stats.json"});
    if (!c.chunk.empty())
        command.insert(command.end(), {"--chunk", c.chunk});
    const pt_test::Outcome outcome = pt_test::spawn(command, dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    if (outcome.status != 0)
        return 0.0;
    const auto stats = nlohmann::json::parse(pt_test::slurp(dir.path() / "stats.json"));
    return stats.at(1).at("peak_rss_bytes").get<double>();
}

class WorkerMemory : public ::testing::TestWithParam<Case> {};

TEST_P(WorkerMemory, grows_by_less_than_8_mb_from_256x192_to_2048x1536) {
    const Case& c = GetParam();
    const double small = worker_peak_rss(c, 256, 192);
    const double large = worker_peak_rss(c, 2048, 1536);
    ASSERT_GT(small, 0.0);
    std::printf("%s%s: rank 1 peak RSS %.1f MB at 256x192, %.1f MB at 2048x1536, growth %.1f MB\n",
                c.strategy.c_str(), c.chunk.empty() ? "" : ("/" + c.chunk).c_str(), small / 1e6, large / 1e6,
                (large - small) / 1e6);
    EXPECT_LT(large - small, kMaxGrowthBytes)
        << c.strategy << (c.chunk.empty() ? "" : "/" + c.chunk) << ": rank 1 peaked at " << small / 1e6
        << " MB for 256x192 and " << large / 1e6 << " MB for 2048x1536";
}

INSTANTIATE_TEST_SUITE_P(EveryStrategyAndPolicy, WorkerMemory, ::testing::ValuesIn(all_cases()),
                         [](const auto& param_info) {
                             const Case& c = param_info.param;
                             std::string name = c.strategy + "_" + (c.chunk.empty() ? "default" : c.chunk);
                             for (char& ch : name) {
                                 if (std::isalnum(static_cast<unsigned char>(ch)) == 0)
                                     ch = '_';
                             }
                             return name;
                         });

}  // namespace
