// The pathtracer program under mpirun, as a user runs it: bad input and configurations that differ
// between ranks end every rank with status 2 and one sentence, write nothing, and never hang.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spawn.hpp"
#include "test_dir.hpp"

#ifndef PATHTRACER_EXE
#error "PATHTRACER_EXE must name the pathtracer binary"
#endif
#ifndef MPIEXEC_EXE
#error "MPIEXEC_EXE must name mpiexec"
#endif

namespace {

// mpirun with a backstop timeout (a hang fails the test instead of blocking ctest), then per-program
// blocks of arguments (several blocks: MPMD, one program per block).
pt_test::Outcome mpirun(const std::vector<std::vector<std::string>>& blocks,
                        const std::filesystem::path& cwd) {
    std::vector<std::string> command = {MPIEXEC_EXE,           "--oversubscribe", "--bind-to", "none",
                                        "--allow-run-as-root", "--timeout",       "60"};
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        if (b != 0)
            command.emplace_back(":");
        command.insert(command.end(), blocks[b].begin(), blocks[b].end());
    }
    return pt_test::spawn(command, cwd);
}

using pt_test::pathtracer_lines;

std::vector<std::string> program(int ranks, std::vector<std::string> args, const std::string& spp = "4") {
    std::vector<std::string> block = {"-np",
                                      std::to_string(ranks),
                                      PATHTRACER_EXE,
                                      "--width",
                                      "9",
                                      "--height",
                                      "7",
                                      "--spp",
                                      spp,
                                      "--threads",
                                      "1"};
    block.insert(block.end(), args.begin(), args.end());
    return block;
}

bool empty_dir(const std::filesystem::path& dir) {
    return std::filesystem::directory_iterator(dir) == std::filesystem::directory_iterator();
}

TEST(MpiCli, bad_input_on_every_rank_gives_one_sentence_and_status_2) {
    const std::vector<std::vector<std::string>> cases = {
        {"--strategy", "bogus", "--output", "x.png"}, {"--chunk", "fixed:0", "--output", "x.png"},
        {"--chunk", "wf:1,2,3", "--output", "x.png"},  // three weights for two ranks
        {"--slowdown", "5=2", "--output", "x.png"},    // rank 5 does not exist
        {"--width", "-3", "--output", "x.png"},       {"--output", "missing/x.png"},
        {"--stats", "missing/s.json", "--checksum"},
    };
    for (const auto& args : cases) {
        const pt_test::TempDir dir;
        const pt_test::Outcome outcome = mpirun({program(2, args)}, dir.path());
        EXPECT_EQ(outcome.status, 2) << args[1] << "\n" << outcome.err;
        EXPECT_EQ(pathtracer_lines(outcome.err).size(), 1U) << args[1] << "\n" << outcome.err;
        EXPECT_TRUE(outcome.out.empty()) << outcome.out;
        EXPECT_TRUE(empty_dir(dir.path())) << args[1];
    }
}

TEST(MpiCli, ranks_started_with_different_images_are_told_apart) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        mpirun({program(1, {"--output", "x.png"}), program(1, {"--output", "x.png"}, "8")}, dir.path());
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    const auto said = pathtracer_lines(outcome.err);
    ASSERT_EQ(said.size(), 1U) << outcome.err;
    EXPECT_NE(said[0].find("different configurations"), std::string::npos) << said[0];
    EXPECT_TRUE(empty_dir(dir.path()));
}

TEST(MpiCli, ranks_started_with_different_strategies_are_told_apart) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = mpirun({program(1, {"--checksum", "--strategy", "work_stealing"}),
                                             program(2, {"--checksum", "--strategy", "adaptive"})},
                                            dir.path());
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    const auto said = pathtracer_lines(outcome.err);
    ASSERT_EQ(said.size(), 1U) << outcome.err;
    EXPECT_NE(said[0].find("strategy"), std::string::npos) << said[0];
    EXPECT_TRUE(outcome.out.empty()) << outcome.out;
}

TEST(MpiCli, ranks_started_with_different_integrators_are_told_apart) {
    // A different integrator gives a different image; a different kernel gives the same one and may differ.
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome = mpirun({program(1, {"--checksum", "--integrator", "nee"}),
                                             program(1, {"--checksum", "--integrator", "path"})},
                                            dir.path());
    EXPECT_EQ(outcome.status, 2) << outcome.err;
    const auto said = pathtracer_lines(outcome.err);
    ASSERT_EQ(said.size(), 1U) << outcome.err;
    EXPECT_NE(said[0].find("different configurations"), std::string::npos) << said[0];
    EXPECT_TRUE(outcome.out.empty()) << outcome.out;

    const pt_test::Outcome mixed = mpirun(
        {program(1, {"--checksum", "--kernel", "scalar"}), program(1, {"--checksum", "--kernel", "packet"})},
        dir.path());
    EXPECT_EQ(mixed.status, 0) << mixed.err;
    EXPECT_EQ(pt_test::lines(mixed.out).size(), 1U) << mixed.out;
}

TEST(MpiCli, a_good_run_under_mpirun_prints_only_the_checksum_on_stdout) {
    const pt_test::TempDir dir;
    const pt_test::Outcome outcome =
        mpirun({program(3, {"--checksum", "--output", "x.png", "--quiet"})}, dir.path());
    EXPECT_EQ(outcome.status, 0) << outcome.err;
    const auto out = pt_test::lines(outcome.out);
    ASSERT_EQ(out.size(), 1U) << outcome.out;
    EXPECT_EQ(out[0].rfind("checksum: ", 0), 0U);
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "x.png"));
}

// --group-size 2 under mpirun at 1-4 ranks: the serial image's checksum; ranks started with
// different group sizes are told apart.
TEST(MpiCli, master_worker_in_groups_of_2_prints_the_serial_checksum) {
    const pt_test::TempDir dir;
    const pt_test::Outcome serial = mpirun({program(1, {"--checksum", "--strategy", "serial"})}, dir.path());
    ASSERT_EQ(serial.status, 0) << serial.err;
    const auto expected = pt_test::lines(serial.out);
    ASSERT_EQ(expected.size(), 1U) << serial.out;
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const pt_test::Outcome outcome = mpirun({program(ranks, {"--checksum", "--strategy", "master_worker",
                                                                 "--group-size", "2", "--chunk", "ss"})},
                                                dir.path());
        EXPECT_EQ(outcome.status, 0) << ranks << " ranks\n" << outcome.err;
        EXPECT_EQ(pt_test::lines(outcome.out), expected) << ranks << " ranks";
    }
    const pt_test::Outcome mixed = mpirun(
        {program(1, {"--checksum", "--group-size", "2"}), program(1, {"--checksum", "--group-size", "3"})},
        dir.path());
    EXPECT_EQ(mixed.status, 2) << mixed.err;
    const auto err = pathtracer_lines(mixed.err);
    ASSERT_FALSE(err.empty()) << mixed.err;
    EXPECT_NE(err[0].find("group size"), std::string::npos) << err[0];
}

}  // namespace

namespace {

// --strategy auto --costs F: the first run has no map (the default, and F written), the second
// simulates on F (or says why not), and both print the serial checksum at 1-3 ranks; a malformed F
// is one sentence and status 2.
TEST(MpiCli, strategy_auto_with_a_cost_file_prints_the_serial_checksum) {
    const pt_test::TempDir dir;
    const auto render = [&](int ranks, std::vector<std::string> args) {
        std::vector<std::string> block = {"-np",
                                          std::to_string(ranks),
                                          PATHTRACER_EXE,
                                          "--width",
                                          "128",
                                          "--height",
                                          "96",
                                          "--spp",
                                          "16",
                                          "--threads",
                                          "1",
                                          "--checksum"};
        block.insert(block.end(), args.begin(), args.end());
        return mpirun({block}, dir.path());
    };
    const pt_test::Outcome serial = render(1, {"--strategy", "serial"});
    ASSERT_EQ(serial.status, 0) << serial.err;
    const auto expected = pt_test::lines(serial.out);
    for (int ranks = 1; ranks <= 3; ++ranks) {
        const std::string costs = "costs" + std::to_string(ranks) + ".csv";
        const pt_test::Outcome first = render(ranks, {"--strategy", "auto", "--costs", costs});
        EXPECT_EQ(first.status, 0) << first.err;
        EXPECT_EQ(pt_test::lines(first.out), expected) << ranks << " ranks";
        EXPECT_NE(first.err.find("no cost map"), std::string::npos) << first.err;
        ASSERT_TRUE(std::filesystem::exists(dir.path() / costs));
        const pt_test::Outcome second =
            render(ranks, {"--strategy", "auto", "--costs", costs, "--auto-budget", "1"});
        EXPECT_EQ(second.status, 0) << second.err;
        EXPECT_EQ(pt_test::lines(second.out), expected) << ranks << " ranks";
        // Whether the simulations fit the budget depends on the machine's load; either way it says.
        const bool chose = second.err.find("strategy auto chose") != std::string::npos;
        const bool skipped = second.err.find("strategy auto skipped") != std::string::npos;
        EXPECT_TRUE(chose || skipped) << second.err;
        EXPECT_NE(second.err.find("auto: "), std::string::npos)
            << second.err;  // the summary names the choice
    }
    std::ofstream(dir.path() / "bad.csv") << "item,rank,seconds\n0,0,0.1\n2,0,0.1\n";
    const pt_test::Outcome bad = render(2, {"--strategy", "auto", "--costs", "bad.csv"});
    EXPECT_EQ(bad.status, 2) << bad.err;
    const auto err = pathtracer_lines(bad.err);
    ASSERT_FALSE(err.empty()) << bad.err;
    EXPECT_NE(err[0].find("no line for item 1"), std::string::npos) << err[0];
    const pt_test::Outcome budget = render(1, {"--auto-budget", "0.5"});
    EXPECT_EQ(budget.status, 2) << budget.err;
}

}  // namespace
