/// @file
/// Self-test of wq_mpi_gtest_main, run by ctest at 1-4 ranks.
///
/// The DISABLED_ tests fail on one rank only. ctest runs each of them alone at 2 and 3 ranks through
/// expect_every_rank_fails.sh (tests/support/CMakeLists.txt), which checks that rank 0 reports the
/// failure with the failing rank's message and that every rank, not just the failing one, exits
/// non-zero. By hand:
///   mpirun -np 3 build/tests/support/mpi_main_selftest --gtest_also_run_disabled_tests

#include <functional>

#include <boost/mpi/collectives.hpp>
#include <gtest/gtest.h>

#include "wq_test_support.hpp"

namespace {

TEST(MpiMainTest, all_ranks_run_the_test) {
    const auto world = wq::test::world();
    ASSERT_GE(wq::test::world_rank(), 0);
    ASSERT_LT(wq::test::world_rank(), wq::test::world_size());
    const int n = wq::test::world_size();
    EXPECT_EQ(boost::mpi::all_reduce(world, 1, std::plus<>()), n);
    EXPECT_EQ(boost::mpi::all_reduce(world, wq::test::world_rank(), std::plus<>()), n * (n - 1) / 2);
}

TEST(MpiMainTest, skips_below_two_ranks) {
    WQ_REQUIRE_RANKS(2);
    EXPECT_GE(wq::test::world_size(), 2);
}

// A failure another rank must learn of: rank 0 has to show it, and every other rank must fail too.
TEST(MpiMainTest, DISABLED_fails_on_the_last_rank_only) {
    WQ_REQUIRE_RANKS(2);
    EXPECT_NE(wq::test::world_rank(), wq::test::world_size() - 1) << "planted failure on the last rank";
}

// A failure of rank 0 alone: the ranks where the test passed must still exit non-zero.
TEST(MpiMainTest, DISABLED_fails_on_rank_0_only) {
    WQ_REQUIRE_RANKS(2);
    EXPECT_NE(wq::test::world_rank(), 0) << "planted failure on rank 0";
}

}  // namespace
