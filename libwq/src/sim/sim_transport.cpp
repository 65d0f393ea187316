// wq::SimTransport: a rank's mailboxes as SimGrid mailboxes with the rank's actor as their permanent
// receiver (wq/sim_transport.hpp says what is modelled and why).

#include <algorithm>
#include <iterator>
#include <string>

#include <wq/sim_transport.hpp>

#include "poll_schedule.hpp"
#include "world.hpp"

namespace wq {

SimTransport::SimTransport(sim::World& world, int rank) : _world(world), _rank(rank) {
    if (rank < 0 || rank >= world.size())
        throw ConfigError("rank " + std::to_string(rank) + " is not in the simulated world");
    sim::SimRank& me = world.rank(rank);
    for (std::size_t box = 0; box < 2; ++box) {
        if (!me.sent[box]) {
            me.sent[box] = simgrid::s4u::ConditionVariable::create();
            me.sent_mutex[box] = simgrid::s4u::Mutex::create();
        }
    }
}

int SimTransport::size() const { return _world.size(); }

std::uint64_t SimTransport::messages_sent() const { return _world.rank(_rank).result.messages_sent; }

void SimTransport::send(int dest, Mailbox box, int tag, Bytes payload) {
    if (dest < 0 || dest >= size())
        throw TransportError("send to rank " + std::to_string(dest) + ", which does not exist");
    const sim::MessageCost& cost = _world.config().message;
    const auto bytes = static_cast<std::uint64_t>(payload.size());
    // The sender's CPU time comes first: the message leaves once the MPI library has copied it.
    const double cpu_s = cost.send_s + cost.per_byte_s * static_cast<double>(bytes);
    sim::RankResult& me = _world.rank(_rank).result;
    me.messages_sent += 1;
    me.bytes_sent += bytes;
    me.messaging_s += cpu_s;
    _world.pass(cpu_s);
    sim::Envelope* envelope = _world.make_envelope(_rank, tag, std::move(payload));
    const auto index = static_cast<std::size_t>(box);
    sim::SimRank& target = _world.rank(dest);
    if (_world.config().network == sim::Network::fifo) {
        enqueue(dest, index, envelope, bytes + cost.header_bytes);
    } else {
        // Detached: the network carries it on its own; the world owns the envelope until it is taken.
        if (target.actor && target.actor->is_suspended())
            target.held_while_stalled.push_back({index, envelope, bytes + cost.header_bytes});
        else
            target.boxes[index]->put_init(envelope, bytes + cost.header_bytes)->detach();
    }
    target.queued[index] += 1;
    target.sends[index] += 1;
    if (target.sent[index])
        target.sent[index]->notify_all();
}

// Network::fifo (the Network enum says what it models): the message's arrival time from the two
// link queues on its path, the sender's up and the receiver's down, each served at the bandwidth.
void SimTransport::enqueue(int dest, std::size_t box, sim::Envelope* envelope, std::uint64_t wire_bytes) {
    const sim::Config& config = _world.config();
    const double now_s = _world.now_s();
    sim::SimRank& target = _world.rank(dest);
    double at_s = now_s;  // to itself: a memory copy, charged by MessageCost alone
    if (dest != _rank) {
        const double transfer_s = static_cast<double>(wire_bytes) / config.bandwidth_Bps;
        sim::SimRank& me = _world.rank(_rank);
        const double leaves_s = std::max(now_s, me.up_free_s);
        me.up_free_s = leaves_s + transfer_s;
        // Cut through: its first bytes reach the receiver's link one latency after they left, and
        // it ends there a transfer time after that link is free for it.
        at_s = std::max(leaves_s + config.latency_s, target.down_free_s) + transfer_s;
        target.down_free_s = at_s;
    }
    // Arrival times on one link only grow; a rank's messages to itself, there at once, may come
    // before those still on their way.
    auto& arrivals = target.arrivals[box];
    auto it = arrivals.end();
    while (it != arrivals.begin() && std::prev(it)->at_s > at_s)
        --it;
    arrivals.insert(it, sim::Arrival{at_s, envelope});
}

sim::Envelope* SimTransport::take_arrived(std::size_t box) {
    sim::SimRank& me = _world.rank(_rank);
    if (_world.config().network == sim::Network::fifo) {
        // A nanosecond of slack: SimGrid's clock, after a wait until a look's time, may stop a
        // rounding error short of it.
        constexpr double kSlack_s = 1e-9;
        auto& arrivals = me.arrivals[box];
        if (arrivals.empty() || arrivals.front().at_s > _world.now_s() + kSlack_s)
            return nullptr;
        sim::Envelope* envelope = arrivals.front().envelope;
        arrivals.pop_front();
        return envelope;
    }
    simgrid::s4u::Mailbox* mailbox = me.boxes[box];
    // ready(): the mailbox's first message has arrived in full, so get() takes no simulated time.
    return mailbox->ready() ? mailbox->get<sim::Envelope>() : nullptr;
}

std::optional<Message> SimTransport::try_receive(Mailbox box) {
    const sim::MessageCost& cost = _world.config().message;
    sim::RankResult& me = _world.rank(_rank).result;
    sim::Envelope* arrived = take_arrived(static_cast<std::size_t>(box));
    if (arrived == nullptr) {
        if (cost.probe_s > 0.0) {
            me.messaging_s += cost.probe_s;
            _world.pass(cost.probe_s);
        }
        return std::nullopt;
    }
    std::unique_ptr<sim::Envelope> envelope = _world.take(arrived);
    _world.rank(_rank).queued[static_cast<std::size_t>(box)] -= 1;
    const auto bytes = static_cast<std::uint64_t>(envelope->payload.size());
    const double cpu_s = cost.receive_s + cost.per_byte_s * static_cast<double>(bytes);
    me.messages_received += 1;
    me.bytes_received += bytes;
    me.messaging_s += cpu_s;
    _world.pass(cpu_s);
    return Message{envelope->source, envelope->tag, std::move(envelope->payload)};
}

std::optional<Message> SimTransport::receive_for(Mailbox box, std::chrono::microseconds timeout) {
    // As MpiTransport: look, then back off, so that the simulated rank notices a message when the
    // real one would. The looks while no message is on its way to the mailbox would find nothing:
    // they are skipped (PollSchedule gives their times) by waiting for a send instead.
    const auto index = static_cast<std::size_t>(box);
    sim::SimRank& me = _world.rank(_rank);
    const double deadline_s = _world.now_s() + 1e-6 * static_cast<double>(timeout.count());
    sim::PollSchedule schedule(_world.now_s(), _world.config().wait);
    for (;;) {
        if (auto message = try_receive(box))
            return message;
        const double look_s = _world.now_s();
        if (look_s >= deadline_s)
            return std::nullopt;
        double next_s = schedule.after(look_s);
        // The looks that cannot find anything are skipped up to `ready_s`, unless a send comes
        // first: with the fifo network up to the first message's known arrival; with SimGrid's
        // sharing only while nothing is on its way (its arrival is SimGrid's to tell), up to the
        // look that sees the deadline pass.
        const bool fifo = _world.config().network == sim::Network::fifo;
        const auto& arrivals = me.arrivals[index];
        if (fifo || me.queued[index] == 0) {
            const double ready_s =
                fifo && !arrivals.empty() ? std::min(deadline_s, arrivals.front().at_s) : deadline_s;
            sim::PollSchedule ahead = schedule;
            double last_s = next_s;
            while (last_s < ready_s)
                last_s = ahead.after(last_s);
            if (_world.wait_for_send(_rank, index, me.sends[index], last_s) || !fifo) {
                while (next_s < _world.now_s())
                    next_s = schedule.after(next_s);
            } else {
                // At the message's look now (SimGrid's clock may be past it by a rounding error,
                // and stepping the schedule again would skip it).
                schedule = ahead;
                next_s = last_s;
            }
        }
        _world.pass(next_s - _world.now_s());
    }
}

}  // namespace wq
