// The project's signature property: the image rendered over MPI ranks with any libwq strategy, chunk
// policy, rank count, thread count, image size, prefetch depth, grain, coordinator mode, message size,
// slowdown or random delay has the bits of the serial render. Registered at 1, 2, 3 and 4 ranks, with
// MPI_THREAD_MULTIPLE and below. (bench/scripts/mpi_stress.py draws random combinations of all of
// these for hundreds of runs; ctest runs a short, seeded version of it.)

#include <map>
#include <string>
#include <tuple>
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
#include "shared_transport.hpp"
#include "wq_test_support.hpp"

namespace {

// Small and odd, so that no strategy's arithmetic can hide behind even divisions.
const pt::RenderSettings kSettings{37, 23, 8};

/// The checksum of the serial render of `settings` by the scalar kernel, one path at a time: the
/// reference every distributed render (with the packet kernel by default) must match.
std::uint64_t serial_checksum(const pt::RenderSettings& settings) {
    static std::map<std::tuple<int, int, int, pt::Integrator>, std::uint64_t> cache;
    const auto key = std::make_tuple(settings.width, settings.height, settings.spp, settings.integrator);
    const auto found = cache.find(key);
    if (found != cache.end()) {
        return found->second;
    }
    pt::RenderSettings scalar = settings;
    scalar.kernel = pt::Kernel::scalar;
    return cache[key] = pt::checksum(pt::render(pt::cornell_box(), scalar, 1));
}

std::string describe(const pt::RenderSettings& settings) {
    return std::to_string(settings.width) + "x" + std::to_string(settings.height) + " " +
           std::to_string(settings.spp) + " spp";
}

// Renders with `options` on all ranks; on rank 0 checks the checksum against the serial render's.
void expect_serial_bits(const wq::Options& options, int threads, const std::string& what,
                        const wq::testing::Heterogeneity& heterogeneity = {},
                        const pt::RenderSettings& settings = kSettings) {
    const boost::mpi::communicator world;
    wq::MpiTransport& transport = wq::test::shared_transport();
    wq::RunReport report;
    const std::string where = what + ", " + describe(settings) + ", " + std::to_string(threads) +
                              " thread(s), " + std::to_string(world.size()) + " rank(s)" +
                              (heterogeneity.none() ? "" : ", " + heterogeneity.describe());
    const auto image = pt::app::render_distributed(transport, pt::cornell_box(), settings, options,
                                                   heterogeneity, threads, report);
    if (world.rank() == 0) {
        ASSERT_TRUE(image.has_value()) << where;
        EXPECT_EQ(pt::to_hex(pt::checksum(*image)), pt::to_hex(serial_checksum(settings))) << where;
        std::size_t rows = 0;
        for (const auto& rank : report.ranks)
            rows += rank.items - rank.duplicate_items;  // a row copied (Options::reissue) counts once
        EXPECT_EQ(rows, static_cast<std::size_t>(settings.height)) << where;
    } else {
        EXPECT_FALSE(image.has_value()) << "only rank 0 holds the image: " << where;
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
    return {"ss",  "fixed:4", "mfsc",  "gss",   "tss",   "fac2", weights,
            "awf", "awf-b",   "awf-c", "awf-d", "awf-e", "af"};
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

// Every strategy under 1, 2 and 3 threads per rank, master_worker with every chunk policy.
TEST(MpiRender, one_to_three_threads_with_every_strategy_and_chunk_policy_give_the_serial_image) {
    const int ranks = wq::test::world_size();
    const pt::RenderSettings settings{37, 23, 4};
    for (int threads : {1, 2, 3}) {
        for (const auto& strategy : wq::strategy_names()) {
            for (const auto& chunk : policies_for(strategy, ranks)) {
                wq::Options options;
                options.strategy = strategy;
                options.chunk = chunk;
                expect_serial_bits(options, threads, strategy + "/" + std::string(chunk), {}, settings);
            }
        }
    }
}

// Sizes that catch off-by-ones: fewer rows than ranks (1, 2 and 3 rows), a width under 32 and a
// multiple of 32, odd and even, one pixel wide.
TEST(MpiRender, explicit_light_sampling_and_either_kernel_give_the_serial_image) {
    for (const pt::Integrator integrator : {pt::Integrator::path, pt::Integrator::nee}) {
        for (const pt::Kernel kernel : {pt::Kernel::packet, pt::Kernel::scalar}) {
            pt::RenderSettings settings{37, 23, 4};
            settings.integrator = integrator;
            settings.kernel = kernel;
            const std::string what = std::string(integrator == pt::Integrator::nee ? "nee" : "path") + ", " +
                                     (kernel == pt::Kernel::packet ? "packet" : "scalar") + " kernel, ";
            for (const std::string& strategy : wq::strategy_names()) {
                wq::Options options;
                options.strategy = strategy;
                expect_serial_bits(options, 2, what + strategy, {}, settings);
            }
        }
    }
}

TEST(MpiRender, every_image_size_gives_the_serial_image) {
    const std::vector<pt::RenderSettings> sizes = {{37, 23, 4}, {19, 13, 4}, {64, 32, 4}, {32, 3, 4},
                                                   {33, 2, 4},  {8, 1, 4},   {1, 17, 4},  {31, 33, 4}};
    for (const auto& settings : sizes) {
        for (const auto& strategy : wq::strategy_names()) {
            for (const char* chunk : {"awf-c", "ss", "fac2"}) {
                if (strategy != "master_worker" && std::string(chunk) != "awf-c") {
                    continue;
                }
                wq::Options options;
                options.strategy = strategy;
                options.chunk = chunk;
                expect_serial_bits(options, 2, strategy + "/" + chunk, {}, settings);
            }
        }
    }
}

// master_worker with 0 to 3 requests in flight beside the chunk being computed, for every policy.
TEST(MpiRender, every_prefetch_depth_gives_the_serial_image) {
    const int ranks = wq::test::world_size();
    const pt::RenderSettings settings{37, 23, 4};
    for (int prefetch : {0, 1, 2, 3}) {
        for (const auto& chunk : policies_for("master_worker", ranks)) {
            wq::Options options;
            options.strategy = "master_worker";
            options.chunk = chunk;
            options.prefetch = prefetch;
            expect_serial_bits(options, 1, "master_worker/" + chunk + " prefetch " + std::to_string(prefetch),
                               {}, settings);
        }
    }
}

// static_block in blocks of `grain` rows: grains that divide the height, that do not, and one above it.
TEST(MpiRender, static_blocks_of_several_rows_give_the_serial_image) {
    for (const pt::RenderSettings& settings : {pt::RenderSettings{37, 23, 4}, pt::RenderSettings{19, 3, 4}}) {
        for (std::size_t grain : {2U, 3U, 5U, 8U, 64U}) {
            for (int threads : {1, 2}) {
                wq::Options options;
                options.strategy = "static_block";
                options.grain = grain;
                expect_serial_bits(options, threads, "static_block grain " + std::to_string(grain), {},
                                   settings);
            }
        }
    }
}

// Random delays under several seeds, with each rank in turn three times slower.
TEST(MpiRender, slowed_and_delayed_ranks_give_the_serial_image) {
    const int ranks = wq::test::world_size();
    const pt::RenderSettings settings{37, 23, 4};
    for (const auto& strategy : wq::strategy_names()) {
        for (std::uint64_t seed : {17ULL, 1ULL, 2ULL, 0x5eedULL}) {
            const int threads = 1 + static_cast<int>(seed % 2);
            wq::Options options;
            options.strategy = strategy;
            options.seed = seed;
            wq::testing::Heterogeneity heterogeneity;
            heterogeneity.slowdown = wq::testing::parse_slowdown(
                std::to_string(static_cast<int>(seed % static_cast<std::uint64_t>(ranks))) + "=3", ranks);
            heterogeneity.random_delay_s = 300e-6;
            heterogeneity.delay_seed = seed;
            expect_serial_bits(options, threads, strategy + " seed " + std::to_string(seed), heterogeneity,
                               settings);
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

// master_worker in groups of 2 and 3 (wq::Options::group_size, --group-size): every policy, one and
// two threads, every coordinator mode, and a slowed, delayed rank.
TEST(MpiRender, master_worker_in_groups_gives_the_serial_image) {
    const boost::mpi::communicator world;
    const int ranks = world.size();
    const pt::RenderSettings settings{37, 23, 4};
    for (int group_size : {2, 3}) {
        const std::string groups = " groups of " + std::to_string(group_size);
        for (const auto& chunk : policies_for("master_worker", ranks)) {
            for (int threads : {1, 2}) {
                wq::Options options;
                options.strategy = "master_worker";
                options.chunk = chunk;
                options.group_size = group_size;
                expect_serial_bits(options, threads, "master_worker/" + chunk + groups, {}, settings);
            }
        }
        std::vector<wq::CoordinatorMode> modes = {wq::CoordinatorMode::inline_};
        if (wq::MpiTransport(world).supports_threads())
            modes.push_back(wq::CoordinatorMode::thread);
        if (ranks >= 2)
            modes.push_back(wq::CoordinatorMode::dedicated);
        for (const auto mode : modes) {
            wq::Options options;
            options.strategy = "master_worker";
            options.chunk = "gss";
            options.group_size = group_size;
            options.coordinator = mode;
            wq::testing::Heterogeneity heterogeneity;
            heterogeneity.slowdown = wq::testing::parse_slowdown(std::to_string(ranks - 1) + "=3", ranks);
            heterogeneity.random_delay_s = 200e-6;
            heterogeneity.delay_seed = static_cast<std::uint64_t>(group_size);
            expect_serial_bits(options, 1,
                               "master_worker/gss" + groups + ", slowed, coordinator " +
                                   std::string(wq::coordinator_mode_name(mode)),
                               heterogeneity, settings);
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
