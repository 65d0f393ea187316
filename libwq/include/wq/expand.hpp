#pragma once
/// @file
/// Open-ended work: wq::expand() runs tasks whose bodies may spawn follow-up tasks, until no task is
/// left, with any strategy. The tasks form a tree; rank 0 gets every task's result in the order a
/// serial depth-first program would compute them, whatever the schedule, so a sum over them has
/// the serial bits.
/// @code
// clang-format off
///   struct Interval { double a, b; };       // trivially copyable, or Boost-serialisable
///   auto tree = wq::expand(transport, std::vector<Interval>{{0.0, 1.0}},
///       [](const Interval& x, wq::Spawner<Interval>& spawn) {
///           if (too_coarse(x)) {            // refine: two follow-up tasks, no value of its own
///               spawn(Interval{x.a, mid(x)});
///               spawn(Interval{mid(x), x.b});
///               return 0.0;
///           }
///           return estimate(x);
///       }, options);
///   double integral = 0.0;                  // rank 0: left to right, as a serial recursion adds
///   for (double r : tree.results) integral += r;
// clang-format on
/// @endcode
///
/// How it runs: in generations. The roots are generation 0; generation g + 1 is every task that the
/// tasks of generation g spawned, in the order of their parents and then of their spawn() calls. Each
/// generation is one ordinary run of the chosen strategy over its tasks (wq::map_to()), so every
/// strategy and chunk policy works, static ones included, with every guarantee of map_to(); rank 0
/// then sends the next generation to every rank. The price is a synchronisation per generation: a
/// rank that finishes its share of a generation waits for the generation's last task, so a tree
/// with many generations of few tasks each keeps ranks idle, where a scheduler that ran a task as
/// soon as its parent ended would not. Trees of a few wide generations (refinement, parameter
/// sweeps that zoom in, search frontiers) lose little.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <wq/detail/codec.hpp>
#include <wq/detail/engine.hpp>
#include <wq/error.hpp>
#include <wq/options.hpp>
#include <wq/run.hpp>
#include <wq/stats.hpp>
#include <wq/transport.hpp>

namespace wq {

/// Where the body of wq::expand() puts the follow-up tasks of the task it computes. They run in a
/// later generation, on any rank, in the order they were spawned as far as results are concerned.
template <class Task>
class Spawner {
public:
    /// Adds `task` as the next child of the task being computed.
    void operator()(Task task) { _children.push_back(std::move(task)); }
    /// As operator().
    void spawn(Task task) { _children.push_back(std::move(task)); }
    /// The children spawned so far by the task being computed.
    [[nodiscard]] std::size_t spawned() const noexcept { return _children.size(); }

    /// For wq::expand(): the children go to `children`.
    explicit Spawner(std::vector<Task>& children) : _children(children) {}

private:
    std::vector<Task>& _children;
};

/// What wq::expand() computed. On rank 0, every task that ran, in depth-first order: a task, then the
/// subtrees of its children in spawn order, the roots in their order (the order of a serial recursive
/// program). On other ranks the vectors but `generations` are empty.
template <class Task, class R>
struct TaskTree {
    /// The parent of a root.
    static constexpr std::size_t no_parent = static_cast<std::size_t>(-1);

    std::vector<Task> tasks;             ///< Every task, in depth-first order.
    std::vector<R> results;              ///< results[i]: what the body returned for tasks[i].
    std::vector<std::size_t> parent;     ///< parent[i]: the index of tasks[i]'s parent, or no_parent.
    std::vector<std::size_t> depth;      ///< depth[i]: the generation of tasks[i] (0 for roots).
    std::vector<RunReport> generations;  ///< One report per generation, as map_to() gives them.
};

/// The body of wq::expand() for tasks of type Task: `R body(const Task&, wq::Spawner<Task>&)`.
template <class Body, class Task>
concept TaskBody = std::invocable < Body&,
        const Task&, Spawner<Task>
& > ;

namespace detail {

/// One generation on rank 0: its tasks, their results and how many children each spawned.
template <class Task, class R>
struct Generation {
    std::vector<Task> tasks;
    std::vector<R> results;
    std::vector<std::size_t> children;  // how many each task spawned
};

/// A task's outcome as it travels: u64 length and the result's encoding, u64 child count and the
/// children's encodings (wq/detail/codec.hpp).
template <class Task, class R>
std::vector<std::byte> encode_outcome(const R& result, const std::vector<Task>& children) {
    ResultEncoder<R> encoded_result;
    encoded_result.add(result);
    ResultEncoder<Task> encoded_children;
    for (const Task& child : children)
        encoded_children.add(child);
    const Bytes r = encoded_result.take();
    const Bytes c = encoded_children.take();
    std::vector<std::byte> out(2 * sizeof(std::uint64_t) + r.size() + c.size());
    const std::uint64_t r_size = r.size();
    const std::uint64_t count = children.size();
    std::byte* at = out.data();
    std::memcpy(at, &r_size, sizeof r_size);
    at += sizeof r_size;
    if (!r.empty())
        std::memcpy(at, r.data(), r.size());
    at += r.size();
    std::memcpy(at, &count, sizeof count);
    at += sizeof count;
    if (!c.empty())
        std::memcpy(at, c.data(), c.size());
    return out;
}

/// Reads a u64 from the front of `bytes`, or throws ProtocolError naming `what`.
inline std::uint64_t take_u64(std::span<const std::byte>& bytes, const char* what) {
    std::uint64_t value = 0;
    if (bytes.size() < sizeof value)
        throw ProtocolError(std::string("wq::expand: a truncated ") + what);
    std::memcpy(&value, bytes.data(), sizeof value);
    bytes = bytes.subspan(sizeof value);
    return value;
}

/// Decodes an outcome: the task's result into `result`, its children into `children`.
template <class Task, class R>
void decode_outcome(std::span<const std::byte> bytes, R& result, std::vector<Task>& children) {
    const std::uint64_t r_size = take_u64(bytes, "task outcome");
    if (bytes.size() < r_size)
        throw ProtocolError("wq::expand: a task outcome shorter than its result");
    decode_results<R>(bytes.first(r_size), 1, [&](std::size_t, R&& value) { result = std::move(value); });
    bytes = bytes.subspan(r_size);
    const std::uint64_t count = take_u64(bytes, "task outcome");
    // A corrupt count is caught by decode_results(), not reserved first.
    if (count <= bytes.size() / min_encoded_bytes<Task>)
        children.reserve(count);
    decode_results<Task>(bytes, count,
                         [&](std::size_t, Task&& child) { children.push_back(std::move(child)); });
}

/// The tasks of a generation as rank 0 sends them: u64 count, then their encodings.
template <class Task>
Bytes encode_tasks(const std::vector<Task>& tasks) {
    ResultEncoder<Task> encoder;
    for (const Task& task : tasks)
        encoder.add(task);
    Bytes encoded = encoder.take();
    Bytes out(sizeof(std::uint64_t) + encoded.size());
    const std::uint64_t count = tasks.size();
    std::memcpy(out.data(), &count, sizeof count);
    if (!encoded.empty())
        std::memcpy(out.data() + sizeof count, encoded.data(), encoded.size());
    return out;
}

template <class Task>
std::vector<Task> decode_tasks(std::span<const std::byte> bytes) {
    const std::uint64_t count = take_u64(bytes, "generation of tasks");
    std::vector<Task> tasks;
    tasks.reserve(count <= bytes.size() / min_encoded_bytes<Task> ? count : 0);
    decode_results<Task>(bytes, count, [&](std::size_t, Task&& task) { tasks.push_back(std::move(task)); });
    return tasks;
}

/// The options of generation `g`: the caller's, with the generation in the fingerprint, so that the
/// handshake tells ranks that have lost step apart, and the caller's progress callable itself.
inline Options options_for_generation(const Options& options, std::size_t g) {
    Options run = options;
    const std::string mine = "wq::expand generation " + std::to_string(g);
    run.fingerprint = options.fingerprint.empty() ? mine : options.fingerprint + "; " + mine;
    if (options.on_progress) {
        run.on_progress = [&options](std::size_t done, std::size_t total) {
            options.on_progress(done, total);
        };
    }
    return run;
}

/// Rank 0: the generations' tasks and results in depth-first order.
template <class Task, class R>
void order_depth_first(std::vector<Generation<Task, R>>& generations, TaskTree<Task, R>& tree) {
    // first[g][i]: the index in generation g + 1 of task i's first child.
    std::vector<std::vector<std::size_t>> first(generations.size());
    std::size_t total = 0;
    for (std::size_t g = 0; g < generations.size(); ++g) {
        total += generations[g].tasks.size();
        first[g].resize(generations[g].children.size());
        std::size_t next = 0;
        for (std::size_t i = 0; i < first[g].size(); ++i) {
            first[g][i] = next;
            next += generations[g].children[i];
        }
    }
    tree.tasks.reserve(total);
    tree.results.reserve(total);
    tree.parent.reserve(total);
    tree.depth.reserve(total);
    struct Visit {
        std::size_t g, i, parent;
    };
    std::vector<Visit> stack;
    if (!generations.empty()) {
        for (std::size_t i = generations[0].tasks.size(); i-- > 0;)
            stack.push_back({0, i, TaskTree<Task, R>::no_parent});
    }
    while (!stack.empty()) {
        const Visit visit = stack.back();
        stack.pop_back();
        Generation<Task, R>& generation = generations[visit.g];
        const std::size_t here = tree.tasks.size();
        tree.tasks.push_back(std::move(generation.tasks[visit.i]));
        tree.results.push_back(std::move(generation.results[visit.i]));
        tree.parent.push_back(visit.parent);
        tree.depth.push_back(visit.g);
        const std::size_t children = generation.children[visit.i];
        for (std::size_t k = children; k-- > 0;)
            stack.push_back({visit.g + 1, first[visit.g][visit.i] + k, here});
    }
}

}  // namespace detail

/// Runs `body` on the tasks `roots` and on every task a body spawns, until none is left, spread over
/// the ranks of `transport` generation by generation (see the file's comment) with the strategy of
/// `options`. `body(task, spawn)` computes one task, returns its result and may call `spawn(child)`
/// for follow-up tasks; the tree is deterministic if the children are a function of their parent,
/// and then so is everything rank 0 gets, in the same order whatever the strategy or the ranks.
///
/// Tasks and results may be any type map_to()'s results may be (trivially copyable, vectors of such,
/// or Boost-serialisable); results must also be default-constructible. Rank 0's `roots` are the
/// first generation; other ranks' are not used (they may pass the same, or none). Every task of a
/// generation travels to every rank, so tasks should be descriptions (an interval, a parameter
/// point), not data.
///
/// Collective, with the same options on every rank; Options::journal is refused (wq::ConfigError).
/// Returns, on rank 0, the whole tree in
/// depth-first order, and on every rank one report per generation. A body's exception ends the run
/// on every rank as with map_to() (wq::RemoteError on rank 0, wq::AbortedError elsewhere).
template <class Task, class Body>
requires TaskBody<Body, Task> TaskTree < Task, std::remove_cvref_t < std::invoke_result_t < Body &,
    const Task &, Spawner<Task>
& >>> expand(Transport& transport, std::vector<Task> roots, Body&& body, const Options& options = {}) {
    using R = std::remove_cvref_t<std::invoke_result_t<Body&, const Task&, Spawner<Task>&>>;
    static_assert(!std::is_void_v<R>, "wq::expand needs a body that returns a result");
    static_assert(std::is_default_constructible_v<R>, "wq::expand: results must be default-constructible");
    // Each generation is a run of its own, which would start the journal again: refused on every rank
    // alike (every rank must pass the same options) before any message.
    if (!options.journal.empty())
        throw ConfigError(
            "wq::expand cannot resume from a journal (Options::journal): its generations are "
            "separate runs");
    const bool root_rank = transport.rank() == 0;
    TaskTree<Task, R> tree;
    std::vector<detail::Generation<Task, R>> generations;  // rank 0's

    // Rank 0's bytes for every rank; if rank 0 fails making them, every rank throws, none waits.
    const auto share = [&](const std::vector<Task>* tasks) -> std::vector<Task> {
        if (!root_rank)
            return detail::decode_tasks<Task>(detail::share_from_rank0(transport, Bytes{}));
        Bytes bytes;
        try {
            bytes = detail::encode_tasks(*tasks);
        } catch (const std::exception& e) {
            detail::share_failure_from_rank0(transport, std::string("wq::expand: ") + e.what());
            throw;
        }
        (void)detail::share_from_rank0(transport, std::move(bytes));
        return {};
    };

    std::vector<Task> frontier = std::move(roots);
    if (!root_rank)
        frontier = share(nullptr);
    else
        (void)share(&frontier);
    for (std::size_t g = 0; !frontier.empty(); ++g) {
        detail::Generation<Task, R> generation;
        std::vector<std::vector<Task>> spawned;  // rank 0: by task of this generation
        if (root_rank) {
            generation.results.resize(frontier.size());
            spawned.resize(frontier.size());
        }
        tree.generations.push_back(wq::map_to(
            transport, frontier.size(),
            [&](std::size_t i) {
                std::vector<Task> children;
                Spawner<Task> spawner(children);
                const R result = body(static_cast<const Task&>(frontier[i]), spawner);
                return detail::encode_outcome(result, children);
            },
            [&](std::size_t i, std::vector<std::byte>&& outcome) {
                detail::decode_outcome(std::span<const std::byte>(outcome), generation.results[i],
                                       spawned[i]);
            },
            detail::options_for_generation(options, g)));

        if (!root_rank) {
            frontier = share(nullptr);
            continue;
        }
        std::vector<Task> next;
        try {
            generation.children.resize(frontier.size());
            std::size_t count = 0;
            for (const auto& children : spawned)
                count += children.size();
            next.reserve(count);
            for (std::size_t i = 0; i < spawned.size(); ++i) {
                generation.children[i] = spawned[i].size();
                for (Task& child : spawned[i])
                    next.push_back(std::move(child));
            }
            generation.tasks = std::move(frontier);
            generations.push_back(std::move(generation));
        } catch (const std::exception& e) {
            detail::share_failure_from_rank0(transport, std::string("wq::expand: ") + e.what());
            throw;
        }
        (void)share(&next);
        frontier = std::move(next);
    }
    if (root_rank)
        detail::order_depth_first(generations, tree);
    return tree;
}

}  // namespace wq
