#pragma once
/// @file
/// After a run that ended without some ranks (Options::silent_rank_s, RunReport::left_behind).

#include <chrono>
#include <vector>

#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq {

/// On rank 0, after a run whose report names ranks left behind: waits up to `timeout` for each of
/// them to say that it has left the run (a rank does so as soon as it wakes and finds the run's end
/// in its mailbox), receiving and dropping meanwhile whatever they still send of that run, which a
/// rank left behind may need received before its own sends complete. Returns the ranks that did not
/// say so in time (empty: all have left, and the program may go on to MPI_Finalize, which one
/// stopped rank would hold up for every rank). On other ranks, and after a run that left nobody
/// behind, returns an empty list at once. Not collective; call it before the next run on `transport`.
std::vector<int> wait_for_left_behind(Transport& transport, const RunReport& report,
                                      std::chrono::duration<double> timeout);

}  // namespace wq
