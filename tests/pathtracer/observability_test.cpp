// The pathtracer's observability as a user sees it, through the real binary, under mpirun and alone:
// --trace writes a Chrome trace whose chunk events cover every row exactly once, for every strategy;
// --costs writes one line per row, sorted; progress goes to stderr and never to stdout; bad paths and
// values are refused before rendering with status 2, one sentence and nothing written.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <pt/checksum.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>
#include <stdlib.h>

#include "spawn.hpp"
#include "test_dir.hpp"

#ifndef PATHTRACER_EXE
#error "PATHTRACER_EXE must name the pathtracer binary"
#endif
#ifndef MPIEXEC_EXE
#error "MPIEXEC_EXE must name mpiexec"
#endif

namespace {

// Small and odd, and slow enough per row (1 thread) for the strategies to move work around.
constexpr pt::RenderSettings kSmall{37, 23, 8};
constexpr std::size_t kRows = 23;

std::vector<std::string> render_args(std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "--width", std::to_string(kSmall.width), "--height",  std::to_string(kSmall.height),
        "--spp",   std::to_string(kSmall.spp),   "--threads", "1"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
}

// The program alone (a singleton MPI process).
pt_test::Outcome alone(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
    return pt_test::spawn_program(PATHTRACER_EXE, args, cwd);
}

// The program on `ranks` ranks under mpirun, with a backstop timeout so that a hang fails the test.
pt_test::Outcome mpirun(int ranks, const std::vector<std::string>& args, const std::filesystem::path& cwd) {
    std::vector<std::string> command = {MPIEXEC_EXE, "--oversubscribe", "--bind-to", "none"};
    command.insert(command.end(), {"--allow-run-as-root", "--timeout", "60", "-np", std::to_string(ranks)});
    command.push_back(PATHTRACER_EXE);
    command.insert(command.end(), args.begin(), args.end());
    return pt_test::spawn(command, cwd);
}

std::string expected_checksum_line() {
    static const std::string line =
        "checksum: " + pt::to_hex(pt::checksum(pt::render(pt::cornell_box(), kSmall, 1))) + "\n";
    return line;
}

// Lines of stderr that are progress reports ("pathtracer: 5/23 rows (21%), ...").
std::vector<std::string> progress_lines(const std::string& err) {
    std::vector<std::string> found;
    for (const auto& line : pt_test::lines(err)) {
        if (pt_test::is_progress_line(line))
            found.push_back(line);
    }
    return found;
}

// --- Trace and costs, for every strategy ---------------------------------------------------------

struct Case {
    std::string strategy;
    int ranks;
};

std::ostream& operator<<(std::ostream& os, const Case& c) { return os << c.strategy << " np" << c.ranks; }

// The instant events each strategy may record.
std::set<std::string> instants_of(const std::string& strategy) {
    if (strategy == "master_worker")
        return {"request", "assign"};
    if (strategy == "work_stealing")
        return {"steal"};
    if (strategy == "adaptive")
        return {"reassign"};
    return {};
}

class TraceAndCosts : public ::testing::TestWithParam<Case> {};

TEST_P(TraceAndCosts, cover_every_row_exactly_once) {
    const Case& c = GetParam();
    const pt_test::TempDir dir;
    const auto start = std::chrono::steady_clock::now();
    const pt_test::Outcome outcome =
        mpirun(c.ranks,
               // --reissue off: the trace must hold every row in exactly one chunk, which copies of
               // a slow rank's rows would break (reissue_test.cpp covers them).
               render_args({"--strategy", c.strategy, "--slowdown", "1=3", "--checksum", "--trace",
                            "run.json", "--costs", "costs.csv", "--reissue", "off"}),
               dir.path());
    const double outer_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(outcome.out, expected_checksum_line()) << "tracing changes no bit of the image";
    EXPECT_EQ(dir.entries().size(), 2U);

    // The trace: JSON, every rank named, one complete event per chunk, the chunks covering each row once.
    const nlohmann::json trace = nlohmann::json::parse(pt_test::slurp(dir.path() / "run.json"));
    std::vector<int> covered(kRows, 0);
    std::vector<int> rank_of_row(kRows, -1);
    std::set<int> named;
    const std::set<std::string> allowed = instants_of(c.strategy);
    for (const auto& event : trace.at("traceEvents")) {
        const std::string ph = event.at("ph");
        const int pid = event.at("pid");
        ASSERT_GE(pid, 0);
        ASSERT_LT(pid, c.ranks);
        if (ph == "M") {
            if (event.at("name") == "process_name")
                named.insert(pid);
            continue;
        }
        ASSERT_GE(event.at("ts").get<double>(), 0.0);
        if (ph == "i") {
            EXPECT_EQ(allowed.count(event.at("name")), 1U) << event.dump();
            continue;
        }
        ASSERT_EQ(ph, "X") << event.dump();
        ASSERT_EQ(event.at("name"), "chunk");
        ASSERT_EQ(event.at("tid"), 0);
        ASSERT_GE(event.at("dur").get<double>(), 0.0);
        const auto first = event.at("args").at("first").get<std::size_t>();
        const auto count = event.at("args").at("count").get<std::size_t>();
        ASSERT_LE(first + count, kRows) << event.dump();
        for (std::size_t row = first; row < first + count; ++row) {
            ++covered[row];
            rank_of_row[row] = pid;
        }
    }
    EXPECT_EQ(named.size(), static_cast<std::size_t>(c.ranks));
    for (std::size_t row = 0; row < kRows; ++row)
        EXPECT_EQ(covered[row], 1) << "row " << row;

    // The costs: a header, then each row once, in order, on the rank whose chunk holds it.
    const std::vector<std::string> csv = pt_test::lines(pt_test::slurp(dir.path() / "costs.csv"));
    ASSERT_EQ(csv.size(), kRows + 1);
    EXPECT_EQ(csv[0], "item,rank,seconds");
    for (std::size_t row = 0; row < kRows; ++row) {
        std::istringstream line(csv[row + 1]);
        std::size_t item = 0;
        int rank = -1;
        double seconds = -1.0;
        char comma1 = 0;
        char comma2 = 0;
        line >> item >> comma1 >> rank >> comma2 >> seconds;
        ASSERT_TRUE(line && comma1 == ',' && comma2 == ',') << csv[row + 1];
        EXPECT_EQ(item, row);
        EXPECT_EQ(rank, rank_of_row[row]) << csv[row + 1];
        EXPECT_GT(seconds, 0.0) << csv[row + 1];
        EXPECT_LE(seconds, outer_s) << csv[row + 1] << ": a row cannot take longer than the whole run";
    }
}

std::vector<Case> all_cases() {
    std::vector<Case> cases;
    for (const char* strategy :
         {"static_block", "static_cyclic", "random", "master_worker", "work_stealing", "adaptive"}) {
        for (int ranks : {2, 3})
            cases.push_back({strategy, ranks});
    }
    return cases;
}

INSTANTIATE_TEST_SUITE_P(ObservabilityTest, TraceAndCosts, ::testing::ValuesIn(all_cases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                             return param_info.param.strategy + "_np" +
                                    std::to_string(param_info.param.ranks);
                         });

TEST(ObservabilityTest, costs_alone_on_a_single_rank) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        alone(render_args({"--checksum", "--quiet", "--costs", "costs.csv"}), dir.path());
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(outcome.out, expected_checksum_line());
    EXPECT_EQ(outcome.err, "");
    const std::vector<std::string> csv = pt_test::lines(pt_test::slurp(dir.path() / "costs.csv"));
    ASSERT_EQ(csv.size(), kRows + 1);
    for (std::size_t row = 0; row < kRows; ++row) {
        EXPECT_EQ(csv[row + 1].rfind(std::to_string(row) + ",0,", 0), 0U) << csv[row + 1];
    }
}

// --- Progress ------------------------------------------------------------------------------------

TEST(ObservabilityTest, progress_goes_to_stderr_and_stdout_holds_only_the_checksum) {
    for (int ranks : {1, 2}) {
        const pt_test::TempDir dir;
        const auto args = render_args({"--checksum", "--progress-interval", "0"});
        const pt_test::Outcome outcome =
            ranks == 1 ? alone(args, dir.path()) : mpirun(ranks, args, dir.path());
        ASSERT_EQ(outcome.status, 0) << outcome.err;
        EXPECT_EQ(outcome.out, expected_checksum_line()) << "np " << ranks;
        const auto progress = progress_lines(outcome.err);
        ASSERT_FALSE(progress.empty()) << outcome.err;
        EXPECT_EQ(progress.back().rfind("pathtracer: 23/23 rows (100%), ", 0), 0U) << progress.back();
        EXPECT_NE(progress.back().find(" rows/s, ETA "), std::string::npos) << progress.back();
        EXPECT_EQ(outcome.err.find('\r'), std::string::npos) << "no bar when stderr is a file";
        // The summary still comes last.
        const auto err = pt_test::lines(outcome.err);
        EXPECT_NE(err.back().find(" in "), std::string::npos) << outcome.err;
    }
}

TEST(ObservabilityTest, quiet_turns_progress_off) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        mpirun(2, render_args({"--checksum", "--quiet", "--progress-interval", "0"}), dir.path());
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(outcome.out, expected_checksum_line());
    EXPECT_EQ(outcome.err, "");
}

// By default a plain line comes at most every 2 s and none before the first 2 s, so short renders
// print nothing. The test's own clock around the run bounds the program's: a run that the test saw
// end within 2 s printed no line, and a longer one (a loaded machine) at most one per full 2 s.
TEST(ObservabilityTest, progress_lines_by_default_come_at_most_every_2_s_and_none_before) {
    const pt_test::TempDir dir;
    const auto start = std::chrono::steady_clock::now();
    const pt_test::Outcome outcome = mpirun(2, render_args({"--checksum"}), dir.path());
    const double outer_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    ASSERT_EQ(outcome.status, 0) << outcome.err;
    EXPECT_EQ(outcome.out, expected_checksum_line());
    const auto allowed = static_cast<std::size_t>(outer_s / 2.0);
    EXPECT_LE(progress_lines(outcome.err).size(), allowed)
        << "the run took at most " << outer_s << " s: " << outcome.err;
    EXPECT_EQ(pt_test::lines(outcome.err).size(), 1U + progress_lines(outcome.err).size())
        << "the summary and progress only: " << outcome.err;
}

// --- Bad input -----------------------------------------------------------------------------------

struct BadInput {
    const char* name;
    std::vector<std::string> args;
};

std::ostream& operator<<(std::ostream& os, const BadInput& c) { return os << c.name; }

class BadObservabilityInput : public ::testing::TestWithParam<BadInput> {};

void expect_refused(const pt_test::Outcome& outcome, const pt_test::TempDir& dir,
                    const std::vector<std::string>& existing) {
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    EXPECT_EQ(outcome.out, "");
    const auto err = pt_test::lines(outcome.err);
    ASSERT_EQ(err.size(), 1U) << outcome.err;
    EXPECT_EQ(err[0].rfind("pathtracer: ", 0), 0U) << err[0];
    EXPECT_EQ(outcome.err.back(), '\n');
    EXPECT_EQ(dir.entries(), existing) << "nothing half-written";
}

TEST_P(BadObservabilityInput, one_line_on_stderr_status_2_and_no_file) {
    const pt_test::TempDir dir;
    std::filesystem::create_directory(dir.path() / "taken");
    expect_refused(alone(render_args(GetParam().args), dir.path()), dir, {"taken"});
}

INSTANTIATE_TEST_SUITE_P(
    ObservabilityTest, BadObservabilityInput,
    ::testing::Values(
        BadInput{"trace_directory_missing", {"--checksum", "--trace", "missing/t.json"}},
        BadInput{"costs_directory_missing", {"--checksum", "--costs", "missing/c.csv"}},
        BadInput{"trace_is_a_directory", {"--checksum", "--trace", "taken"}},
        BadInput{"costs_is_a_directory", {"--checksum", "--costs", "taken"}},
        BadInput{"trace_empty", {"--checksum", "--trace", ""}},
        BadInput{"costs_missing_value", {"--checksum", "--costs"}},
        BadInput{"trace_and_costs_same_file", {"--checksum", "--trace", "x", "--costs", "./x"}},
        BadInput{"trace_and_output_same_file", {"--output", "x.png", "--trace", "x.png"}},
        BadInput{"trace_with_serial", {"--checksum", "--strategy", "serial", "--trace", "t.json"}},
        BadInput{"costs_with_serial", {"--checksum", "--strategy", "serial", "--costs", "c.csv"}},
        BadInput{"progress_interval_negative", {"--checksum", "--progress-interval=-1"}},
        BadInput{"progress_interval_word", {"--checksum", "--progress-interval", "often"}},
        BadInput{"trace_repeated", {"--checksum", "--trace", "a.json", "--trace", "b.json"}}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return std::string(param_info.param.name); });

TEST(ObservabilityTest, a_bad_trace_path_under_mpirun_is_refused_on_every_rank) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        mpirun(3, render_args({"--checksum", "--trace", "missing/t.json", "--costs", "c.csv"}), dir.path());
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    EXPECT_EQ(outcome.out, "");
    // Beside mpirun's own report of the exit status, one sentence of ours.
    const auto err = pt_test::lines(outcome.err);
    EXPECT_EQ(std::count_if(err.begin(), err.end(),
                            [](const std::string& line) { return line.rfind("pathtracer: ", 0) == 0; }),
              1)
        << outcome.err;
    EXPECT_NE(outcome.err.find("missing/t.json"), std::string::npos) << outcome.err;
    EXPECT_TRUE(dir.entries().empty()) << "nothing half-written";
}

TEST(ObservabilityTest, stats_count_each_ranks_samples_and_rays) {
    // Each rank's samples are its rows' pixels times spp; every sample traces its camera ray and, in
    // the Cornell box, bounces further; explicit light sampling adds shadow rays. The image does not
    // depend on the kernel, so neither do the counts.
    const std::uint64_t samples_per_row = static_cast<std::uint64_t>(kSmall.width) * kSmall.spp;
    std::uint64_t path_rays = 0;
    for (const char* integrator : {"path", "nee"}) {
        for (const char* kernel : {"packet", "scalar"}) {
            const pt_test::TempDir dir;
            const pt_test::Outcome outcome =
                mpirun(3,
                       // --reissue off: the samples are counted, and a copy of a row would add its own.
                       render_args({"--strategy", "work_stealing", "--integrator", integrator, "--kernel",
                                    kernel, "--stats", "stats.json", "--quiet", "--reissue", "off"}),
                       dir.path());
            ASSERT_EQ(outcome.status, 0) << outcome.err;
            const nlohmann::json stats = nlohmann::json::parse(pt_test::slurp(dir.path() / "stats.json"));
            ASSERT_EQ(stats.size(), 3U);
            std::uint64_t samples = 0;
            std::uint64_t rays = 0;
            for (const auto& rank : stats) {
                const auto rank_samples = rank.at("samples").get<std::uint64_t>();
                const auto rank_rays = rank.at("rays").get<std::uint64_t>();
                EXPECT_EQ(rank_samples, rank.at("items").get<std::uint64_t>() * samples_per_row) << rank;
                EXPECT_GE(rank_rays, rank_samples) << rank;
                samples += rank_samples;
                rays += rank_rays;
            }
            EXPECT_EQ(samples, kRows * samples_per_row) << integrator << " " << kernel;
            EXPECT_GT(rays, 3 * samples) << integrator << " " << kernel;
            if (std::string(integrator) == "path") {
                if (path_rays == 0) {
                    path_rays = rays;
                }
                EXPECT_EQ(rays, path_rays) << "the same paths whatever the kernel and the split over ranks";
            } else {
                EXPECT_GT(rays, path_rays) << "shadow rays";
            }
        }
    }
}

TEST(ObservabilityTest, help_describes_trace_and_costs) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = alone({"--help"}, dir.path());
    EXPECT_EQ(outcome.status, 0);
    EXPECT_NE(outcome.out.find("--trace FILE.json"), std::string::npos) << outcome.out;
    EXPECT_NE(outcome.out.find("--costs FILE.csv"), std::string::npos) << outcome.out;
    EXPECT_NE(outcome.out.find("Perfetto"), std::string::npos) << outcome.out;
    EXPECT_EQ(outcome.out.find("--progress-interval"), std::string::npos) << "a hidden option for tests";
}

}  // namespace
