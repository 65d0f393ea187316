#pragma once
// GNU parallel's joblog: written by rank 0 as tasks finish, read back by --resume.

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "task_list.hpp"

namespace wq_farm {

/// One line of a joblog, as --resume needs it.
struct JoblogEntry {
    std::uint64_t seq = 0;           ///< The task's number, 1-based (its id + 1).
    bool failed = false;             ///< Exitval or Signal not 0.
    std::uint64_t command_hash = 0;  ///< text_hash of its Command column.
};

/// Reads every entry of the joblog at `path` (a missing file has none). Lines it cannot parse (a line
/// torn by a kill) are skipped. Throws UsageError if the file exists but cannot be read.
std::vector<JoblogEntry> read_joblog(const std::string& path);

/// What --resume makes of a joblog: which tasks are done (and so skipped), task by task.
struct ResumeState {
    std::vector<std::uint8_t> done;  ///< 1 for a task this run skips.
    std::size_t matched = 0;         ///< Entries whose number and command text are a task's.
    std::size_t mismatched = 0;      ///< Entries of a task whose text has changed, or of no task.
};

/// Compares the joblog's entries with `tasks`: a task is done if an entry has its number and the
/// hash of its text and, with `rerun_failed`, succeeded. Throws UsageError if the joblog has entries
/// and none of them matches: the log of another task file.
ResumeState resume_state(const std::string& joblog_path, const std::vector<JoblogEntry>& entries,
                         const TaskList& tasks, bool rerun_failed, const std::string& task_file);

/// The joblog being written: one flushed line per finished task.
class JoblogWriter {
public:
    /// Opens `path`: anew (emptied) or, with `append`, after what it holds. Writes the header line
    /// if the file is empty. Throws UsageError naming the file if it cannot be opened.
    JoblogWriter(const std::string& path, bool append);
    ~JoblogWriter();
    JoblogWriter(const JoblogWriter&) = delete;
    JoblogWriter& operator=(const JoblogWriter&) = delete;

    /// Appends one task's line and flushes it to the file.
    void write(std::uint64_t seq, std::string_view host, double start_epoch_s, double runtime_s,
               std::uint64_t received_bytes, int exit_code, int signal, std::string_view command);

private:
    std::FILE* _file = nullptr;
    std::string _path;
    std::string _line;  // reused
};

}  // namespace wq_farm
