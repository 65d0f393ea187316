#pragma once
// The one way libwq waits for something that MPI cannot signal: look, and if it is not there, yield
// the core for a moment, then sleep for growing times. Nothing of libwq ever spins a core while it
// waits (see wq/mpi_transport.hpp for why blocking MPI calls would).
//
// The figures: an answer is usually within tens of microseconds, so the first 50 us only yield (the
// shortest sleep Linux gives is ~60 us); then sleeps double from 10 us to 1 ms. A waiter that has
// waited long wakes 1000 times a second at ~5 us each, half a percent of a core; a wait that ends
// early costs at most its own length again in latency.

#include <algorithm>
#include <chrono>
#include <thread>

namespace wq::detail {

class Backoff {
public:
    using Clock = std::chrono::steady_clock;

    /// A wait whose sleeps grow to `max_sleep` at most (1 ms unless a caller needs answers sooner).
    explicit Backoff(std::chrono::microseconds max_sleep = kDefaultMaxSleep) : _max_sleep(max_sleep) {}

    /// Waits a little: yields while the wait is young, then sleeps for doubling times up to the cap.
    void pause() {
        const auto now = Clock::now();
        if (now - _start < kYieldFor) {
            std::this_thread::yield();
            return;
        }
        std::this_thread::sleep_for(_sleep);
        _sleep = std::min(_sleep * 2, _max_sleep);
    }
    /// Something happened: the next pause starts short again.
    void reset() {
        _start = Clock::now();
        _sleep = kMinSleep;
    }
    /// When the current wait began.
    [[nodiscard]] Clock::time_point start() const { return _start; }

private:
    static constexpr std::chrono::microseconds kYieldFor{50};
    static constexpr std::chrono::microseconds kMinSleep{10};
    static constexpr std::chrono::microseconds kDefaultMaxSleep{1000};
    Clock::time_point _start = Clock::now();
    std::chrono::microseconds _max_sleep;
    std::chrono::microseconds _sleep = kMinSleep;
};

}  // namespace wq::detail
