// wq::expand() on the in-process transport (ranks as threads): an adaptive quadrature, whose tasks
// spawn tasks, gives the serial recursion's integral bit for bit and its tree, for every strategy,
// several chunk policies, 1-4 ranks and every coordinator placement; the tree comes back in
// depth-first order with parents and depths; tasks and results of Boost-serialised types; roots on
// rank 0 only; no roots; a body that throws in a later generation; ranks that disagree.

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cstdint>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <gtest/gtest.h>

#include <wq/wq.hpp>

#include "quadrature.hpp"
#include "strategy_cases.hpp"

namespace {

using wq::test::Interval;
using wq::test::Piece;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

using wq::test::Case;
using wq::test::case_name;

std::vector<Case> all_cases() {
    return wq::test::strategy_cases({"ss", "fixed:7", "gss", "fac2", "awf-b", "af"});
}

wq::Options options_of(const Case& c, wq::CoordinatorMode mode = wq::CoordinatorMode::automatic) {
    wq::Options options;
    options.strategy = c.strategy;
    options.chunk = c.chunk;
    options.coordinator = mode;
    return options;
}

// The quadrature of the tests: sin(1/x) over [0.02, 1] from 4 roots, to 1e-9.
std::vector<Interval> quadrature_roots() { return wq::test::roots(0.02, 1.0, 4, 1e-9); }

using Tree = wq::TaskTree<Interval, Piece>;

// Rank 0's tree of the quadrature at `ranks` ranks, and how many other ranks got tasks or results.
struct Expanded {
    Tree tree;
    int others_with_tasks = 0;
};
Expanded expand_quadrature(const Case& c, int ranks,
                           wq::CoordinatorMode mode = wq::CoordinatorMode::automatic, bool threads = true) {
    Expanded out;
    std::atomic<int> others{0};
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            Tree tree = wq::expand(transport, quadrature_roots(), wq::test::refine_task, options_of(c, mode));
            if (transport.rank() == 0)
                out.tree = std::move(tree);
            else if (!tree.tasks.empty() || !tree.results.empty())
                others.fetch_add(1);
        },
        threads);
    out.others_with_tasks = others.load();
    return out;
}

TEST(ExpandTest, the_quadrature_is_an_uneven_tree_whose_sum_depends_on_the_order) {
    const auto serial = wq::test::serial_quadrature(quadrature_roots());
    EXPECT_GT(serial.tasks, 500U);
    EXPECT_GE(serial.deepest, 12);
    // Adding the leaves in another order (right to left) changes the bits: the order is what the
    // bit-identity below pins.
    Tree tree;
    wq::run_in_process(
        1, [&](wq::Transport& t) { tree = wq::expand(t, quadrature_roots(), wq::test::refine_task); });
    double reversed = 0.0;
    for (auto it = tree.results.rbegin(); it != tree.results.rend(); ++it) {
        if (it->leaf)
            reversed += it->value;
    }
    EXPECT_NE(bits(reversed), bits(serial.sum));
    // And the quadrature is right: with u = 1/x the integral of sin(1/x) over [0.02, 1] is that of
    // sin(u)/u^2 over [1, 50], Ci(50) - sin(50)/50 - Ci(1) + sin(1) = 0.503686172656891 (Ci the
    // cosine integral; mpmath).
    EXPECT_NEAR(serial.sum, 0.503686172656891, 1e-8);
}

class ExpandStrategy : public ::testing::TestWithParam<Case> {};

TEST_P(ExpandStrategy, adaptive_quadrature_has_the_serial_bits_and_tree_at_1_to_4_ranks) {
    const auto serial = wq::test::serial_quadrature(quadrature_roots());
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const Expanded e = expand_quadrature(GetParam(), ranks);
        const std::string where =
            GetParam().strategy + "/" + GetParam().chunk + " P=" + std::to_string(ranks);
        EXPECT_EQ(bits(wq::test::sum_of_leaves(e.tree)), bits(serial.sum)) << where;
        EXPECT_EQ(e.tree.tasks.size(), serial.tasks) << where;
        EXPECT_EQ(static_cast<std::size_t>(std::count_if(e.tree.results.begin(), e.tree.results.end(),
                                                         [](const Piece& p) { return p.leaf; })),
                  serial.leaves)
            << where;
        EXPECT_EQ(e.tree.generations.size(), static_cast<std::size_t>(serial.deepest) + 1) << where;
        EXPECT_EQ(e.others_with_tasks, 0) << where << ": only rank 0 gets the tree";
    }
}

TEST_P(ExpandStrategy, same_bits_with_the_coordinator_inline_and_dedicated) {
    const auto serial = wq::test::serial_quadrature(quadrature_roots());
    for (int ranks : {2, 3}) {
        const Expanded inline_run =
            expand_quadrature(GetParam(), ranks, wq::CoordinatorMode::automatic, false);
        EXPECT_EQ(bits(wq::test::sum_of_leaves(inline_run.tree)), bits(serial.sum)) << "inline P=" << ranks;
        const Expanded dedicated = expand_quadrature(GetParam(), ranks, wq::CoordinatorMode::dedicated);
        EXPECT_EQ(bits(wq::test::sum_of_leaves(dedicated.tree)), bits(serial.sum)) << "dedicated P=" << ranks;
    }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, ExpandStrategy, ::testing::ValuesIn(all_cases()), case_name);

TEST(ExpandTest, the_tree_is_in_depth_first_order_with_parents_and_depths) {
    const Expanded e = expand_quadrature({"work_stealing", "fac2"}, 3);
    const Tree& tree = e.tree;
    ASSERT_FALSE(tree.tasks.empty());
    ASSERT_EQ(tree.results.size(), tree.tasks.size());
    ASSERT_EQ(tree.parent.size(), tree.tasks.size());
    ASSERT_EQ(tree.depth.size(), tree.tasks.size());
    double next_leaf_starts = 0.02;  // the leaves tile [0.02, 1] from left to right
    std::size_t roots = 0;
    for (std::size_t i = 0; i < tree.tasks.size(); ++i) {
        const Interval& x = tree.tasks[i];
        EXPECT_EQ(tree.depth[i], static_cast<std::size_t>(x.depth)) << i;
        if (tree.parent[i] == Tree::no_parent) {
            ++roots;
            EXPECT_EQ(x.depth, 0) << i;
        } else {
            const std::size_t p = tree.parent[i];
            ASSERT_LT(p, i) << "a parent comes before its children";
            EXPECT_EQ(tree.depth[p] + 1, tree.depth[i]) << i;
            EXPECT_FALSE(tree.results[p].leaf) << "a leaf spawned nothing";
            const Interval& parent = tree.tasks[p];
            const double m = 0.5 * (parent.a + parent.b);
            EXPECT_TRUE((x.a == parent.a && x.b == m) || (x.a == m && x.b == parent.b))
                << "task " << i << " is not a half of its parent";
        }
        if (tree.results[i].leaf) {
            EXPECT_EQ(x.a, next_leaf_starts) << "leaf " << i << " is not the next one to the right";
            next_leaf_starts = x.b;
        }
    }
    EXPECT_EQ(next_leaf_starts, 1.0);
    EXPECT_EQ(roots, 4U);
}

TEST(ExpandTest, every_generation_is_one_run_over_its_tasks) {
    const Expanded e = expand_quadrature({"master_worker", "gss"}, 2);
    std::vector<std::size_t> per_depth(e.tree.generations.size());
    for (std::size_t d : e.tree.depth)
        ++per_depth.at(d);
    for (std::size_t g = 0; g < e.tree.generations.size(); ++g) {
        std::size_t items = 0;
        for (const auto& rank : e.tree.generations[g].ranks)
            items += rank.items - rank.duplicate_items;  // copies (Options::reissue) counted once
        EXPECT_EQ(items, per_depth[g]) << "generation " << g;
    }
}

// Strings as tasks and results (Boost.Serialization): each task spawns its extensions by 'a' and
// 'b' while shorter than 4 characters; a serial recursion lists them in depth-first order.
std::string name_task(const std::string& task, wq::Spawner<std::string>& spawn) {
    if (task.size() < 4) {
        spawn(task + "a");
        spawn.spawn(task + "b");
    }
    return "<" + task + ">";
}
void serial_names(const std::string& task, std::vector<std::string>& out) {
    out.push_back("<" + task + ">");
    if (task.size() < 4) {
        serial_names(task + "a", out);
        serial_names(task + "b", out);
    }
}

TEST(ExpandTest, serialised_tasks_and_results_come_back_in_serial_order) {
    std::vector<std::string> expected;
    for (const char* root : {"x", "yy"})
        serial_names(root, expected);
    for (int ranks : {1, 2, 4}) {
        for (const char* strategy : {"master_worker", "adaptive", "static_cyclic"}) {
            std::vector<std::string> got;
            wq::run_in_process(ranks, [&](wq::Transport& transport) {
                wq::Options options;
                options.strategy = strategy;
                auto tree = wq::expand(transport, std::vector<std::string>{"x", "yy"}, name_task, options);
                if (transport.rank() == 0)
                    got = std::move(tree.results);
            });
            EXPECT_EQ(got, expected) << strategy << " P=" << ranks;
        }
    }
}

TEST(ExpandTest, only_rank_0s_roots_count) {
    const auto serial = wq::test::serial_quadrature(quadrature_roots());
    double sum = 0.0;
    wq::run_in_process(3, [&](wq::Transport& transport) {
        // Other ranks pass no roots, or different ones: theirs are not used.
        std::vector<Interval> roots;
        if (transport.rank() == 0)
            roots = quadrature_roots();
        else if (transport.rank() == 2)
            roots = wq::test::roots(0.5, 1.0, 1, 1e-3);
        auto tree = wq::expand(transport, roots, wq::test::refine_task);
        if (transport.rank() == 0)
            sum = wq::test::sum_of_leaves(tree);
    });
    EXPECT_EQ(bits(sum), bits(serial.sum));
}

TEST(ExpandTest, no_roots_run_no_generation) {
    for (int ranks = 1; ranks <= 3; ++ranks) {
        std::atomic<int> calls{0};
        std::atomic<int> generations{0};
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            auto tree = wq::expand(transport, std::vector<Interval>{},
                                   [&](const Interval& x, wq::Spawner<Interval>& s) {
                                       ++calls;
                                       return wq::test::refine_task(x, s);
                                   });
            generations += static_cast<int>(tree.generations.size());
            EXPECT_TRUE(tree.tasks.empty());
        });
        EXPECT_EQ(calls.load(), 0);
        EXPECT_EQ(generations.load(), 0);
    }
}

TEST(ExpandTest, a_body_that_throws_in_a_later_generation_ends_the_run_on_every_rank) {
    for (const char* strategy : {"master_worker", "work_stealing", "adaptive"}) {
        std::atomic<int> remote{0};
        std::atomic<int> aborted{0};
        std::string message;
        wq::run_in_process(3, [&](wq::Transport& transport) {
            wq::Options options;
            options.strategy = strategy;
            try {
                (void)wq::expand(
                    transport, quadrature_roots(),
                    [](const Interval& x, wq::Spawner<Interval>& s) {
                        if (x.depth == 3 && x.a == 0.02)
                            throw std::runtime_error("no interval at depth 3 from 0.02");
                        return wq::test::refine_task(x, s);
                    },
                    options);
            } catch (const wq::RemoteError& e) {
                ++remote;
                message = e.what();
            } catch (const wq::AbortedError&) {
                ++aborted;
            }
        });
        EXPECT_EQ(remote.load(), 1) << strategy << ": rank 0 reports the body's error";
        EXPECT_EQ(aborted.load(), 2) << strategy;
        EXPECT_NE(message.find("no interval at depth 3 from 0.02"), std::string::npos) << message;
    }
}

TEST(ExpandTest, a_journal_is_refused_on_every_rank) {
    std::atomic<int> config_errors{0};
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.journal = "/tmp/never-written-by-expand";
        try {
            (void)wq::expand(transport, quadrature_roots(), wq::test::refine_task, options);
        } catch (const wq::ConfigError& e) {
            if (std::string(e.what()).find("journal") != std::string::npos)
                ++config_errors;
        }
    });
    EXPECT_EQ(config_errors.load(), 2);
}

TEST(ExpandTest, ranks_with_different_options_fail_with_a_config_error_on_every_rank) {
    std::atomic<int> config_errors{0};
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = transport.rank() == 1 ? "adaptive" : "master_worker";
        try {
            (void)wq::expand(transport, quadrature_roots(), wq::test::refine_task, options);
        } catch (const wq::ConfigError&) {
            ++config_errors;
        }
    });
    EXPECT_EQ(config_errors.load(), 3);
}

}  // namespace
