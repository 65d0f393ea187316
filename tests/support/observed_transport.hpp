#pragma once

/// @file
/// In-process ranks whose messages the test can see: for tests that need an order of events (a steal
/// request sent before the victim's item ends, a release request before the slow rank's first item
/// ends) and force it with a latch in the body instead of hoping for it with a sleep.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include <wq/inprocess_transport.hpp>
#include <wq/transport.hpp>

#include "core/session_transport.hpp"

namespace wq::test {

/// What the observer of a world is told of each message, once it is in the destination's mailbox.
struct SentMessage {
    int source = -1;
    int dest = -1;
    Mailbox box = Mailbox::worker;
    int tag = 0;
};

using SendObserver = std::function<void(const SentMessage&)>;

/// A Transport that forwards everything to another and tells an observer of every message it sent.
/// The in-process transport delivers in send(), so when the observer runs the message can already be
/// received.
class ObservedTransport final : public Transport {
public:
    ObservedTransport(Transport& inner, SendObserver observer)
        : _inner(inner), _observer(std::move(observer)) {}

    [[nodiscard]] int rank() const override { return _inner.rank(); }
    [[nodiscard]] int size() const override { return _inner.size(); }
    [[nodiscard]] bool supports_threads() const override { return _inner.supports_threads(); }
    void send(int dest, Mailbox box, int tag, Bytes payload) override {
        _inner.send(dest, box, tag, std::move(payload));
        // The engine's tag, without the session libwq adds to it (src/core/session_transport.hpp).
        _observer(SentMessage{_inner.rank(), dest, box, tag % wq::detail::SessionTransport::kTagSpan});
    }
    [[nodiscard]] std::optional<Message> try_receive(Mailbox box) override { return _inner.try_receive(box); }
    [[nodiscard]] std::optional<Message> receive_for(Mailbox box,
                                                     std::chrono::microseconds timeout) override {
        return _inner.receive_for(box, timeout);
    }
    void flush() override { _inner.flush(); }
    void wait_for_sends_below(std::size_t bytes) override { _inner.wait_for_sends_below(bytes); }
    void recycle(Mailbox box, Bytes&& payload) override { _inner.recycle(box, std::move(payload)); }
    [[nodiscard]] std::uint64_t messages_sent() const override { return _inner.messages_sent(); }

private:
    Transport& _inner;
    SendObserver _observer;
};

/// run_in_process() with every rank's sends shown to `observer` (called on the sending thread).
inline void run_in_process_observed(int size, const SendObserver& observer,
                                    const std::function<void(Transport&)>& rank_main) {
    run_in_process(size, [&](Transport& inner) {
        ObservedTransport observed(inner, observer);
        rank_main(observed);
    });
}

/// A one-shot event: set() once from any thread, wait() until it is. A wait that would outlast
/// `limit` throws instead, so that a test whose forced order never comes fails rather than hangs.
class Flag {
public:
    void set() {
        {
            const std::lock_guard lock(_mutex);
            _set = true;
        }
        _changed.notify_all();
    }
    [[nodiscard]] bool is_set() const {
        const std::lock_guard lock(_mutex);
        return _set;
    }
    void wait(const std::string& what, std::chrono::seconds limit = std::chrono::seconds(30)) const {
        std::unique_lock lock(_mutex);
        if (!_changed.wait_for(lock, limit, [this] { return _set; })) {
            throw std::runtime_error("waited " + std::to_string(limit.count()) + " s in vain for " + what);
        }
    }

private:
    mutable std::mutex _mutex;
    mutable std::condition_variable _changed;
    bool _set = false;
};

/// An observer that sets `flag` once `source` has sent a message with `tag` to `dest`; `flag` must
/// outlive the observer.
inline SendObserver set_when_sent(Flag& flag, int source, int dest, int tag) {
    return [&flag, source, dest, tag](const SentMessage& m) {
        if (m.source == source && m.dest == dest && m.tag == tag) {
            flag.set();
        }
    };
}

}  // namespace wq::test
