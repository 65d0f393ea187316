#include "session_transport.hpp"

#include <algorithm>

#include <wq/error.hpp>

#include "../util/backoff.hpp"

namespace wq::detail {

SessionTransport::SessionTransport(Transport& inner, bool begin) : _inner(inner) {
    if (begin)
        ++inner._sessions_begun;
    _session = inner._sessions_begun % kSessions;
}

void SessionTransport::send(int dest, Mailbox box, int tag, Bytes payload) {
    if (tag < 0 || tag >= kTagSpan)
        throw ProtocolError("libwq bug: tag " + std::to_string(tag) + " is outside the engine's tags");
    _inner.send(dest, box, tag + kTagSpan * static_cast<int>(_session), std::move(payload));
}

std::optional<Message> SessionTransport::take(Mailbox box, Message&& message) {
    if (message.tag < 0)
        throw ProtocolError("a message with the negative tag " + std::to_string(message.tag));
    const auto session = static_cast<std::uint32_t>(message.tag / kTagSpan) % kSessions;
    const std::uint32_t ahead = (session + kSessions - _session) % kSessions;
    if (ahead == 0) {
        message.tag %= kTagSpan;
        return std::move(message);
    }
    if (ahead < kSessions / 2) {  // a later session's: keep it for that session
        _inner._early[static_cast<std::size_t>(box)].push_back(std::move(message));
        return std::nullopt;
    }
    _stale.fetch_add(1, std::memory_order_relaxed);  // an earlier session's: nobody waits for it any more
    _inner.recycle(box, std::move(message.payload));
    return std::nullopt;
}

std::optional<Message> SessionTransport::try_receive(Mailbox box) {
    auto& early = _inner._early[static_cast<std::size_t>(box)];
    // Kept messages of this session first, in the order they came (one sender's order is kept).
    for (auto it = early.begin(); it != early.end(); ++it) {
        if (static_cast<std::uint32_t>(it->tag / kTagSpan) == _session) {
            Message message = std::move(*it);
            early.erase(it);
            message.tag %= kTagSpan;
            return message;
        }
    }
    for (;;) {
        auto message = _inner.try_receive(box);
        if (!message)
            return std::nullopt;
        if (auto current = take(box, std::move(*message)))
            return current;
    }
}

std::optional<Message> SessionTransport::receive_for(Mailbox box, std::chrono::microseconds timeout) {
    if (auto message = try_receive(box))
        return message;
    const auto deadline = Backoff::Clock::now() + timeout;
    for (;;) {
        const auto now = Backoff::Clock::now();
        if (now >= deadline)
            return std::nullopt;
        // The inner transport waits without spinning; what it hands over may be of another session.
        auto message =
            _inner.receive_for(box, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now) +
                                        std::chrono::microseconds(1));
        if (!message)
            return std::nullopt;
        if (auto current = take(box, std::move(*message)))
            return current;
    }
}

}  // namespace wq::detail
