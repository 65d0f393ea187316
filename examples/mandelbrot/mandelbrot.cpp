// A Mandelbrot image computed row by row over MPI with libwq. Rows inside the set cost up to
// max-iter iterations per pixel and rows far outside almost nothing: the kind of loop whose
// iterations cost unequal, unknown amounts of time that libwq is for.
//
//   mpirun -np 4 wq_mandelbrot --width 1200 --height 800 --output mandelbrot.pgm
//   mpirun -np 3 wq_mandelbrot --check        # compares with a serial run on rank 0

#include <complex>
#include <cstdint>
#include <cstdio>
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

struct Settings {
    int width = 800;
    int height = 600;
    int max_iter = 2000;
};

// The escape counts of one row of the view [-2.2, 1] x [-1.2, 1.2].
std::vector<std::uint16_t> mandelbrot_row(const Settings& s, std::size_t row) {
    std::vector<std::uint16_t> counts(static_cast<std::size_t>(s.width));
    const double y = 1.2 - 2.4 * (static_cast<double>(row) + 0.5) / s.height;
    for (int column = 0; column < s.width; ++column) {
        const double x = -2.2 + 3.2 * (column + 0.5) / s.width;
        double zr = 0.0;
        double zi = 0.0;
        int n = 0;
        while (n < s.max_iter && zr * zr + zi * zi <= 4.0) {
            const double t = zr * zr - zi * zi + x;
            zi = 2.0 * zr * zi + y;
            zr = t;
            ++n;
        }
        counts[static_cast<std::size_t>(column)] = static_cast<std::uint16_t>(n);
    }
    return counts;
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, wq_examples::WqFlags::threading_level(argc, argv));
    const boost::mpi::communicator world;
    namespace po = boost::program_options;
    Settings settings;
    wq_examples::WqFlags flags;
    std::string output;
    po::options_description description("wq_mandelbrot: a Mandelbrot image over MPI with libwq");
    description.add_options()("help", "show this help")(
        "width", po::value(&settings.width)->default_value(settings.width), "image width in pixels")(
        "height", po::value(&settings.height)->default_value(settings.height),
        "image height in pixels (the items)")("max-iter",
                                              po::value(&settings.max_iter)->default_value(settings.max_iter),
                                              "iterations before a point counts as inside")(
        "output", po::value(&output), "write the image as a PGM file")(
        "check", "compare the result with a serial computation on rank 0; exit 1 if they differ");
    flags.add_to(description);
    po::variables_map vm;
    try {
        po::store(po::parse_command_line(argc, argv, description), vm);
        po::notify(vm);
        if (settings.width < 1 || settings.height < 1 || settings.max_iter < 1 || settings.max_iter > 65535) {
            throw po::error("width, height must be positive and max-iter in 1..65535");
        }
    } catch (const po::error& e) {
        if (world.rank() == 0)
            std::cerr << "wq_mandelbrot: " << e.what() << "\n";
        return 2;
    }
    if (vm.count("help")) {
        if (world.rank() == 0)
            std::cout << description << "\n";
        return 0;
    }
    return wq_examples::exit_status_of("wq_mandelbrot", world, [&] {
        const wq::Options options = flags.options();
        wq::MpiTransport transport(world);
        const auto height = static_cast<std::size_t>(settings.height);
        const auto rows = wq::map(
            transport, height, [&](std::size_t row) { return mandelbrot_row(settings, row); }, options);
        if (world.rank() != 0)
            return 0;
        if (vm.count("check")) {
            for (std::size_t row = 0; row < height; ++row) {
                if (rows[row] != mandelbrot_row(settings, row)) {
                    std::cerr << "wq_mandelbrot: row " << row << " differs from the serial computation\n";
                    return 1;
                }
            }
            std::cout << "wq_mandelbrot: " << height << " rows match the serial computation\n";
        }
        if (!output.empty()) {
            std::ofstream file(output, std::ios::binary);
            file << "P5\n" << settings.width << " " << settings.height << "\n255\n";
            for (const auto& row : rows) {
                for (std::uint16_t n : row)
                    file.put(static_cast<char>(n >= settings.max_iter ? 0 : 255 - (n * 7) % 256));
            }
            if (!file) {
                std::cerr << "wq_mandelbrot: cannot write " << output << "\n";
                return 2;
            }
        }
        return 0;
    });
}
