#pragma once
/// @file
/// Ranks as threads of one process: a Transport for fast, deterministic unit tests of every strategy
/// without MPI.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include <wq/transport.hpp>

namespace wq {

/// The shared mailboxes of `size` in-process ranks. Create one per run, then one InProcessTransport
/// per rank (or call run_in_process()).
class InProcessWorld {
public:
    /// A world of `size` >= 1 ranks. With `threads` false, each rank's transport says it does not
    /// support threads (as MPI below MPI_THREAD_MULTIPLE) and enforces it: a call from a second thread
    /// throws wq::ProtocolError, which is how the tests prove that inline coordination keeps to one.
    explicit InProcessWorld(int size, bool threads = true);
    [[nodiscard]] int size() const noexcept { return static_cast<int>(_boxes.size() / 2); }
    [[nodiscard]] bool threads() const noexcept { return _threads; }

private:
    friend class InProcessTransport;
    struct Box {
        std::mutex mutex;
        std::condition_variable arrived;
        std::deque<Message> messages;
    };
    Box& box(int rank, Mailbox mailbox) {
        return *_boxes[static_cast<std::size_t>(rank) * 2 + static_cast<std::size_t>(mailbox)];
    }
    std::vector<std::unique_ptr<Box>> _boxes;
    bool _threads;
};

/// One rank's view of an InProcessWorld. Thread-safe as the Transport contract requires.
class InProcessTransport final : public Transport {
public:
    /// Rank `rank` of `world`; the world must outlive the transport.
    InProcessTransport(InProcessWorld& world, int rank);

    [[nodiscard]] int rank() const override { return _rank; }
    [[nodiscard]] int size() const override { return _world.size(); }
    [[nodiscard]] bool supports_threads() const override { return _world.threads(); }
    void send(int dest, Mailbox box, int tag, Bytes payload) override;
    [[nodiscard]] std::optional<Message> try_receive(Mailbox box) override;
    [[nodiscard]] std::optional<Message> receive_for(Mailbox box, std::chrono::microseconds timeout) override;
    void flush() override {}
    void wait_for_sends_below(std::size_t /*bytes*/) override {}
    [[nodiscard]] std::uint64_t messages_sent() const override { return _messages_sent.load(); }

private:
    void check_thread();  // without thread support: only the first thread that calls may call

    InProcessWorld& _world;
    int _rank;
    std::atomic<std::thread::id> _user{};
    std::atomic<std::uint64_t> _messages_sent{0};  // the worker and the coordinator thread both send
};

/// Runs `rank_main` on `size` threads, one per rank, each with its own transport, and waits for all.
/// If any rank throws, the exception of the lowest such rank is rethrown after all have finished.
/// `threads`: as for InProcessWorld.
void run_in_process(int size, const std::function<void(Transport&)>& rank_main, bool threads = true);

}  // namespace wq
