// wq::expand() over the Boost.MPI transport, at 1, 2, 3 and 4 ranks (CMakeLists.txt): an adaptive
// quadrature, whose tasks spawn tasks, gives the serial recursion's integral bit for bit and its
// tree for every strategy; a body that throws in a later generation ends the run on every rank;
// ranks that disagree on the options fail on every rank.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <shared_transport.hpp>
#include <wq_test_support.hpp>

#include <wq/wq.hpp>

#include "quadrature.hpp"
#include "strategy_cases.hpp"

namespace {

using wq::test::Interval;
using wq::test::Piece;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

std::vector<Interval> quadrature_roots() { return wq::test::roots(0.02, 1.0, 4, 1e-9); }

std::vector<wq::test::Case> strategy_and_policies() {
    return wq::test::strategy_cases({"ss", "gss", "fac2", "af"});
}

TEST(MpiExpandTest, adaptive_quadrature_has_the_serial_bits_and_tree_for_every_strategy) {
    const auto serial = wq::test::serial_quadrature(quadrature_roots());
    wq::MpiTransport& transport = wq::test::shared_transport();
    for (const auto& [strategy, chunk] : strategy_and_policies()) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = chunk;
        // Only rank 0's roots are used; the others pass none.
        const auto roots = wq::test::world_rank() == 0 ? quadrature_roots() : std::vector<Interval>{};
        const auto tree = wq::expand(transport, roots, wq::test::refine_task, options);
        const std::string where = strategy + "/" + chunk + " P=" + std::to_string(wq::test::world_size());
        EXPECT_EQ(tree.generations.size(), static_cast<std::size_t>(serial.deepest) + 1) << where;
        if (wq::test::world_rank() != 0) {
            EXPECT_TRUE(tree.tasks.empty() && tree.results.empty()) << where;
            continue;
        }
        EXPECT_EQ(bits(wq::test::sum_of_leaves(tree)), bits(serial.sum)) << where;
        EXPECT_EQ(tree.tasks.size(), serial.tasks) << where;
        std::size_t computed = 0;
        for (const auto& generation : tree.generations) {
            for (const auto& rank : generation.ranks)
                computed += rank.items - rank.duplicate_items;  // copies (Options::reissue) once
        }
        EXPECT_EQ(computed, serial.tasks) << where << ": each task computed once";
    }
}

TEST(MpiExpandTest, a_body_that_throws_in_a_later_generation_ends_the_run_on_every_rank) {
    WQ_REQUIRE_RANKS(2);
    wq::MpiTransport& transport = wq::test::shared_transport();
    for (const char* strategy : {"master_worker", "work_stealing", "adaptive"}) {
        wq::Options options;
        options.strategy = strategy;
        std::string caught;
        try {
            (void)wq::expand(
                transport, quadrature_roots(),
                [](const Interval& x, wq::Spawner<Interval>& spawn) {
                    if (x.depth == 5 && x.a == 0.02)
                        throw std::runtime_error("no interval at depth 5 from 0.02");
                    return wq::test::refine_task(x, spawn);
                },
                options);
            caught = "nothing";
        } catch (const wq::RemoteError& e) {
            caught = std::string("remote: ") + e.what();
        } catch (const wq::AbortedError& e) {
            caught = std::string("aborted: ") + e.what();
        }
        if (wq::test::world_rank() == 0) {
            EXPECT_EQ(caught.rfind("remote: ", 0), 0U) << strategy << ": " << caught;
            EXPECT_NE(caught.find("no interval at depth 5 from 0.02"), std::string::npos) << caught;
        } else {
            EXPECT_EQ(caught.rfind("aborted: ", 0), 0U) << strategy << ": " << caught;
        }
    }
}

TEST(MpiExpandTest, ranks_with_different_options_fail_with_a_config_error_on_every_rank) {
    WQ_REQUIRE_RANKS(2);
    wq::MpiTransport& transport = wq::test::shared_transport();
    wq::Options options;
    options.strategy = wq::test::world_rank() == 1 ? "adaptive" : "master_worker";
    std::string caught;
    try {
        (void)wq::expand(transport, quadrature_roots(), wq::test::refine_task, options);
    } catch (const wq::ConfigError& e) {
        caught = e.what();
    }
    EXPECT_NE(caught.find("different configurations"), std::string::npos) << "'" << caught << "'";
}

}  // namespace
