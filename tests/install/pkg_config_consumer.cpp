// A program built against an installed libwq with nothing but `pkg-config --cflags --libs wq`
// (pkg_config_consumer.sh), run under mpirun. Each item's result is a string naming its square and
// the rank that computed it, so Boost.Serialization is instantiated in this program's own code; rank
// 0 prints the sum of the squares of 0..999 and how many items each rank computed.
#include <cstdio>
#include <string>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>

#include <wq/wq.hpp>

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
    wq::MpiTransport transport{boost::mpi::communicator{}};
    const int rank = transport.rank();
    wq::Options options;
    options.strategy = wq::StrategyKind::static_block;  // every rank gets items, whatever the timing
    const std::vector<std::string> results = wq::map(
        transport, 1000, [rank](std::size_t i) { return std::to_string(i * i) + "@" + std::to_string(rank); },
        options);
    if (rank != 0)
        return results.empty() ? 0 : 1;

    long sum = 0;
    std::vector<int> items_per_rank(static_cast<std::size_t>(transport.size()), 0);
    for (const std::string& result : results) {
        const std::size_t at = result.find('@');
        sum += std::stol(result.substr(0, at));
        ++items_per_rank.at(std::stoul(result.substr(at + 1)));
    }
    std::printf("ranks %d sum %ld items per rank", transport.size(), sum);
    bool every_rank_computed = true;
    for (const int items : items_per_rank) {
        std::printf(" %d", items);
        every_rank_computed = every_rank_computed && items > 0;
    }
    std::printf("\n");
    return sum == 332833500L && every_rank_computed ? 0 : 1;
}
