#!/usr/bin/env bash
# The checkers of the suite, on fixtures: scripts/check-test-cases names a case that was deleted from
# a program, one that skipped, one that was disabled, a program that ran no case and a labelled test
# whose program was not built, and passes a run whose every case is listed and passed (or skipped
# with its reason); scripts/check-figures names a document's missing script and an image with no
# producer.
#
#   check_test_cases_test.sh SOURCE_DIR WORK_DIR
set -euo pipefail
source_dir="$1"
work="$2"
rm -rf "$work"
mkdir -p "$work/project"

# A project whose "programs" write canned reports, as a GoogleTest program under mpirun does:
# prog.sh CASES_FILE --gtest_output=xml:FILE writes the cases CASES_FILE names ("name:result" words).
cat >"$work/prog.sh" <<'EOF'
file="${2#--gtest_output=xml:}"
mkdir -p "$(dirname "$file")"
{
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo '<testsuites name="AllTests"><testsuite name="Suite">'
    for item in $(cat "$1"); do
        echo "<testcase name=\"${item%%:*}\" status=\"run\" result=\"${item#*:}\" classname=\"Suite\"/>"
    done
    echo '</testsuite></testsuites>'
} >"$file"
EOF
: >"$work/no-cases.txt"
cat >"$work/project/CMakeLists.txt" <<EOF
cmake_minimum_required(VERSION 3.21)
project(fixture NONE)
enable_testing()
# prog.np2 runs the cases cases.txt names; empty.np2 writes a report with no case; script has none.
add_test(NAME prog.np2 COMMAND bash $work/prog.sh $work/cases.txt
                               --gtest_output=xml:$work/build/test-reports/prog.np2/report.xml)
add_test(NAME empty.np2 COMMAND bash $work/prog.sh $work/no-cases.txt
                                --gtest_output=xml:$work/build/test-reports/empty.np2/report.xml)
add_test(NAME script COMMAND true)
# A labelled test whose program was never built, as a sanitizer pass that builds by label may leave.
add_test(NAME unbuilt COMMAND $work/build/no_such_program)
set_tests_properties(unbuilt PROPERTIES LABELS lonely)
set_tests_properties(script PROPERTIES LABELS built)
EOF
cmake -S "$work/project" -B "$work/build" >/dev/null

export WQ_TEST_CASES_FILE="$work/test-cases" WQ_SKIPPED_CASES_FILE="$work/skipped-cases"
checker="$source_dir/scripts/check-test-cases"
failures=0
run_suite() {  # [-R REGEX] CASES: the cases prog.np2 runs, then ctest as scripts/test runs it
    local -a select=()
    if [[ $1 == -R ]]; then
        select=(-R "$2")
        shift 2
    fi
    echo "$*" >"$work/cases.txt"
    rm -rf "$work/build/test-reports"
    mkdir -p "$work/build/test-reports"
    ctest --test-dir "$work/build" --output-junit "$work/build/test-reports/ctest.xml" "${select[@]}" \
        >/dev/null 2>&1 || true
}
expect() {  # expect STATUS PATTERN COMMAND...: the command exits with STATUS and prints PATTERN
    local want="$1" pattern="$2"
    shift 2
    local out status=0
    out="$("$@" 2>&1)" || status=$?
    if [[ $status != "$want" ]] || ! grep -qF -- "$pattern" <<<"$out"; then
        echo "FAILED: $* gave status $status (expected $want) and no line with '$pattern':"
        echo "$out"
        failures=$((failures + 1))
    fi
}

printf '%s\n' '# fixture' >"$work/test-cases"
printf '# empty.np2 runs no case; the checker must say so anyway\nnothing: matches\n' >"$work/skipped-cases"
run_suite a:completed b:completed
expect 1 "empty.np2 ran no test case" "$checker" check plain "$work/build"
# The first full run lists its cases (and refuses nothing: none were listed).
expect 0 "3 added" "$checker" update plain "$work/build"
expect 0 "prog.np2: Suite.b" cat "$work/test-cases"

# A case deleted from the program, one skipped, one disabled: each named.
run_suite a:completed
expect 1 "prog.np2: Suite.b did not run in the plain pass" "$checker" check plain "$work/build"
expect 2 "listed case(s) would be dropped" "$checker" update plain "$work/build"
run_suite a:completed b:skipped
expect 1 "prog.np2: Suite.b was skipped" "$checker" check plain "$work/build"
run_suite a:completed b:suppressed
expect 1 "prog.np2: Suite.b was disabled" "$checker" check plain "$work/build"
# On the allowlist with its reason, a skip passes (the empty and the unbuilt program still fail).
printf '# b needs two hosts\nprog.np2: Suite.b\n' >"$work/skipped-cases"
run_suite a:completed b:skipped
expect 1 "2 problem(s)" "$checker" check plain "$work/build"
expect 1 "unbuilt could not run: ctest finds no program for it" "$checker" check plain "$work/build"
# Dropping needs a reason, which goes into the file.
run_suite a:completed
expect 0 "1 dropped" "$checker" update plain "$work/build" --because "b moved to another program"
expect 0 "b moved to another program" cat "$work/test-cases"
# A run of some tests only (scripts/test -R ...) that leaves out the empty program passes, the
# allowlisted skip included.
run_suite -R 'prog|script' a:completed b:skipped
expect 0 "2 cases passed, 2 of the 2" "$checker" check plain "$work/build" --partial
# A pattern without a reason above it is refused.
printf 'prog.np2: Suite.b\n' >"$work/skipped-cases"
expect 2 "has no comment above it" "$checker" check plain "$work/build"

# built: a labelled test whose program is missing is named; a label whose programs exist passes.
expect 1 "unbuilt carries the label lonely, but ctest finds no program for it" "$checker" built lonely "$work/build"
expect 0 "1 tests carry the label built" "$checker" built built "$work/build"

# check-figures: a missing script and an image without its producer, in a document of the fixture.
printf 'Made by `bench/scripts/no_such_script.py`.\n' >"$work/doc.md"
expect 1 "bench/scripts/no_such_script.py\` does not exist" "$source_dir/scripts/check-figures" "$work/doc.md"
printf 'A plot.\n\n![plot](plot.png)\n' >"$work/doc.md"
touch "$work/plot.png"
expect 1 "the figure plot.png does not say which script" "$source_dir/scripts/check-figures" "$work/doc.md"
printf 'Made by `bench/scripts/plots.py`:\n![plot](plot.png)\n' >"$work/doc.md"
expect 0 "every path they name exists" "$source_dir/scripts/check-figures" "$work/doc.md"

if ((failures > 0)); then
    echo "$failures check(s) failed"
    exit 1
fi
echo "all checks passed"
