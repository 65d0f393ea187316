// Slots as ranks: local mailboxes, and a router between processes.

#include "slot_transport.hpp"

#include <algorithm>
#include <cstring>

#include <wq/error.hpp>

namespace wq_farm {
namespace {

// A message between processes carries its sending and receiving slot after its payload.
struct Trailer {
    std::uint32_t source_slot;
    std::uint32_t dest_slot;
};

}  // namespace

SlotWorld::SlotWorld(wq::Transport& processes, int slots) : _processes(processes), _slots(slots) {
    for (int i = 0; i < 2 * slots; ++i)
        _boxes.push_back(std::make_unique<Box>());
    for (int s = 0; s < slots; ++s)
        _transports.push_back(std::make_unique<SlotTransport>(*this, s));
    if (processes.size() > 1)
        _router = std::thread([this] { route(); });
}

SlotWorld::~SlotWorld() {
    _stop = true;
    if (_router.joinable())
        _router.join();
}

wq::Transport& SlotWorld::slot(int slot) { return *_transports[static_cast<std::size_t>(slot)]; }

void SlotWorld::deliver(int slot, wq::Mailbox mailbox, wq::Message message) {
    Box& target = box(slot, mailbox);
    {
        std::lock_guard lock(target.mutex);
        target.messages.push_back(std::move(message));
    }
    target.arrived.notify_one();
}

void SlotWorld::route() {
    // Sleeps that double from 20 us to 1 ms while nothing arrives: a waiting router costs little
    // CPU, and a message waits at most a millisecond for it (master_worker's prefetch hides that).
    auto pause = std::chrono::microseconds(20);
    while (!_stop.load(std::memory_order_relaxed)) {
        bool any = false;
        for (const wq::Mailbox mailbox : {wq::Mailbox::coordinator, wq::Mailbox::worker}) {
            while (auto message = _processes.try_receive(mailbox)) {
                any = true;
                Trailer trailer{};
                if (message->payload.size() < sizeof trailer)
                    throw wq::ProtocolError("wq-farm: a message between processes lacks its slots");
                std::memcpy(&trailer, message->payload.data() + message->payload.size() - sizeof trailer,
                            sizeof trailer);
                message->payload.resize(message->payload.size() - sizeof trailer);
                if (trailer.dest_slot >= static_cast<std::uint32_t>(_slots) ||
                    trailer.source_slot >= static_cast<std::uint32_t>(_slots))
                    throw wq::ProtocolError("wq-farm: a message between processes names a slot out of range");
                message->source = message->source * _slots + static_cast<int>(trailer.source_slot);
                deliver(static_cast<int>(trailer.dest_slot), mailbox, std::move(*message));
            }
        }
        if (any) {
            pause = std::chrono::microseconds(20);
        } else {
            std::this_thread::sleep_for(pause);
            pause = std::min(pause * 2, std::chrono::microseconds(1000));
        }
    }
}

void SlotTransport::send(int dest, wq::Mailbox box, int tag, wq::Bytes payload) {
    ++_sent;
    const int process = dest / _world._slots;
    const int dest_slot = dest % _world._slots;
    if (process == _world._processes.rank()) {
        _world.deliver(dest_slot, box, wq::Message{rank(), tag, std::move(payload)});
        return;
    }
    const Trailer trailer{static_cast<std::uint32_t>(_slot), static_cast<std::uint32_t>(dest_slot)};
    const std::size_t size = payload.size();
    payload.resize(size + sizeof trailer);
    std::memcpy(payload.data() + size, &trailer, sizeof trailer);
    _world._processes.send(process, box, tag, std::move(payload));
}

std::optional<wq::Message> SlotTransport::try_receive(wq::Mailbox box) {
    SlotWorld::Box& mine = _world.box(_slot, box);
    std::lock_guard lock(mine.mutex);
    if (mine.messages.empty())
        return std::nullopt;
    wq::Message message = std::move(mine.messages.front());
    mine.messages.pop_front();
    return message;
}

std::optional<wq::Message> SlotTransport::receive_for(wq::Mailbox box, std::chrono::microseconds timeout) {
    SlotWorld::Box& mine = _world.box(_slot, box);
    std::unique_lock lock(mine.mutex);
    if (!mine.arrived.wait_for(lock, timeout, [&] { return !mine.messages.empty(); }))
        return std::nullopt;
    wq::Message message = std::move(mine.messages.front());
    mine.messages.pop_front();
    return message;
}

}  // namespace wq_farm
