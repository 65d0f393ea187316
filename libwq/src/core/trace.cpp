// The Chrome Trace Event format writer (the "JSON Object Format" of Google's "Trace Event Format"
// document, which Perfetto and chrome://tracing read). The events hold only numbers and fixed ASCII
// names, so the JSON is written by hand and libwq needs no JSON library.

#include <array>
#include <cinttypes>
#include <cstdio>
#include <ostream>
#include <string>

#include <wq/stats.hpp>
#include <wq/trace.hpp>

namespace wq {
namespace {

// Nanoseconds as microseconds with three decimals, exactly (no rounding through a double).
std::string microseconds(std::int64_t ns) {
    const char* sign = ns < 0 ? "-" : "";
    const auto magnitude = static_cast<std::uint64_t>(ns < 0 ? -ns : ns);
    std::array<char, 32> text{};
    std::snprintf(text.data(), text.size(), "%s%" PRIu64 ".%03" PRIu64, sign, magnitude / 1000U,
                  magnitude % 1000U);
    return text.data();
}

// Writes the events of the array one per line, with the commas between them.
class EventList {
public:
    explicit EventList(std::ostream& out) : _out(out) {}
    std::ostream& next() {
        _out << (_first ? "" : ",\n");
        _first = false;
        return _out;
    }

private:
    std::ostream& _out;
    bool _first = true;
};

void write_metadata(std::ostream& out, int pid, int tid, const char* what, const std::string& name) {
    out << R"({"ph":"M","pid":)" << pid << R"(,"tid":)" << tid << R"(,"name":")" << what
        << R"(","args":{"name":")" << name << R"("}})";
}

void write_args(std::ostream& out, const TraceEvent& e) {
    const auto range = [&] {
        out << R"("first":)" << e.first << R"(,"count":)" << e.count;
    };
    out << R"("args":{)";
    switch (e.kind) {
        case TraceKind::chunk:
            range();
            break;
        case TraceKind::request:
            out << R"("worker":)" << e.from;
            break;
        case TraceKind::assign:
            out << R"("worker":)" << e.to << ',';
            range();
            break;
        case TraceKind::steal:
            out << R"("thief":)" << e.to << R"(,"victim":)" << e.from << ',';
            range();
            break;
        case TraceKind::reassign:
            out << R"("from":)" << e.from << R"(,"to":)" << e.to << ',';
            range();
            break;
        case TraceKind::reissue:
            out << R"("worker":)" << e.to << ',';
            range();
            break;
        case TraceKind::duplicate:
            out << R"("worker":)" << e.from << ',';
            range();
            break;
    }
    out << '}';
}

}  // namespace

std::string_view trace_kind_name(TraceKind kind) noexcept {
    switch (kind) {
        case TraceKind::chunk:
            return "chunk";
        case TraceKind::request:
            return "request";
        case TraceKind::assign:
            return "assign";
        case TraceKind::steal:
            return "steal";
        case TraceKind::reassign:
            return "reassign";
        case TraceKind::reissue:
            return "reissue";
        case TraceKind::duplicate:
            return "duplicate";
    }
    return "unknown";
}

void write_chrome_trace(std::ostream& out, const RunReport& report) {
    out << R"({"displayTimeUnit":"ms","traceEvents":[)" << '\n';
    EventList list(out);
    // Name the ranks and threads, so that the viewer shows "rank 1 / worker" rather than bare ids.
    const int ranks = static_cast<int>(report.ranks.size());
    for (int rank = 0; rank < ranks; ++rank) {
        write_metadata(list.next(), rank, 0, "process_name", "rank " + std::to_string(rank));
        write_metadata(list.next(), rank, 0, "thread_name", "worker");
    }
    if (ranks > 0) {
        write_metadata(list.next(), 0, coordinator_thread, "thread_name", "coordinator");
    }
    for (const TraceEvent& e : report.events) {
        std::ostream& line = list.next();
        line << R"({"name":")" << trace_kind_name(e.kind) << R"(","cat":"wq",)";
        if (e.kind == TraceKind::chunk) {
            line << R"("ph":"X","ts":)" << microseconds(e.start_ns) << R"(,"dur":)"
                 << microseconds(e.duration_ns);
        } else {
            line << R"("ph":"i","s":"t","ts":)" << microseconds(e.start_ns);
        }
        line << R"(,"pid":)" << e.rank << R"(,"tid":)" << e.thread << ',';
        write_args(line, e);
        line << '}';
    }
    out << "\n]}\n";
}

}  // namespace wq
