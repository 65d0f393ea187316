// GNU parallel's joblog format: a header, then one tab-separated line per job
// (Seq Host Starttime JobRuntime Send Receive Exitval Signal Command).

#include "joblog.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>

#include "farm_options.hpp"

namespace wq_farm {
namespace {

constexpr std::string_view kHeader =
    "Seq\tHost\tStarttime\tJobRuntime\tSend\tReceive\tExitval\tSignal\tCommand";

template <class T>
bool parse_number(std::string_view text, T& value) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    return error == std::errc{} && end == text.data() + text.size();
}

}  // namespace

std::vector<JoblogEntry> read_joblog(const std::string& path) {
    std::vector<JoblogEntry> entries;
    std::ifstream in(path);
    if (!in) {
        if (errno == ENOENT)
            return entries;
        throw UsageError("cannot read the joblog " + path + ": " + std::strerror(errno) + ".");
    }
    std::string line;
    while (std::getline(in, line)) {
        if (line.starts_with("Seq\t"))
            continue;
        // Eight tab-separated columns, then the command (which may hold tabs itself).
        std::string_view rest(line);
        std::array<std::string_view, 8> columns;
        bool complete = true;
        for (auto& column : columns) {
            const std::size_t tab = rest.find('\t');
            if (tab == std::string_view::npos) {
                complete = false;
                break;
            }
            column = rest.substr(0, tab);
            rest.remove_prefix(tab + 1);
        }
        JoblogEntry entry;
        long long exit_code = 0;
        long long signal = 0;
        if (!complete || !parse_number(columns[0], entry.seq) || !parse_number(columns[6], exit_code) ||
            !parse_number(columns[7], signal))
            continue;
        entry.failed = exit_code != 0 || signal != 0;
        entry.command_hash = text_hash(rest);
        entries.push_back(entry);
    }
    if (in.bad())
        throw UsageError("cannot read the joblog " + path + ": a read failed.");
    return entries;
}

ResumeState resume_state(const std::string& joblog_path, const std::vector<JoblogEntry>& entries,
                         const TaskList& tasks, bool rerun_failed, const std::string& task_file) {
    ResumeState state;
    state.done.assign(tasks.size(), 0);
    for (const JoblogEntry& entry : entries) {
        if (entry.seq >= 1 && entry.seq <= tasks.size() &&
            text_hash(tasks.command(entry.seq - 1)) == entry.command_hash) {
            ++state.matched;
            // A later line of the same task (a resumed run's) says more than an earlier one.
            state.done[entry.seq - 1] = (!rerun_failed || !entry.failed) ? 1 : 0;
        } else {
            ++state.mismatched;
        }
    }
    if (!entries.empty() && state.matched == 0) {
        throw UsageError("the joblog " + joblog_path + " is the log of another task file: none of its " +
                         std::to_string(entries.size()) +
                         " entries has the number and command of a task of " +
                         (task_file == "-" ? std::string("standard input") : task_file) + ".");
    }
    return state;
}

JoblogWriter::JoblogWriter(const std::string& path, bool append) : _path(path) {
    _file = std::fopen(path.c_str(), append ? "a" : "w");
    if (_file == nullptr)
        throw UsageError("cannot write the joblog " + path + ": " + std::strerror(errno) + ".");
    std::fseek(_file, 0, SEEK_END);  // "a" leaves the position unspecified until the first write
    const long size = std::ftell(_file);
    if (size > 0) {
        // A job killed while writing a line leaves it torn: end it, so that the next line starts on a
        // line of its own (the torn one is skipped on reading).
        std::FILE* reader = std::fopen(path.c_str(), "r");
        if (reader != nullptr && std::fseek(reader, size - 1, SEEK_SET) == 0 && std::fgetc(reader) != '\n') {
            std::fputc('\n', _file);
            std::fflush(_file);
        }
        if (reader != nullptr)
            std::fclose(reader);
    }
    if (size == 0) {
        std::fprintf(_file, "%.*s\n", static_cast<int>(kHeader.size()), kHeader.data());
        std::fflush(_file);
    }
}

JoblogWriter::~JoblogWriter() {
    if (_file != nullptr)
        std::fclose(_file);
}

void JoblogWriter::write(std::uint64_t seq, std::string_view host, double start_epoch_s, double runtime_s,
                         std::uint64_t received_bytes, int exit_code, int signal, std::string_view command) {
    std::array<char, 160> numbers{};
    const int length =
        std::snprintf(numbers.data(), numbers.size(), "%llu\t", static_cast<unsigned long long>(seq));
    _line.assign(numbers.data(), static_cast<std::size_t>(length));
    _line.append(host);
    const int more =
        std::snprintf(numbers.data(), numbers.size(), "\t%.3f\t%8.3f\t0\t%llu\t%d\t%d\t", start_epoch_s,
                      runtime_s, static_cast<unsigned long long>(received_bytes), exit_code, signal);
    _line.append(numbers.data(), static_cast<std::size_t>(more));
    // One line per task: a newline in the command would split it, so it is written as a space.
    for (const char c : command)
        _line += c == '\n' ? ' ' : c;
    _line += '\n';
    if (std::fwrite(_line.data(), 1, _line.size(), _file) != _line.size() || std::fflush(_file) != 0)
        throw std::runtime_error("wq-farm: writing the joblog " + _path + " failed: " + std::strerror(errno));
}

}  // namespace wq_farm
