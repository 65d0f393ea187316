#pragma once
/// @file
/// libwq: dynamic load balancing of embarrassingly parallel loops over MPI ranks.
///
/// A loop over items 0..N-1 whose iterations are independent but cost unequal, unknown amounts of
/// time is spread over the ranks by a strategy (static_block, static_cyclic, random, master_worker
/// with a chunk policy, work_stealing, adaptive), and the results come back to rank 0:
/// @code
// clang-format off
///   #include <wq/wq.hpp>
///   #include <boost/mpi/environment.hpp>
///
///   int main(int argc, char** argv) {
///       boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
///       wq::MpiTransport transport{boost::mpi::communicator{}};
///       wq::Options options;                       // master_worker with the default chunk policy
///       options.chunk = "gss";                     // or any name from wq::chunk_policy_names()
///       std::vector<double> squares =
///           wq::map(transport, 1000, [](std::size_t i) { return double(i) * i; }, options);
///       if (transport.rank() == 0)
///           std::printf("%g\n", squares[999]);     // rank 0 has all 1000 results
///   }
// clang-format on
/// @endcode
/// wq::map_to() hands results to a sink as they arrive instead, wq::for_each() has no results,
/// wq::reduce() folds them where they are computed, wq::expand() runs tasks that spawn tasks, and a
/// body may take a wq::Range to compute a contiguous run of items at once. Any MPI threading level
/// works (wq::CoordinatorMode). In tests, the same code runs on ranks that are threads of one
/// process: wq::run_in_process(4, [](wq::Transport& t) { ... }); wq/testing.hpp makes ranks slower
/// on demand.

#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>
#include <wq/expand.hpp>
#include <wq/inprocess_transport.hpp>
#include <wq/left_behind.hpp>
#include <wq/mpi_threading.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/range.hpp>
#include <wq/reduce.hpp>
#include <wq/run.hpp>
#include <wq/stats.hpp>
#include <wq/strategy.hpp>
#include <wq/transport.hpp>
