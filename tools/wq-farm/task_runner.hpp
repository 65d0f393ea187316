#pragma once
// One task: its command under /bin/sh -c, in a process group of its own, its output captured or
// written to files, a timeout that signals the whole group.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace wq_farm {

/// What a task ran with.
struct TaskSpec {
    std::string_view command;  ///< Its shell command line.
    std::size_t id = 0;        ///< WQ_TASK_ID, 0-based.
    std::uint32_t line = 0;    ///< WQ_TASK_LINE, its line in the task file.
    int rank = 0;              ///< WQ_RANK: the MPI rank running it.
    int slot = 0;              ///< WQ_SLOT: the rank's slot running it, 0-based.
};

/// How long a task may take and how it is stopped.
struct TaskLimits {
    std::optional<double> timeout_s;  ///< SIGTERM to the group after this.
    double kill_grace_s = 2.0;        ///< SIGKILL this long after SIGTERM.
    int omp_threads = 0;              ///< OMP_NUM_THREADS for the task; 0: leave it as it is.
    std::string cpu_list;             ///< CPUs to bind the task to (sched_setaffinity), "" for none.
};

/// How a task ended.
struct TaskOutcome {
    int exit_code = 0;            ///< Its exit status (0 if a signal ended it), as GNU parallel logs it.
    int signal = 0;               ///< The signal that ended it (SIGTERM for a timeout it obeyed), or 0.
    double start_epoch_s = 0.0;   ///< When it started, in seconds since 1970.
    double runtime_s = 0.0;       ///< How long it ran.
    std::uint64_t out_bytes = 0;  ///< Bytes it wrote to stdout.
    std::uint64_t err_bytes = 0;  ///< Bytes it wrote to stderr.
    std::string out;              ///< Its stdout, when captured.
    std::string err;              ///< Its stderr, when captured.
    bool timed_out = false;       ///< --timeout stopped it.
    bool interrupted = false;     ///< Stopped by `stop` (SIGTERM, --halt now, a faster copy): no result.

    [[nodiscard]] bool failed() const { return exit_code != 0 || signal != 0; }
};

/// Runs `spec.command` and waits for it to end and for its output to close. With `output_dir`, its
/// stdout and stderr go to DIR/<id>.out and DIR/<id>.err; otherwise they are captured. `stop` is
/// asked every 20 ms or so: once it says true, the task's group gets SIGTERM, and SIGKILL after the
/// grace period. A shell that cannot start gives exit code 127 and says why on the task's stderr.
TaskOutcome run_task(const TaskSpec& spec, const std::optional<std::string>& output_dir,
                     const TaskLimits& limits, const std::function<bool()>& stop);

/// A path of `output_dir` for task `id`'s stream: DIR/<id>.out or DIR/<id>.err.
std::string output_path(const std::string& output_dir, std::size_t id, bool err);

}  // namespace wq_farm
