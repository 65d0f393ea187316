#pragma once
// The libwq options every example takes on its command line, in one place: --strategy, --chunk,
// --prefetch, --coordinator and --threading. MPI's threading level has to be chosen before MPI starts,
// so main() asks threading_level() first and builds the rest after parsing.

#include <string>

#include <boost/mpi/environment.hpp>
#include <boost/program_options.hpp>

#include <wq/mpi_threading.hpp>
#include <wq/options.hpp>

namespace wq_examples {

class WqFlags {
public:
    /// The level to start MPI with: --threading's, else multiple. A bad name is reported by options().
    static boost::mpi::threading::level threading_level(int argc, const char* const* argv) {
        return wq::parse_threading(wq::threading_argument(argc, argv).value_or("multiple"),
                                   boost::mpi::threading::multiple);
    }

    /// Adds the flags to `description`.
    void add_to(boost::program_options::options_description& description) {
        namespace po = boost::program_options;
        description.add_options()("strategy", po::value(&_strategy)->default_value(_strategy),
                                  "libwq strategy")("chunk", po::value(&_chunk)->default_value(_chunk),
                                                    "chunk policy of master_worker")(
            "prefetch", po::value(&_prefetch)->default_value(_prefetch),
            "master_worker: requests in flight beyond the next chunk")(
            "coordinator", po::value(&_coordinator)->default_value(_coordinator),
            "where rank 0's coordinator runs: auto, thread, inline or dedicated")(
            "threading", po::value(&_threading)->default_value(_threading),
            "MPI threading level: multiple, serialized, funneled or single");
    }

    /// libwq's options from the parsed flags. Throws wq::ConfigError for a bad coordinator mode or
    /// threading level (strategy and chunk policy names are checked by libwq when the run starts).
    [[nodiscard]] wq::Options options() const {
        (void)wq::parse_threading(_threading);
        wq::Options options;
        options.strategy = _strategy;
        options.chunk = _chunk;
        options.prefetch = _prefetch;
        options.coordinator = wq::parse_coordinator_mode(_coordinator);
        return options;
    }

private:
    std::string _strategy = "master_worker";
    std::string _chunk = std::string(wq::default_chunk_policy);
    int _prefetch = 1;
    std::string _coordinator = "auto";
    std::string _threading = "multiple";
};

}  // namespace wq_examples
