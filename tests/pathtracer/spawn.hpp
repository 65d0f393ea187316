#pragma once

// Spawning a program for a test and capturing what a user would see: exit status, stdout, stderr.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "test_dir.hpp"

namespace pt_test {

struct Outcome {
    int status = -1;  ///< Exit status, or -1 if the program did not exit normally.
    std::string out;
    std::string err;
};

inline std::string slurp(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// True for a progress report of the pathtracer on stderr ("pathtracer: 5/23 rows (21%), ...").
inline bool is_progress_line(const std::string& line) {
    return line.rfind("pathtracer: ", 0) == 0 && line.find(" rows (") != std::string::npos;
}

inline std::vector<std::string> lines(const std::string& text) {
    std::vector<std::string> result;
    std::size_t start = 0;
    while (start < text.size()) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string::npos) {
            result.push_back(text.substr(start));
            break;
        }
        result.push_back(text.substr(start, end - start));
        start = end + 1;
    }
    return result;
}

/// Open MPI's session directory in a folder of this test process's own, for mpirun and singletons
/// alike: two tests started at once (ctest -j) would otherwise race to create the same
/// /tmp/ompi.<host>.<uid>, and one would fail.
inline void use_own_session_directory() {
    static const TempDir session;
    ::setenv("OMPI_MCA_orte_tmpdir_base", session.path().c_str(), 1);
}

/// Runs `command` (argv[0] a path) in working directory `cwd`; stdout and stderr are captured in
/// files outside `cwd` so that `cwd` shows only what the program itself created.
inline Outcome spawn(const std::vector<std::string>& command, const std::filesystem::path& cwd) {
    const pt_test::TempDir capture;
    const std::string out_path = (capture.path() / "stdout").string();
    const std::string err_path = (capture.path() / "stderr").string();
    use_own_session_directory();
    std::vector<std::string> storage = command;
    std::vector<char*> argv;
    argv.reserve(storage.size() + 1);
    for (std::string& s : storage) {
        argv.push_back(s.data());
    }
    argv.push_back(nullptr);

    const pid_t pid = ::fork();
    if (pid == 0) {
        // Child: only async-signal-safe calls until exec.
        const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
        const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
        const int in = ::open("/dev/null", O_RDONLY);
        if (out < 0 || err < 0 || in < 0 || ::dup2(out, 1) < 0 || ::dup2(err, 2) < 0 || ::dup2(in, 0) < 0 ||
            ::chdir(cwd.c_str()) != 0) {
            ::_exit(127);
        }
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    Outcome outcome;
    int status = 0;
    if (pid > 0 && ::waitpid(pid, &status, 0) == pid && WIFEXITED(status)) {
        outcome.status = WEXITSTATUS(status);
    }
    outcome.out = slurp(out_path);
    outcome.err = slurp(err_path);
    return outcome;
}

/// Runs `program` with `args` in working directory `cwd` (spawn() of the two).
inline Outcome spawn_program(const std::string& program, const std::vector<std::string>& args,
                             const std::filesystem::path& cwd) {
    std::vector<std::string> command = {program};
    command.insert(command.end(), args.begin(), args.end());
    return spawn(command, cwd);
}

/// The lines of `err` that the pathtracer wrote ("pathtracer: ..."); mpirun may add its own.
inline std::vector<std::string> pathtracer_lines(const std::string& err) {
    std::vector<std::string> result;
    for (const auto& line : lines(err)) {
        if (line.rfind("pathtracer: ", 0) == 0) {
            result.push_back(line);
        }
    }
    return result;
}

}  // namespace pt_test
