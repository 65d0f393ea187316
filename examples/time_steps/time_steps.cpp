// An outer time-step loop over libwq: every step maps the same cells again, and the loop's memory
// (wq::LoopHistory, Options::loop) carries what one step learned into the next: the cost map that
// strategy "auto" simulates its candidates on, and the weights of chunk policy "awf". The cells'
// costs drift from step to step (a hot spot moving across the grid), as in a simulation whose
// expensive region moves.
//
//   mpirun -np 4 wq_time_steps --steps 8 --strategy auto      # says what auto chose at each step
//   mpirun -np 4 wq_time_steps --steps 8 --chunk awf          # AWF: weights updated between steps
//   mpirun -np 2 wq_time_steps --check                        # every step against a serial run

#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <vector>

#include <boost/mpi/environment.hpp>
#include <boost/program_options.hpp>

#include <wq/loop_history.hpp>
#include <wq/wq.hpp>
#ifdef WQ_EXAMPLE_WITH_SIM
#include <wq/sim_choose.hpp>
#endif

#include "../common/wq_errors.hpp"
#include "../common/wq_flags.hpp"

namespace {

// Cell `cell` of `cells` at step `step`: an iteration count that peaks where the hot spot is now, and
// a value that depends on nothing else (so every strategy gives the same bits).
double cell_value(std::size_t cell, std::size_t cells, int step, int steps) {
    const double where = static_cast<double>(cell) / static_cast<double>(cells);
    const double hot = (static_cast<double>(step) + 0.5) / static_cast<double>(steps);
    const auto work =
        static_cast<std::uint32_t>(2000.0 + 60000.0 * std::exp(-std::pow((where - hot) / 0.08, 2)));
    double x = where;
    for (std::uint32_t i = 0; i < work; ++i)
        x = std::fmod(x * 3.9 * (1.0 - x / 4.0) + 0.1, 1.0);
    return x;
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, wq_examples::WqFlags::threading_level(argc, argv));
    const boost::mpi::communicator world;
#ifdef WQ_EXAMPLE_WITH_SIM
    wq::sim::enable_auto_strategy();
#endif
    namespace po = boost::program_options;
    std::size_t cells = 2000;
    int steps = 6;
    wq_examples::WqFlags flags;
    po::options_description description("wq_time_steps: one wq::map per time step, with the loop's memory");
    description.add_options()("help", "show this help")("cells", po::value(&cells)->default_value(cells),
                                                        "cells (items) per step, at least 1")(
        "steps", po::value(&steps)->default_value(steps), "time steps, 1 to 1000")(
        "check", "compare every step with a serial computation on rank 0; exit 1 if one differs");
    flags.add_to(description);
    po::variables_map vm;
    try {
        po::store(po::parse_command_line(argc, argv, description), vm);
        po::notify(vm);
        if (cells < 1 || steps < 1 || steps > 1000)
            throw po::error("--cells must be at least 1 and --steps from 1 to 1000");
    } catch (const po::error& e) {
        if (world.rank() == 0)
            std::cerr << "wq_time_steps: " << e.what() << "\n";
        return 2;
    }
    if (vm.count("help")) {
        if (world.rank() == 0)
            std::cout << description << "\n";
        return 0;
    }
    return wq_examples::exit_status_of("wq_time_steps", world, [&] {
        wq::Options options = flags.options();
        options.loop = std::make_shared<wq::LoopHistory>();  // the same history for every step
        wq::MpiTransport transport(world);
        for (int step = 0; step < steps; ++step) {
            wq::RunReport report;
            const std::vector<double> values = wq::map(
                transport, cells, [&](std::size_t cell) { return cell_value(cell, cells, step, steps); },
                options, &report);
            if (world.rank() != 0)
                continue;
            std::cout << "step " << step << ": " << report.wall_s << " s"
                      << (report.chosen_strategy.empty()
                              ? ""
                              : ", auto ran " + report.chosen_strategy +
                                    (report.chosen_chunk.empty() ? "" : "/" + report.chosen_chunk))
                      << "\n";
            if (vm.count("check")) {
                for (std::size_t cell = 0; cell < cells; ++cell) {
                    if (values[cell] != cell_value(cell, cells, step, steps)) {
                        std::cerr << "wq_time_steps: step " << step << ", cell " << cell
                                  << " differs from the serial computation\n";
                        return 1;
                    }
                }
            }
        }
        if (world.rank() == 0 && vm.count("check"))
            std::cout << "wq_time_steps: " << steps << " steps of " << cells
                      << " cells match the serial computation\n";
        return 0;
    });
}
