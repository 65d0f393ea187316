#include "relay.hpp"

#include <algorithm>
#include <iterator>
#include <string>

#include <wq/error.hpp>

namespace wq::detail {
namespace {

// The group size the relays follow: master_worker's groups, else none (1).
int group_size_of(const Options& options) {
    return options.group_size > 1 && options.strategy.kind() == StrategyKind::master_worker
               ? options.group_size
               : 1;
}

}  // namespace

int relay_parent(const Options& options, WorkerLayout layout, int rank) {
    const int size = group_size_of(options);
    const int worker = layout.worker_of(rank);
    if (size <= 1 || worker < 0 || worker >= layout.workers())
        return 0;
    const int leader = layout.rank_of(worker / size * size);
    return leader == rank ? 0 : leader;
}

std::pair<int, int> relayed_ranks(const Options& options, WorkerLayout layout, int rank) {
    const int size = group_size_of(options);
    const int worker = layout.worker_of(rank);
    if (size <= 1 || rank == 0 || worker < 0 || worker >= layout.workers() || worker % size != 0)
        return {rank, rank};
    return {rank + 1, layout.rank_of(std::min(worker + size, layout.workers()))};
}

Relay::Relay(Transport& transport, const Options& options, WorkerLayout layout)
    : _transport(transport),
      _max_bytes(std::max<std::size_t>(options.max_message_bytes, 1)),
      _parent(relay_parent(options, layout, transport.rank())) {
    std::tie(_first, _end) = relayed_ranks(options, layout, transport.rank());
}

bool Relay::take(Message& message) {
    switch (static_cast<Tag>(message.tag)) {
        case Tag::hello:
            hold(_hellos, message);
            return true;
        case Tag::result:
            hold(_results, message);
            return true;
        case Tag::done:
            hold(_dones, message);
            return true;
        default:
            return false;
    }
}

void Relay::hold(Held& held, Message& message) {
    if (message.source >= _first && message.source < _end)
        ++held.members;
    held.entries.push_back(RelayBundle::Entry{message.source, message.tag, std::move(message.payload)});
}

void Relay::hold_own(Tag tag, Bytes payload) {
    Held& held = tag == Tag::hello ? _hellos : _dones;
    held.own = true;
    held.entries.push_back(RelayBundle::Entry{_transport.rank(), tag_value(tag), std::move(payload)});
}

void Relay::flush(bool force_hellos, bool force_dones) {
    // Results first: a member's pieces reach the coordinator before its done.
    send(_results.entries);
    for (Held* held : {&_hellos, &_dones}) {
        if (held->entries.empty())
            continue;
        const bool due = !leads() || held->sent || complete(*held) || (held == &_hellos && force_hellos) ||
                         (held == &_dones && force_dones && held->own);
        if (!due)
            continue;
        if (held == &_hellos && !held->sent && leads())
            shorten_hellos();
        send(held->entries);
        held->sent = true;
    }
    if (force_hellos)
        _hellos.sent = true;  // nothing held: the next ones go at once
}

// A member's hello that is byte for byte the leader's own (the usual case: the same program with
// the same options) goes as an empty payload, which no real hello is: at 4096 ranks the hellos'
// bytes would otherwise keep rank 0's link busy for a couple of milliseconds. The leader's own comes
// first in the bundle (it is held before any member's arrives), so the coordinator can fill them in.
void Relay::shorten_hellos() {
    auto& entries = _hellos.entries;
    const auto own = std::find_if(entries.begin(), entries.end(),
                                  [&](const RelayBundle::Entry& e) { return e.source == _transport.rank(); });
    if (own != entries.begin())
        return;
    for (auto entry = std::next(own); entry != entries.end(); ++entry) {
        if (entry->payload == own->payload)
            entry->payload.clear();
    }
}

void Relay::send(std::vector<RelayBundle::Entry>& entries) {
    std::size_t begin = 0;
    while (begin < entries.size()) {
        RelayBundle bundle;
        std::size_t bytes = 0;
        while (begin < entries.size() &&
               (bundle.entries.empty() || bytes + entries[begin].payload.size() <= _max_bytes)) {
            bytes += entries[begin].payload.size();
            bundle.entries.push_back(std::move(entries[begin++]));
        }
        // As a worker's own pieces: at most one bundle in the transport besides this one.
        _transport.wait_for_sends_below(_max_bytes);
        _transport.send(0, Mailbox::coordinator, tag_value(Tag::relayed), bundle.encode());
    }
    entries.clear();
}

void Relay::pass_down(Tag tag, const Bytes& payload) {
    if (!leads())
        return;
    if (tag != Tag::bye) {
        for (int rank = _first; rank < _end; ++rank)
            _transport.send(rank, Mailbox::worker, tag_value(tag), payload);
        return;
    }
    // Each member gets its own count of rank 0's messages (Bye).
    const Bye bye = payload.empty() ? Bye{} : Bye::decode(payload);
    if (!bye.sent.empty() && bye.sent.size() != static_cast<std::size_t>(_end - _first))
        throw ProtocolError("rank 0's bye counts " + std::to_string(bye.sent.size()) + " members, not " +
                            std::to_string(_end - _first));
    for (int rank = _first; rank < _end; ++rank) {
        const std::uint64_t sent = bye.sent.empty() ? 0 : bye.sent[static_cast<std::size_t>(rank - _first)];
        _transport.send(rank, Mailbox::worker, tag_value(tag), Bye{{sent}}.encode());
    }
}

}  // namespace wq::detail
