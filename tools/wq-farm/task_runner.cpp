// Spawning, watching and stopping one task (posix_spawn, poll on its pipes and a pidfd).

#include "task_runner.hpp"

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace wq_farm {
namespace {

using SteadyClock = std::chrono::steady_clock;

double seconds_between(SteadyClock::time_point from, SteadyClock::time_point to) {
    return std::chrono::duration<double>(to - from).count();
}

class Fd {
public:
    Fd() = default;
    explicit Fd(int fd) : _fd(fd) {}
    Fd(Fd&& other) noexcept : _fd(other.release()) {}
    Fd& operator=(Fd&& other) noexcept {
        reset(other.release());
        return *this;
    }
    ~Fd() { reset(); }
    [[nodiscard]] int get() const { return _fd; }
    int release() {
        const int fd = _fd;
        _fd = -1;
        return fd;
    }
    void reset(int fd = -1) {
        if (_fd >= 0)
            ::close(_fd);
        _fd = fd;
    }

private:
    int _fd = -1;
};

// The task's environment: ours without the WQ_ variables it gets anew (and OMP_NUM_THREADS if set
// for it), then those.
std::vector<char*> environment(std::vector<std::string>& own, const TaskSpec& spec,
                               const TaskLimits& limits) {
    own = {"WQ_TASK_ID=" + std::to_string(spec.id), "WQ_TASK_LINE=" + std::to_string(spec.line),
           "WQ_RANK=" + std::to_string(spec.rank), "WQ_SLOT=" + std::to_string(spec.slot)};
    if (limits.omp_threads > 0)
        own.push_back("OMP_NUM_THREADS=" + std::to_string(limits.omp_threads));
    std::vector<char*> env;
    for (char** entry = environ; *entry != nullptr; ++entry) {
        const std::string_view text(*entry);
        const bool replaced = text.starts_with("WQ_TASK_ID=") || text.starts_with("WQ_TASK_LINE=") ||
                              text.starts_with("WQ_RANK=") || text.starts_with("WQ_SLOT=") ||
                              (limits.omp_threads > 0 && text.starts_with("OMP_NUM_THREADS="));
        if (!replaced)
            env.push_back(*entry);
    }
    for (std::string& entry : own)
        env.push_back(entry.data());
    env.push_back(nullptr);
    return env;
}

void bind_to(pid_t pid, const std::string& cpu_list) {
    if (cpu_list.empty())
        return;
    cpu_set_t set;
    CPU_ZERO(&set);
    std::size_t at = 0;
    while (at < cpu_list.size()) {
        const std::size_t comma = cpu_list.find(',', at);
        const std::string cpu =
            cpu_list.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
        CPU_SET(std::stoi(cpu), &set);
        at = comma == std::string::npos ? cpu_list.size() : comma + 1;
    }
    (void)sched_setaffinity(pid, sizeof set, &set);  // a task that outran us stays unbound: harmless
}

// Appends what `fd` has to `sink`; false at end of file.
bool drain(int fd, std::string& sink, std::uint64_t& bytes) {
    std::array<char, 65536> buffer;  // NOLINT(cppcoreguidelines-pro-type-member-init): read fills it
    for (;;) {
        const ssize_t got = ::read(fd, buffer.data(), buffer.size());
        if (got > 0) {
            sink.append(buffer.data(), static_cast<std::size_t>(got));
            bytes += static_cast<std::uint64_t>(got);
            continue;
        }
        if (got == 0)
            return false;
        if (errno == EINTR)
            continue;
        return errno == EAGAIN || errno == EWOULDBLOCK;
    }
}

}  // namespace

std::string output_path(const std::string& output_dir, std::size_t id, bool err) {
    return output_dir + "/" + std::to_string(id) + (err ? ".err" : ".out");
}

TaskOutcome run_task(const TaskSpec& spec, const std::optional<std::string>& output_dir,
                     const TaskLimits& limits, const std::function<bool()>& stop) {
    TaskOutcome outcome;
    const std::string command(spec.command);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    Fd out_read, err_read, out_file, err_file;
    if (output_dir) {
        out_file.reset(::open(output_path(*output_dir, spec.id, false).c_str(),
                              O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
        err_file.reset(::open(output_path(*output_dir, spec.id, true).c_str(),
                              O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
        if (out_file.get() < 0 || err_file.get() < 0) {
            // The task cannot run without its output files: a failed task, said on this rank's stderr
            std::fprintf(stderr, "wq-farm: task %zu cannot write its output in %s: %s\n", spec.id,
                         output_dir->c_str(), std::strerror(errno));
            posix_spawn_file_actions_destroy(&actions);
            outcome.exit_code = 127;
            outcome.start_epoch_s =
                std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
            return outcome;
        }
        posix_spawn_file_actions_adddup2(&actions, out_file.get(), 1);
        posix_spawn_file_actions_adddup2(&actions, err_file.get(), 2);
    } else {
        std::array<int, 2> out_pipe{};
        std::array<int, 2> err_pipe{};
        if (::pipe2(out_pipe.data(), O_CLOEXEC) != 0 || ::pipe2(err_pipe.data(), O_CLOEXEC) != 0)
            throw std::runtime_error(std::string("wq-farm: pipe failed: ") + std::strerror(errno));
        out_read.reset(out_pipe[0]);
        err_read.reset(err_pipe[0]);
        out_file.reset(out_pipe[1]);
        err_file.reset(err_pipe[1]);
        posix_spawn_file_actions_adddup2(&actions, out_file.get(), 1);
        posix_spawn_file_actions_adddup2(&actions, err_file.get(), 2);
    }

    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    // A process group of its own, so that a timeout or a halt reaches everything the task started;
    // default signal handling and an empty mask, whatever wq-farm itself does with signals.
    posix_spawnattr_setpgroup(&attributes, 0);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attributes, &none);
    sigset_t defaults;
    sigemptyset(&defaults);
    for (const int signal : {SIGTERM, SIGINT, SIGHUP, SIGPIPE, SIGCHLD, SIGQUIT, SIGUSR1, SIGUSR2})
        sigaddset(&defaults, signal);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setflags(&attributes,
                             POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);

    std::vector<std::string> own;
    std::vector<char*> env = environment(own, spec, limits);
    std::string sh = "/bin/sh";
    std::string dash_c = "-c";
    std::array<char*, 4> argv{sh.data(), dash_c.data(), const_cast<char*>(command.c_str()), nullptr};

    const auto start = SteadyClock::now();
    outcome.start_epoch_s =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    pid_t pid = -1;
    const int spawned = posix_spawn(&pid, sh.c_str(), &actions, &attributes, argv.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    out_file.reset();  // the child holds its ends now; EOF comes when it (and its children) close them
    err_file.reset();
    if (spawned != 0) {
        outcome.exit_code = 127;
        outcome.err = std::string("wq-farm: cannot start /bin/sh: ") + std::strerror(spawned) + "\n";
        outcome.err_bytes = outcome.err.size();
        return outcome;
    }
    bind_to(pid, limits.cpu_list);

    Fd pidfd(static_cast<int>(::syscall(SYS_pidfd_open, pid, 0)));
    bool reaped = false;
    int status = 0;
    bool out_open = out_read.get() >= 0;
    bool err_open = err_read.get() >= 0;
    if (out_open)
        ::fcntl(out_read.get(), F_SETFL, O_NONBLOCK);
    if (err_open)
        ::fcntl(err_read.get(), F_SETFL, O_NONBLOCK);
    const auto deadline = limits.timeout_s ? start + std::chrono::duration_cast<SteadyClock::duration>(
                                                         std::chrono::duration<double>(*limits.timeout_s))
                                           : SteadyClock::time_point::max();
    std::optional<SteadyClock::time_point> kill_at;  // set when SIGTERM was sent
    bool killed = false;
    const auto terminate_group = [&](SteadyClock::time_point now) {
        if (kill_at)
            return;
        ::kill(-pid, SIGTERM);
        kill_at = now + std::chrono::duration_cast<SteadyClock::duration>(
                            std::chrono::duration<double>(limits.kill_grace_s));
    };

    while (!reaped || out_open || err_open) {
        std::array<pollfd, 3> fds{};
        nfds_t count = 0;
        int out_index = -1, err_index = -1, pid_index = -1;
        if (out_open) {
            out_index = static_cast<int>(count);
            fds[count++] = {out_read.get(), POLLIN, 0};
        }
        if (err_open) {
            err_index = static_cast<int>(count);
            fds[count++] = {err_read.get(), POLLIN, 0};
        }
        if (!reaped && pidfd.get() >= 0) {
            pid_index = static_cast<int>(count);
            fds[count++] = {pidfd.get(), POLLIN, 0};
        }
        // Wake at least every 20 ms to ask `stop`, and at the timeout's and the kill's moments; without
        // a pidfd (kernels before 5.3), every millisecond to look for the child's end.
        auto now = SteadyClock::now();
        double wait_s = pidfd.get() >= 0 || reaped ? 0.02 : 0.001;
        if (!kill_at && deadline != SteadyClock::time_point::max())
            wait_s = std::min(wait_s, std::max(0.0, seconds_between(now, deadline)));
        if (kill_at && !killed)
            wait_s = std::min(wait_s, std::max(0.0, seconds_between(now, *kill_at)));
        const int ready = ::poll(fds.data(), count, static_cast<int>(wait_s * 1000.0) + 1);
        if (ready < 0 && errno != EINTR)
            throw std::runtime_error(std::string("wq-farm: poll failed: ") + std::strerror(errno));
        if (out_index >= 0 && (fds[out_index].revents & (POLLIN | POLLHUP | POLLERR)) != 0)
            out_open = drain(out_read.get(), outcome.out, outcome.out_bytes);
        if (err_index >= 0 && (fds[err_index].revents & (POLLIN | POLLHUP | POLLERR)) != 0)
            err_open = drain(err_read.get(), outcome.err, outcome.err_bytes);
        if (!reaped && (pid_index < 0 || (fds[pid_index].revents & POLLIN) != 0)) {
            const pid_t done = ::waitpid(pid, &status, WNOHANG);
            if (done == pid) {
                reaped = true;
                outcome.runtime_s = seconds_between(start, SteadyClock::now());
            }
        }
        now = SteadyClock::now();
        if (now >= deadline && !kill_at && (!reaped || out_open || err_open)) {
            outcome.timed_out = true;
            terminate_group(now);
        }
        if (!kill_at && (!reaped || out_open || err_open) && stop && stop()) {
            outcome.interrupted = true;
            terminate_group(now);
        }
        if (kill_at && !killed && now >= *kill_at) {
            ::kill(-pid, SIGKILL);
            killed = true;
        }
    }
    if (WIFEXITED(status)) {
        outcome.exit_code = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
        outcome.signal = WTERMSIG(status);
    }
    // A timed-out task that caught SIGTERM and exited is still one the timeout ended.
    if (outcome.timed_out && outcome.signal == 0)
        outcome.signal = killed ? SIGKILL : SIGTERM;
    if (output_dir) {
        struct stat info {};
        if (::stat(output_path(*output_dir, spec.id, false).c_str(), &info) == 0)
            outcome.out_bytes = static_cast<std::uint64_t>(info.st_size);
        if (::stat(output_path(*output_dir, spec.id, true).c_str(), &info) == 0)
            outcome.err_bytes = static_cast<std::uint64_t>(info.st_size);
    }
    return outcome;
}

}  // namespace wq_farm
