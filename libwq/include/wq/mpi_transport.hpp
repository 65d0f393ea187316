#pragma once
/// @file
/// The Transport for real runs, over MPI (Open MPI here; any MPI-3 library), at any threading level:
/// @code
///   boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);  // or funneled, single
///   wq::MpiTransport transport{boost::mpi::communicator{}};
/// @endcode
/// With MPI_THREAD_MULTIPLE, rank 0's coordinator runs on a thread beside its worker; with less,
/// libwq runs it on the calling thread between items (wq::CoordinatorMode), and every MPI call of
/// libwq comes from that thread.
///
/// Why nothing here ever blocks inside MPI. A blocking receive (MPI_Recv, MPI_Mrecv, MPI_Wait) does not
/// sleep: the library polls its progress engine until the message is complete, a whole core's worth.
/// That is no small matter even when the message has already been matched. A message above the eager
/// limit (4 KB for Open MPI's shared-memory transport; a 512-pixel row of doubles is 12 KB) travels
/// by rendezvous: the sender's first fragment announces it, the rest moves only when the sender enters
/// MPI again. A worker that sent a result and went back to computing enters MPI only at its next
/// result, so a blocking receive on rank 0 spins through a whole item's compute time. Measured on a
/// 2-core machine: rank 0's coordinator thread at 91 % of a core through a 2-rank render, next to the
/// two rendering threads, every rank 1.5x slower than it should be. Raising the eager limit only moves
/// the threshold, and every fast network has a rendezvous protocol. So every receive is started
/// non-blocking (MPI_Imrecv after a matched probe, or MPI_Irecv) and completed by MPI_Test under
/// receive_for()'s sleeping back-off; sends are MPI_Isend, completed by MPI_Test as later sends
/// happen, and flush() and the destructor test with the same back-off instead of MPI_Wait. Do not
/// "simplify" any of this into a blocking call.
///
/// For the same reason a mailbox keeps several receives in flight: a large result from a busy rank
/// may take a whole item's time to complete, and the messages of every other rank (and this rank's
/// own later small ones, in order behind it) are started and delivered meanwhile. A message is handed
/// out when it is complete and no earlier message from its sender is still incomplete, which keeps
/// MPI's per-sender order.

#include <array>
#include <mutex>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <mpi.h>

#include <wq/transport.hpp>

namespace wq {

/// Messages between the ranks of an MPI communicator. Each mailbox is its own duplicate of the
/// communicator, so libwq's messages never meet the application's and the two mailboxes of a rank
/// never meet each other. Construct it on every rank of `comm` at once (duplication is collective).
class MpiTransport final : public Transport {
public:
    /// How incoming messages are found.
    enum class Probe {
        /// `matched`, unless the environment variable WQ_MPI_PROBE says `plain` (for MPI libraries
        /// whose matched probes are missing or broken) or `matched`.
        automatic,
        /// MPI_Improbe + MPI_Imrecv: the message probed is the one received.
        matched,
        /// MPI_Iprobe + MPI_Irecv from the probed source and tag. Just as safe here: each mailbox has
        /// one reader, and MPI's non-overtaking rule makes the receive match the probed message.
        plain,
    };

    /// Duplicates `comm` once per mailbox. Works at every MPI threading level; supports_threads() says
    /// whether it is MPI_THREAD_MULTIPLE. Throws wq::TransportError if MPI fails.
    explicit MpiTransport(const boost::mpi::communicator& comm, Probe probe = Probe::automatic);
    /// Completes outstanding sends; after an aborted run, cancels those not received within 0.5 s.
    ~MpiTransport() override;
    MpiTransport(const MpiTransport&) = delete;
    MpiTransport& operator=(const MpiTransport&) = delete;

    [[nodiscard]] int rank() const override { return _rank; }
    [[nodiscard]] int size() const override { return _size; }
    [[nodiscard]] bool supports_threads() const override { return _threads; }
    void send(int dest, Mailbox box, int tag, Bytes payload) override;
    [[nodiscard]] std::optional<Message> try_receive(Mailbox box) override;
    [[nodiscard]] std::optional<Message> receive_for(Mailbox box, std::chrono::microseconds timeout) override;
    void flush() override;
    void wait_for_sends_below(std::size_t bytes) override;
    /// Keeps a few payloads to receive into: allocating and freeing a large buffer per message made
    /// the C library return memory to the kernel and fault it in again, each time with TLB
    /// shootdowns across the process's threads (measured: half of a waiting coordinator's CPU time).
    void recycle(Mailbox box, Bytes&& payload) override;
    [[nodiscard]] std::uint64_t messages_sent() const override;
    /// The probe in use: Probe::matched or Probe::plain.
    [[nodiscard]] Probe probe() const noexcept { return _probe; }

private:
    struct PendingSend {
        MPI_Request request;
        Bytes payload;  // owned until MPI is done with it
    };
    // One receive in flight: started when its message was probed, handed out once complete.
    struct Incoming {
        MPI_Request request = MPI_REQUEST_NULL;
        Message message;
        bool complete = false;
    };
    // One mailbox's receives in flight, in the order they were started (the order of each sender's
    // messages). Only the mailbox's one reader touches it.
    struct Inbox {
        std::vector<Incoming> flight;
        std::vector<int> blocked;  // scratch: senders with an incomplete receive ahead
        std::vector<Bytes> spare;  // recycled payloads to receive into
    };
    bool reap_completed_sends();                      // with _send_mutex held; true if none is left
    bool start_receive(Inbox& inbox, MPI_Comm comm);  // true if a message was found
    std::optional<Message> take_complete(Inbox& inbox);

    std::array<boost::mpi::communicator, 2> _comms;
    std::array<Inbox, 2> _inboxes;
    int _rank = 0;
    int _size = 1;
    bool _threads = false;
    Probe _probe = Probe::matched;
    mutable std::mutex _send_mutex;
    std::vector<PendingSend> _pending;
    std::size_t _pending_bytes = 0;
    std::uint64_t _messages_sent = 0;
};

}  // namespace wq
