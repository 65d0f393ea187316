// Reading, broadcasting and expanding the task list.

#include "task_list.hpp"

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>

#include <boost/mpi/collectives/broadcast.hpp>

#include "farm_options.hpp"

namespace wq_farm {

std::uint64_t text_hash(std::string_view text) noexcept {
    std::uint64_t hash = 0xcbf29ce484222325ULL;
    for (const char c : text) {
        hash ^= static_cast<unsigned char>(c);
        hash *= 0x100000001b3ULL;
    }
    return hash;
}

std::string shell_quote(std::string_view text) {
    const bool plain = !text.empty() && text.find_first_not_of(
                                            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789_./:=@%+,-") == std::string_view::npos;
    if (plain)
        return std::string(text);
    std::string quoted = "'";
    for (const char c : text) {
        if (c == '\'')
            quoted += "'\\''";
        else
            quoted += c;
    }
    quoted += '\'';
    return quoted;
}

std::string expand_template(std::string_view command_template, std::string_view argument,
                            std::size_t sequence) {
    std::string text(command_template);
    if (text.find("{}") == std::string::npos)
        text += " {}";
    std::string out;
    out.reserve(text.size() + argument.size() + 8);
    for (std::size_t i = 0; i < text.size();) {
        if (text.compare(i, 2, "{}") == 0) {
            out += shell_quote(argument);
            i += 2;
        } else if (text.compare(i, 3, "{#}") == 0) {
            out += std::to_string(sequence);
            i += 3;
        } else {
            out += text[i++];
        }
    }
    return out;
}

void TaskList::add(std::string_view command, std::uint32_t line) {
    _text.append(command);
    _starts.push_back(_text.size());
    _lines.push_back(line);
}

std::uint64_t TaskList::fingerprint() const {
    std::uint64_t hash = text_hash(_text);
    for (std::size_t id = 0; id < size(); ++id)  // the boundaries too: "a b" + "c" is not "a" + "b c"
        hash = (hash ^ _starts[id + 1]) * 0x100000001b3ULL;
    return hash;
}

TaskList TaskList::read(const std::string& path, const std::optional<std::string>& command_template) {
    std::ifstream file;
    std::istream* in = &std::cin;
    const std::string name = path == "-" ? std::string("standard input") : "the task file " + path;
    if (path != "-") {
        file.open(path);
        if (!file)
            throw UsageError("cannot read " + name + ": " + std::strerror(errno) + ".");
        in = &file;
    }
    TaskList list;
    std::string text;
    std::uint32_t number = 0;
    while (std::getline(*in, text)) {
        if (number == std::numeric_limits<std::uint32_t>::max())
            throw UsageError(name + " has more than 2^32 lines.");
        ++number;
        if (!text.empty() && text.back() == '\r')
            text.pop_back();
        const std::size_t first = text.find_first_not_of(" \t");
        if (first == std::string::npos || text[first] == '#')
            continue;
        if (command_template)
            list.add(expand_template(*command_template, text, list.size() + 1), number);
        else
            list.add(text, number);
    }
    if (in->bad() || (path != "-" && !file.eof()))
        throw UsageError("cannot read " + name + ": a read failed.");
    return list;
}

TaskList TaskList::broadcast(const boost::mpi::communicator& comm, TaskList list) {
    if (comm.size() == 1)
        return list;
    std::array<std::uint64_t, 2> sizes{list._text.size(), list._lines.size()};
    boost::mpi::broadcast(comm, sizes.data(), 2, 0);
    if (comm.rank() != 0) {
        list._text.resize(sizes[0]);
        list._starts.resize(sizes[1] + 1);
        list._lines.resize(sizes[1]);
    }
    // In pieces below 2^31 elements, the most one MPI call takes.
    const auto in_pieces = [&](auto* data, std::size_t count) {
        constexpr std::size_t piece = std::size_t{1} << 30U;
        for (std::size_t first = 0; first < count; first += piece)
            boost::mpi::broadcast(comm, data + first, static_cast<int>(std::min(piece, count - first)), 0);
    };
    in_pieces(list._text.data(), list._text.size());
    in_pieces(list._starts.data(), list._starts.size());
    in_pieces(list._lines.data(), list._lines.size());
    return list;
}

}  // namespace wq_farm
