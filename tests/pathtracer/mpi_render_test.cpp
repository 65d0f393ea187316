// The project's signature property: the image rendered over MPI ranks with any libwq strategy, chunk
// policy, rank count, thread count, coordinator mode, message size, slowdown or random delay has the
// bits of the serial render. Registered at 1, 2, 3 and 4 ranks, with MPI_THREAD_MULTIPLE and below.

#include <string>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <gtest/gtest.h>
#include <omp.h>
#include <pt/checksum.hpp>
#include <pt/render.hpp>
#include <pt/scene.hpp>

#include <wq/chunk_policy.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/testing.hpp>

#include "distributed.hpp"
#include "wq_test_support.hpp"

namespace {

// Small and odd, so that no strategy's arithmetic can hide behind even divisions.
const pt::RenderSettings kSettings{37, 23, 8};

std::uint64_t serial_checksum() {
    static const std::uint64_t checksum = pt::checksum(pt::render(pt::cornell_box(), kSettings, 1));
    return checksum;
}

// Renders with `options` on all ranks; on rank 0 checks the checksum against the serial render's.
void expect_serial_bits(const wq::Options& options, int threads, const std::string& what,
                        const wq::testing::Heterogeneity& heterogeneity = {}) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::RunReport report;
    const auto image = pt::app::render_distributed(transport, pt::cornell_box(), kSettings, options,
                                                   heterogeneity, threads, report);
    if (world.rank() == 0) {
        ASSERT_TRUE(image.has_value()) << what;
        EXPECT_EQ(pt::to_hex(pt::checksum(*image)), pt::to_hex(serial_checksum())) << what;
        std::size_t rows = 0;
        for (const auto& rank : report.ranks)
            rows += rank.items;
        EXPECT_EQ(rows, static_cast<std::size_t>(kSettings.height)) << what;
    } else {
        EXPECT_FALSE(image.has_value()) << "only rank 0 holds the image: " << what;
    }
}

std::vector<std::string> policies_for(const std::string& strategy, int ranks) {
    if (strategy != "master_worker")
        return {std::string(wq::default_chunk_policy)};
    std::string weights = "wf:1";
    for (int r = 1; r < ranks; ++r) {
        weights += ',';
        weights += std::to_string(r + 1);
    }
    return {"ss", "fixed:4", "gss", "tss", "fac2", weights, "awf-b", "awf-c", "af"};
}

TEST(MpiRender, every_strategy_and_chunk_policy_gives_the_serial_image) {
    const int ranks = wq::test::world_size();
    for (const auto& strategy : wq::strategy_names()) {
        for (const auto& chunk : policies_for(strategy, ranks)) {
            wq::Options options;
            options.strategy = strategy;
            options.chunk = chunk;
            expect_serial_bits(options, 1, strategy + "/" + chunk);
        }
    }
}

TEST(MpiRender, two_threads_per_rank_give_the_serial_image) {
    for (const auto& strategy : wq::strategy_names()) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = "gss";
        expect_serial_bits(options, 2, strategy + " x 2 threads");
    }
}

TEST(MpiRender, slowed_and_delayed_ranks_give_the_serial_image) {
    const int ranks = wq::test::world_size();
    for (const auto& strategy : wq::strategy_names()) {
        for (int threads : {1, 2}) {
            wq::Options options;
            options.strategy = strategy;
            wq::testing::Heterogeneity heterogeneity;
            heterogeneity.slowdown = wq::testing::parse_slowdown(std::to_string(ranks - 1) + "=3", ranks);
            heterogeneity.random_delay_s = 300e-6;
            heterogeneity.delay_seed = 17;
            expect_serial_bits(options, threads,
                               strategy + " slowed, delayed, " + std::to_string(threads) + " threads",
                               heterogeneity);
        }
    }
}

// Every coordinator mode the MPI library allows: a thread only with MPI_THREAD_MULTIPLE, inline on
// rank 0's thread always, dedicated (rank 0 renders nothing) from 2 ranks on.
TEST(MpiRender, every_coordinator_mode_gives_the_serial_image) {
    const boost::mpi::communicator world;
    const bool threads_allowed = wq::MpiTransport(world).supports_threads();
    std::vector<wq::CoordinatorMode> modes = {wq::CoordinatorMode::automatic, wq::CoordinatorMode::inline_};
    if (threads_allowed)
        modes.push_back(wq::CoordinatorMode::thread);
    if (world.size() >= 2)
        modes.push_back(wq::CoordinatorMode::dedicated);
    for (const auto mode : modes) {
        for (const auto& strategy : wq::strategy_names()) {
            wq::Options options;
            options.strategy = strategy;
            options.coordinator = mode;
            expect_serial_bits(options, 1,
                               strategy + " coordinator " + std::string(wq::coordinator_mode_name(mode)));
        }
    }
}

// Pieces of 1 KiB hold one row of 37 pixels (888 bytes): every chunk of more than a row travels in
// several messages, and the range body is called one row at a time.
TEST(MpiRender, results_in_pieces_of_one_row_give_the_serial_image) {
    for (const auto& strategy : wq::strategy_names()) {
        for (const char* chunk : {"fac2", "gss"}) {
            wq::Options options;
            options.strategy = strategy;
            options.chunk = chunk;
            options.max_message_bytes = 1024;
            expect_serial_bits(options, 2, strategy + "/" + chunk + " in 1 KiB pieces");
        }
    }
}

TEST(MpiRender, random_permutations_with_other_seeds_give_the_serial_image) {
    for (std::uint64_t seed : {1ULL, 2ULL, 0xdeadbeefULL}) {
        wq::Options options;
        options.strategy = "random";
        options.seed = seed;
        expect_serial_bits(options, 1, "random seed " + std::to_string(seed));
    }
}

}  // namespace
