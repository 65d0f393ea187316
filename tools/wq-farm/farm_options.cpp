// wq-farm's command line (Boost.Program_options; flag names and values as the path tracer's).

#include "farm_options.hpp"

#include <cctype>
#include <cmath>
#include <iostream>
#include <string_view>

#include <boost/program_options.hpp>

#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>
#include <wq/strategy.hpp>

namespace po = boost::program_options;

namespace wq_farm {
namespace {

constexpr int kMaxSlots = 4096;
constexpr double kMaxTimeoutSeconds = 366.0 * 24 * 3600;

po::options_description describe() {
    po::options_description description(
        "wq-farm: runs a file of shell command lines as one load-balanced MPI job.\n"
        "Usage: mpirun -np P wq-farm [OPTIONS] TASKS   (TASKS: a file, or - for standard input)\n"
        "Each task runs under /bin/sh -c in a process group of its own, with WQ_TASK_ID, WQ_TASK_LINE,\n"
        "WQ_RANK and WQ_SLOT set. Exit status: 0 if every task succeeded, else the number of failed\n"
        "tasks up to 100, 101 for more, 2 for bad usage, 143 when stopped by SIGTERM.\nOptions");
    auto add = description.add_options();
    add("help", "print this help and exit");
    add("template", po::value<std::string>()->value_name("CMD"),
        "each line of TASKS is an argument: {} in CMD becomes it (shell-quoted), {#} the task's number "
        "(1-based); without {}, the argument is appended");
    add("slots", po::value<int>()->value_name("N"), "tasks at once per rank (1 to 4096; default 1)");
    add("strategy", po::value<std::string>()->value_name("NAME"),
        "static_block, static_cyclic, random, master_worker, work_stealing or adaptive (default "
        "master_worker)");
    add("chunk", po::value<std::string>()->value_name("POLICY"),
        "master_worker's chunk policy: ss, fixed:K, gss, tss, fac2, wf:W0,W1,..., awf-b, awf-c or af "
        "(default ss: one task per request)");
    add("prefetch", po::value<int>()->value_name("N"),
        "master_worker: requests in flight beyond the next task's (default 1)");
    add("coordinator", po::value<std::string>()->value_name("MODE"),
        "where rank 0's coordinator runs: auto, thread or dedicated (rank 0 runs no task); default auto");
    add("output-dir", po::value<std::string>()->value_name("DIR"),
        "each task's stdout in DIR/<id>.out and stderr in DIR/<id>.err (DIR is created); default: the "
        "job's stdout and stderr, grouped per task");
    add("keep-order", "grouped output in task order instead of completion order");
    add("joblog", po::value<std::string>()->value_name("FILE"),
        "GNU parallel's joblog (Seq Host Starttime JobRuntime Send Receive Exitval Signal Command), "
        "one line per task as it finishes, flushed");
    add("resume", "with --joblog: skip the tasks it records as done with the same command text");
    add("resume-failed", "as --resume, and run the tasks it records as failed again");
    add("retries", po::value<int>()->value_name("N"),
        "run a failed task again up to N times, on another rank where there is one (default 0)");
    add("timeout", po::value<double>()->value_name("SECONDS"),
        "per task: SIGTERM to its process group after SECONDS, SIGKILL after --kill-grace more");
    add("kill-grace", po::value<double>()->value_name("SECONDS"),
        "from SIGTERM to SIGKILL for --timeout, --halt now and SIGTERM (0 to 3600; default 2)");
    add("halt", po::value<std::string>()->value_name("WHEN,fail=K"),
        "never (default), soon,fail=K (start no task after K failures) or now,fail=K (kill the running "
        "tasks too)");
    add("progress", "a progress line on stderr: tasks done, failed and running, ETA");
    add("speculate",
        "tasks may safely run twice: let libwq re-issue a straggler's task to an idle rank; the copy "
        "that ends second is killed and the joblog records one result");
    return description;
}

// Boost 1.74 replaces a placeholder in its error texts by the argument until none is left, so an
// argument holding one would never end its error message.
void refuse_placeholders(int argc, const char* const* argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view word = argv[i];
        for (const std::string_view placeholder :
             {"%canonical_option%", "%option%", "%original_token%", "%value%", "%prefix%"}) {
            if (word.find(placeholder) != std::string_view::npos)
                throw UsageError("the argument '" + std::string(word) + "' is not valid.");
        }
    }
}

template <class T>
T get(const po::variables_map& vm, const char* name, T fallback) {
    return vm.count(name) != 0 ? vm[name].as<T>() : fallback;
}

}  // namespace

HaltPolicy parse_halt(const std::string& text) {
    HaltPolicy halt;
    if (text == "never")
        return halt;
    const std::size_t comma = text.find(',');
    const std::string when = text.substr(0, comma);
    const std::string bad = "--halt must be never, soon,fail=K or now,fail=K (K >= 1), not '" + text + "'.";
    if (comma == std::string::npos || (when != "soon" && when != "now"))
        throw UsageError(bad);
    const std::string rest = text.substr(comma + 1);
    if (rest.rfind("fail=", 0) != 0 || rest.size() == 5 || rest.size() > 15 ||
        rest.find_first_not_of("0123456789", 5) != std::string::npos)
        throw UsageError(bad);
    halt.failures = std::stoull(rest.substr(5));
    if (halt.failures == 0)
        throw UsageError(bad);
    halt.when = when == "now" ? HaltPolicy::When::now : HaltPolicy::When::soon;
    return halt;
}

std::optional<FarmOptions> parse_options(int argc, const char* const* argv) {
    refuse_placeholders(argc, argv);
    const po::options_description description = describe();
    po::options_description hidden;
    hidden.add_options()("tasks", po::value<std::vector<std::string>>());
    po::options_description all;
    all.add(description).add(hidden);
    po::positional_options_description positional;
    positional.add("tasks", -1);
    po::variables_map vm;
    try {
        po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
        po::notify(vm);
    } catch (const po::error& e) {
        std::string text = e.what();
        if (!text.empty())
            text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
        throw UsageError(text + ".");
    }
    if (vm.count("help") != 0) {
        std::cout << description << '\n';
        return std::nullopt;
    }
    FarmOptions options;
    const auto tasks = get(vm, "tasks", std::vector<std::string>{});
    if (tasks.size() != 1)
        throw UsageError(tasks.empty() ? "give the task file (or - for standard input); --help says more."
                                       : "give one task file, not " + std::to_string(tasks.size()) + ".");
    options.tasks = tasks.front();
    if (vm.count("template") != 0)
        options.command_template = vm["template"].as<std::string>();

    options.slots = get(vm, "slots", options.slots);
    if (options.slots < 1 || options.slots > kMaxSlots)
        throw UsageError("--slots must be from 1 to " + std::to_string(kMaxSlots) + ".");

    const std::string strategy = get(vm, "strategy", std::string("master_worker"));
    const std::string chunk = get(vm, "chunk", std::string("ss"));
    const std::string coordinator = get(vm, "coordinator", std::string("auto"));
    try {
        options.wq.strategy = wq::parse_strategy(strategy);
        options.wq.coordinator = wq::parse_coordinator_mode(coordinator);
        // the chunk policy is checked in main(), where the number of slots in all is known (wf's weights)
    } catch (const wq::ConfigError& e) {
        throw UsageError(e.what());
    }
    if (options.wq.coordinator == wq::CoordinatorMode::inline_)
        throw UsageError(
            "--coordinator inline would leave other ranks' requests waiting for a whole task; "
            "use auto, thread or dedicated.");
    options.wq.chunk = chunk;
    options.wq.prefetch = get(vm, "prefetch", options.wq.prefetch);
    if (options.wq.prefetch < 0 || options.wq.prefetch > 64)
        throw UsageError("--prefetch must be from 0 to 64.");

    if (vm.count("output-dir") != 0) {
        options.output_dir = vm["output-dir"].as<std::string>();
        if (options.output_dir->empty())
            throw UsageError("--output-dir must name a folder.");
    }
    options.keep_order = vm.count("keep-order") != 0;
    if (options.keep_order && options.output_dir)
        throw UsageError("--keep-order orders the grouped output; with --output-dir there is none to order.");
    if (vm.count("joblog") != 0) {
        options.joblog = vm["joblog"].as<std::string>();
        if (options.joblog->empty())
            throw UsageError("--joblog must name a file.");
    }
    options.resume = vm.count("resume") != 0;
    options.resume_failed = vm.count("resume-failed") != 0;
    if ((options.resume || options.resume_failed) && !options.joblog)
        throw UsageError(std::string(options.resume ? "--resume" : "--resume-failed") +
                         " needs --joblog FILE, the log of the run to resume.");
    options.resume = options.resume || options.resume_failed;

    options.retries = get(vm, "retries", options.retries);
    if (options.retries < 0 || options.retries > 1000)
        throw UsageError("--retries must be from 0 to 1000.");
    if (vm.count("timeout") != 0) {
        const double timeout_s = vm["timeout"].as<double>();
        if (!(timeout_s > 0.0 && timeout_s <= kMaxTimeoutSeconds))
            throw UsageError("--timeout must be a number of seconds above 0 and at most a year (31622400).");
        options.timeout_s = timeout_s;
    }
    options.kill_grace_s = get(vm, "kill-grace", options.kill_grace_s);
    if (!(options.kill_grace_s >= 0.0 && options.kill_grace_s <= 3600.0))
        throw UsageError("--kill-grace must be a number of seconds from 0 to 3600.");
    if (vm.count("halt") != 0)
        options.halt = parse_halt(vm["halt"].as<std::string>());
    options.progress = vm.count("progress") != 0;
    options.speculate = vm.count("speculate") != 0;
    // Tasks have side effects: a second copy of one runs only when the user says it may.
    options.wq.reissue = options.speculate;
    return options;
}

}  // namespace wq_farm
