// libwq's C API (bindings/c/include/wq/wq.h) over wq::Loop and wq::Options: handles are C++ objects
// behind opaque pointers, every exception becomes a status and a sentence, and wq_map() is the loop
// driven by libwq itself.

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/mpi/communicator.hpp>

#include <wq/error.hpp>
#include <wq/loop.hpp>
#include <wq/mpi_transport.hpp>
#include <wq/options.hpp>
#include <wq/stats.hpp>
#include <wq/trace.hpp>
#include <wq/wq.h>

namespace {

// A status with its sentence, thrown inside the API's functions and turned into their result.
struct StatusError {
    wq_status status;
    std::string message;
};

thread_local std::string last_message;

[[noreturn]] void fail(wq_status status, std::string message) {
    throw StatusError{status, std::move(message)};
}

template <class T>
void require(const T& pointer, const char* function, const char* what) {
    if (pointer == nullptr)
        fail(WQ_ERR_NULL, std::string(function) + ": " + what + " is NULL");
}

// Runs `call`, returning WQ_OK or the status of what it threw, whose sentence wq_error_message() gives.
template <class Call>
int guarded(Call&& call) noexcept {
    try {
        call();
        return WQ_OK;
    } catch (const StatusError& e) {
        last_message = e.message;
        return e.status;
    } catch (const wq::ConfigError& e) {
        last_message = e.what();
        return WQ_ERR_CONFIG;
    } catch (const wq::RemoteError& e) {
        last_message = e.what();
        return WQ_ERR_FAILED;
    } catch (const wq::AbortedError& e) {
        last_message = e.what();
        return WQ_ERR_ABORTED;
    } catch (const wq::TransportError& e) {
        last_message = e.what();
        return WQ_ERR_MPI;
    } catch (const wq::ProtocolError& e) {
        last_message = e.what();
        return WQ_ERR_MPI;
    } catch (const wq::Error& e) {  // wq::Loop's refusal of a call out of order
        last_message = e.what();
        return WQ_ERR_STATE;
    } catch (const std::bad_alloc&) {
        last_message = "libwq ran out of memory";
        return WQ_ERR_INTERNAL;
    } catch (const std::exception& e) {
        last_message = e.what();
        return WQ_ERR_INTERNAL;
    } catch (...) {
        last_message = "an exception that is not a std::exception";
        return WQ_ERR_INTERNAL;
    }
}

std::string items_text(std::size_t first, std::size_t count) {
    return count == 1 ? "item " + std::to_string(first)
                      : "items " + std::to_string(first) + ".." + std::to_string(first + count - 1);
}

// ---- options by name ------------------------------------------------------------------------------

template <class T>
T parse_number(std::string_view name, std::string_view value, T low, T high) {
    T number{};
    const char* end = value.data() + value.size();
    const auto [at, error] = std::from_chars(value.data(), end, number);
    if (value.empty() || error != std::errc{} || at != end || number < low || number > high) {
        fail(WQ_ERR_BAD_VALUE, "option " + std::string(name) + " takes a number from " + std::to_string(low) +
                                   " to " + std::to_string(high) + ", not '" + std::string(value) + "'");
    }
    return number;
}

bool parse_bool(std::string_view name, std::string_view value) {
    for (const char* yes : {"true", "on", "yes", "1"}) {
        if (value == yes)
            return true;
    }
    for (const char* no : {"false", "off", "no", "0"}) {
        if (value == no)
            return false;
    }
    fail(WQ_ERR_BAD_VALUE, "option " + std::string(name) +
                               " takes true or false (on/off, yes/no, 1/0), not '" + std::string(value) +
                               "'");
}

std::string joined(const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& name : names)
        text += (text.empty() ? "" : ", ") + name;
    return text;
}

std::string number_text(double value) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", value);
    return buffer;
}

}  // namespace

struct wq_options {
    wq::Options options;
    std::string trace_path;  // rank 0 writes the run's Chrome trace here at its end
    std::string costs_path;  // and its items' costs here
};

namespace {

struct OptionName {
    const char* name;
    void (*set)(wq_options& o, std::string_view value);
    std::string (*get)(const wq_options& o);
};

// One entry per option; docs/BINDINGS.md, "Option names", lists them with their C++ and Fortran spellings.
const OptionName kOptions[] = {
    {"strategy",
     [](wq_options& o, std::string_view v) {
         const std::vector<std::string> names = wq::strategy_names();
         if (std::find(names.begin(), names.end(), v) == names.end())
             fail(WQ_ERR_BAD_VALUE,
                  "option strategy takes one of " + joined(names) + ", not '" + std::string(v) + "'");
         o.options.strategy = std::string(v);
     },
     [](const wq_options& o) {
         return o.options.strategy.name();
     }},
    {"chunk",
     [](wq_options& o, std::string_view v) {
         const wq::ChunkPolicySpec spec{std::string(v)};
         const auto weights = static_cast<int>(std::count(v.begin(), v.end(), ',') + 1);
         try {
             (void)spec.make(v.starts_with("wf") ? weights : 1);
         } catch (const std::exception& e) {
             fail(WQ_ERR_BAD_VALUE, "option chunk: " + std::string(e.what()));
         }
         o.options.chunk = spec;
     },
     [](const wq_options& o) {
         return o.options.chunk.name();
     }},
    {"prefetch",
     [](wq_options& o, std::string_view v) {
         o.options.prefetch = parse_number(std::string_view("prefetch"), v, 0, 64);
     },
     [](const wq_options& o) {
         return std::to_string(o.options.prefetch);
     }},
    {"group-size",
     [](wq_options& o, std::string_view v) {
         o.options.group_size = parse_number(std::string_view("group-size"), v, 0, 1 << 20);
     },
     [](const wq_options& o) {
         return std::to_string(o.options.group_size);
     }},
    {"grain",
     [](wq_options& o, std::string_view v) {
         o.options.grain = parse_number<std::size_t>("grain", v, 1, std::size_t{1} << 40U);
     },
     [](const wq_options& o) {
         return std::to_string(o.options.grain);
     }},
    {"seed",
     [](wq_options& o, std::string_view v) {
         o.options.seed =
             parse_number<std::uint64_t>("seed", v, 0, std::numeric_limits<std::uint64_t>::max());
     },
     [](const wq_options& o) {
         return std::to_string(o.options.seed);
     }},
    {"coordinator",
     [](wq_options& o, std::string_view v) {
         try {
             o.options.coordinator = wq::parse_coordinator_mode(v);
         } catch (const wq::ConfigError&) {
             fail(WQ_ERR_BAD_VALUE,
                  "option coordinator takes auto, thread, inline or dedicated, not '" + std::string(v) + "'");
         }
     },
     [](const wq_options& o) {
         return std::string(wq::coordinator_mode_name(o.options.coordinator));
     }},
    {"checkpoint", [](wq_options& o, std::string_view v) { o.options.journal = std::string(v); },
     [](const wq_options& o) {
         return o.options.journal;
     }},
    {"resume", [](wq_options& o, std::string_view v) { o.options.resume = parse_bool("resume", v); },
     [](const wq_options& o) {
         return std::string(o.options.resume ? "true" : "false");
     }},
    {"checkpoint-interval",
     [](wq_options& o, std::string_view v) {
         o.options.journal_flush_s = parse_number<double>("checkpoint-interval", v, 1e-6, 1e9);
     },
     [](const wq_options& o) {
         return number_text(o.options.journal_flush_s);
     }},
    {"trace",
     [](wq_options& o, std::string_view v) {
         o.trace_path = std::string(v);
         o.options.trace = !v.empty();
     },
     [](const wq_options& o) {
         return o.trace_path;
     }},
    {"costs",
     [](wq_options& o, std::string_view v) {
         o.costs_path = std::string(v);
         o.options.record_costs = !v.empty();
     },
     [](const wq_options& o) {
         return o.costs_path;
     }},
    {"retries",
     [](wq_options& o, std::string_view v) {
         o.options.retries = parse_number(std::string_view("retries"), v, 0, 1000000);
     },
     [](const wq_options& o) {
         return std::to_string(o.options.retries);
     }},
    {"max-message-bytes",
     [](wq_options& o, std::string_view v) {
         o.options.max_message_bytes =
             parse_number<std::size_t>("max-message-bytes", v, 1024, std::size_t{1} << 30U);
     },
     [](const wq_options& o) {
         return std::to_string(o.options.max_message_bytes);
     }},
    {"reissue", [](wq_options& o, std::string_view v) { o.options.reissue = parse_bool("reissue", v); },
     [](const wq_options& o) {
         return std::string(o.options.reissue ? "true" : "false");
     }},
    {"silent-rank-s",
     [](wq_options& o, std::string_view v) {
         o.options.silent_rank_s = parse_number<double>("silent-rank-s", v, 1e-3, 1e9);
     },
     [](const wq_options& o) {
         return number_text(o.options.silent_rank_s);
     }},
    {"fingerprint", [](wq_options& o, std::string_view v) { o.options.fingerprint = std::string(v); },
     [](const wq_options& o) {
         return o.options.fingerprint;
     }},
};

const OptionName& option_named(const char* function, std::string_view name) {
    for (const OptionName& option : kOptions) {
        if (name == option.name)
            return option;
    }
    std::string names;
    for (const OptionName& option : kOptions)
        names += (names.empty() ? "" : ", ") + std::string(option.name);
    if (name == "threading")
        fail(WQ_ERR_UNKNOWN_OPTION, std::string(function) +
                                        ": the threading level is the one the program gave "
                                        "MPI_Init_thread; libwq works at every level");
    fail(WQ_ERR_UNKNOWN_OPTION, std::string(function) + ": no option is called '" + std::string(name) +
                                    "' (the options: " + names + ")");
}

// ---- runs -------------------------------------------------------------------------------------------

void require_mpi(const char* function, MPI_Comm comm) {
    int initialized = 0;
    int finalized = 0;
    MPI_Initialized(&initialized);
    MPI_Finalized(&finalized);
    if (initialized == 0 || finalized != 0)
        fail(WQ_ERR_STATE, std::string(function) + ": MPI is not initialised (or already finalised)");
    if (comm == MPI_COMM_NULL)
        fail(WQ_ERR_ARGUMENT, std::string(function) + ": the communicator is MPI_COMM_NULL");
}

std::unique_ptr<wq::MpiTransport> transport_of(MPI_Comm comm) {
    return std::make_unique<wq::MpiTransport>(boost::mpi::communicator(comm, boost::mpi::comm_attach));
}

void check_sizes(const char* function, std::size_t items, std::size_t result_bytes) {
    constexpr std::size_t kMaxItemBytes = std::size_t{1} << 30U;
    if (result_bytes > kMaxItemBytes)
        fail(WQ_ERR_ARGUMENT, std::string(function) + ": result_bytes " + std::to_string(result_bytes) +
                                  " is above the limit of 1 GiB per item");
    if (result_bytes > 0 && items > std::numeric_limits<std::size_t>::max() / result_bytes)
        fail(WQ_ERR_ARGUMENT, std::string(function) + ": items * result_bytes does not fit in a size_t");
}

}  // namespace

struct wq_report {
    wq::RunReport report;
    int rank = 0;
};

struct wq_loop {
    // Declared before the loop, so destroyed after it: an unfinished loop still talks to the others.
    std::unique_ptr<wq::MpiTransport> transport;
    wq::Loop loop;
    std::size_t result_bytes = 0;
    std::string trace_path;
    std::string costs_path;
    std::optional<wq::Range> given;  // handed out by wq_loop_next, not yet reported
    bool over = false;               // wq_loop_next has said count 0, or failed
    bool finished = false;
    int status = WQ_OK;  // the run's error, once one was seen: every later call returns it
    std::string message;
};

namespace {

int remember(wq_loop& loop, int status) {
    if (status != WQ_OK && status != WQ_ERR_NULL && status != WQ_ERR_ARGUMENT && status != WQ_ERR_STATE) {
        loop.status = status;
        loop.message = last_message;
        loop.over = true;
    }
    return status;
}

void write_observations(const wq_options* options, const wq::RunReport& report, int rank) {
    if (options == nullptr || rank != 0)
        return;
    wq_report view{report, rank};
    if (!options->trace_path.empty() && wq_report_write_trace(&view, options->trace_path.c_str()) != WQ_OK)
        fail(WQ_ERR_IO, last_message);
    if (!options->costs_path.empty() && wq_report_write_costs(&view, options->costs_path.c_str()) != WQ_OK)
        fail(WQ_ERR_IO, last_message);
}

wq::LoopSink sink_of(wq_sink sink, void* user) {
    return [sink, user](wq::Range range, std::span<const std::byte> bytes) {
        const int answer = sink(range.first, range.count, bytes.data(), user);
        if (answer != 0)
            throw std::runtime_error("the sink returned " + std::to_string(answer) + " for " +
                                     items_text(range.first, range.count));
    };
}

wq::LoopSink output_of(void* output, std::size_t result_bytes) {
    auto* bytes = static_cast<std::byte*>(output);
    return [bytes, result_bytes](wq::Range range, std::span<const std::byte> results) {
        std::memcpy(bytes + range.first * result_bytes, results.data(), results.size());
    };
}

int rank_of(MPI_Comm comm) {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    return rank;
}

// Begins `*out` with rank 0's results going to `sink` (empty: dropped; only rank 0 calls it).
int begin_loop(const char* function, MPI_Comm comm, std::size_t items, std::size_t result_bytes,
               wq::LoopSink sink, const wq_options* options, wq_loop** out) {
    return guarded([&] {
        require(out, function, "the loop pointer");
        *out = nullptr;
        require_mpi(function, comm);
        check_sizes(function, items, result_bytes);
        auto loop = std::make_unique<wq_loop>();
        loop->transport = transport_of(comm);
        loop->result_bytes = result_bytes;
        const wq::Options run_options = options != nullptr ? options->options : wq::Options{};
        if (options != nullptr) {
            loop->trace_path = options->trace_path;
            loop->costs_path = options->costs_path;
        }
        if (result_bytes == 0)
            loop->loop.begin(*loop->transport, items, run_options);
        else
            loop->loop.begin(*loop->transport, items, result_bytes, std::move(sink), run_options);
        *out = loop.release();
    });
}

// Rank 0's results into `output` (items * result_bytes bytes), after checking it is given where needed.
wq::LoopSink checked_output(const char* function, MPI_Comm comm, std::size_t items, std::size_t result_bytes,
                            void* output) {
    require_mpi(function, comm);
    if (result_bytes == 0 && output != nullptr)
        fail(WQ_ERR_ARGUMENT,
             std::string(function) + ": an output array for a run without results (result_bytes 0)");
    if (result_bytes > 0 && rank_of(comm) == 0 && output == nullptr && items > 0)
        fail(WQ_ERR_NULL, std::string(function) + ": rank 0's output array is NULL");
    return output != nullptr ? output_of(output, result_bytes) : wq::LoopSink{};
}

// Rank 0's results to `sink`, after checking it is given where needed.
wq::LoopSink checked_sink(const char* function, MPI_Comm comm, std::size_t result_bytes, wq_sink sink,
                          void* user) {
    require_mpi(function, comm);
    if (result_bytes == 0 && sink != nullptr)
        fail(WQ_ERR_ARGUMENT, std::string(function) + ": a sink for a run without results (result_bytes 0)");
    if (result_bytes > 0 && rank_of(comm) == 0 && sink == nullptr)
        fail(WQ_ERR_NULL, std::string(function) + ": rank 0's sink is NULL");
    return sink != nullptr ? sink_of(sink, user) : wq::LoopSink{};
}

// wq_map and wq_map_to: the loop, driven by libwq with the body.
int run_map(const char* function, MPI_Comm comm, std::size_t items, std::size_t result_bytes, wq_body body,
            void* user, wq::LoopSink sink, const wq_options* options, wq_report** report) {
    wq_loop* loop = nullptr;
    int status = begin_loop(function, comm, items, result_bytes, std::move(sink), options, &loop);
    if (status != WQ_OK)
        return status;
    std::vector<std::byte> results;
    std::size_t first = 0;
    std::size_t count = 0;
    while ((status = wq_loop_next(loop, &first, &count)) == WQ_OK && count > 0) {
        results.resize(count * result_bytes);
        const int answer = body(first, count, result_bytes > 0 ? results.data() : nullptr, user);
        if (answer != 0) {
            const std::string text =
                "the body returned " + std::to_string(answer) + " for " + items_text(first, count);
            status = wq_loop_fail(loop, first, count, text.c_str());
        } else {
            status = wq_loop_done(loop, first, count, results.data());
        }
        if (status != WQ_OK)
            break;
    }
    // After an error the loop is over: finish returns the run's status again.
    const int finished = wq_loop_finish(loop, report);
    if (status == WQ_OK)
        status = finished;
    const std::string message = last_message;
    wq_loop_destroy(loop);
    last_message = message;
    return status;
}

// Checks that `first, count` is the range the loop gave out.
void check_given(const wq_loop& loop, const char* function, std::size_t first, std::size_t count) {
    if (loop.finished)
        fail(WQ_ERR_STATE, std::string(function) + ": the loop is finished");
    if (!loop.given)
        fail(WQ_ERR_STATE, std::string(function) + ": no range is given out (call wq_loop_next first)");
    if (loop.given->first != first || loop.given->count != count)
        fail(WQ_ERR_ARGUMENT, std::string(function) + ": " + items_text(first, count) +
                                  " are not the range given out (" +
                                  items_text(loop.given->first, loop.given->count) + ")");
}

}  // namespace

extern "C" {

const char* wq_error_message(void) { return last_message.c_str(); }

const char* wq_status_name(int status) {
    switch (status) {
        case WQ_OK:
            return "WQ_OK";
        case WQ_ERR_NULL:
            return "WQ_ERR_NULL";
        case WQ_ERR_ARGUMENT:
            return "WQ_ERR_ARGUMENT";
        case WQ_ERR_UNKNOWN_OPTION:
            return "WQ_ERR_UNKNOWN_OPTION";
        case WQ_ERR_BAD_VALUE:
            return "WQ_ERR_BAD_VALUE";
        case WQ_ERR_CONFIG:
            return "WQ_ERR_CONFIG";
        case WQ_ERR_FAILED:
            return "WQ_ERR_FAILED";
        case WQ_ERR_ABORTED:
            return "WQ_ERR_ABORTED";
        case WQ_ERR_STATE:
            return "WQ_ERR_STATE";
        case WQ_ERR_MPI:
            return "WQ_ERR_MPI";
        case WQ_ERR_IO:
            return "WQ_ERR_IO";
        case WQ_ERR_INTERNAL:
            return "WQ_ERR_INTERNAL";
        default:
            return "unknown status";
    }
}

int wq_options_create(wq_options** options) {
    return guarded([&] {
        require(options, "wq_options_create", "the options pointer");
        *options = new wq_options;
    });
}

int wq_options_destroy(wq_options* options) {
    return guarded([&] {
        require(options, "wq_options_destroy", "the options");
        delete options;
    });
}

int wq_options_set(wq_options* options, const char* name, const char* value) {
    return guarded([&] {
        require(options, "wq_options_set", "the options");
        require(name, "wq_options_set", "the name");
        require(value, "wq_options_set", "the value");
        const OptionName& option = option_named("wq_options_set", name);
        wq_options changed = *options;  // unchanged if the value is refused
        option.set(changed, value);
        *options = std::move(changed);
    });
}

int wq_options_get(const wq_options* options, const char* name, char* buffer, size_t size, size_t* length) {
    return guarded([&] {
        require(options, "wq_options_get", "the options");
        require(name, "wq_options_get", "the name");
        require(buffer, "wq_options_get", "the buffer");
        const std::string value = option_named("wq_options_get", name).get(*options);
        if (length != nullptr)
            *length = value.size();
        if (value.size() + 1 > size)
            fail(WQ_ERR_ARGUMENT, "wq_options_get: the value of " + std::string(name) + " needs " +
                                      std::to_string(value.size() + 1) + " bytes, the buffer has " +
                                      std::to_string(size));
        std::memcpy(buffer, value.c_str(), value.size() + 1);
    });
}

int wq_report_destroy(wq_report* report) {
    return guarded([&] {
        require(report, "wq_report_destroy", "the report");
        delete report;
    });
}

int wq_report_ranks(const wq_report* report, int* count) {
    return guarded([&] {
        require(report, "wq_report_ranks", "the report");
        require(count, "wq_report_ranks", "the count pointer");
        *count = static_cast<int>(report->report.ranks.size());
    });
}

int wq_report_rank(const wq_report* report, int index, wq_rank_stats* stats) {
    return guarded([&] {
        require(report, "wq_report_rank", "the report");
        require(stats, "wq_report_rank", "the stats pointer");
        const auto count = static_cast<int>(report->report.ranks.size());
        if (index < 0 || index >= count)
            fail(WQ_ERR_ARGUMENT, "wq_report_rank: index " + std::to_string(index) + " is outside 0.." +
                                      std::to_string(count - 1));
        const wq::RankStats& r = report->report.ranks[static_cast<std::size_t>(index)];
        *stats = wq_rank_stats{
            r.rank,           0,       r.items,    r.chunks,       r.busy_s,         r.idle_s,
            r.wall_s,         r.cpu_s, r.messages, r.result_bytes, r.peak_rss_bytes, r.reissued_items,
            r.duplicate_items};
    });
}

int wq_report_wall_s(const wq_report* report, double* seconds) {
    return guarded([&] {
        require(report, "wq_report_wall_s", "the report");
        require(seconds, "wq_report_wall_s", "the seconds pointer");
        *seconds = report->report.wall_s;
    });
}

int wq_report_retries(const wq_report* report, size_t* retries) {
    return guarded([&] {
        require(report, "wq_report_retries", "the report");
        require(retries, "wq_report_retries", "the retries pointer");
        *retries = report->report.retries.size();
    });
}

int wq_report_replayed_items(const wq_report* report, size_t* items) {
    return guarded([&] {
        require(report, "wq_report_replayed_items", "the report");
        require(items, "wq_report_replayed_items", "the items pointer");
        *items = report->report.replayed_items;
    });
}

int wq_report_write_trace(const wq_report* report, const char* path) {
    return guarded([&] {
        require(report, "wq_report_write_trace", "the report");
        require(path, "wq_report_write_trace", "the path");
        if (report->rank != 0)
            fail(WQ_ERR_STATE, "wq_report_write_trace: only rank 0's report holds the events");
        std::ofstream file(path, std::ios::binary | std::ios::trunc);
        wq::write_chrome_trace(file, report->report);
        file.close();
        if (!file)
            fail(WQ_ERR_IO, "wq_report_write_trace: cannot write '" + std::string(path) + "'");
    });
}

int wq_report_write_costs(const wq_report* report, const char* path) {
    return guarded([&] {
        require(report, "wq_report_write_costs", "the report");
        require(path, "wq_report_write_costs", "the path");
        if (report->rank != 0)
            fail(WQ_ERR_STATE, "wq_report_write_costs: only rank 0's report holds the costs");
        std::ofstream file(path, std::ios::binary | std::ios::trunc);
        file << "item,rank,seconds\n";
        char line[64];
        for (std::size_t item = 0; item < report->report.costs.size(); ++item) {
            const wq::ItemCost& cost = report->report.costs[item];
            std::snprintf(line, sizeof line, "%zu,%d,%.9f\n", item, cost.rank, cost.seconds);
            file << line;
        }
        file.close();
        if (!file)
            fail(WQ_ERR_IO, "wq_report_write_costs: cannot write '" + std::string(path) + "'");
    });
}

int wq_loop_begin(MPI_Comm comm, size_t items, size_t result_bytes, void* output, const wq_options* options,
                  wq_loop** loop) {
    wq::LoopSink sink;
    const int checked = guarded([&] {
        require(loop, "wq_loop_begin", "the loop pointer");
        *loop = nullptr;
        sink = checked_output("wq_loop_begin", comm, items, result_bytes, output);
    });
    return checked != WQ_OK
               ? checked
               : begin_loop("wq_loop_begin", comm, items, result_bytes, std::move(sink), options, loop);
}

int wq_loop_begin_to(MPI_Comm comm, size_t items, size_t result_bytes, wq_sink sink, void* sink_user,
                     const wq_options* options, wq_loop** loop) {
    wq::LoopSink to;
    const int checked = guarded([&] {
        require(loop, "wq_loop_begin_to", "the loop pointer");
        *loop = nullptr;
        to = checked_sink("wq_loop_begin_to", comm, result_bytes, sink, sink_user);
    });
    return checked != WQ_OK
               ? checked
               : begin_loop("wq_loop_begin_to", comm, items, result_bytes, std::move(to), options, loop);
}

int wq_loop_next(wq_loop* loop, size_t* first, size_t* count) {
    if (loop != nullptr && loop->status != WQ_OK && !loop->finished && first != nullptr && count != nullptr) {
        *first = 0;
        *count = 0;
        last_message = loop->message;
        return loop->status;
    }
    const int status = guarded([&] {
        require(loop, "wq_loop_next", "the loop");
        require(first, "wq_loop_next", "the first pointer");
        require(count, "wq_loop_next", "the count pointer");
        // A call out of order leaves *first and *count as they were: they may hold the range given.
        if (loop->finished)
            fail(WQ_ERR_STATE, "wq_loop_next: the loop is finished");
        if (loop->given)
            fail(WQ_ERR_STATE,
                 "wq_loop_next: " + items_text(loop->given->first, loop->given->count) +
                     " were given out and not reported (call wq_loop_done or wq_loop_fail first)");
        *first = 0;
        *count = 0;
        if (loop->over)
            return;
        const std::optional<wq::Range> range = loop->loop.next();
        if (!range) {
            loop->over = true;
            return;
        }
        loop->given = range;
        *first = range->first;
        *count = range->count;
    });
    return loop != nullptr ? remember(*loop, status) : status;
}

int wq_loop_done(wq_loop* loop, size_t first, size_t count, const void* results) {
    const int status = guarded([&] {
        require(loop, "wq_loop_done", "the loop");
        check_given(*loop, "wq_loop_done", first, count);
        if (loop->result_bytes > 0 && results == nullptr)
            fail(WQ_ERR_NULL, "wq_loop_done: the results of " + items_text(first, count) + " are NULL");
        const wq::Range range{first, count};
        loop->given.reset();
        if (loop->result_bytes == 0)
            loop->loop.done(range);
        else
            loop->loop.done(range, std::span<const std::byte>(static_cast<const std::byte*>(results),
                                                              count * loop->result_bytes));
    });
    return loop != nullptr ? remember(*loop, status) : status;
}

int wq_loop_fail(wq_loop* loop, size_t first, size_t count, const char* message) {
    const int status = guarded([&] {
        require(loop, "wq_loop_fail", "the loop");
        check_given(*loop, "wq_loop_fail", first, count);
        loop->given.reset();
        loop->loop.fail(wq::Range{first, count},
                        message != nullptr && *message != '\0'
                            ? std::string(message)
                            : "the loop reported " + items_text(first, count) + " failed");
    });
    return loop != nullptr ? remember(*loop, status) : status;
}

int wq_loop_finish(wq_loop* loop, wq_report** report) {
    if (report != nullptr)
        *report = nullptr;
    return guarded([&] {
        require(loop, "wq_loop_finish", "the loop");
        if (loop->finished)
            fail(WQ_ERR_STATE, "wq_loop_finish: the loop is finished already");
        if (loop->given)
            fail(WQ_ERR_STATE,
                 "wq_loop_finish: " + items_text(loop->given->first, loop->given->count) +
                     " were given out and not reported (call wq_loop_done or wq_loop_fail first)");
        if (loop->status == WQ_OK && !loop->over)
            fail(WQ_ERR_STATE, "wq_loop_finish: wq_loop_next has not yet said the loop is over (count 0)");
        loop->finished = true;
        if (loop->status != WQ_OK) {
            try {
                (void)loop->loop.finish();
            } catch (...) {  // the error was returned by wq_loop_next already; return it again
            }
            fail(static_cast<wq_status>(loop->status), loop->message);
        }
        auto made = std::make_unique<wq_report>();
        made->report = loop->loop.finish();
        made->rank = loop->transport->rank();
        wq_options paths;
        paths.trace_path = loop->trace_path;
        paths.costs_path = loop->costs_path;
        write_observations(&paths, made->report, made->rank);
        if (report != nullptr)
            *report = made.release();
    });
}

int wq_loop_destroy(wq_loop* loop) {
    return guarded([&] {
        require(loop, "wq_loop_destroy", "the loop");
        delete loop;
    });
}

int wq_map_to(MPI_Comm comm, size_t items, size_t result_bytes, wq_body body, void* user, wq_sink sink,
              void* sink_user, const wq_options* options, wq_report** report) {
    wq::LoopSink to;
    const int checked = guarded([&] {
        if (report != nullptr)
            *report = nullptr;
        require(body, "wq_map_to", "the body");
        to = checked_sink("wq_map_to", comm, result_bytes, sink, sink_user);
    });
    return checked != WQ_OK
               ? checked
               : run_map("wq_map_to", comm, items, result_bytes, body, user, std::move(to), options, report);
}

int wq_map(MPI_Comm comm, size_t items, size_t result_bytes, wq_body body, void* user, void* output,
           const wq_options* options, wq_report** report) {
    wq::LoopSink to;
    const int checked = guarded([&] {
        if (report != nullptr)
            *report = nullptr;
        require(body, "wq_map", "the body");
        to = checked_output("wq_map", comm, items, result_bytes, output);
    });
    return checked != WQ_OK
               ? checked
               : run_map("wq_map", comm, items, result_bytes, body, user, std::move(to), options, report);
}

int wq_map_f(MPI_Fint comm, size_t items, size_t result_bytes, wq_body body, void* user, void* output,
             const wq_options* options, wq_report** report) {
    return wq_map(MPI_Comm_f2c(comm), items, result_bytes, body, user, output, options, report);
}

int wq_loop_begin_f(MPI_Fint comm, size_t items, size_t result_bytes, void* output, const wq_options* options,
                    wq_loop** loop) {
    return wq_loop_begin(MPI_Comm_f2c(comm), items, result_bytes, output, options, loop);
}

}  // extern "C"
