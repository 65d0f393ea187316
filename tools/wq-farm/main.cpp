// wq-farm: runs a file of shell command lines as one load-balanced MPI job (docs/FARM.md).
//
// Exit status: 0 if every task succeeded, the number of failed tasks up to 100, 101 for more, 2 for
// bad usage (one sentence on stderr from rank 0, every rank exits 2, before any task runs), 143 when
// stopped by SIGTERM or SIGINT, 1 for any other failure.

#include <array>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include <boost/mpi/collectives/broadcast.hpp>
#include <boost/mpi/collectives/gather.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <unistd.h>

#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>

#include "control.hpp"
#include "farm.hpp"
#include "farm_options.hpp"
#include "joblog.hpp"
#include "task_list.hpp"

namespace {

using namespace wq_farm;

constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

std::string host_name() {
    std::array<char, 256> name{};
    if (::gethostname(name.data(), name.size() - 1) != 0)
        return "localhost";
    return name.data();
}

// Creates the output folder if need be and checks that this rank can write in it.
void check_output_dir(const std::string& dir, int rank) {
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error)
        throw UsageError("cannot create the output folder " + dir + ": " + error.message() + ".");
    if (!std::filesystem::is_directory(dir, error))
        throw UsageError("the output folder " + dir + " is not a folder.");
    const std::string probe =
        dir + "/.wq-farm-probe-" + std::to_string(rank) + "-" + std::to_string(::getpid());
    {
        std::ofstream out(probe);
        if (!out)
            throw UsageError("cannot write in the output folder " + dir + ": " + std::strerror(errno) + ".");
    }
    std::filesystem::remove(probe, error);
}

// Rank 0: everything that can be wrong with the input, checked before any task runs.
FarmPlan prepare(const FarmOptions& options, TaskList& tasks) {
    tasks = TaskList::read(options.tasks, options.command_template);
    if (options.output_dir)
        check_output_dir(*options.output_dir, 0);
    FarmPlan plan;
    std::vector<std::uint8_t> done(tasks.size(), 0);
    if (options.resume)
        done = resume_state(*options.joblog, read_joblog(*options.joblog), tasks, options.resume_failed,
                            options.tasks)
                   .done;
    for (std::size_t id = 0; id < tasks.size(); ++id) {
        if (done[id] == 0)
            plan.pending.push_back(static_cast<std::uint32_t>(id));
    }
    if (options.joblog)  // last: a new joblog empties the old one only once all else is right
        plan.joblog = std::make_unique<JoblogWriter>(*options.joblog, options.resume);
    return plan;
}

int farm_main(int argc, char** argv, const boost::mpi::environment& env,
              const boost::mpi::communicator& world) {
    const bool root = world.rank() == 0;
    const auto refuse = [&](const std::string& sentence) {
        if (root)
            std::cerr << "wq-farm: " << sentence << (sentence.ends_with('.') ? "\n" : ".\n");
        return kExitUsage;
    };
    if (env.thread_level() < boost::mpi::threading::multiple)
        return refuse(
            "wq-farm needs an MPI library with MPI_THREAD_MULTIPLE (its slots and its stop "
            "signals use MPI from several threads).");
    std::optional<FarmOptions> options;
    try {
        options = parse_options(argc, argv);
    } catch (const UsageError& e) {
        return refuse(e.what());
    }
    if (!options)
        return 0;
    // What depends on the number of libwq ranks (every slot is one), checked before any file is touched.
    const int slot_ranks = world.size() * options->slots;
    if (options->wq.coordinator == wq::CoordinatorMode::dedicated && slot_ranks < 2)
        return refuse(
            "--coordinator dedicated needs at least 2 slots in all (ranks x --slots), as rank 0's "
            "first slot then runs no task.");
    try {
        const bool dedicated = options->wq.coordinator == wq::CoordinatorMode::dedicated;
        (void)wq::make_chunk_policy(options->wq.chunk.name(), slot_ranks - (dedicated ? 1 : 0));
    } catch (const wq::ConfigError& e) {
        return refuse(std::string(e.what()) + " (every slot is a libwq rank: " + std::to_string(slot_ranks) +
                      " here)");
    }

    // Rank 0 reads and checks; every rank hears the verdict before anything runs.
    TaskList tasks;
    FarmPlan plan;
    std::string problem;
    if (root) {
        try {
            plan = prepare(*options, tasks);
        } catch (const UsageError& e) {
            problem = e.what();
        }
    }
    if (world.size() > 1)
        boost::mpi::broadcast(world, problem, 0);
    if (!problem.empty())
        return refuse(problem);
    if (options->output_dir && world.size() > 1) {  // every node must be able to write there
        std::string mine;
        try {
            if (!root)
                check_output_dir(*options->output_dir, world.rank());
        } catch (const UsageError& e) {
            mine = "rank " + std::to_string(world.rank()) + ": " + e.what();
        }
        std::vector<std::string> all;
        boost::mpi::gather(world, mine, all, 0);
        if (root) {
            for (const std::string& one : all) {
                if (!one.empty() && problem.empty())
                    problem = one;
            }
        }
        boost::mpi::broadcast(world, problem, 0);
        if (!problem.empty())
            return refuse(problem);
    }

    tasks = TaskList::broadcast(world, std::move(tasks));
    if (world.size() > 1)
        boost::mpi::broadcast(world, plan.pending, 0);
    const std::string host = host_name();
    if (world.size() > 1) {
        boost::mpi::gather(world, host, plan.hosts, 0);
    } else {
        plan.hosts = {host};
    }
    return run_farm(world, *options, tasks, std::move(plan));
}

}  // namespace

int main(int argc, char** argv) {
    boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
    boost::mpi::communicator world;
    install_termination_handler();
    try {
        return farm_main(argc, argv, env, world);
    } catch (const wq::ConfigError& e) {
        if (world.rank() == 0)
            std::cerr << "wq-farm: " << e.what()
                      << (std::string_view(e.what()).ends_with('.') ? "\n" : ".\n");
        return kExitUsage;
    } catch (const std::exception& e) {
        std::cerr << "wq-farm (rank " << world.rank() << "): " << e.what() << "\n";
        return kExitFailure;
    }
}
