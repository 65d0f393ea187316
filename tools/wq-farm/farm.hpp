#pragma once
// The farm itself: every slot of every rank a libwq rank, each task a libwq item, every result to
// rank 0, which logs it, prints its output and decides what runs again.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <boost/mpi/communicator.hpp>

#include <wq/transport.hpp>

#include "control.hpp"
#include "farm_options.hpp"
#include "joblog.hpp"
#include "task_list.hpp"
#include "task_runner.hpp"

namespace wq_farm {

/// The exit status of a farm stopped by SIGTERM or SIGINT (128 + SIGTERM, as a shell reports it).
constexpr int kExitTerminated = 143;

/// What rank 0 prepared before any task runs (the other ranks get `pending` only).
struct FarmPlan {
    std::vector<std::uint32_t> pending;    ///< The tasks to run, in id order.
    std::unique_ptr<JoblogWriter> joblog;  ///< Rank 0, with --joblog.
    std::vector<std::string> hosts;        ///< Rank 0: every rank's host name, for the joblog.
};

/// Runs the farm on every rank (collective) and returns its exit status, the same on every rank:
/// 0, the number of failed tasks up to 100, 101 for more, or kExitTerminated.
int run_farm(const boost::mpi::communicator& world, const FarmOptions& options, const TaskList& tasks,
             FarmPlan plan);

/// The limits every task of this process runs under: the timeout, and OMP_NUM_THREADS and CPUs for
/// each of `slots` slots after examples/slurm/wq-run's conventions (a rank's CPUs shared by its slots).
std::vector<TaskLimits> slot_limits(const FarmOptions& options);

}  // namespace wq_farm
