#pragma once
// wq-farm's command line.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>

#include <wq/options.hpp>

namespace wq_farm {

/// Bad input from the user: one sentence, exit status 2 on every rank, before any task runs.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// When to stop a farm after failures (GNU parallel's --halt).
struct HaltPolicy {
    enum class When {
        never,  ///< Run every task whatever fails (the default).
        soon,   ///< Start no task after the K-th failure; let the running ones finish.
        now,    ///< Kill the running tasks at the K-th failure.
    };
    When when = When::never;
    std::size_t failures = 1;  ///< K: the failures that halt the farm.
};

/// Everything the command line says.
struct FarmOptions {
    std::string tasks;                            ///< The task file, "-" for standard input.
    std::optional<std::string> command_template;  ///< --template: each line is an argument of it.
    int slots = 1;                                ///< Tasks at once per rank.
    std::optional<std::string> output_dir;        ///< Each task's output in DIR/<id>.out and .err.
    bool keep_order = false;                      ///< Grouped output in task order.
    std::optional<std::string> joblog;            ///< GNU parallel's joblog, written by rank 0.
    bool resume = false;                          ///< Skip the tasks the joblog records as done.
    bool resume_failed = false;                   ///< ... and rerun the failed ones.
    int retries = 0;                              ///< Runs again of a failed task.
    std::optional<double> timeout_s;              ///< Per task; SIGTERM to its group, then SIGKILL.
    double kill_grace_s = 2.0;                    ///< From SIGTERM to SIGKILL.
    HaltPolicy halt;                              ///< When failures stop the farm.
    bool progress = false;                        ///< A progress line on stderr.
    bool speculate = false;                       ///< Tasks may run twice (libwq's re-issue).
    wq::Options wq;                               ///< Strategy, chunk policy, prefetch, coordinator.
};

/// Parses the command line; std::nullopt after printing --help. Throws UsageError. Checks the
/// command line alone; what needs the file system is checked by prepare_farm().
std::optional<FarmOptions> parse_options(int argc, const char* const* argv);

/// "--halt now,fail=3" and its kin; throws UsageError.
HaltPolicy parse_halt(const std::string& text);

}  // namespace wq_farm
