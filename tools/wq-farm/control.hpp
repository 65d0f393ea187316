#pragma once
// What stops tasks, beside their own end: SIGTERM, --halt, and under --speculate a copy of a task
// that another rank has finished. Rank 0 decides; a small side channel (a communicator of its own)
// tells the other processes, whose watcher threads set the flags that their running tasks' loops
// read.

#include <atomic>
#include <cstddef>
#include <memory>
#include <thread>
#include <vector>

#include <boost/mpi/communicator.hpp>

namespace wq_farm {

/// Installs wq-farm's SIGTERM and SIGINT handler: it only sets a flag (terminate_requested()).
void install_termination_handler();
/// True once SIGTERM or SIGINT has arrived.
[[nodiscard]] bool terminate_requested() noexcept;

/// One process's view of the farm's stop signals. Collective to construct (it duplicates `world`).
class Control {
public:
    Control(const boost::mpi::communicator& world, std::size_t tasks, bool speculate);
    ~Control();
    Control(const Control&) = delete;
    Control& operator=(const Control&) = delete;

    /// No task may start any more (--halt soon, or any stop below).
    [[nodiscard]] bool stop_starting() const noexcept { return _stop_starting.load() || kill_running(); }
    /// Running tasks must be killed (SIGTERM here or on rank 0, --halt now).
    [[nodiscard]] bool kill_running() const noexcept { return _kill_running.load() || terminate_requested(); }
    /// Under --speculate: task `id` has a delivered result, so a copy still running is killed.
    [[nodiscard]] bool finished_elsewhere(std::size_t id) const noexcept {
        return !_finished.empty() && _finished[id].load(std::memory_order_relaxed) != 0;
    }

    /// Rank 0: stop starting tasks (`now`: kill the running ones too), on every process.
    void halt(bool now);
    /// Rank 0, under --speculate: task `id` is done; every process kills a copy of it.
    void task_finished(std::size_t id);
    /// Ends the watcher threads (collective: rank 0 tells the others, then every process joins).
    void finish();

private:
    void watch();          // other ranks: the side channel into the flags
    void watch_signals();  // rank 0: a SIGTERM here reaches every process
    void send_all(int tag, long long value);

    boost::mpi::communicator _comm;
    std::atomic<bool> _stop_starting{false};
    std::atomic<bool> _kill_running{false};
    std::vector<std::atomic<std::uint8_t>> _finished;  // --speculate: 1 for a task delivered
    std::atomic<bool> _over{false};
    std::thread _watcher;
};

}  // namespace wq_farm
