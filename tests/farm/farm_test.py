#!/usr/bin/env python3
"""Black-box tests of wq-farm: each case runs the program under mpirun on small task files and checks
what it wrote (stdout, stderr, the joblog, the tasks' own marker files) and its exit status.

    farm_test.py --farm PATH --mpiexec MPIRUN [--mpiexec-flag F]... --ranks K CASE

A failing case prints the command that failed, its exit status and its output.
"""

import argparse
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEADER = ["Seq", "Host", "Starttime", "JobRuntime", "Send", "Receive", "Exitval", "Signal", "Command"]


class Failure(Exception):
    pass


class Farm:
    def __init__(self, args, work: Path):
        self.farm = os.path.abspath(args.farm)
        self.mpiexec = [args.mpiexec, "-np", str(args.ranks)] + args.mpiexec_flag
        self.ranks = args.ranks
        self.work = work

    def command(self, *farm_args, program=None):
        return self.mpiexec + (program or [self.farm]) + [str(a) for a in farm_args]

    def run(self, *farm_args, stdin=None, expect=0, timeout=60):
        cmd = self.command(*farm_args)
        result = subprocess.run(cmd, cwd=self.work, input=stdin, capture_output=True, text=True, timeout=timeout)
        result.cmd = cmd
        if expect is not None and result.returncode != expect:
            raise Failure(f"exit status {result.returncode}, expected {expect}", result)
        return result

    def start(self, *farm_args):
        cmd = self.command(*farm_args)
        return subprocess.Popen(cmd, cwd=self.work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def rank_pids(self, process):
        """The wq-farm processes mpirun started (its children)."""
        for _ in range(200):
            children = Path(f"/proc/{process.pid}/task/{process.pid}/children").read_text().split()
            pids = [int(c) for c in children if Path(f"/proc/{c}/exe").exists()
                    and os.path.basename(os.readlink(f"/proc/{c}/exe")) == "wq-farm"]
            if len(pids) == self.ranks:
                return pids
            time.sleep(0.05)
        raise Failure(f"could not find the {self.ranks} wq-farm ranks of mpirun {process.pid}")

    def write(self, name, lines):
        path = self.work / name
        path.write_text("".join(line + "\n" for line in lines))
        return path


def check(condition, what, result=None):
    if not condition:
        raise Failure(what, result)


def joblog(path: Path):
    lines = path.read_text().splitlines()
    check(lines and lines[0].split("\t") == HEADER, f"the joblog's header is {lines[:1]}")
    rows = []
    for line in lines[1:]:
        columns = line.split("\t", 8)
        check(len(columns) == 9, f"a joblog line has {len(columns)} columns: {line!r}")
        rows.append(dict(zip(HEADER, columns)))
    return rows


def wait_for(condition, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


def markers(directory: Path, suffix):
    counts = {}
    for path in directory.glob(f"*.{suffix}"):
        counts[int(path.stem)] = len(path.read_text().splitlines())
    return counts


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"


# ---- the cases ----------------------------------------------------------------------------------

def case_grouping(f: Farm):
    """Item 3: a task's lines stay together although tasks run at once and write slowly."""
    tasks = f.write("tasks", [f"for i in 1 2 3 4; do echo T{t}-$i; echo E{t}-$i >&2; sleep 0.01; done"
                              for t in range(12)])
    r = f.run("--slots", 3, tasks)
    for stream, prefix in ((r.stdout, "T"), (r.stderr, "E")):
        lines = [l for l in stream.splitlines() if l.startswith(prefix)]
        check(len(lines) == 48, f"{len(lines)} lines on the {prefix} stream, expected 48", r)
        for k in range(0, 48, 4):
            task = lines[k].split("-")[0]
            check([l.split("-")[0] for l in lines[k:k + 4]] == [task] * 4 and
                  [l.split("-")[1] for l in lines[k:k + 4]] == ["1", "2", "3", "4"],
                  f"task output interleaved: {lines[k:k + 4]}", r)


def case_keep_order(f: Farm):
    """Item 3: --keep-order prints in task order although later tasks finish first."""
    tasks = f.write("tasks", [f"sleep 0.{9 - t}; echo out{t}; echo err{t} >&2" for t in range(10)])
    r = f.run("--slots", 2, "--keep-order", tasks)
    check(r.stdout.split() == [f"out{t}" for t in range(10)], f"stdout out of order: {r.stdout.split()}", r)
    check([l for l in r.stderr.split() if l.startswith("err")] == [f"err{t}" for t in range(10)],
          "stderr out of order", r)


def case_slots_balance(f: Farm):
    """Item 2: every slot asks for its own work, so a slot busy with a long task holds up nothing: the
    slot that runs it runs at most the one task it had asked for ahead, the others share the rest."""
    lines = ["sleep 1.5; echo long $WQ_RANK $WQ_SLOT"] + ["sleep 0.05; echo short $WQ_RANK $WQ_SLOT"] * 16
    r = f.run("--slots", 2, f.write("tasks", lines))
    runs = [tuple(l.split()) for l in r.stdout.splitlines()]
    long_slot = [run[1:] for run in runs if run[0] == "long"][0]
    on_long_slot = sum(1 for run in runs if run[1:] == long_slot)
    check(len(runs) == 17 and on_long_slot <= 2, f"the long task's slot ran {on_long_slot} tasks: {runs}", r)
    slots_used = {run[1:] for run in runs}
    check(len(slots_used) == 2 * f.ranks, f"only slots {sorted(slots_used)} ran tasks", r)


def case_output_dir(f: Farm):
    """Item 3: --output-dir DIR gives DIR/<id>.out and DIR/<id>.err, and the joblog's Receive column."""
    tasks = f.write("tasks", [f"echo out{t}; printf err{t} >&2" for t in range(7)])
    r = f.run("--output-dir", "results/sub", "--joblog", "log", tasks)
    check(r.stdout.strip() == "", "output on stdout with --output-dir", r)
    for t in range(7):
        check((f.work / f"results/sub/{t}.out").read_text() == f"out{t}\n", f"{t}.out is wrong")
        check((f.work / f"results/sub/{t}.err").read_text() == f"err{t}", f"{t}.err is wrong")
    rows = joblog(f.work / "log")
    check(sorted(int(row["Receive"]) for row in rows) == [5] * 7, "Receive is not the stdout bytes")


def case_environment(f: Farm):
    """Item 1: comments and blank lines skipped; WQ_TASK_ID, WQ_TASK_LINE, WQ_RANK, WQ_SLOT; stdin."""
    lines = ["# a comment", "", "echo $WQ_TASK_ID $WQ_TASK_LINE $WQ_RANK $WQ_SLOT", "   ",
             "  # another", "echo $WQ_TASK_ID $WQ_TASK_LINE $WQ_RANK $WQ_SLOT"]
    lines += ["echo $WQ_TASK_ID $WQ_TASK_LINE $WQ_RANK $WQ_SLOT"] * 10
    r = f.run("--slots", 2, "-", stdin="".join(l + "\n" for l in lines))
    seen = sorted(tuple(int(x) for x in l.split()) for l in r.stdout.splitlines())
    check([s[0] for s in seen] == list(range(12)), f"task ids {[s[0] for s in seen]}", r)
    expected_lines = [3, 6] + list(range(7, 17))
    check([s[1] for s in seen] == expected_lines, f"task lines {[s[1] for s in seen]}", r)
    check(all(0 <= s[2] < f.ranks and 0 <= s[3] < 2 for s in seen), "WQ_RANK or WQ_SLOT out of range", r)


def case_template(f: Farm):
    """Item 1: --template with {} (shell-quoted) and {#} (1-based)."""
    args = f.write("args", ["plain", "two words", "it's $HOME; `x`", "a\tb"])
    r = f.run("--keep-order", "--template", "printf '%s|%s\\n' {} {#}", args)
    check(r.stdout.splitlines() == ["plain|1", "two words|2", "it's $HOME; `x`|3", "a\tb|4"],
          f"template output {r.stdout.splitlines()}", r)
    r = f.run("--template", "echo", args, "--keep-order")
    check(r.stdout.splitlines()[0] == "plain", "a template without {} gets the argument appended", r)


def case_joblog(f: Farm):
    """Item 4: GNU parallel's columns, one line per task, flushed as tasks finish."""
    tasks = f.write("tasks", ["echo hello", "exit 3", "kill -9 $$", "sleep 0.2; printf 1234"])
    r = f.run("--joblog", "log", tasks, expect=2)
    rows = {int(row["Seq"]): row for row in joblog(f.work / "log")}
    check(sorted(rows) == [1, 2, 3, 4], f"joblog Seq {sorted(rows)}", r)
    check(rows[1]["Exitval"] == "0" and rows[1]["Signal"] == "0" and rows[1]["Receive"] == "6", "row 1", r)
    check(rows[2]["Exitval"] == "3" and rows[2]["Signal"] == "0", "row 2's Exitval", r)
    check(rows[3]["Signal"] == "9", f"row 3's Signal is {rows[3]['Signal']}", r)
    check(float(rows[4]["JobRuntime"]) >= 0.2 and rows[4]["Receive"] == "4", "row 4's runtime or Receive", r)
    check(all(row["Command"] == line for row, line in zip([rows[k] for k in range(1, 5)],
                                                           tasks.read_text().splitlines())), "Command column", r)
    check(all(abs(float(row["Starttime"]) - time.time()) < 120 for row in rows.values()), "Starttime", r)
    check(all(row["Send"] == "0" and row["Host"] for row in rows.values()), "Send or Host", r)
    if f.ranks > 1:
        return
    # Flushed as tasks finish: the first line is in the file while a long task still runs.
    slow = f.write("slow", ["true", "sleep 3"])
    process = f.start("--joblog", "log2", slow)
    try:
        check(wait_for(lambda: (f.work / "log2").exists() and len(joblog(f.work / "log2")) == 1, 2.5),
              "the joblog line of a finished task is not in the file while another runs")
    finally:
        process.wait(timeout=30)


def case_exit_status(f: Farm):
    """Item 6: 0, the number of failures, 101 for more than 100; 127 is a failed task."""
    f.run(f.write("ok", ["true"] * 5), expect=0)
    r = f.run("--joblog", "log", f.write("some", ["true", "false", "no_such_command_here", "exit 7"]), expect=3)
    rows = {int(row["Seq"]): row for row in joblog(f.work / "log")}
    check(rows[3]["Exitval"] == "127", "a command not found is not logged with 127", r)
    check("not found" in r.stderr, "the shell's 'not found' is not on stderr", r)
    f.run(f.write("many", ["exit 1"] * 102), expect=101)
    f.run(f.write("hundred", ["exit 1"] * 100), expect=100)
    f.run(f.write("empty", ["# nothing", ""]), expect=0)


def case_retries(f: Farm):
    """Item 6: a failed task runs again, on another rank where there is one; one joblog line."""
    (f.work / "m").mkdir()
    flaky = "if [ -e m/$WQ_TASK_ID.first ]; then echo $WQ_RANK >> m/$WQ_TASK_ID.second; exit 0; fi; " \
            "echo $WQ_RANK > m/$WQ_TASK_ID.first; exit 1"
    tasks = f.write("tasks", [flaky] * 6 + ["echo x >> m/always.count; exit 5"])
    r = f.run("--retries", 2, "--joblog", "log", "--slots", 2, tasks, expect=1)
    rows = joblog(f.work / "log")
    check(len(rows) == 7, f"{len(rows)} joblog lines for 7 tasks", r)
    check(sorted(row["Exitval"] for row in rows) == ["0"] * 6 + ["5"], "joblog Exitvals", r)
    check(len((f.work / "m/always.count").read_text().splitlines()) == 3, "a failing task did not run 3 times", r)
    for t in range(6):
        first = (f.work / f"m/{t}.first").read_text().split()
        second = (f.work / f"m/{t}.second").read_text().split()
        check(len(second) == 1, f"task {t} succeeded {len(second)} times", r)
        if f.ranks > 1:
            check(first != second, f"task {t} was retried on the rank it failed on ({first[0]})", r)


def case_timeout(f: Farm):
    """Item 6: --timeout signals the task's whole process group; the Signal column says so."""
    tasks = f.write("tasks", ["sleep 30 & echo $! > bg.pid; sleep 30", "trap '' TERM; sleep 30",
                              "sleep 0.1"])
    start = time.monotonic()
    r = f.run("--timeout", 0.5, "--kill-grace", 0.5, "--joblog", "log", "--slots", 3, tasks, expect=2)
    check(time.monotonic() - start < 15, "the timed-out tasks were not stopped", r)
    rows = {int(row["Seq"]): row for row in joblog(f.work / "log")}
    check(rows[1]["Signal"] == "15" and rows[2]["Signal"] == "9" and rows[3]["Signal"] == "0",
          f"Signal column {[rows[k]['Signal'] for k in (1, 2, 3)]}", r)
    background = int((f.work / "bg.pid").read_text())
    check(wait_for(lambda: not alive(background), 3), "the task's background child outlived its timeout", r)


def case_halt(f: Farm):
    """Item 6: --halt now,fail=K kills the running tasks; soon,fail=K lets them finish, starts no more."""
    (f.work / "m").mkdir()
    lines = ["sleep 0.3; exit 1"] + ["sleep 1.2; touch m/$WQ_TASK_ID.done"] * 3 + ["touch m/$WQ_TASK_ID.late"] * 30
    tasks = f.write("tasks", lines)
    start = time.monotonic()
    r = f.run("--halt", "now,fail=1", "--slots", 4, "--joblog", "log", "--strategy", "static_cyclic", tasks,
              expect=1)
    # (mpirun itself takes ~2 s to end a job whose ranks exit non-zero, so no wall-time check here)
    time.sleep(max(0.0, start + 1.8 - time.monotonic()))  # a task --halt now missed has finished now
    check(not list((f.work / "m").glob("*.done")), "a task --halt now should have killed finished", r)
    check(len(joblog(f.work / "log")) <= 1 + 30, "joblog", r)
    # soon: the tasks running at the failure finish and are logged; none starts after it
    for p in (f.work / "m").iterdir():
        p.unlink()
    lines = ["sleep 0.3; exit 1"] + ["date +%s.%N > m/$WQ_TASK_ID.start; sleep 1; touch m/$WQ_TASK_ID.done"] * 40
    r = f.run("--halt", "soon,fail=1", "--slots", 4, "--joblog", "log", f.write("tasks2", lines), expect=1)
    rows = joblog(f.work / "log")
    failure = [row for row in rows if row["Seq"] == "1"]
    check(len(failure) == 1, "the failed task is not logged", r)
    failed_at = float(failure[0]["Starttime"]) + float(failure[0]["JobRuntime"])
    started = {int(p.stem): float(p.read_text()) for p in (f.work / "m").glob("*.start")}
    done = {int(p.stem) for p in (f.work / "m").glob("*.done")}
    check(started and set(started) == done, f"tasks running under --halt soon did not finish: {started} {done}", r)
    check(all(t < failed_at + 0.25 for t in started.values()), "a task started after --halt soon's failure", r)
    check({int(row["Seq"]) - 1 for row in rows} == done | {0}, "--halt soon: the finished tasks are logged", r)
    check(len(done) < 40, "--halt soon ran every task", r)


def run_with_markers(f: Farm, count):
    (f.work / "m").mkdir(exist_ok=True)
    lines = [f"echo s >> m/{t}.start; sleep 0.{1 + (t * 7) % 3}; echo d >> m/{t}.done" for t in range(count)]
    return f.write("tasks", lines)


def check_exactly_once(f: Farm, count, killed_at_most, logged_at_kill, r=None):
    """Every task finished, at most twice; only tasks the joblog lacked at the kill (running, or ended
    with their result on its way to rank 0) twice, and at most `killed_at_most` of them."""
    done = markers(f.work / "m", "done")
    check(sorted(done) == list(range(count)), f"tasks never finished: {sorted(set(range(count)) - set(done))}", r)
    twice = {t for t, n in done.items() if n > 1}
    check(all(n <= 2 for n in done.values()), "a task finished more than twice", r)
    check(not twice & logged_at_kill, f"tasks the joblog had at the kill ran again: {twice & logged_at_kill}", r)
    check(len(twice) <= killed_at_most, f"{len(twice)} tasks ran twice, more than were running ({twice})", r)


def case_resume_sigterm(f: Farm):
    """Item 5: SIGTERM kills the running tasks' groups, flushes the log, exits 143; --resume finishes."""
    count = 24
    tasks = run_with_markers(f, count)
    process = f.start("--slots", 2, "--joblog", "log", tasks)
    pids = f.rank_pids(process)
    wait_for(lambda: len(markers(f.work / "m", "done")) >= count // 3)
    for pid in pids:  # as SLURM does at the time limit: every task of the job step gets SIGTERM
        os.kill(pid, signal.SIGTERM)
    out, err = process.communicate(timeout=30)
    check(len(markers(f.work / "m", "done")) < count, "every task had finished before SIGTERM")
    check(process.returncode == 143, f"exit status {process.returncode} after SIGTERM, expected 143\n{err}")
    logged = {int(row["Seq"]) - 1 for row in joblog(f.work / "log")}
    done = markers(f.work / "m", "done")
    check(logged <= set(done), "the joblog lists a task that did not finish")
    time.sleep(0.3)  # a task SIGTERM missed would finish now
    check(set(markers(f.work / "m", "done")) == set(done), "a task went on running after SIGTERM")
    r = f.run("--resume", "--slots", 2, "--joblog", "log", tasks)
    # lost: at most the tasks running at SIGTERM, and those whose result was on its way, per slot
    check_exactly_once(f, count, 2 * f.ranks * 2, logged, r)
    check(len(joblog(f.work / "log")) == count, "the resumed joblog lacks tasks", r)


def case_resume_sigkill(f: Farm):
    """Item 5 (done-when): SIGKILL at half, then --resume: every task ran exactly once to completion,
    except those running at the kill, which ran at most twice."""
    count = 30
    slots = 2
    tasks = run_with_markers(f, count)
    process = f.start("--slots", slots, "--joblog", "log", tasks)
    pids = f.rank_pids(process)
    wait_for(lambda: len(markers(f.work / "m", "done")) >= count // 2)
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    process.communicate(timeout=30)
    check(len(markers(f.work / "m", "done")) < count, "every task had finished before the kill")
    logged = {int(row["Seq"]) - 1 for row in joblog(f.work / "log")}
    time.sleep(0.3)  # the orphaned tasks of the killed ranks finish (they may: they were running)
    r = f.run("--resume", "--slots", slots, "--joblog", "log", tasks)
    # per slot: the task it ran and one that had ended with its result on its way
    check_exactly_once(f, count, 2 * f.ranks * slots, logged, r)


def case_resume_edited(f: Farm):
    """Item 5: --resume reruns an edited task, --resume-failed the failed ones; another file's log is refused."""
    (f.work / "m").mkdir()
    lines = [f"echo x >> m/{t}.done" for t in range(8)] + ["echo x >> m/8.done; exit 4"]
    tasks = f.write("tasks", lines)
    f.run("--joblog", "log", tasks, expect=1)
    lines[3] = "echo edited >> m/3.done"
    f.write("tasks", lines)
    with open(f.work / "log", "a") as log:  # a line torn by a kill: skipped, and ended before the next
        log.write("4\tvm\t17")
    f.run("--resume", "--joblog", "log", tasks, expect=0)
    done = markers(f.work / "m", "done")
    check(done == {**{t: 1 for t in range(9)}, 3: 2}, f"after an edit, --resume ran {done}")
    text = (f.work / "log").read_text()
    check("\n4\tvm\t17\n4\t" in text, f"the torn line was not ended before the next one: {text!r}")
    (f.work / "log").write_text(text.replace("4\tvm\t17\n", ""))
    f.run("--resume-failed", "--joblog", "log", tasks, expect=1)
    done = markers(f.work / "m", "done")
    check(done == {**{t: 1 for t in range(9)}, 3: 2, 8: 2}, f"--resume-failed ran {done}")
    other = f.write("other", ["echo y >> m/other.done"] * 3)
    r = f.run("--resume", "--joblog", "log", other, expect=2)
    check("another task file" in r.stderr and not (f.work / "m/other.done").exists(),
          "a joblog of another task file was not refused", r)


def case_bad_input(f: Farm):
    """Item 10: one sentence naming the input, exit status 2 on every rank, before any task runs."""
    (f.work / "m").mkdir()
    tasks = f.write("tasks", ["touch m/ran"])
    (f.work / "afile").write_text("x\n")
    (f.work / "adir").mkdir()
    (f.work / "old.log").write_text("\t".join(HEADER) + "\n1\tvm\t1.0\t0.1\t0\t0\t0\t0\techo other\n")
    wrapper = f.work / "each_rank.sh"
    wrapper.write_text(f"#!/bin/sh\n{shlex.quote(f.farm)} \"$@\"\nrc=$?\necho $rc > rc.${{OMPI_COMM_WORLD_RANK:-0}}\nexit $rc\n")
    wrapper.chmod(0o755)
    cases = [
        (["missing-file"], "missing-file"),
        (["adir"], "adir"),
        (["--output-dir", "afile/sub", tasks], "afile/sub"),
        (["--joblog", "adir", tasks], "adir"),
        (["--joblog", "no/such/dir/log", tasks], "no/such/dir/log"),
        (["--slots", 0, tasks], "--slots"),
        (["--slots", 100000, tasks], "--slots"),
        (["--timeout", 0, tasks], "--timeout"),
        (["--timeout", -1, tasks], "--timeout"),
        (["--timeout", "soon", tasks], "timeout"),
        (["--kill-grace", -1, tasks], "--kill-grace"),
        (["--halt", "now,fail=0", tasks], "--halt"),
        (["--strategy", "nope", tasks], "nope"),
        (["--chunk", "fixed:0", tasks], "fixed"),
        (["--chunk", "wf:1,1,1,1,1,1,1", tasks], "wf:1,1,1,1,1,1,1"),
        (["--resume", "--joblog", "old.log", tasks], "old.log"),
        (["--resume", tasks], "--resume"),
        ([], "task file"),
        ([tasks, tasks], "one task file"),
    ]
    for arguments, named in cases:
        for rc in f.work.glob("rc.*"):
            rc.unlink()
        before = (f.work / "old.log").read_text()
        # mpirun would kill the other ranks when the first exits non-zero, before they say how they exit
        # A command line wrong by itself is seen the same way by every rank (the "--slots 0" case shows
        # it under mpirun): the others run as one rank, without mpirun's start-up.
        alone = named not in ("missing-file", "adir", "afile/sub", "no/such/dir/log", "old.log", "wf:1,1,1,1,1,1,1")
        if alone and arguments[:2] != ["--slots", 0]:
            cmd = [str(wrapper)] + [str(a) for a in arguments]
            ranks = 1
        else:
            cmd = f.command(*arguments, program=["--mca", "orte_abort_on_non_zero_status", "0", str(wrapper)])
            ranks = f.ranks
        r = subprocess.run(cmd, cwd=f.work, capture_output=True, text=True, timeout=60)
        r.cmd = cmd
        codes = [(f.work / f"rc.{k}").read_text().strip() for k in range(ranks)]
        check(codes == ["2"] * ranks, f"{arguments}: exit statuses per rank {codes}", r)
        said = [l for l in r.stderr.splitlines() if l.startswith("wq-farm:")]
        check(len(said) == 1 and named in said[0] and said[0].rstrip().endswith("."),
              f"{arguments}: not one sentence naming {named!r}: {said}", r)
        check(not (f.work / "m/ran").exists(), f"{arguments}: a task ran", r)
        check((f.work / "old.log").read_text() == before, f"{arguments}: the old joblog changed", r)


def case_strategies(f: Farm):
    """Item 2: every strategy and chunk policy runs every task once."""
    (f.work / "m").mkdir()
    tasks = f.write("tasks", [f"echo $WQ_RANK >> m/{t}.done" for t in range(30)])
    combinations = [("master_worker", c) for c in ("ss", "fixed:3", "gss", "tss", "fac2", "awf-b", "awf-c", "af")]
    combinations += [(s, "ss") for s in ("static_block", "static_cyclic", "random", "work_stealing", "adaptive")]
    for strategy, chunk in combinations:
        for p in (f.work / "m").iterdir():
            p.unlink()
        r = f.run("--strategy", strategy, "--chunk", chunk, "--slots", 2, tasks)
        done = markers(f.work / "m", "done")
        check(done == {t: 1 for t in range(30)}, f"{strategy}/{chunk}: tasks ran {done}", r)
    if f.ranks > 1:
        f.run("--coordinator", "dedicated", tasks)


def case_speculate(f: Farm):
    """Item 8: without --speculate no task runs twice; with it an idle rank gets a copy of a straggler,
    the copy that ends second is killed (one done marker) and the joblog has one line per task."""
    (f.work / "m").mkdir()
    lines = ["echo s >> m/$WQ_TASK_ID.start; sleep 1; echo d >> m/$WQ_TASK_ID.done"] + \
            ["echo s >> m/$WQ_TASK_ID.start; sleep 0.05; echo d >> m/$WQ_TASK_ID.done"] * 5
    straggler = f.write("straggler", lines)
    for speculate in (False, True):
        for p in (f.work / "m").iterdir():
            p.unlink()
        log = f"log.{int(speculate)}"
        r = f.run(*(["--speculate"] if speculate else []), "--joblog", log, straggler)
        time.sleep(1.1)  # a copy that was not killed would finish now
        started, done = markers(f.work / "m", "start"), markers(f.work / "m", "done")
        # The straggler's copy is killed when the first copy ends; a short task's two copies may both
        # end before either hears of the other (that is what --speculate allows), never without it.
        check(sorted(done) == list(range(6)) and done[0] == 1 and
              all(n <= (2 if speculate else 1) for n in done.values()),
              f"speculate={speculate}: tasks finished {done}", r)
        check(sorted(int(row["Seq"]) for row in joblog(f.work / log)) == list(range(1, 7)),
              f"speculate={speculate}: not one joblog line per task", r)
        expected = 2 if speculate and f.ranks > 1 else 1
        check(started[0] == expected, f"speculate={speculate}: the straggler started {started[0]} times", r)
        check(speculate or all(started[t] == 1 for t in range(1, 6)), "a task ran twice without --speculate", r)
    tasks = f.write("tasks", [f"sleep 0.0{t % 5}" for t in range(20)])
    f.run("--speculate", "--slots", 2, "--joblog", "log", tasks)
    rows = joblog(f.work / "log")
    check(sorted(int(row["Seq"]) for row in rows) == list(range(1, 21)), "one joblog line per task")
    # a failed try is not a finished task: its retry runs
    flaky = f.write("flaky", ["if [ -e $WQ_TASK_ID.tried ]; then exit 0; fi; touch $WQ_TASK_ID.tried; exit 1"] * 6)
    f.run("--speculate", "--retries", 1, "--slots", 2, "--joblog", "log2", flaky)
    check(sorted(row["Exitval"] for row in joblog(f.work / "log2")) == ["0"] * 6, "--speculate skipped a retry")


def case_progress(f: Farm):
    """Item 7: the progress line counts done, failed and running tasks."""
    r = f.run("--progress", f.write("tasks", ["true"] * 9 + ["false"]), expect=1)
    last = [l for l in r.stderr.replace("\r", "\n").splitlines() if "tasks done" in l]
    check(last and "10/10 tasks done, 1 failed, 0 running" in last[-1], f"progress line {last[-1:]}", r)


def case_sbatch(f: Farm):
    """Item 9: examples/slurm/farm.sbatch outside SLURM (mpirun) and in a faked job (an srun stub that
    records its arguments and starts the ranks with mpirun)."""
    script = Path(__file__).resolve().parents[2] / "examples" / "slurm" / "farm.sbatch"
    tasks = f.write("tasks", ["echo $WQ_RANK $WQ_SLOT $OMP_NUM_THREADS"] * 8)
    env = dict(os.environ, WQ_PROGRAM=f.farm, WQ_RANKS=str(f.ranks), WQ_SLOTS="2")
    for name in ("SLURM_JOB_ID", "SLURM_NTASKS", "SLURM_CPUS_PER_TASK", "SLURM_SUBMIT_DIR"):
        env.pop(name, None)
    r = subprocess.run(["bash", str(script), "--joblog", "log", str(tasks)], cwd=f.work, env=env,
                       capture_output=True, text=True, timeout=60)
    check(r.returncode == 0 and len(joblog(f.work / "log")) == 8, "farm.sbatch failed outside SLURM", r)
    check(f"mpirun -np {f.ranks} " in r.stderr and "--slots 2" in r.stderr, "farm.sbatch's command line", r)
    check({tuple(l.split()[1:]) for l in r.stdout.splitlines()} <= {("0", "1"), ("1", "1")},
          "slots or OMP_NUM_THREADS (the rank's 2 CPUs over 2 slots: 1 each) wrong", r)
    (f.work / "bin").mkdir()
    stub = f.work / "bin" / "srun"
    stub.write_text("#!/usr/bin/env bash\n"
                    f"echo \"$*\" >> {f.work}/srun.log\n"
                    "while [[ $1 == --* ]]; do shift; done\n"
                    f"exec {shlex.join(f.mpiexec[:1])} -n $SLURM_NTASKS {shlex.join(f.mpiexec[3:])} "
                    "-x OMP_NUM_THREADS \"$@\"\n")
    stub.chmod(0o755)
    env.update(PATH=f"{f.work}/bin:{env['PATH']}", SLURM_JOB_ID="4242", SLURM_NTASKS=str(f.ranks),
               SLURM_CPUS_PER_TASK="3", SLURM_SUBMIT_DIR=str(script.parents[2]))
    del env["WQ_SLOTS"]
    r = subprocess.run(["bash", str(script), "--joblog", "log2", str(tasks)], cwd=f.work, env=env,
                       capture_output=True, text=True, timeout=60)
    check(r.returncode == 0 and len(joblog(f.work / "log2")) == 8, "farm.sbatch failed in a faked job", r)
    srun = (f.work / "srun.log").read_text()
    check(f"--ntasks={f.ranks} --cpus-per-task=3 --cpu-bind=cores" in srun and "--slots 3" in srun,
          f"srun was called as {srun!r}", r)


def case_help(f: Farm):
    r = f.run("--help")
    for flag in ("--slots", "--joblog", "--resume", "--timeout", "--halt", "--template", "--speculate"):
        check(flag in r.stdout, f"--help does not mention {flag}", r)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--farm", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--mpiexec-flag", action="append", default=[])
    parser.add_argument("--ranks", type=int, required=True)
    parser.add_argument("case")
    args = parser.parse_args()
    case = globals().get(f"case_{args.case}")
    if case is None:
        sys.exit(f"no case {args.case}")
    with tempfile.TemporaryDirectory(prefix=f"wq-farm-{args.case}-") as work:
        try:
            case(Farm(args, Path(work)))
        except Failure as failure:
            what, result = failure.args[0], failure.args[1] if len(failure.args) > 1 else None
            print(f"FAILED {args.case} at {args.ranks} ranks: {what}")
            if result is not None:
                print("command:", shlex.join(getattr(result, "cmd", [])))
                print("exit status:", result.returncode)
                print("stdout:", result.stdout[-3000:])
                print("stderr:", result.stderr[-3000:])
            sys.exit(1)
    print(f"ok {args.case} at {args.ranks} ranks")


if __name__ == "__main__":
    main()
