#pragma once
// The tasks of a farm: one shell command line each, read by rank 0 from a task file (or standard
// input) and broadcast to every rank, stored as one block of text so that a million tasks cost their
// text and 12 bytes each.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/mpi/communicator.hpp>

namespace wq_farm {

/// Every task's command text, its line in the task file and its position (the task id, 0-based).
class TaskList {
public:
    /// Reads `path` ("-": standard input). Blank lines and lines whose first non-blank character is
    /// `#` are skipped. Without a template each line is a command; with one, each line is the argument
    /// of the template (see expand_template). Throws UsageError naming the file if it cannot be read.
    static TaskList read(const std::string& path, const std::optional<std::string>& command_template);

    /// Rank 0's list on every rank of `comm` (collective; `list` matters on rank 0 only).
    static TaskList broadcast(const boost::mpi::communicator& comm, TaskList list);

    /// Adds one task with its line number in the file (1-based).
    void add(std::string_view command, std::uint32_t line);

    [[nodiscard]] std::size_t size() const noexcept { return _lines.size(); }
    /// Task `id`'s command text.
    [[nodiscard]] std::string_view command(std::size_t id) const {
        return std::string_view(_text).substr(_starts[id], _starts[id + 1] - _starts[id]);
    }
    /// Task `id`'s line in the task file (1-based).
    [[nodiscard]] std::uint32_t line(std::size_t id) const { return _lines[id]; }
    /// A hash of every task's text in order: the fingerprint by which libwq checks that every rank
    /// farms the same tasks.
    [[nodiscard]] std::uint64_t fingerprint() const;

private:
    std::string _text;                      // every command, one after the other
    std::vector<std::uint64_t> _starts{0};  // task id's text is [_starts[id], _starts[id + 1])
    std::vector<std::uint32_t> _lines;      // task id's line in the file
};

/// The 64-bit FNV-1a hash of `text`: what --resume compares to tell an edited command from the one
/// the joblog records (a change of the text, not only of the number, as disBatch keys its tasks).
[[nodiscard]] std::uint64_t text_hash(std::string_view text) noexcept;

/// GNU parallel's replacement strings in `command_template`: `{}` becomes `argument`, quoted for the
/// shell unless it needs no quoting, and `{#}` the task's 1-based sequence number. A template without
/// `{}` gets ` {}` appended, as parallel does.
[[nodiscard]] std::string expand_template(std::string_view command_template, std::string_view argument,
                                          std::size_t sequence);

/// `text` as one shell word: itself if it has only characters the shell leaves alone, else in single
/// quotes (a quote inside written '\'').
[[nodiscard]] std::string shell_quote(std::string_view text);

}  // namespace wq_farm
