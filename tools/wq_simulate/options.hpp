#pragma once
// wq_simulate's command line.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <wq/options.hpp>
#include <wq/sim_transport.hpp>

namespace wq_simulate {

/// What the command line asks for.
struct Options {
    int ranks = 4;
    wq::Options wq;  ///< strategy, chunk, prefetch, grain, coordinator, seed
    std::string strategy = "master_worker";
    std::string chunk = "awf-c";
    std::string coordinator = "auto";
    std::optional<std::string> costs_file;  ///< --costs
    std::string cost_model = "uniform:0.001";
    std::size_t items = 100000;
    int tiles = 1;
    std::uint64_t seed = 1;
    std::size_t result_bytes = 24 * 64;  ///< a 64-pixel tile of three doubles
    wq::sim::Config sim;
    bool json = false;
    std::optional<std::string> ranks_csv;  ///< --ranks-csv: one line per rank
};

/// The parsed command line, or nothing after --help (printed on stdout). Throws UsageError.
std::optional<Options> parse_options(int argc, const char* const* argv);

}  // namespace wq_simulate
