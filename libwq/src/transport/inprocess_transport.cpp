#include <exception>
#include <string>
#include <thread>

#include <wq/error.hpp>
#include <wq/inprocess_transport.hpp>

namespace wq {

InProcessWorld::InProcessWorld(int size, bool threads) : _threads(threads) {
    if (size < 1)
        throw ConfigError("an in-process world needs at least one rank, not " + std::to_string(size));
    _boxes.resize(static_cast<std::size_t>(size) * 2);
    for (auto& box : _boxes)
        box = std::make_unique<Box>();
}

InProcessTransport::InProcessTransport(InProcessWorld& world, int rank) : _world(world), _rank(rank) {
    if (rank < 0 || rank >= world.size())
        throw ConfigError("rank " + std::to_string(rank) + " is not in the world");
}

void InProcessTransport::check_thread() {
    if (_world.threads())
        return;
    const std::thread::id me = std::this_thread::get_id();
    std::thread::id expected{};
    if (_user.compare_exchange_strong(expected, me) || expected == me)
        return;
    throw ProtocolError("rank " + std::to_string(_rank) +
                        "'s transport, which supports one thread only, was used from a second thread");
}

void InProcessTransport::send(int dest, Mailbox box, int tag, Bytes payload) {
    check_thread();
    if (dest < 0 || dest >= size())
        throw TransportError("send to rank " + std::to_string(dest) + ", which does not exist");
    ++_messages_sent;
    auto& target = _world.box(dest, box);
    {
        std::lock_guard lock(target.mutex);
        target.messages.push_back(Message{_rank, tag, std::move(payload)});
    }
    target.arrived.notify_one();
}

std::optional<Message> InProcessTransport::try_receive(Mailbox box) {
    check_thread();
    auto& own = _world.box(_rank, box);
    std::lock_guard lock(own.mutex);
    if (own.messages.empty())
        return std::nullopt;
    Message message = std::move(own.messages.front());
    own.messages.pop_front();
    return message;
}

std::optional<Message> InProcessTransport::receive_for(Mailbox box, std::chrono::microseconds timeout) {
    check_thread();
    auto& own = _world.box(_rank, box);
    std::unique_lock lock(own.mutex);
    if (!own.arrived.wait_for(lock, timeout, [&] { return !own.messages.empty(); }))
        return std::nullopt;
    Message message = std::move(own.messages.front());
    own.messages.pop_front();
    return message;
}

void run_in_process(int size, const std::function<void(Transport&)>& rank_main, bool threads) {
    InProcessWorld world(size, threads);
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(size));
    std::vector<std::thread> rank_threads;
    rank_threads.reserve(static_cast<std::size_t>(size));
    for (int rank = 0; rank < size; ++rank) {
        rank_threads.emplace_back([&, rank] {
            try {
                InProcessTransport transport(world, rank);
                rank_main(transport);
            } catch (...) {
                errors[static_cast<std::size_t>(rank)] = std::current_exception();
            }
        });
    }
    for (auto& thread : rank_threads)
        thread.join();
    for (auto& error : errors) {
        if (error)
            std::rethrow_exception(error);
    }
}

}  // namespace wq
