// Rank 0's bytes for every rank between two runs (wq::expand()'s next generation of tasks). The
// transport has only point-to-point messages, so rank 0 sends one to each rank; P - 1 sends from one
// rank are fine for the sizes this is for (a generation of small task descriptions), and unlike an
// MPI collective they need nothing of the transport beyond what the strategies use.

#include <string>

#include <wq/detail/engine.hpp>
#include <wq/error.hpp>

#include "messages.hpp"
#include "session_transport.hpp"

namespace wq::detail {

Bytes share_from_rank0(Transport& caller_transport, Bytes bytes) {
    SessionTransport transport(caller_transport);  // a session of its own (session_transport.hpp)
    if (transport.rank() == 0) {
        for (int rank = 1; rank < transport.size(); ++rank)
            transport.send(rank, Mailbox::worker, tag_value(Tag::shared), bytes);
        transport.flush();
        return bytes;
    }
    Message message = transport.receive(Mailbox::worker);
    if (message.source != 0)
        throw ProtocolError("between runs, rank " + std::to_string(transport.rank()) + " got a " +
                            tag_name(message.tag) + " message from rank " + std::to_string(message.source) +
                            " instead of rank 0's shared bytes");
    if (message.tag == tag_value(Tag::shared_failure)) {
        const Failure failure = Failure::decode(message.payload);
        throw AbortedError("rank 0 failed between runs: " + failure.text);
    }
    if (message.tag != tag_value(Tag::shared))
        throw ProtocolError("between runs, rank " + std::to_string(transport.rank()) + " got a " +
                            tag_name(message.tag) + " message instead of rank 0's shared bytes");
    return std::move(message.payload);
}

void share_failure_from_rank0(Transport& caller_transport, const std::string& text) {
    if (caller_transport.rank() != 0)
        return;
    SessionTransport transport(caller_transport);  // in place of share_from_rank0's session
    const Bytes failure = Failure{0, text}.encode();
    for (int rank = 1; rank < transport.size(); ++rank)
        transport.send(rank, Mailbox::worker, tag_value(Tag::shared_failure), failure);
    transport.flush();
}

}  // namespace wq::detail
