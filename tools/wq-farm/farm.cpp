// The farm's rounds: the first runs every pending task; each later one runs the failed tasks that
// have retries left, each on another rank than the one it failed on where there is one.

#include "farm.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include <boost/mpi/collectives/broadcast.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <sched.h>
#include <unistd.h>

#include <wq/error.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/run.hpp>

#include "slot_transport.hpp"

namespace wq_farm {

/// What a task's body sends to rank 0 through libwq.
struct TaskReport {
    enum State : std::uint8_t {
        ran = 0,          ///< It ran to its end (or its timeout): a result for the joblog.
        skipped = 1,      ///< Not started: the farm is stopping, or a placeholder of a retry round.
        interrupted = 2,  ///< Killed by SIGTERM, --halt now or a faster copy: no result.
    };
    std::uint8_t state = ran;
    std::int32_t exit_code = 0;
    std::int32_t signal = 0;
    std::int32_t process = 0;  // the MPI rank that ran it
    double start_epoch_s = 0.0;
    double runtime_s = 0.0;
    std::uint64_t out_bytes = 0;
    std::string out;
    std::string err;

    [[nodiscard]] bool failed() const { return exit_code != 0 || signal != 0; }

    template <class Archive>
    void serialize(Archive& archive, unsigned /*version*/) {
        archive& state& exit_code& signal& process& start_epoch_s& runtime_s& out_bytes& out& err;
    }
};

namespace {

constexpr std::uint32_t kHole = UINT32_MAX;  // an item of a retry round that runs nothing

// Thrown by a task's body to end a run that must stop now (libwq aborts it on every rank).
struct StopRequested : std::runtime_error {
    StopRequested() : std::runtime_error("wq-farm is stopping (SIGTERM or --halt now)") {}
};

int cpus_of_this_process() {
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) != 0)
        return 1;
    return std::max(1, CPU_COUNT(&set));
}

// "12/400 tasks done, 1 failed, 8 running, 95.3 tasks/s, ETA 4 s" on stderr: redrawn on a terminal,
// a line every 10 s elsewhere.
class ProgressLine {
public:
    ProgressLine() : _terminal(::isatty(2) != 0) {}
    void show(std::size_t done, std::size_t total, std::size_t failed, std::size_t running, bool last) {
        const auto now = std::chrono::steady_clock::now();
        const double elapsed_s = std::chrono::duration<double>(now - _start).count();
        if (!last && std::chrono::duration<double>(now - _last).count() < (_terminal ? 0.2 : 10.0))
            return;
        _last = now;
        const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
        std::array<char, 32> eta{"ETA ?"};
        if (rate > 0.0)
            std::snprintf(eta.data(), eta.size(), "ETA %.0f s", static_cast<double>(total - done) / rate);
        std::fprintf(stderr, "%swq-farm: %zu/%zu tasks done, %zu failed, %zu running, %.1f tasks/s, %s%s",
                     _terminal ? "\r" : "", done, total, failed, running, rate, eta.data(),
                     _terminal && !last ? "\033[K" : "\n");
        std::fflush(stderr);
    }

private:
    bool _terminal;
    std::chrono::steady_clock::time_point _start = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point _last = _start - std::chrono::hours(1);
};

class Farm {
public:
    Farm(const boost::mpi::communicator& world, const FarmOptions& options, const TaskList& tasks,
         FarmPlan& plan)
        : _world(world),
          _options(options),
          _tasks(tasks),
          _plan(plan),
          _control(world, tasks.size(), options.speculate),
          _limits(slot_limits(options)),
          _mpi(world) {
        if (options.slots > 1)
            _slots = std::make_unique<SlotWorld>(_mpi, options.slots);
        if (world.rank() == 0) {
            _in_job.assign(tasks.size(), 0);
            for (const std::uint32_t id : plan.pending)
                _in_job[id] = 1;
            _total = plan.pending.size();
        }
    }

    int run() {
        std::vector<std::uint32_t> round = _plan.pending;
        std::unordered_map<std::uint32_t, int> failed_on;  // rank 0: a retried task's last process
        for (int attempt = 0; !round.empty(); ++attempt) {
            _attempt = attempt;
            run_round(round, attempt);
            if (_world.rank() == 0) {
                round.clear();
                if (!_control.stop_starting()) {
                    std::swap(_retry, failed_on);
                    _retry.clear();
                    round = place_retries(failed_on);
                }
            }
            if (_world.size() > 1)
                boost::mpi::broadcast(_world, round, 0);
        }
        _control.finish();
        int status = 0;
        if (_world.rank() == 0) {
            flush_in_order(true);
            if (_options.progress)
                _progress.show(_done, _total, _failed, 0, true);
            status = terminate_requested() ? kExitTerminated
                                           : static_cast<int>(std::min<std::size_t>(_failed, 101));
        }
        if (_world.size() > 1)
            boost::mpi::broadcast(_world, status, 0);
        return terminate_requested() ? kExitTerminated : status;
    }

private:
    // One round over `round`'s tasks, every slot a libwq rank of its own.
    void run_round(const std::vector<std::uint32_t>& round, int attempt) {
        wq::Options options = _options.wq;
        options.fingerprint =
            "wq-farm tasks=" + std::to_string(_tasks.fingerprint()) + " round=" + std::to_string(attempt);
        if (attempt > 0)  // retries are placed on the rank they must run on (place_retries)
            options.strategy = wq::StrategyKind::static_cyclic;
        const int slots = _options.slots;
        std::vector<std::exception_ptr> errors(static_cast<std::size_t>(slots));
        const auto slot_main = [&](int slot) {
            try {
                wq::Transport& transport = _slots ? _slots->slot(slot) : static_cast<wq::Transport&>(_mpi);
                wq::Options mine = options;
                if (transport.rank() == 0 && _options.progress) {
                    mine.progress_interval_s = 0.2;
                    mine.on_progress = [this, &round](std::size_t, std::size_t) {
                        _progress.show(_done, _total, _failed, running(round.size()), false);
                    };
                }
                (void)wq::map_to(
                    transport, round.size(), [&](std::size_t item) { return run_item(round[item], slot); },
                    [&](std::size_t item, TaskReport&& report) { deliver(round[item], std::move(report)); },
                    mine);
            } catch (const wq::Error&) {
                // A stop (SIGTERM, --halt now) ends the run by aborting it (run_item): not an error.
                if (!_control.kill_running())
                    errors[static_cast<std::size_t>(slot)] = std::current_exception();
            } catch (...) {
                errors[static_cast<std::size_t>(slot)] = std::current_exception();
            }
        };
        std::vector<std::thread> threads;
        for (int slot = 1; slot < slots; ++slot)
            threads.emplace_back(slot_main, slot);
        slot_main(0);
        for (std::thread& thread : threads)
            thread.join();
        for (const std::exception_ptr& error : errors) {
            if (error)
                std::rethrow_exception(error);
        }
        _round_delivered = 0;
    }

    // Rank 0's estimate of the tasks running now: every slot is busy until fewer tasks are left.
    [[nodiscard]] std::size_t running(std::size_t round_items) const {
        const std::size_t slots =
            static_cast<std::size_t>(_world.size()) * static_cast<std::size_t>(_options.slots);
        return std::min(slots, round_items - std::min(round_items, _round_delivered.load()));
    }

    TaskReport run_item(std::uint32_t id, int slot) {
        TaskReport report;
        report.process = _world.rank();
        if (_control.kill_running()) {
            // Stopping now: rather than skip the tasks left one request at a time (a million of them
            // would outlast SLURM's 30 s from SIGTERM to SIGKILL), abort the run, once the results of
            // the tasks that ended at the stop have had a moment to reach rank 0's joblog.
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            throw StopRequested();
        }
        if (id == kHole || _control.stop_starting() || _control.finished_elsewhere(id)) {
            report.state = TaskReport::skipped;
            return report;
        }
        const TaskSpec spec{_tasks.command(id), id, _tasks.line(id), _world.rank(), slot};
        const bool speculate = _options.speculate;
        TaskOutcome outcome = run_task(
            spec, _options.output_dir, _limits[static_cast<std::size_t>(slot)],
            [&] { return _control.kill_running() || (speculate && _control.finished_elsewhere(id)); });
        report.state = outcome.interrupted ? TaskReport::interrupted : TaskReport::ran;
        report.exit_code = outcome.exit_code;
        report.signal = outcome.signal;
        report.start_epoch_s = outcome.start_epoch_s;
        report.runtime_s = outcome.runtime_s;
        report.out_bytes = outcome.out_bytes;
        report.out = std::move(outcome.out);
        report.err = std::move(outcome.err);
        return report;
    }

    // Rank 0, on libwq's coordinator thread: one task's result.
    void deliver(std::uint32_t id, TaskReport&& report) {
        ++_round_delivered;
        if (id == kHole || report.state != TaskReport::ran)
            return;  // nothing ran to an end: the task stays to do (a resumed run picks it up)
        if (report.failed() && _attempt < _options.retries && !_control.stop_starting()) {
            _retry[id] = report.process;  // runs again in the next round; this attempt is not logged
            return;
        }
        _control.task_finished(id);  // --speculate: a copy still running is killed (not before a retry)
        ++_done;
        if (report.failed())
            ++_failed;
        if (_plan.joblog) {
            _plan.joblog->write(std::uint64_t{id} + 1, _plan.hosts[static_cast<std::size_t>(report.process)],
                                report.start_epoch_s, report.runtime_s, report.out_bytes, report.exit_code,
                                report.signal, _tasks.command(id));
        }
        if (!_options.output_dir) {
            if (_options.keep_order) {
                _held.emplace(id, std::make_pair(std::move(report.out), std::move(report.err)));
                _in_job[id] = 2;  // finished
                flush_in_order(false);
            } else {
                print(report.out, report.err);
            }
        }
        if (_options.halt.when != HaltPolicy::When::never && _failed >= _options.halt.failures)
            _control.halt(_options.halt.when == HaltPolicy::When::now);
    }

    static void print(const std::string& out, const std::string& err) {
        // A task's stdout, then its stderr, each whole: never interleaved with another task's.
        if (!out.empty()) {
            std::fwrite(out.data(), 1, out.size(), stdout);
            std::fflush(stdout);
        }
        if (!err.empty()) {
            std::fwrite(err.data(), 1, err.size(), stderr);
            std::fflush(stderr);
        }
    }

    // --keep-order: prints the finished tasks that no unfinished task precedes (at the end: all held).
    void flush_in_order(bool at_end) {
        if (!_options.keep_order)
            return;
        while (_next_printed < _in_job.size()) {
            const std::uint8_t state = _in_job[_next_printed];
            if (state == 1 && !at_end)
                break;
            if (state == 2) {
                const auto held = _held.find(static_cast<std::uint32_t>(_next_printed));
                print(held->second.first, held->second.second);
                _held.erase(held);
            }
            ++_next_printed;
        }
    }

    // The next round: the failed tasks, each on a process other than the one it failed on where
    // there is one, spread round-robin over the other processes and their slots; static_cyclic then
    // hands item k to worker k mod W, so the item list has each task at a position of its worker's.
    std::vector<std::uint32_t> place_retries(const std::unordered_map<std::uint32_t, int>& failed_on) {
        if (failed_on.empty())
            return {};
        const int processes = _world.size();
        const int slots = _options.slots;
        const bool dedicated = _options.wq.coordinator == wq::CoordinatorMode::dedicated;
        const int first_worker = dedicated ? 1 : 0;  // under dedicated rank 0 computes nothing
        const int workers = processes * slots - first_worker;
        std::vector<std::uint32_t> ids;
        for (const auto& [id, process] : failed_on)
            ids.push_back(id);
        std::sort(ids.begin(), ids.end());
        std::vector<std::vector<std::uint32_t>> per_worker(static_cast<std::size_t>(workers));
        std::size_t turn = 0;
        for (const std::uint32_t id : ids) {
            const int failed = failed_on.at(id);
            int process = 0;
            for (;;) {  // the next process in turn that is not the one it failed on (if there is another)
                process = static_cast<int>(turn++ % static_cast<std::size_t>(processes));
                if (process != failed || processes == 1)
                    break;
            }
            int vrank = process * slots + static_cast<int>((turn / static_cast<std::size_t>(processes)) %
                                                           static_cast<std::size_t>(slots));
            if (vrank < first_worker)  // rank 0's only slot coordinates: the next worker instead
                vrank = first_worker;
            per_worker[static_cast<std::size_t>(vrank - first_worker)].push_back(id);
        }
        std::size_t depth = 0;
        for (const auto& list : per_worker)
            depth = std::max(depth, list.size());
        std::vector<std::uint32_t> items(depth * static_cast<std::size_t>(workers), kHole);
        for (std::size_t w = 0; w < per_worker.size(); ++w) {
            for (std::size_t k = 0; k < per_worker[w].size(); ++k)
                items[k * static_cast<std::size_t>(workers) + w] = per_worker[w][k];
        }
        return items;
    }

    const boost::mpi::communicator& _world;
    const FarmOptions& _options;
    const TaskList& _tasks;
    FarmPlan& _plan;
    Control _control;
    std::vector<TaskLimits> _limits;
    wq::MpiTransport _mpi;
    std::unique_ptr<SlotWorld> _slots;
    int _attempt = 0;
    // Rank 0 only, touched by libwq's coordinator thread (one call at a time):
    std::vector<std::uint8_t> _in_job;  // 0: not run by this job, 1: to do, 2: finished
    std::size_t _next_printed = 0;
    std::map<std::uint32_t, std::pair<std::string, std::string>> _held;  // --keep-order's waiting output
    std::unordered_map<std::uint32_t, int> _retry;
    std::size_t _total = 0;
    std::size_t _done = 0;
    std::size_t _failed = 0;
    std::atomic<std::size_t> _round_delivered{0};
    ProgressLine _progress;
};

}  // namespace

std::vector<TaskLimits> slot_limits(const FarmOptions& options) {
    std::vector<TaskLimits> limits(static_cast<std::size_t>(options.slots));
    // A rank's CPUs (OMP_NUM_THREADS as wq-run sets it, else its affinity) shared among its slots.
    const int cpus = cpus_of_this_process();
    int threads = cpus;
    if (const char* omp = std::getenv("OMP_NUM_THREADS"); omp != nullptr && std::atoi(omp) > 0)
        threads = std::atoi(omp);
    cpu_set_t set;
    const bool bound =
        sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) < ::sysconf(_SC_NPROCESSORS_ONLN);
    std::vector<int> mine;
    if (bound) {
        for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
            if (CPU_ISSET(cpu, &set))
                mine.push_back(cpu);
        }
    }
    for (int slot = 0; slot < options.slots; ++slot) {
        TaskLimits& limit = limits[static_cast<std::size_t>(slot)];
        limit.timeout_s = options.timeout_s;
        limit.kill_grace_s = options.kill_grace_s;
        if (options.slots > 1) {
            limit.omp_threads = std::max(1, threads / options.slots);
            // A bound rank's slots each get their share of its cores, as wq-run binds ranks.
            if (bound && static_cast<int>(mine.size()) >= options.slots) {
                const std::size_t share = mine.size() / static_cast<std::size_t>(options.slots);
                for (std::size_t k = 0; k < share; ++k) {
                    if (!limit.cpu_list.empty())
                        limit.cpu_list += ',';
                    limit.cpu_list += std::to_string(mine[static_cast<std::size_t>(slot) * share + k]);
                }
            }
        }
    }
    return limits;
}

int run_farm(const boost::mpi::communicator& world, const FarmOptions& options, const TaskList& tasks,
             FarmPlan plan) {
    Farm farm(world, options, tasks, plan);
    return farm.run();
}

}  // namespace wq_farm
