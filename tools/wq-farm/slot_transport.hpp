#pragma once
// Slots as ranks: N tasks at once per process, each slot a rank of libwq of its own, so that one
// process with N slots balances exactly as N processes would (every slot asks for its own work).
//
// P processes with N slots each make P x N virtual ranks (process p's slot s is rank p * N + s, so
// rank 0 is process 0's first slot, where the results arrive). A message between two slots of one
// process goes through a local mailbox; between processes it goes through one wq::MpiTransport, with
// the sending and receiving slot in a trailer, and a router thread per process hands what arrives to
// its slots' mailboxes.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <wq/transport.hpp>

namespace wq_farm {

class SlotTransport;

/// One process's slots over a transport between processes. `processes` must allow threads
/// (MPI_THREAD_MULTIPLE) when there is more than one process, and outlive the world.
class SlotWorld {
public:
    SlotWorld(wq::Transport& processes, int slots);
    ~SlotWorld();
    SlotWorld(const SlotWorld&) = delete;
    SlotWorld& operator=(const SlotWorld&) = delete;

    /// Slot `slot`'s transport (rank process * slots + slot).
    [[nodiscard]] wq::Transport& slot(int slot);
    [[nodiscard]] int slots() const noexcept { return _slots; }

private:
    friend class SlotTransport;
    struct Box {
        std::mutex mutex;
        std::condition_variable arrived;
        std::deque<wq::Message> messages;
    };
    Box& box(int slot, wq::Mailbox mailbox) {
        return *_boxes[static_cast<std::size_t>(slot) * 2 + static_cast<std::size_t>(mailbox)];
    }
    void deliver(int slot, wq::Mailbox mailbox, wq::Message message);
    void route();  // the router thread: from the process transport into the slots' boxes

    wq::Transport& _processes;
    int _slots;
    std::vector<std::unique_ptr<Box>> _boxes;
    std::vector<std::unique_ptr<SlotTransport>> _transports;
    std::atomic<bool> _stop{false};
    std::thread _router;
};

/// One slot's view of a SlotWorld: a wq::Transport whose every call is thread-safe.
class SlotTransport final : public wq::Transport {
public:
    SlotTransport(SlotWorld& world, int slot) : _world(world), _slot(slot) {}
    [[nodiscard]] int rank() const override { return _world._processes.rank() * _world._slots + _slot; }
    [[nodiscard]] int size() const override { return _world._processes.size() * _world._slots; }
    [[nodiscard]] bool supports_threads() const override { return true; }
    void send(int dest, wq::Mailbox box, int tag, wq::Bytes payload) override;
    [[nodiscard]] std::optional<wq::Message> try_receive(wq::Mailbox box) override;
    [[nodiscard]] std::optional<wq::Message> receive_for(wq::Mailbox box,
                                                         std::chrono::microseconds timeout) override;
    void flush() override { _world._processes.flush(); }
    void wait_for_sends_below(std::size_t bytes) override { _world._processes.wait_for_sends_below(bytes); }
    [[nodiscard]] std::uint64_t messages_sent() const override { return _sent.load(); }

private:
    SlotWorld& _world;
    int _slot;
    std::atomic<std::uint64_t> _sent{0};
};

}  // namespace wq_farm
