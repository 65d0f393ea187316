#pragma once
// Internal: the sessions of a transport. Every run of the engine, and every broadcast between runs,
// is a session, numbered alike on every rank (they are collective). A run may end without a rank
// that stopped answering (Options::silent_rank_s): when that rank wakes, its messages of the old
// session (results, a steal request, its done) arrive while the others are in the next one, and
// so may messages between workers that the run's early end left in flight. So every message
// carries its session: the wire tag is the engine's tag plus kTagSpan times the session modulo
// kSessions. A message of an earlier session is dropped when it is received; one of a later
// session (a fast rank's hello while this one is still ending the last run) is kept for it.
//
// A rank lags the others by at most one session, since a session begins only with every rank's
// part in it (the handshake's hellos, a broadcast's bytes), so half of the kSessions numbers are
// read as "later" and half as "earlier".

#include <atomic>
#include <cstdint>
#include <optional>

#include <wq/transport.hpp>

namespace wq::detail {

/// The engine's view of a transport for one session: the same interface, with the session in
/// every tag. Made on the caller's transport at the start of a run or broadcast (`begin`), or to
/// look at the last session's leftovers after it (`begin` false, wq::wait_for_left_behind).
class SessionTransport final : public Transport {
public:
    /// Tags of the engine and strategies are below this (messages.hpp).
    static constexpr int kTagSpan = 1024;
    /// Sessions told apart; a lag of up to kSessions / 2 - 1 is read right.
    static constexpr std::uint32_t kSessions = 16;

    explicit SessionTransport(Transport& inner, bool begin = true);

    [[nodiscard]] int rank() const override { return _inner.rank(); }
    [[nodiscard]] int size() const override { return _inner.size(); }
    [[nodiscard]] bool supports_threads() const override { return _inner.supports_threads(); }
    void send(int dest, Mailbox box, int tag, Bytes payload) override;
    [[nodiscard]] std::optional<Message> try_receive(Mailbox box) override;
    [[nodiscard]] std::optional<Message> receive_for(Mailbox box, std::chrono::microseconds timeout) override;
    void flush() override { _inner.flush(); }
    void wait_for_sends_below(std::size_t bytes) override { _inner.wait_for_sends_below(bytes); }
    void recycle(Mailbox box, Bytes&& payload) override { _inner.recycle(box, std::move(payload)); }
    [[nodiscard]] std::uint64_t messages_sent() const override { return _inner.messages_sent(); }

    /// Messages of earlier sessions dropped so far by this object.
    [[nodiscard]] std::uint64_t stale_dropped() const noexcept {
        return _stale.load(std::memory_order_relaxed);
    }

private:
    // The message if it is of this session (its tag the engine's again); otherwise kept for a later
    // session or dropped as an earlier one's.
    std::optional<Message> take(Mailbox box, Message&& message);

    Transport& _inner;
    std::uint32_t _session;                // modulo kSessions
    std::atomic<std::uint64_t> _stale{0};  // both mailboxes' threads count
};

}  // namespace wq::detail
