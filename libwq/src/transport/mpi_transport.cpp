// MpiTransport: every MPI call non-blocking, completed by MPI_Test under a sleeping back-off. The
// header says why; MPI calls made here: MPI_Comm_dup (through Boost.MPI), MPI_Query_thread,
// MPI_Isend, MPI_Improbe + MPI_Imrecv or MPI_Iprobe + MPI_Irecv, MPI_Test, MPI_Cancel.

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <string>
#include <string_view>

#include <wq/error.hpp>
#include <wq/mpi_transport.hpp>

#include "../util/backoff.hpp"

namespace wq {
namespace {

// MPI error codes become one sentence with MPI's own text.
void check_mpi(int code, const char* what) {
    if (code == MPI_SUCCESS)
        return;
    std::array<char, MPI_MAX_ERROR_STRING> text{};
    int length = 0;
    MPI_Error_string(code, text.data(), &length);
    throw TransportError(std::string(what) +
                         " failed: " + std::string(text.data(), static_cast<std::size_t>(length)));
}

MpiTransport::Probe choose_probe(MpiTransport::Probe asked) {
    if (asked != MpiTransport::Probe::automatic)
        return asked;
    const char* env = std::getenv("WQ_MPI_PROBE");
    const std::string_view value = env != nullptr ? env : "";
    if (value.empty() || value == "matched")
        return MpiTransport::Probe::matched;
    if (value == "plain")
        return MpiTransport::Probe::plain;
    throw ConfigError("WQ_MPI_PROBE is '" + std::string(value) + "'; expected 'matched' or 'plain'");
}

}  // namespace

MpiTransport::MpiTransport(const boost::mpi::communicator& comm, Probe probe)
    : _comms{boost::mpi::communicator(comm, boost::mpi::comm_duplicate),
             boost::mpi::communicator(comm, boost::mpi::comm_duplicate)},
      _rank(comm.rank()),
      _size(comm.size()),
      _probe(choose_probe(probe)) {
    int provided = MPI_THREAD_SINGLE;
    check_mpi(MPI_Query_thread(&provided), "MPI_Query_thread");
    _threads = provided >= MPI_THREAD_MULTIPLE;
    // Errors come back as codes, which check_mpi() turns into exceptions, instead of aborting the job.
    for (auto& c : _comms)
        MPI_Comm_set_errhandler(MPI_Comm(c), MPI_ERRORS_RETURN);
}

MpiTransport::~MpiTransport() {
    // After a normal run every send has been received. After an aborted one a send may never be
    // matched: give it a moment, then cancel it rather than hang in the destructor.
    std::lock_guard lock(_send_mutex);
    detail::Backoff backoff;
    const auto deadline = backoff.start() + std::chrono::milliseconds(500);
    while (!reap_completed_sends() && detail::Backoff::Clock::now() < deadline)
        backoff.pause();
    for (auto& pending : _pending) {
        MPI_Cancel(&pending.request);
        int done = 0;
        // A cancelled request completes at once; a send that cannot be cancelled any more completes
        // when its receiver takes it, which may be never: stop looking after a while.
        for (int tries = 0; tries < 1000 && done == 0; ++tries) {
            MPI_Test(&pending.request, &done, MPI_STATUS_IGNORE);
            if (done == 0)
                backoff.pause();
        }
    }
    for (auto& inbox : _inboxes) {
        for (auto& incoming : inbox.flight) {
            if (incoming.complete)
                continue;
            MPI_Cancel(&incoming.request);
            int done = 0;
            MPI_Test(&incoming.request, &done, MPI_STATUS_IGNORE);
        }
    }
}

bool MpiTransport::reap_completed_sends() {
    std::erase_if(_pending, [this](PendingSend& pending) {
        int done = 0;
        check_mpi(MPI_Test(&pending.request, &done, MPI_STATUS_IGNORE), "MPI_Test");
        if (done != 0)
            _pending_bytes -= pending.payload.size();
        return done != 0;
    });
    return _pending.empty();
}

void MpiTransport::send(int dest, Mailbox box, int tag, Bytes payload) {
    if (payload.size() > static_cast<std::size_t>(INT_MAX)) {
        throw TransportError("a message of " + std::to_string(payload.size()) +
                             " bytes is larger than MPI can send at once (2 GiB)");
    }
    std::lock_guard lock(_send_mutex);
    (void)reap_completed_sends();
    PendingSend& pending = _pending.emplace_back(PendingSend{MPI_REQUEST_NULL, std::move(payload)});
    check_mpi(MPI_Isend(pending.payload.data(), static_cast<int>(pending.payload.size()), MPI_BYTE, dest, tag,
                        MPI_Comm(_comms[static_cast<std::size_t>(box)]), &pending.request),
              "MPI_Isend");
    _pending_bytes += pending.payload.size();
    ++_messages_sent;
}

bool MpiTransport::start_receive(Inbox& inbox, MPI_Comm comm) {
    int found = 0;
    MPI_Status status;
    MPI_Message handle = MPI_MESSAGE_NULL;
    if (_probe == Probe::matched) {
        check_mpi(MPI_Improbe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm, &found, &handle, &status), "MPI_Improbe");
    } else {
        check_mpi(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm, &found, &status), "MPI_Iprobe");
    }
    if (found == 0)
        return false;
    int count = 0;
    check_mpi(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
    Incoming& incoming = inbox.flight.emplace_back();
    Bytes payload;
    if (!inbox.spare.empty()) {
        payload = std::move(inbox.spare.back());
        inbox.spare.pop_back();
    }
    payload.resize(static_cast<std::size_t>(count));
    incoming.message = Message{status.MPI_SOURCE, status.MPI_TAG, std::move(payload)};
    if (_probe == Probe::matched) {
        check_mpi(MPI_Imrecv(incoming.message.payload.data(), count, MPI_BYTE, &handle, &incoming.request),
                  "MPI_Imrecv");
    } else {
        // The first message from this source with this tag is the one probed: one reader per
        // communicator, and MPI does not let messages from one sender overtake each other.
        check_mpi(MPI_Irecv(incoming.message.payload.data(), count, MPI_BYTE, status.MPI_SOURCE,
                            status.MPI_TAG, comm, &incoming.request),
                  "MPI_Irecv");
    }
    return true;
}

std::optional<Message> MpiTransport::take_complete(Inbox& inbox) {
    inbox.blocked.clear();
    for (auto it = inbox.flight.begin(); it != inbox.flight.end(); ++it) {
        if (!it->complete) {
            int done = 0;
            check_mpi(MPI_Test(&it->request, &done, MPI_STATUS_IGNORE), "MPI_Test");
            it->complete = done != 0;
        }
        const int source = it->message.source;
        const bool behind =
            std::find(inbox.blocked.begin(), inbox.blocked.end(), source) != inbox.blocked.end();
        if (it->complete && !behind) {
            Message message = std::move(it->message);
            inbox.flight.erase(it);
            return message;
        }
        if (!it->complete && !behind)
            inbox.blocked.push_back(source);
    }
    return std::nullopt;
}

std::optional<Message> MpiTransport::try_receive(Mailbox box) {
    // Start a receive for every message that has arrived (up to a bound on what is held in flight),
    // then hand out the first one that is complete and not behind an incomplete one of its sender.
    constexpr std::size_t kMaxInFlight = 64;
    const auto index = static_cast<std::size_t>(box);
    Inbox& inbox = _inboxes[index];
    const MPI_Comm comm = MPI_Comm(_comms[index]);
    while (inbox.flight.size() < kMaxInFlight && start_receive(inbox, comm)) {
    }
    if (inbox.flight.empty())
        return std::nullopt;
    return take_complete(inbox);
}

void MpiTransport::recycle(Mailbox box, Bytes&& payload) {
    // A few buffers, the largest first to be reused; tiny ones are not worth keeping.
    constexpr std::size_t kSpares = 4;
    constexpr std::size_t kWorthKeeping = 4096;
    auto& spare = _inboxes[static_cast<std::size_t>(box)].spare;
    if (payload.capacity() < kWorthKeeping || spare.size() >= kSpares)
        return;
    payload.clear();
    spare.push_back(std::move(payload));
}

std::optional<Message> MpiTransport::receive_for(Mailbox box, std::chrono::microseconds timeout) {
    detail::Backoff backoff;
    const auto deadline = backoff.start() + timeout;
    for (;;) {
        if (auto message = try_receive(box))
            return message;
        if (detail::Backoff::Clock::now() >= deadline)
            return std::nullopt;
        backoff.pause();
    }
}

void MpiTransport::flush() { wait_for_sends_below(0); }

void MpiTransport::wait_for_sends_below(std::size_t bytes) {
    // The lock is not held while sleeping: rank 0's other thread may need to send meanwhile (and its
    // sends may be what the receiver of ours is waiting for).
    detail::Backoff backoff;
    for (;;) {
        {
            // _pending_bytes only falls when sends are reaped: under the bound already, no need.
            std::lock_guard lock(_send_mutex);
            if (_pending_bytes <= bytes)
                return;
            (void)reap_completed_sends();
            if (_pending_bytes <= bytes)
                return;
        }
        backoff.pause();
    }
}

std::uint64_t MpiTransport::messages_sent() const {
    std::lock_guard lock(_send_mutex);
    return _messages_sent;
}

}  // namespace wq
