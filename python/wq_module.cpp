/// @file
/// The Python module `wq`: wq.map(), wq.map_to(), wq.for_each() and wq.expand() over an mpi4py
/// communicator, with the guarantees of their C++ namesakes (each item once; map's results in index
/// order; expand's in depth-first order).
///
/// How a call works. Every rank parses its arguments, then all of them agree, in one MPI_Allreduce,
/// that every rank's arguments were valid (so a bad keyword on one rank is a wq.ConfigError on all of
/// them, never a hang). The call then releases the GIL and runs libwq over an MpiTransport on a
/// duplicate of the communicator. The body takes the GIL only to call `fn` and pickle its result;
/// results travel as pickled bytes (std::vector<std::uint8_t>: raw bytes through libwq's codec) and
/// are unpickled on rank 0, large buffers (NumPy arrays) out of band: copied once from the array into
/// the message, and viewed, not copied, by the array unpickled from it (out_of_band.hpp).
///
/// Where Python runs on rank 0. With MPI_THREAD_MULTIPLE (what mpi4py asks for by default) libwq's
/// coordinator runs on a thread of its own, which must never wait for the GIL: rank 0's worker holds
/// it while `fn` runs, and a coordinator stuck behind it would answer no other rank. So the C++ sinks
/// here never touch Python off the calling thread: wq.map() stores the bytes, and wq.map_to() queues
/// (index, bytes) that the calling thread hands to the Python sink between its items and after the
/// run. On the calling thread (inline or dedicated coordinator) the sink is called at once, which is
/// why wq.map_to() runs its coordinator inline unless told otherwise.

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <mpi.h>
#include <mpi4py/mpi4py.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>
#include <wq/expand.hpp>
#include <wq/loop.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/run.hpp>
#include <wq/stats.hpp>
#include <wq/strategy.hpp>
#include <wq/trace.hpp>

#include "out_of_band.hpp"

namespace py = pybind11;

namespace {

using Bytes = std::vector<std::uint8_t>;

// The module's exception types, made at import; the module and these pointers keep them alive.
struct ExceptionTypes {
    PyObject* error = nullptr;      // wq.Error(RuntimeError)
    PyObject* config = nullptr;     // wq.ConfigError(wq.Error, ValueError)
    PyObject* remote = nullptr;     // wq.RemoteError(wq.Error), with .rank and .message
    PyObject* aborted = nullptr;    // wq.AbortedError(wq.Error)
    PyObject* transport = nullptr;  // wq.TransportError(wq.Error)
    PyObject* protocol = nullptr;   // wq.ProtocolError(wq.Error)
};
ExceptionTypes exception_types;

PyObject* add_exception(py::module_& module, const char* name, const py::tuple& bases, const char* doc) {
    const std::string qualified = std::string("wq.") + name;
    PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
    if (type == nullptr)
        throw py::error_already_set();
    module.add_object(name, py::handle(type));
    return type;
}

// Raises `type(text)` with the given attributes set and `cause` as its __cause__.
[[noreturn]] void raise_python(PyObject* type, const std::string& text, const py::object& cause,
                               std::optional<int> rank = std::nullopt, const std::string& message = {}) {
    py::object error = py::handle(type)(text);
    if (rank) {
        error.attr("rank") = *rank;
        error.attr("message") = message;
    }
    if (cause)
        PyException_SetCause(error.ptr(), cause.inc_ref().ptr());  // steals the reference
    PyErr_SetObject(type, error.ptr());
    throw py::error_already_set();
}

// An argument of this rank's call that is not valid.
class ArgumentError : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};

// "TypeName: message" of a Python exception (module-qualified unless a builtin), for RemoteError.
std::string describe(const py::error_already_set& error) {
    try {
        const py::handle type = error.type();
        std::string name = py::str(type.attr("__qualname__"));
        const std::string module = py::str(type.attr("__module__"));
        if (module != "builtins")
            name = module + "." + name;
        const std::string text = py::str(error.value());
        return text.empty() ? name : name + ": " + text;
    } catch (const py::error_already_set&) {
        return error.what();
    }
}

// A non-negative Python int (not a bool) as a size.
std::size_t to_size(const py::handle& value, const std::string& what) {
    if (!PyLong_Check(value.ptr()) || PyBool_Check(value.ptr()))
        throw ArgumentError(what + " must be an int, not " +
                            std::string(py::str(value.get_type().attr("__name__"))));
    const unsigned long long size = PyLong_AsUnsignedLongLong(value.ptr());
    if (PyErr_Occurred()) {
        PyErr_Clear();
        throw ArgumentError(what + " must be an int >= 0, not " + std::string(py::str(value)));
    }
    return static_cast<std::size_t>(size);
}

std::string to_text(const py::handle& value, const std::string& what) {
    if (!py::isinstance<py::str>(value))
        throw ArgumentError(what + " must be a str, not " +
                            std::string(py::str(value.get_type().attr("__name__"))));
    return py::str(value);
}

const char* const known_options =
    "strategy, chunk, prefetch, group_size, grain, seed, max_message_bytes, coordinator, fingerprint, "
    "retries, "
    "journal, resume, journal_flush_s, trace, record_costs, reissue, silent_rank_s, report";

bool to_bool(const py::handle& value, const std::string& what) {
    if (!PyBool_Check(value.ptr()))
        throw ArgumentError(what + " must be True or False, not " + std::string(py::str(value)));
    return value.ptr() == Py_True;
}

// A positive finite Python float or int, in seconds.
double to_seconds(const py::handle& value, const std::string& what) {
    if (PyBool_Check(value.ptr()) || (!PyFloat_Check(value.ptr()) && !PyLong_Check(value.ptr())))
        throw ArgumentError(what + " must be a number of seconds, not " + std::string(py::str(value)));
    const double seconds = value.cast<double>();
    if (!(seconds > 0.0) || seconds > 1e9)
        throw ArgumentError(what + " must be a number of seconds > 0, not " + std::string(py::str(value)));
    return seconds;
}

// One rank's call, parsed.
struct Call {
    std::string name;  // "wq.map", for messages
    MPI_Comm comm = MPI_COMM_NULL;
    int rank = 0;
    std::size_t items = 0;
    wq::Options options;
};

// Fills `call` from the arguments; throws ArgumentError or wq::ConfigError for a bad one.
void parse_arguments(Call& call, const py::object& fn, const py::object& n, const py::object& strategy,
                     const py::object& chunk, const py::kwargs& options) {
    if (!PyCallable_Check(fn.ptr()))
        throw ArgumentError("fn must be callable");
    call.items = to_size(n, "n");
    call.options.strategy = to_text(strategy, "strategy");
    if (!chunk.is_none())
        call.options.chunk = to_text(chunk, "chunk");
    for (const auto& [key, value] : options) {
        const std::string name = py::str(key);
        if (name == "prefetch") {
            const std::size_t prefetch = to_size(value, "prefetch");
            if (prefetch > 1'000'000)
                throw ArgumentError("prefetch must be at most 1000000");
            call.options.prefetch = static_cast<int>(prefetch);
        } else if (name == "grain") {
            call.options.grain = to_size(value, "grain");
        } else if (name == "seed") {
            call.options.seed = to_size(value, "seed");
        } else if (name == "max_message_bytes") {
            call.options.max_message_bytes = to_size(value, "max_message_bytes");
        } else if (name == "coordinator") {
            call.options.coordinator = wq::parse_coordinator_mode(to_text(value, "coordinator"));
        } else if (name == "fingerprint") {
            call.options.fingerprint = to_text(value, "fingerprint");
        } else if (name == "group_size") {
            const std::size_t group_size = to_size(value, "group_size");
            if (group_size > (1U << 20U))
                throw ArgumentError("group_size must be at most 1048576");
            call.options.group_size = static_cast<int>(group_size);
        } else if (name == "retries") {
            const std::size_t retries = to_size(value, "retries");
            if (retries > 1'000'000)
                throw ArgumentError("retries must be at most 1000000");
            call.options.retries = static_cast<int>(retries);
        } else if (name == "journal") {
            call.options.journal = to_text(value, "journal");
        } else if (name == "resume") {
            call.options.resume = to_bool(value, "resume");
        } else if (name == "journal_flush_s") {
            call.options.journal_flush_s = to_seconds(value, "journal_flush_s");
        } else if (name == "trace") {
            call.options.trace = to_bool(value, "trace");
        } else if (name == "record_costs") {
            call.options.record_costs = to_bool(value, "record_costs");
        } else if (name == "reissue") {
            call.options.reissue = to_bool(value, "reissue");
        } else if (name == "silent_rank_s") {
            call.options.silent_rank_s = to_seconds(value, "silent_rank_s");
        } else if (name == "report") {
            if (!value.is_none() && !py::isinstance<wq::RunReport>(value))
                throw ArgumentError("report must be a wq.RunReport (to fill) or None");
        } else {
            throw ArgumentError("unknown keyword argument '" + name + "' (known: " + known_options + ")");
        }
    }
}

// Parses the call on every rank of `comm` and checks, collectively, that every rank's arguments were
// valid: raises wq.ConfigError on every rank if one rank's were not.
// `more`, if given, checks what only this call has (wq.expand's roots) in the same way.
Call parse_call(const char* name, const py::object& fn, const py::object& n, const py::object& comm_object,
                const py::object& strategy, const py::object& chunk, const py::kwargs& options,
                const std::function<void(const Call&)>& more = {}) {
    Call call;
    call.name = name;
    int initialized = 0;
    int finalized = 0;
    MPI_Initialized(&initialized);
    MPI_Finalized(&finalized);
    if (!initialized || finalized)
        raise_python(exception_types.error, call.name + "(): MPI is not running (import mpi4py.MPI first)",
                     {});
    const py::object comm =
        comm_object.is_none() ? py::module_::import("mpi4py.MPI").attr("COMM_WORLD") : comm_object;
    MPI_Comm* handle = PyMPIComm_Get(comm.ptr());  // raises TypeError for anything but an MPI.Comm
    if (handle == nullptr)
        throw py::error_already_set();
    if (*handle == MPI_COMM_NULL)
        raise_python(exception_types.config, call.name + "(): comm is MPI.COMM_NULL", {});
    call.comm = *handle;
    int size = 1;
    MPI_Comm_rank(call.comm, &call.rank);
    MPI_Comm_size(call.comm, &size);

    std::string problem;
    try {
        parse_arguments(call, fn, n, strategy, chunk, options);
        if (more)
            more(call);
    } catch (const py::error_already_set& e) {  // from `more`: a root that does not pickle
        problem = describe(e);
    } catch (const std::exception& e) {  // ArgumentError, wq::ConfigError
        problem = e.what();
    }
    int first_bad = problem.empty() ? size : call.rank;
    {
        py::gil_scoped_release nogil;
        MPI_Allreduce(MPI_IN_PLACE, &first_bad, 1, MPI_INT, MPI_MIN, call.comm);
    }
    if (!problem.empty())
        raise_python(exception_types.config, call.name + "(): " + problem, {});
    if (first_bad < size) {
        raise_python(
            exception_types.config,
            call.name + "(): rank " + std::to_string(first_bad) + " was called with invalid arguments", {});
    }
    return call;
}

// What one call's callbacks share with it: the Python objects, and what went wrong where.
struct CallState {
    py::object fn;
    py::object sink;             // map_to only
    wq_python::Pickler pickler;  // pickle with buffers out of band (out_of_band.hpp)
    std::thread::id caller = std::this_thread::get_id();
    bool interrupted = false;  // a KeyboardInterrupt on this rank ended the run
    py::object local_error;    // the first exception of fn on this rank: the cause of what is raised
    std::optional<py::error_already_set> sink_error;  // rank 0: what the Python sink raised

    // Results that arrived on the coordinator's thread, for the calling thread to hand to the sink.
    std::mutex pending_mutex;
    std::vector<std::pair<std::size_t, Bytes>> pending;

    CallState(py::object fn_, py::object sink_) : fn(std::move(fn_)), sink(std::move(sink_)) {}
    CallState(const CallState&) = delete;
    CallState& operator=(const CallState&) = delete;
    // Turns the Python exception of a callback into a C++ one that aborts the run. With the GIL held.
    [[noreturn]] void fail(const py::error_already_set& error) {
        if (error.matches(PyExc_KeyboardInterrupt))
            interrupted = true;
        if (!local_error) {
            local_error = error.value();
            if (error.trace())
                PyException_SetTraceback(local_error.ptr(), error.trace().ptr());
        }
        throw std::runtime_error(describe(error));
    }

    // Between items: a pending Ctrl-C ends the run. With the GIL held.
    void check_signals() {
        if (PyErr_CheckSignals() != 0)
            fail(py::error_already_set());
    }

    // Calls fn(item) and returns its result, pickled. Takes the GIL.
    Bytes compute(std::size_t item) {
        py::gil_scoped_acquire gil;
        check_signals();
        deliver_pending();
        try {
            return pickler.dump(fn(item));
        } catch (py::error_already_set& error) {
            fail(error);
        }
    }

    // Pickles `value` into bytes. With the GIL held; raises what pickle raises.
    Bytes pickle(const py::handle& value) const { return pickler.dump(value); }

    // wq.expand's body: fn(task) must return (result, children); the children are spawned in order
    // and the result is returned pickled. Takes the GIL.
    Bytes expand_task(const Bytes& task, wq::Spawner<Bytes>& spawn) {
        py::gil_scoped_acquire gil;
        check_signals();
        try {
            const py::object out = fn(unpickle(Bytes(task)));
            if (!py::isinstance<py::tuple>(out) || py::len(out) != 2) {
                PyErr_SetString(PyExc_TypeError,
                                "wq.expand: fn(task) must return a tuple (result, children), children an "
                                "iterable of follow-up tasks");
                throw py::error_already_set();
            }
            const py::tuple pair = out;
            if (!pair[1].is_none()) {
                for (const py::handle child : py::iter(pair[1]))
                    spawn(pickle(child));
            }
            return pickle(pair[0]);
        } catch (py::error_already_set& error) {
            fail(error);
        }
    }

    // Calls fn(item), for for_each. Takes the GIL.
    void call(std::size_t item) {
        py::gil_scoped_acquire gil;
        check_signals();
        try {
            (void)fn(item);
        } catch (py::error_already_set& error) {
            fail(error);
        }
    }

    // The value of a result or task; takes the bytes, which the value's large buffers then view.
    py::object unpickle(Bytes&& bytes) const { return pickler.load(std::move(bytes)); }

    // map_to's C++ sink: hands the result to the Python sink now if on the calling thread, else queues it.
    void receive(std::size_t item, Bytes&& bytes) {
        if (std::this_thread::get_id() != caller) {
            const std::lock_guard lock(pending_mutex);
            pending.emplace_back(item, std::move(bytes));
            return;
        }
        py::gil_scoped_acquire gil;
        deliver_pending();
        deliver(item, std::move(bytes));
    }

    // Calls the Python sink on each queued result. With the GIL held, on the calling thread.
    void deliver_pending() {
        if (!sink)
            return;
        std::vector<std::pair<std::size_t, Bytes>> ready;
        {
            const std::lock_guard lock(pending_mutex);
            ready.swap(pending);
        }
        for (auto& [item, bytes] : ready)
            deliver(item, std::move(bytes));
    }

    void deliver(std::size_t item, Bytes&& bytes) {
        try {
            sink(item, unpickle(std::move(bytes)));
        } catch (py::error_already_set& error) {
            if (!sink_error)
                sink_error = error;
            throw std::runtime_error("the sink raised " + describe(error));
        }
    }

    // After the run, with the GIL held: raises what ended it, as the Python exception it stands for.
    void raise_failure(const std::exception_ptr& failure) {
        if (interrupted) {
            PyErr_SetNone(PyExc_KeyboardInterrupt);
            throw py::error_already_set();
        }
        if (sink_error) {
            sink_error->restore();
            throw py::error_already_set();
        }
        try {
            std::rethrow_exception(failure);
        } catch (const wq::RemoteError& e) {
            std::string message = e.what();
            const std::string prefix = "rank " + std::to_string(e.origin_rank()) + ": ";
            if (message.starts_with(prefix))
                message.erase(0, prefix.size());
            raise_python(exception_types.remote, e.what(), local_error, e.origin_rank(), message);
        } catch (const wq::AbortedError& e) {
            raise_python(exception_types.aborted, e.what(), local_error);
        } catch (const wq::ConfigError& e) {
            raise_python(exception_types.config, e.what(), {});
        } catch (const wq::TransportError& e) {
            raise_python(exception_types.transport, e.what(), {});
        } catch (const wq::ProtocolError& e) {
            raise_python(exception_types.protocol, e.what(), {});
        } catch (const std::bad_alloc&) {
            throw;  // pybind11 makes it a MemoryError
        } catch (const std::exception& e) {
            raise_python(exception_types.error, e.what(), local_error);
        }
    }
};

// Runs `run(transport)` without the GIL over a duplicate of the call's communicator, then raises what
// ended it, if anything did.
template <class Run>
void run_without_gil(const Call& call, CallState& state, Run&& run) {
    std::exception_ptr failure;
    {
        py::gil_scoped_release nogil;
        try {
            wq::MpiTransport transport{boost::mpi::communicator(call.comm, boost::mpi::comm_attach)};
            run(transport);
        } catch (...) {
            failure = std::current_exception();
        }
    }
    if (failure)
        state.raise_failure(failure);
}

// The wq.RunReport that the `report` keyword names, if any, to fill with the run's report.
wq::RunReport* report_target(const py::kwargs& options) {
    if (!options.contains("report") || options["report"].is_none())
        return nullptr;
    return options["report"].cast<wq::RunReport*>();
}

py::object py_map(const py::object& fn, const py::object& n, const py::object& comm,
                  const py::object& strategy, const py::object& chunk, const py::kwargs& options) {
    const Call call = parse_call("wq.map", fn, n, comm, strategy, chunk, options);
    CallState state(fn, py::object());
    std::vector<Bytes> results;
    wq::RunReport* report = report_target(options);
    run_without_gil(call, state, [&](wq::Transport& transport) {
        results = wq::map(
            transport, call.items, [&](std::size_t item) { return state.compute(item); }, call.options,
            report);
    });
    if (call.rank != 0)
        return py::none();
    py::list values(results.size());
    for (std::size_t item = 0; item < results.size(); ++item) {
        values[item] = state.unpickle(std::move(results[item]));  // the value's buffers keep the bytes
    }
    return values;
}

void py_map_to(const py::object& fn, const py::object& n, const py::object& sink, const py::object& comm,
               const py::object& strategy, const py::object& chunk, const py::kwargs& options) {
    if (!PyCallable_Check(sink.ptr()))
        throw py::type_error("wq.map_to(): sink must be callable");
    Call call = parse_call("wq.map_to", fn, n, comm, strategy, chunk, options);
    // By default the coordinator runs inline, so the sink is called on the calling thread while the
    // run lasts, and a sink that raises ends the run on every rank. On a thread of its own (asked for
    // with coordinator="thread") it can only queue the results for the calling thread, and those that
    // arrive after rank 0's last item reach the sink after the run has ended on the other ranks: a
    // sink that raises then raises on rank 0 alone. (Seen in CI: the other ranks returned normally.)
    if (call.options.coordinator == wq::CoordinatorMode::automatic)
        call.options.coordinator = wq::CoordinatorMode::inline_;
    CallState state(fn, call.rank == 0 ? sink : py::object());
    wq::RunReport* report = report_target(options);
    run_without_gil(call, state, [&](wq::Transport& transport) {
        wq::RunReport run = wq::map_to(
            transport, call.items, [&](std::size_t item) { return state.compute(item); },
            [&](std::size_t item, Bytes&& bytes) { state.receive(item, std::move(bytes)); }, call.options);
        if (report)
            *report = std::move(run);
    });
    try {
        state.deliver_pending();  // what the coordinator's thread queued after rank 0's last item
    } catch (const std::exception&) {
        state.raise_failure(std::current_exception());  // the sink's own exception, not a RuntimeError
    }
}

void py_for_each(const py::object& fn, const py::object& n, const py::object& comm,
                 const py::object& strategy, const py::object& chunk, const py::kwargs& options) {
    const Call call = parse_call("wq.for_each", fn, n, comm, strategy, chunk, options);
    CallState state(fn, py::object());
    wq::RunReport* report = report_target(options);
    run_without_gil(call, state, [&](wq::Transport& transport) {
        wq::RunReport run = wq::for_each(
            transport, call.items, [&](std::size_t item) { state.call(item); }, call.options);
        if (report)
            *report = std::move(run);
    });
}

py::object py_expand(const py::object& fn, const py::object& roots, const py::object& comm,
                     const py::object& strategy, const py::object& chunk, const py::kwargs& options) {
    CallState state(fn, py::object());
    std::vector<Bytes> pickled_roots;  // rank 0's; the others' roots are not used
    const Call call =
        parse_call("wq.expand", fn, py::int_(0), comm, strategy, chunk, options, [&](const Call& parsed) {
            if (parsed.rank != 0)
                return;
            if (roots.is_none())
                throw ArgumentError("roots must be an iterable of tasks on rank 0, not None");
            for (const py::handle root : py::iter(roots))
                pickled_roots.push_back(state.pickle(root));
        });
    wq::TaskTree<Bytes, Bytes> tree;
    run_without_gil(call, state, [&](wq::Transport& transport) {
        tree = wq::expand(
            transport, std::move(pickled_roots),
            [&](const Bytes& task, wq::Spawner<Bytes>& spawn) { return state.expand_task(task, spawn); },
            call.options);
    });
    if (call.rank != 0)
        return py::none();
    py::list values(tree.results.size());
    for (std::size_t k = 0; k < tree.results.size(); ++k) {
        values[k] = state.unpickle(std::move(tree.results[k]));
    }
    return values;
}

// wq.Loop: wq::Loop as a Python iterator over range objects. Each call into libwq releases the GIL;
// every MPI call is made from the calling thread (wq/loop.hpp). With item_bytes > 0, each range's
// results are handed in as a buffer (a NumPy array, bytes) of len(range) * item_bytes bytes and
// rank 0 gets them all, in item order, as `results`.
class PyLoop {
public:
    PyLoop(const py::object& n, const py::object& comm, const py::object& strategy, const py::object& chunk,
           const py::object& item_bytes, const py::kwargs& options)
        : _call(parse_call("wq.Loop", py::module_::import("builtins").attr("len"), n, comm, strategy, chunk,
                           options)),
          _state(py::none(), py::object()),
          _report_target(report_target(options)) {
        _item_bytes = to_size(item_bytes, "item_bytes");
        if (_item_bytes > (std::size_t{1} << 30U))
            raise_python(exception_types.config, "wq.Loop(): item_bytes must be at most 1 GiB", {});
        if (_call.rank == 0)
            _results.resize(_item_bytes * _call.items);
        with_engine([&] {
            _transport = std::make_unique<wq::MpiTransport>(
                boost::mpi::communicator(_call.comm, boost::mpi::comm_attach));
            if (_item_bytes == 0) {
                _loop->begin(*_transport, _call.items, _call.options);
            } else {
                std::byte* out = _results.data();
                const std::size_t bytes = _item_bytes;
                _loop->begin(
                    *_transport, _call.items, _item_bytes,
                    [out, bytes](wq::Range range, std::span<const std::byte> results) {
                        std::memcpy(out + range.first * bytes, results.data(), results.size());
                    },
                    _call.options);
            }
        });
    }
    PyLoop(const PyLoop&) = delete;
    PyLoop& operator=(const PyLoop&) = delete;
    ~PyLoop() { abandon(); }

    // The next range; a loop without results reports the previous one done first. After the last,
    // finishes the loop and raises StopIteration.
    py::object next() {
        if (_finished)
            throw py::stop_iteration();
        if (_given) {
            if (_item_bytes > 0)
                raise_python(
                    exception_types.error,
                    "wq.Loop: call done(results) or fail(message) for the range given before asking for "
                    "the next",
                    {});
            const wq::Range range = *std::exchange(_given, std::nullopt);
            with_engine([&] { _loop->done(range); });
        }
        std::optional<wq::Range> range;
        with_engine([&] { range = _loop->next(); });
        if (!range) {
            finish();
            throw py::stop_iteration();
        }
        _given = range;
        return py::module_::import("builtins").attr("range")(range->first, range->end());
    }

    // Reports the range given computed, with its results (a buffer of len(range) * item_bytes bytes).
    void done(const py::object& results) {
        const wq::Range range = given("done");
        if (_item_bytes == 0) {
            if (!results.is_none())
                raise_python(exception_types.error, "wq.Loop.done(): this loop has no results (item_bytes=0)",
                             {});
            _given.reset();
            with_engine([&] { _loop->done(range); });
            return;
        }
        const py::buffer buffer = py::reinterpret_borrow<py::buffer>(results);
        if (!PyObject_CheckBuffer(results.ptr()))
            raise_python(exception_types.error,
                         "wq.Loop.done(): results must be a buffer (a NumPy array, bytes)", {});
        const py::buffer_info info = buffer.request();
        const auto size = static_cast<std::size_t>(info.size * info.itemsize);
        if (size != range.count * _item_bytes || !PyBuffer_IsContiguous(info.view(), 'C')) {
            raise_python(exception_types.error,
                         "wq.Loop.done(): the results of " + std::to_string(range.count) + " items must be " +
                             std::to_string(range.count * _item_bytes) + " contiguous bytes, not " +
                             std::to_string(size),
                         {});
        }
        const std::span<const std::byte> bytes(static_cast<const std::byte*>(info.ptr), size);
        _given.reset();
        with_engine([&] { _loop->done(range, bytes); });
    }

    // Reports the range given failed: retried elsewhere (retries=...), or the run's error.
    void fail(const std::string& message) {
        const wq::Range range = given("fail");
        _given.reset();
        with_engine([&] { _loop->fail(range, message); });
    }

    // Ends the loop (once the iteration is over) and returns its report.
    wq::RunReport finish() {
        if (!_finished) {
            if (_given)
                raise_python(exception_types.error, "wq.Loop.finish(): a range is given out and not done",
                             {});
            with_engine([&] { _report = _loop->finish(); });
            _finished = true;
            if (_report_target)
                *_report_target = _report;
        }
        return _report;
    }

    // On rank 0 after the loop: every item's results, as bytes (np.frombuffer them); None elsewhere.
    py::object results() const {
        if (_call.rank != 0 || _item_bytes == 0)
            return py::none();
        if (!_finished)
            raise_python(exception_types.error, "wq.Loop.results: the loop has not finished", {});
        return py::bytes(reinterpret_cast<const char*>(_results.data()), _results.size());
    }

    // Leaves a loop that has not finished: a range given fails with `why`, then every range that
    // would still come fails too, so the other ranks do not wait for this one.
    void leave(const std::string& why) {
        if (_finished || !_loop->active())
            return;
        if (_given) {
            const wq::Range range = *std::exchange(_given, std::nullopt);
            try {
                with_engine([&] { _loop->fail(range, why); });
            } catch (const py::error_already_set&) {
            }
        }
        abandon();
    }

private:
    wq::Range given(const char* what) const {
        if (!_given)
            raise_python(
                exception_types.error,
                std::string("wq.Loop.") + what + "(): no range is given out (iterate the loop first)", {});
        return *_given;
    }

    // Runs `call` without the GIL; raises the wq.* exception for what it threw.
    template <class Call>
    void with_engine(Call&& call) {
        std::exception_ptr failure;
        {
            py::gil_scoped_release nogil;
            try {
                call();
            } catch (...) {
                failure = std::current_exception();
            }
        }
        if (failure) {
            _finished = _finished || !_loop->active();
            _state.raise_failure(failure);
        }
    }

    void abandon() {
        if (!_loop->active())
            return;
        py::gil_scoped_release nogil;
        _loop = std::make_unique<wq::Loop>();  // the old one's destructor fails what would still come
        _finished = true;
    }

    Call _call;
    CallState _state;
    wq::RunReport* _report_target = nullptr;
    std::size_t _item_bytes = 0;
    std::vector<std::byte> _results;
    std::unique_ptr<wq::MpiTransport> _transport;  // before the loop: destroyed after it
    std::unique_ptr<wq::Loop> _loop = std::make_unique<wq::Loop>();
    std::optional<wq::Range> _given;
    bool _finished = false;
    wq::RunReport _report;
};

py::dict event_dict(const wq::TraceEvent& event) {
    py::dict d;
    d["kind"] = std::string(wq::trace_kind_name(event.kind));
    d["start_ns"] = event.start_ns;
    d["duration_ns"] = event.duration_ns;
    d["first"] = event.first;
    d["count"] = event.count;
    d["rank"] = event.rank;
    d["thread"] = event.thread;
    d["from"] = event.from;
    d["to"] = event.to;
    return d;
}

void bind_report(py::module_& module) {
    py::class_<wq::RankStats>(module, "RankStats", "One rank's share of a run (wq::RankStats).")
        .def_readonly("rank", &wq::RankStats::rank)
        .def_readonly("items", &wq::RankStats::items)
        .def_readonly("chunks", &wq::RankStats::chunks)
        .def_readonly("busy_s", &wq::RankStats::busy_s)
        .def_readonly("idle_s", &wq::RankStats::idle_s)
        .def_readonly("messages", &wq::RankStats::messages)
        .def_readonly("result_bytes", &wq::RankStats::result_bytes)
        .def_readonly("largest_message_bytes", &wq::RankStats::largest_message_bytes)
        .def_readonly("peak_rss_bytes", &wq::RankStats::peak_rss_bytes)
        .def_readonly("wall_s", &wq::RankStats::wall_s)
        .def_readonly("cpu_s", &wq::RankStats::cpu_s)
        .def_readonly("reissued_items", &wq::RankStats::reissued_items)
        .def_readonly("duplicate_items", &wq::RankStats::duplicate_items)
        .def("__repr__", [](const wq::RankStats& r) {
            return "RankStats(rank=" + std::to_string(r.rank) + ", items=" + std::to_string(r.items) +
                   ", chunks=" + std::to_string(r.chunks) + ")";
        });
    py::class_<wq::RetriedItem>(module, "RetriedItem", "A failure that was retried (retries=...).")
        .def_readonly("item", &wq::RetriedItem::item)
        .def_readonly("rank", &wq::RetriedItem::rank)
        .def_readonly("error", &wq::RetriedItem::error);
    py::class_<wq::RunReport>(module, "RunReport",
                              "What a run measured: pass report=wq.RunReport() to map, map_to, for_each or "
                              "Loop to have it filled (complete on rank 0; other ranks get their own entry).")
        .def(py::init<>())
        .def_readonly("ranks", &wq::RunReport::ranks, "Every rank's RankStats on rank 0, its own elsewhere.")
        .def_readonly("wall_s", &wq::RunReport::wall_s)
        .def_property_readonly(
            "coordinator",
            [](const wq::RunReport& r) { return std::string(wq::coordinator_mode_name(r.coordinator)); })
        .def_readonly("coordinator_cpu_s", &wq::RunReport::coordinator_cpu_s)
        .def_property_readonly(
            "events",
            [](const wq::RunReport& r) {
                py::list events;
                for (const wq::TraceEvent& event : r.events)
                    events.append(event_dict(event));
                return events;
            },
            "With trace=True, on rank 0: every event as a dict (kind, start_ns, duration_ns, first, count, "
            "rank, thread, from, to).")
        .def_property_readonly(
            "costs",
            [](const wq::RunReport& r) {
                py::list costs;
                for (const wq::ItemCost& cost : r.costs)
                    costs.append(py::make_tuple(cost.rank, cost.seconds));
                return costs;
            },
            "With record_costs=True, on rank 0: (rank, seconds) for each item, indexed by item.")
        .def_readonly("retries", &wq::RunReport::retries)
        .def_readonly("replayed_items", &wq::RunReport::replayed_items)
        .def_readonly("journal_warning", &wq::RunReport::journal_warning)
        .def_readonly("left_behind", &wq::RunReport::left_behind)
        .def(
            "chrome_trace",
            [](const wq::RunReport& r) {
                std::ostringstream out;
                wq::write_chrome_trace(out, r);
                return out.str();
            },
            "The events as Chrome Trace Event JSON (for ui.perfetto.dev).");
}

}  // namespace

PYBIND11_MODULE(wq, module) {
    module.doc() =
        "Dynamic load balancing of independent work items over MPI (libwq), on an mpi4py communicator.\n\n"
        "Call map, map_to, for_each and expand on every rank of the communicator with the same arguments.";
    if (import_mpi4py() < 0)  // imports mpi4py.MPI, which starts MPI
        throw py::error_already_set();
    wq_python::register_message_buffer(module);

    exception_types.error = add_exception(module, "Error", py::make_tuple(py::handle(PyExc_RuntimeError)),
                                          "Base of libwq's errors.");
    const py::handle error(exception_types.error);
    exception_types.config = add_exception(
        module, "ConfigError", py::make_tuple(error, py::handle(PyExc_ValueError)),
        "Invalid arguments or options, or options that differ between ranks; raised on every rank.");
    exception_types.remote =
        add_exception(module, "RemoteError", py::make_tuple(error),
                      "Raised on rank 0 when fn raised on some rank: .rank is that rank, "
                      ".message the exception's type name and text.");
    exception_types.aborted =
        add_exception(module, "AbortedError", py::make_tuple(error),
                      "Raised on every rank but 0 when the run ended because of an error.");
    exception_types.transport =
        add_exception(module, "TransportError", py::make_tuple(error), "A failure of MPI itself.");
    exception_types.protocol = add_exception(module, "ProtocolError", py::make_tuple(error),
                                             "A message that breaks libwq's protocol.");

    module.def("map", &py_map, py::arg("fn"), py::arg("n"), py::arg("comm") = py::none(),
               py::arg("strategy") = "master_worker", py::arg("chunk") = py::none(),
               R"(map(fn, n, comm=None, strategy="master_worker", chunk=None, **options)

Computes fn(i) for i in range(n), spread over the ranks of comm (default MPI.COMM_WORLD). Returns the
list of results in index order on rank 0, None on the other ranks. Results may be any picklable object.

options: prefetch, group_size, grain, seed, max_message_bytes, retries (ints), coordinator ("auto",
"thread", "inline", "dedicated"), fingerprint and journal (str), resume, trace, record_costs and reissue
(bools), journal_flush_s and silent_rank_s (seconds), report (a wq.RunReport to fill). If fn raises on any rank, rank 0 raises wq.RemoteError and the others
wq.AbortedError; invalid arguments raise wq.ConfigError on every rank.)");
    module.def("map_to", &py_map_to, py::arg("fn"), py::arg("n"), py::arg("sink"),
               py::arg("comm") = py::none(), py::arg("strategy") = "master_worker",
               py::arg("chunk") = py::none(),
               R"(map_to(fn, n, sink, comm=None, strategy="master_worker", chunk=None, **options)

Like map, but calls sink(i, result) on rank 0 for each item as results arrive (in no particular order,
each item exactly once), on the calling thread. Returns None. If sink raises, the run ends on every
rank and rank 0 raises sink's exception. coordinator "auto" (the default) is "inline" here, so that
every result reaches the sink before the run ends; with "thread" the results that arrive after rank
0's last item reach it after the run, and a sink that raises then raises on rank 0 only.)");
    module.def("for_each", &py_for_each, py::arg("fn"), py::arg("n"), py::arg("comm") = py::none(),
               py::arg("strategy") = "master_worker", py::arg("chunk") = py::none(),
               R"(for_each(fn, n, comm=None, strategy="master_worker", chunk=None, **options)

Calls fn(i) for i in range(n), spread over the ranks of comm; results are discarded. Returns None.)");
    module.def("expand", &py_expand, py::arg("fn"), py::arg("roots"), py::arg("comm") = py::none(),
               py::arg("strategy") = "master_worker", py::arg("chunk") = py::none(),
               R"(expand(fn, roots, comm=None, strategy="master_worker", chunk=None, **options)

Open-ended work: runs fn(task) for every task of roots (rank 0's; other ranks may pass None) and for
every task that a call spawns, until none is left. fn(task) returns (result, children), children an
iterable of follow-up tasks (or None). Returns on rank 0 the results of all tasks in the order of a
serial depth-first recursion (a task, then its children's subtrees in order), None elsewhere; the same
whatever the strategy. Runs generation by generation: each generation is one run of the strategy.
Tasks and results may be any picklable objects; every task travels to every rank.)");
    bind_report(module);
    py::class_<PyLoop>(module, "Loop",
                       R"(Loop(n, comm=None, strategy="master_worker", chunk=None, item_bytes=0, **options)

A loop in pull style (DLS4LB's StartChunk/EndChunk), as an iterator over range objects: for code that
cannot become fn(i). Collective, like map. Without results (item_bytes=0) each range is reported done
when the next is asked for:

    for items in wq.Loop(n, strategy="work_stealing"):
        for i in items:
            work(i)

With item_bytes > 0, call loop.done(buffer) for each range with its results (a NumPy array or bytes of
len(range) * item_bytes bytes); on rank 0, loop.results then holds all of them in item order (bytes:
np.frombuffer(loop.results, dtype)). loop.fail(message) reports a range failed (retried with
retries=...). The iteration ends with loop.finish(), whose RunReport loop.report holds. As a context
manager, an exception in the with block fails the range given and every later one, so the other ranks
end with an error instead of waiting. Options as for map.)")
        .def(py::init<const py::object&, const py::object&, const py::object&, const py::object&,
                      const py::object&, const py::kwargs&>(),
             py::arg("n"), py::arg("comm") = py::none(), py::arg("strategy") = "master_worker",
             py::arg("chunk") = py::none(), py::arg("item_bytes") = 0)
        .def("__iter__", [](py::object self) { return self; })
        .def("__next__", &PyLoop::next)
        .def("done", &PyLoop::done, py::arg("results") = py::none(), "Reports the range given computed.")
        .def("fail", &PyLoop::fail, py::arg("message"), "Reports the range given failed, saying why.")
        .def("finish", &PyLoop::finish, "Ends the loop (after the iteration) and returns its RunReport.")
        .def_property_readonly("results", &PyLoop::results)
        .def_property_readonly("report", [](PyLoop& loop) { return loop.finish(); })
        .def("__enter__", [](py::object self) { return self; })
        .def("__exit__",
             [](PyLoop& loop, const py::object& type, const py::object& value, const py::object&) {
                 if (!type.is_none())
                     loop.leave(std::string(py::str(value)));
                 return false;
             });
    module.def("strategy_names", &wq::strategy_names, "The names the strategy argument accepts.");
    module.def("chunk_policy_names", &wq::chunk_policy_names, "The chunk policy names (docs/STRATEGIES.md).");
}
