#pragma once
/// @file
/// The small message interface every strategy talks through. Strategies never call MPI: the same code
/// runs over Boost.MPI (wq/mpi_transport.hpp), in-process with ranks as threads (wq/inprocess_transport.hpp)
/// and, later, in a discrete-event simulator.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace wq {

namespace detail {
class SessionTransport;
}

/// A message's bytes. libwq encodes its messages into it (src/core/messages.hpp).
using Bytes = std::vector<std::byte>;

/// Every rank has two mailboxes. Rank 0's coordinator (the master of master-worker, the collector of
/// results for every strategy) reads `coordinator`; every rank's worker reads `worker`. Two mailboxes
/// let rank 0 run its coordinator thread beside its worker without either taking the other's messages.
enum class Mailbox : std::uint8_t { coordinator = 0, worker = 1 };

/// One received message.
struct Message {
    int source = -1;  ///< The sending rank.
    int tag = 0;      ///< What the message is (the tag registry of src/core/messages.hpp).
    Bytes payload;    ///< Its bytes.
};

/// Point-to-point messages between the ranks of one run. Messages from one sender to one mailbox
/// arrive in the order they were sent (MPI's non-overtaking rule); nothing else is ordered, and a
/// large message from one sender must not hold up the others' (no head-of-line blocking).
/// A transport whose supports_threads() is true allows one thread per mailbox to use it at the same
/// time; otherwise every call must come from one thread (libwq then runs the coordinator inline).
class Transport {
public:
    virtual ~Transport() = default;

    /// This process's rank, 0..size()-1.
    [[nodiscard]] virtual int rank() const = 0;
    /// The number of ranks.
    [[nodiscard]] virtual int size() const = 0;
    /// True if two threads may use the transport at once, one per mailbox (MPI: MPI_THREAD_MULTIPLE).
    [[nodiscard]] virtual bool supports_threads() const = 0;

    /// Sends `payload` to mailbox `box` of rank `dest` (which may be this rank). Does not wait for the
    /// receiver: the transport owns the bytes until they are delivered.
    virtual void send(int dest, Mailbox box, int tag, Bytes payload) = 0;

    /// The next message in `box` of this rank, if one has arrived; never waits.
    [[nodiscard]] virtual std::optional<Message> try_receive(Mailbox box) = 0;

    /// The next message in `box`, waiting at most `timeout` for one to arrive. Waiting does not spin a
    /// core: the MPI transport tests with a growing sleep, the in-process one sleeps on a condition.
    [[nodiscard]] virtual std::optional<Message> receive_for(Mailbox box,
                                                             std::chrono::microseconds timeout) = 0;

    /// Waits until every message this rank sent has left its buffers (MPI: all sends completed),
    /// without spinning a core.
    virtual void flush() = 0;

    /// Waits, without spinning, until the messages this rank has sent but the transport still holds
    /// (MPI: sends not yet completed) add up to at most `bytes`: what bounds a worker's memory when it
    /// produces results faster than the network takes them. The in-process transport holds nothing.
    virtual void wait_for_sends_below(std::size_t bytes) = 0;

    /// Gives back the payload of a message received from `box` once it has been handled, so that the
    /// transport may receive into it again instead of allocating. Optional: the default drops it.
    virtual void recycle(Mailbox /*box*/, Bytes&& /*payload*/) {}

    /// Number of messages this rank has sent through this transport.
    [[nodiscard]] virtual std::uint64_t messages_sent() const = 0;

    /// The next message in `box`, waiting as long as it takes.
    [[nodiscard]] Message receive(Mailbox box) {
        for (;;) {
            if (auto message = receive_for(box, std::chrono::seconds(1)))
                return std::move(*message);
        }
    }

private:
    // libwq's bookkeeping of the sessions (runs, and the broadcasts between them) on this transport:
    // a rank that a run ended without (Options::silent_rank_s) may send its messages of that run
    // later, and they must not be taken for the next one's (src/core/session_transport.hpp).
    friend class detail::SessionTransport;
    std::uint32_t _sessions_begun = 0;
    std::vector<Message> _early[2];  // by mailbox: messages of a session this rank has not begun yet
};

}  // namespace wq
