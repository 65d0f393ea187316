// wq::Loop: the engine of wq::map on a Boost.Context fiber, so that the caller pulls ranges from it
// instead of being called. docs/DESIGN.md ("The loop interface") describes the switches.

#include <exception>
#include <string>
#include <utility>

#include <boost/context/fiber.hpp>
#include <boost/context/preallocated.hpp>
#include <boost/context/protected_fixedsize_stack.hpp>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/common_interface_defs.h>
#endif

#include <wq/detail/clock.hpp>
#include <wq/detail/engine.hpp>
#include <wq/error.hpp>
#include <wq/loop.hpp>

namespace wq {
namespace detail {

// AddressSanitizer must be told of every switch between stacks, or it takes the other stack's frames
// for overflows and use after return; Boost.Context's fcontext implementation (Debian's) does not
// tell it, so the switches below do (sanitizer/common_interface_defs.h: start before each switch,
// finish after it on the other stack).
struct FiberStack {
    const void* bottom = nullptr;
    std::size_t size = 0;
};
#if defined(__SANITIZE_ADDRESS__)
inline void start_switch(void** fake_stack, FiberStack to) {
    __sanitizer_start_switch_fiber(fake_stack, to.bottom, to.size);
}
inline void finish_switch(void* fake_stack, FiberStack* from) {
    __sanitizer_finish_switch_fiber(fake_stack, from ? &from->bottom : nullptr, from ? &from->size : nullptr);
}
#else
inline void start_switch(void** /*fake_stack*/, FiberStack /*to*/) {}
inline void finish_switch(void* /*fake_stack*/, FiberStack* /*from*/) {}
#endif

}  // namespace detail

namespace {

namespace ctx = boost::context;

// The engine's stack: its deepest frames (a strategy's wait, the coordinator's handling of a
// message, Boost.Serialization) need far less, and pages never touched cost nothing. The guard page
// below it turns an overflow into a crash, not a corruption.
constexpr std::size_t kEngineStackBytes = std::size_t{2} << 20U;

std::string items_text(Range range) {
    return range.count == 1 ? "item " + std::to_string(range.first)
                            : "items " + std::to_string(range.first) + ".." + std::to_string(range.end() - 1);
}

}  // namespace

struct Loop::State {
    // What the caller said about the range it was given.
    enum class Answer { none, done, failed };

    Transport* transport = nullptr;
    std::size_t items = 0;
    std::size_t item_bytes = 0;
    LoopSink sink;
    Options options;
    detail::ComputeFn compute;
    detail::DeliverFn deliver;

    ctx::fiber engine;  // the engine's side, while the caller runs
    ctx::fiber caller;  // the caller's side, while the engine runs

    bool active = false;         // between begin() and finish()
    bool engine_over = false;    // run_erased has returned or thrown
    bool abandoning = false;     // the Loop is destroyed before its end: fail whatever comes
    std::optional<Range> ready;  // offered by the engine, not yet returned by next()
    std::optional<Range> given;  // returned by next(), awaiting done() or fail()
    detail::Clock::time_point given_at;
    Answer answer = Answer::none;
    Bytes results;
    std::string failure;
    std::exception_ptr error;
    RunReport report;

    // Caller side: lets the engine run until it offers a range, takes an answer, or ends.
    void resume_engine() {
        void* fake_stack = nullptr;
        detail::start_switch(&fake_stack, engine_stack);
        engine = std::move(engine).resume();
        detail::finish_switch(fake_stack, nullptr);
    }
    // Engine side: lets the caller run until it answers (or asks for the next range).
    void resume_caller() {
        void* fake_stack = nullptr;
        detail::start_switch(&fake_stack, caller_stack);
        caller = std::move(caller).resume();
        detail::finish_switch(fake_stack, &caller_stack);
    }
    detail::FiberStack engine_stack;  // for AddressSanitizer's view of the switches
    detail::FiberStack caller_stack;

    // The compute function of run_erased: each sub-range goes to the caller through next(), and
    // what it answers to the sink. Sub-ranges are as large as the sink allows in one call (one item
    // on rank 0 with an inline coordinator, which is served only between them) and as a piece of
    // results may hold; one item each when the costs are recorded, so that each item is timed alone.
    void compute_range(Range range, detail::RangeTiming& timing, detail::PieceSink& pieces) {
        std::size_t per_call = timing.item_s ? 1 : pieces.max_items_per_call();
        if (item_bytes > 0)
            per_call = std::min(per_call, std::max<std::size_t>(1, pieces.max_bytes() / item_bytes));
        if (!timing.item_s)
            timing.sum_sq_item_s = -1.0;  // only each call's total is known
        for (std::size_t first = range.first; first < range.end();) {
            const Range part{first, std::min(range.end() - first, per_call)};
            if (abandoning)
                throw detail::BodyFailure(
                    first, "rank " + std::to_string(transport->rank()) + " left its loop before the end");
            ready = part;
            answer = Answer::none;
            resume_caller();  // next() returns `part`; done() or fail() resume us
            if (abandoning && answer == Answer::none)
                throw detail::BodyFailure(
                    first, "rank " + std::to_string(transport->rank()) + " left its loop before the end");
            const double seconds = detail::seconds_since(given_at);
            if (timing.item_s)
                timing.item_s->push_back(seconds);
            if (answer == Answer::failed) {
                resume_caller();  // fail() returns; the failure goes out in the caller's next next()
                throw detail::BodyFailure(first, failure);
            }
            pieces.piece(part, std::move(results), part.end() == range.end());
            results = Bytes{};
            pieces.between_items();
            first = part.end();
            resume_caller();  // done() returns; the next sub-range, or the strategy's next step, in next()
        }
    }

    void start_engine() {
        ctx::protected_fixedsize_stack allocator(kEngineStackBytes);
        const ctx::stack_context stack = allocator.allocate();
        engine_stack = {static_cast<const char*>(stack.sp) - stack.size, stack.size};
        engine = ctx::fiber(
            std::allocator_arg, ctx::preallocated(stack.sp, stack.size, stack), allocator,
            [this](ctx::fiber&& from) {
                detail::finish_switch(nullptr, &caller_stack);
                caller = std::move(from);
                try {
                    report = detail::run_erased(
                        *transport, items, compute, deliver, options,
                        detail::ResultEncoding("wq::Loop, " + std::to_string(item_bytes) + " bytes per item",
                                               detail::ResultLayout{item_bytes, 0}));
                } catch (const ctx::detail::forced_unwind&) {
                    throw;  // the fiber is being destroyed: let Boost.Context unwind it
                } catch (...) {
                    error = std::current_exception();
                }
                engine_over = true;
                detail::start_switch(nullptr, caller_stack);  // for good: this stack is done
                return std::move(caller);
            });
        resume_engine();  // the handshake and the strategy's first step: begin() reports a ConfigError
    }

    [[noreturn]] void rethrow_error() const { std::rethrow_exception(error); }
};

Loop::Loop() : _state(std::make_unique<State>()) {}

Loop::~Loop() {
    State& s = *_state;
    if (!s.active || s.engine_over)
        return;
    // Leaving before the end would leave the other ranks waiting for this one: every range that
    // comes from now on fails instead, until the run is over.
    s.abandoning = true;
    try {
        while (!s.engine_over)
            s.resume_engine();
    } catch (...) {  // nothing may leave a destructor; the engine catches its own errors anyway
    }
}

void Loop::throw_results_size(std::size_t given, std::size_t items) {
    throw Error("wq::Loop::begin_into: rank 0's results hold " + std::to_string(given) + " slots for " +
                std::to_string(items) + " items");
}

void Loop::begin(Transport& transport, std::size_t items, const Options& options) {
    begin(transport, items, 0, LoopSink{}, options);
}

void Loop::begin(Transport& transport, std::size_t items, std::size_t item_bytes, LoopSink sink,
                 const Options& options) {
    if (_state->active)
        throw Error("wq::Loop::begin: the loop is active; finish() it before beginning another");
    _state = std::make_unique<State>();
    State& s = *_state;
    s.transport = &transport;
    s.items = items;
    s.item_bytes = item_bytes;
    s.sink = std::move(sink);
    s.options = options;
    // Without results the caller keeps what it computes (DLS4LB's style: a local array, a running
    // sum), and rank 0 cannot keep one copy of an item it never sees: a copy would count twice
    // there. So, as wq::for_each, such a loop never re-issues work.
    if (item_bytes == 0)
        s.options.reissue = false;
    s.compute = [&s](Range range, detail::RangeTiming& timing, detail::PieceSink& pieces) {
        s.compute_range(range, timing, pieces);
    };
    if (item_bytes > 0) {
        s.deliver = [&s](Range range, std::span<const std::byte> bytes) {
            if (bytes.size() != range.count * s.item_bytes)
                throw ProtocolError("wq::Loop: " + std::to_string(bytes.size()) + " bytes of results for " +
                                    items_text(range) + " of " + std::to_string(s.item_bytes) +
                                    " bytes each");
            if (s.sink)
                s.sink(range, bytes);
        };
    }
    s.active = true;
    s.start_engine();
    if (s.engine_over && s.error) {
        // A ConfigError (every rank has one): the run never started, and the loop is not active. Any
        // other error (the run was aborted before this rank got a range) next() reports.
        try {
            s.rethrow_error();
        } catch (const ConfigError&) {
            s.active = false;
            throw;
        } catch (...) {
        }
    }
}

std::optional<Range> Loop::next() {
    State& s = *_state;
    if (!s.active)
        throw Error("wq::Loop::next: the loop has not begun (or has finished)");
    if (s.given)
        throw Error("wq::Loop::next: " + items_text(*s.given) +
                    " were given out and not reported; call done() "
                    "or fail() for them first");
    if (!s.ready && !s.engine_over)
        s.resume_engine();
    if (s.ready) {
        s.given = std::exchange(s.ready, std::nullopt);
        s.given_at = detail::Clock::now();
        return s.given;
    }
    if (s.error)
        s.rethrow_error();
    return std::nullopt;
}

void Loop::done(Range range) { done(range, {}); }

void Loop::done(Range range, std::span<const std::byte> results) {
    State& s = *_state;
    if (!s.active || !s.given || *s.given != range) {
        throw Error("wq::Loop::done: " + items_text(range) + " " +
                    (s.given ? "are not the range given out (" + items_text(*s.given) + ")"
                             : std::string("were not given out by next()")));
    }
    const std::size_t expected = range.count * s.item_bytes;
    if (results.size() != expected) {
        throw Error("wq::Loop::done: " + std::to_string(results.size()) + " bytes of results for " +
                    items_text(range) + ", which need " + std::to_string(expected) + " (" +
                    std::to_string(s.item_bytes) + " per item)");
    }
    s.results.assign(results.begin(), results.end());
    s.answer = State::Answer::done;
    s.given.reset();
    s.resume_engine();
}

void Loop::fail(Range range, std::string_view what) {
    State& s = *_state;
    if (!s.active || !s.given || *s.given != range) {
        throw Error("wq::Loop::fail: " + items_text(range) + " " +
                    (s.given ? "are not the range given out (" + items_text(*s.given) + ")"
                             : std::string("were not given out by next()")));
    }
    s.failure = what.empty() ? "the loop reported " + items_text(range) + " failed" : std::string(what);
    s.answer = State::Answer::failed;
    s.given.reset();
    s.resume_engine();
}

RunReport Loop::finish() {
    State& s = *_state;
    if (!s.active)
        throw Error("wq::Loop::finish: the loop has not begun (or has finished)");
    if (s.given)
        throw Error("wq::Loop::finish: " + items_text(*s.given) +
                    " were given out and not reported; call done() "
                    "or fail() for them first");
    if (!s.ready && !s.engine_over)
        s.resume_engine();
    if (s.ready)
        throw Error("wq::Loop::finish: called before next() returned no range (" + items_text(*s.ready) +
                    " are waiting)");
    s.active = false;
    if (s.error)
        s.rethrow_error();
    return std::move(s.report);
}

bool Loop::active() const noexcept { return _state->active; }

std::size_t Loop::item_bytes() const noexcept { return _state->item_bytes; }

}  // namespace wq
