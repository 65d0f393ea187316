// The side channel of stop signals: rank 0 sends small messages, a watcher thread elsewhere reads them.

#include "control.hpp"

#include <chrono>
#include <csignal>
#include <mutex>

namespace wq_farm {
namespace {

volatile std::sig_atomic_t g_terminate = 0;

extern "C" void on_terminate(int /*signal*/) { g_terminate = 1; }

enum Tag : int { halt_soon = 1, halt_now = 2, finished = 3, over = 4 };

// Sleeps that double from 1 to 20 ms: the channel carries rare, small messages.
class Pause {
public:
    void reset() { _pause = std::chrono::milliseconds(1); }
    void wait() {
        std::this_thread::sleep_for(_pause);
        _pause = std::min(_pause * 2, std::chrono::milliseconds(20));
    }

private:
    std::chrono::milliseconds _pause{1};
};

}  // namespace

void install_termination_handler() {
    struct sigaction action {};
    action.sa_handler = on_terminate;
    sigemptyset(&action.sa_mask);
    sigaction(SIGTERM, &action, nullptr);
    sigaction(SIGINT, &action, nullptr);
}

bool terminate_requested() noexcept { return g_terminate != 0; }

Control::Control(const boost::mpi::communicator& world, std::size_t tasks, bool speculate)
    : _comm(world, boost::mpi::comm_duplicate) {
    if (speculate)
        _finished = std::vector<std::atomic<std::uint8_t>>(tasks);  // zeros (C++20 value-initializes)
    if (_comm.size() > 1)
        _watcher = std::thread([this] { _comm.rank() == 0 ? watch_signals() : watch(); });
}

Control::~Control() {
    _over = true;
    if (_watcher.joinable())
        _watcher.join();
}

void Control::send_all(int tag, long long value) {
    static std::mutex sending;  // the sink and the signal watcher may both send
    std::lock_guard lock(sending);
    for (int rank = 1; rank < _comm.size(); ++rank)
        _comm.send(rank, tag, value);
}

void Control::halt(bool now) {
    if (now ? _kill_running.exchange(true) : _stop_starting.exchange(true))
        return;
    send_all(now ? halt_now : halt_soon, 0);
}

void Control::task_finished(std::size_t id) {
    if (_finished.empty())
        return;
    _finished[id].store(1, std::memory_order_relaxed);
    if (_comm.size() > 1)
        send_all(finished, static_cast<long long>(id));
}

void Control::finish() {
    if (_comm.rank() == 0) {
        _over = true;  // the signal watcher first: it may send nothing after over
        if (_watcher.joinable())
            _watcher.join();
        send_all(over, 0);
    } else if (_watcher.joinable()) {
        _watcher.join();
    }
}

void Control::watch_signals() {
    while (!_over.load()) {
        if (terminate_requested()) {
            halt(true);
            return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

void Control::watch() {
    Pause pause;
    while (!_over.load()) {  // _over here: the run failed, and rank 0 will send nothing more
        const auto status = _comm.iprobe(0, boost::mpi::any_tag);
        if (!status) {
            pause.wait();
            continue;
        }
        pause.reset();
        long long value = 0;
        _comm.recv(0, status->tag(), value);
        switch (status->tag()) {
            case halt_soon:
                _stop_starting = true;
                break;
            case halt_now:
                _kill_running = true;
                break;
            case finished:
                if (!_finished.empty())
                    _finished[static_cast<std::size_t>(value)].store(1, std::memory_order_relaxed);
                break;
            default:
                return;  // over
        }
    }
}

}  // namespace wq_farm
