// A parameter sweep over MPI with libwq: the Lyapunov exponent of the logistic map x -> r x (1 - x)
// for many values of r. Each point iterates until its estimate settles, so points near the onset of
// chaos cost far more than points in a periodic window. Each item's result is a small trivially
// copyable struct, which libwq sends as raw bytes.
//
//   mpirun -np 4 wq_sweep --points 20000 --output lyapunov.csv
//   mpirun -np 2 wq_sweep --check     # compares with a serial run and with known values

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <boost/mpi/environment.hpp>
#include <boost/program_options.hpp>

#include <wq/wq.hpp>

#include "../common/wq_errors.hpp"
#include "../common/wq_flags.hpp"

namespace {

struct Point {
    double r = 0.0;
    double lyapunov = 0.0;  // nats per iteration
    std::uint32_t iterations = 0;
};

constexpr double r_min = 2.5;
constexpr double r_max = 4.0;

Point lyapunov_at(std::size_t index, std::size_t points) {
    Point p;
    p.r = r_min + (r_max - r_min) * static_cast<double>(index) / static_cast<double>(points - 1);
    double x = 0.3;
    for (int i = 0; i < 1000; ++i)
        x = p.r * x * (1.0 - x);  // forget the start
    double sum = 0.0;
    double previous = 0.0;
    // Iterate in blocks until the running mean moves by less than 1e-5 (or 2 million steps).
    for (std::uint32_t n = 1; n <= 2'000'000; ++n) {
        x = p.r * x * (1.0 - x);
        sum += std::log(std::max(std::abs(p.r * (1.0 - 2.0 * x)), 1e-300));
        if (n % 4096 == 0) {
            const double mean = sum / n;
            p.iterations = n;
            if (std::abs(mean - previous) < 1e-5)
                break;
            previous = mean;
        }
    }
    p.lyapunov = sum / p.iterations;
    return p;
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, wq_examples::WqFlags::threading_level(argc, argv));
    const boost::mpi::communicator world;
    namespace po = boost::program_options;
    std::size_t points = 5000;
    wq_examples::WqFlags flags;
    std::string output;
    po::options_description description("wq_sweep: the logistic map's Lyapunov exponent over r in [2.5, 4]");
    description.add_options()("help", "show this help")("points", po::value(&points)->default_value(points),
                                                        "number of values of r (the items), at least 2")(
        "output", po::value(&output), "write r,lyapunov,iterations as CSV")(
        "check", "compare with a serial computation and known values on rank 0; exit 1 if wrong");
    flags.add_to(description);
    po::variables_map vm;
    try {
        po::store(po::parse_command_line(argc, argv, description), vm);
        po::notify(vm);
        if (points < 2)
            throw po::error("--points must be at least 2");
    } catch (const po::error& e) {
        if (world.rank() == 0)
            std::cerr << "wq_sweep: " << e.what() << "\n";
        return 2;
    }
    if (vm.count("help")) {
        if (world.rank() == 0)
            std::cout << description << "\n";
        return 0;
    }
    return wq_examples::exit_status_of("wq_sweep", world, [&] {
        const wq::Options options = flags.options();
        wq::MpiTransport transport(world);
        const auto sweep = wq::map(
            transport, points, [&](std::size_t i) { return lyapunov_at(i, points); }, options);
        if (world.rank() != 0)
            return 0;
        if (vm.count("check")) {
            for (std::size_t i = 0; i < points; ++i) {
                const Point serial = lyapunov_at(i, points);
                if (serial.lyapunov != sweep[i].lyapunov || serial.iterations != sweep[i].iterations) {
                    std::cerr << "wq_sweep: point " << i << " differs from the serial computation\n";
                    return 1;
                }
            }
            // Known values: ln 2 at r = 4 (fully chaotic); negative in the period-2 regime.
            const double at_4 = sweep.back().lyapunov;
            const double at_3_2 = lyapunov_at(static_cast<std::size_t>(std::lround(
                                                  (3.2 - r_min) / (r_max - r_min) * double(points - 1))),
                                              points)
                                      .lyapunov;
            if (std::abs(at_4 - std::log(2.0)) > 0.01 || !(at_3_2 < 0.0)) {
                std::cerr << "wq_sweep: exponent " << at_4 << " at r=4 (expected ln 2) or " << at_3_2
                          << " at r=3.2 (expected < 0) is wrong\n";
                return 1;
            }
            std::cout << "wq_sweep: " << points
                      << " points match the serial computation; lambda(4) = " << at_4 << "\n";
        }
        if (!output.empty()) {
            std::ofstream file(output);
            file << "r,lyapunov,iterations\n";
            for (const auto& p : sweep)
                file << p.r << "," << p.lyapunov << "," << p.iterations << "\n";
            if (!file) {
                std::cerr << "wq_sweep: cannot write " << output << "\n";
                return 2;
            }
        }
        return 0;
    });
}
