/* The C API's refusals (CMakeLists.txt runs it at 1-4 ranks): every status code that a test can
 * provoke, for every NULL handle or pointer and every out-of-range argument, each with a sentence in
 * wq_error_message(); refused options leave the options unchanged; calls out of order are
 * WQ_ERR_STATE; none crashes or hangs. (WQ_ERR_MPI and WQ_ERR_INTERNAL need a broken MPI or memory.) */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <wq/wq.h>

#include "c_test_support.h"

/* `call` returns `status` and leaves a message. */
#define EXPECT_STATUS(status, call)                                                        \
    do {                                                                                   \
        const int got_ = (call);                                                           \
        if (got_ != (status)) {                                                            \
            fprintf(stderr, "%s:%d: %s gave %s, not %s (%s)\n", __FILE__, __LINE__, #call, \
                    wq_status_name(got_), #status, wq_error_message());                    \
            ++wq_test_failures;                                                            \
        } else if ((status) != WQ_OK && wq_error_message()[0] == '\0') {                   \
            fprintf(stderr, "%s:%d: %s gave no message\n", __FILE__, __LINE__, #call);     \
            ++wq_test_failures;                                                            \
        }                                                                                  \
    } while (0)

static int body_ok(size_t first, size_t count, void* results, void* user) {
    (void)first, (void)count, (void)results, (void)user;
    return 0;
}

static void options_refusals(void) {
    wq_options* options = NULL;
    char buffer[64];
    size_t length = 0;
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_create(NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_destroy(NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_set(NULL, "strategy", "random"));
    EXPECT_STATUS(WQ_OK, wq_options_create(&options));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_set(options, NULL, "random"));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_set(options, "strategy", NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_get(NULL, "strategy", buffer, sizeof buffer, &length));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_get(options, NULL, buffer, sizeof buffer, &length));
    EXPECT_STATUS(WQ_ERR_NULL, wq_options_get(options, "strategy", NULL, sizeof buffer, &length));

    EXPECT_STATUS(WQ_ERR_UNKNOWN_OPTION, wq_options_set(options, "no-such-option", "1"));
    CHECK(strstr(wq_error_message(), "no-such-option") != NULL);
    EXPECT_STATUS(WQ_ERR_UNKNOWN_OPTION, wq_options_set(options, "threading", "single"));
    EXPECT_STATUS(WQ_ERR_UNKNOWN_OPTION, wq_options_set(options, "Strategy", "random"));
    EXPECT_STATUS(WQ_ERR_UNKNOWN_OPTION,
                  wq_options_get(options, "no-such-option", buffer, sizeof buffer, NULL));

    /* Every option's bad values; the value before stays. */
    EXPECT_STATUS(WQ_OK, wq_options_set(options, "strategy", "random"));
    const char* bad[][2] = {
        {"strategy", "nope"},
        {"strategy", ""},
        {"chunk", "fixed:x"},
        {"chunk", "no_policy"},
        {"prefetch", "-1"},
        {"prefetch", "65"},
        {"prefetch", "3x"},
        {"prefetch", ""},
        {"group-size", "-2"},
        {"grain", "0"},
        {"seed", "-1"},
        {"seed", "18446744073709551616"},
        {"coordinator", "sometimes"},
        {"resume", "maybe"},
        {"reissue", "2"},
        {"checkpoint-interval", "0"},
        {"checkpoint-interval", "x"},
        {"retries", "-1"},
        {"max-message-bytes", "10"},
        {"max-message-bytes", "2147483648"},
        {"silent-rank-s", "0"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; ++i) {
        const int status = wq_options_set(options, bad[i][0], bad[i][1]);
        if (status != WQ_ERR_BAD_VALUE) {
            fprintf(stderr, "option %s = '%s' gave %s, not WQ_ERR_BAD_VALUE\n", bad[i][0], bad[i][1],
                    wq_status_name(status));
            ++wq_test_failures;
        }
        CHECK(wq_error_message()[0] != '\0');
    }
    EXPECT_STATUS(WQ_OK, wq_options_get(options, "strategy", buffer, sizeof buffer, &length));
    CHECK(strcmp(buffer, "random") == 0 && length == 6);

    /* Every good name and a good value, read back. */
    const char* good[][2] = {
        {"strategy", "work_stealing"},
        {"chunk", "fixed:8"},
        {"prefetch", "2"},
        {"group-size", "4"},
        {"grain", "3"},
        {"seed", "42"},
        {"coordinator", "inline"},
        {"checkpoint", ""},
        {"resume", "false"},
        {"checkpoint-interval", "0.5"},
        {"trace", ""},
        {"costs", ""},
        {"retries", "2"},
        {"max-message-bytes", "65536"},
        {"reissue", "true"},
        {"silent-rank-s", "3"},
        {"fingerprint", "abc"},
    };
    for (size_t i = 0; i < sizeof good / sizeof *good; ++i) {
        EXPECT_STATUS(WQ_OK, wq_options_set(options, good[i][0], good[i][1]));
        EXPECT_STATUS(WQ_OK, wq_options_get(options, good[i][0], buffer, sizeof buffer, &length));
        CHECK(strcmp(buffer, good[i][1]) == 0);
    }
    EXPECT_STATUS(WQ_OK, wq_options_set(options, "chunk", "wf:1,2,3"));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_options_get(options, "strategy", buffer, 4, &length));
    CHECK(length == strlen("work_stealing"));
    EXPECT_STATUS(WQ_OK, wq_options_destroy(options));
}

static void report_refusals(wq_report* report) {
    int count = 0;
    double seconds = 0.0;
    size_t n = 0;
    wq_rank_stats stats;
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_destroy(NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_ranks(NULL, &count));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_ranks(report, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_rank(NULL, 0, &stats));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_rank(report, 0, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_wall_s(NULL, &seconds));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_wall_s(report, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_retries(NULL, &n));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_replayed_items(report, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_write_trace(report, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_report_write_costs(NULL, "x.csv"));
    EXPECT_STATUS(WQ_OK, wq_report_ranks(report, &count));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_report_rank(report, -1, &stats));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_report_rank(report, count, &stats));
    EXPECT_STATUS(WQ_OK, wq_report_rank(report, count - 1, &stats));
}

static void loop_refusals(int rank, int size) {
    wq_loop* loop = NULL;
    size_t first = 0;
    size_t count = 0;
    double out[100];
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_begin(MPI_COMM_WORLD, 100, 0, NULL, NULL, NULL));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_begin(MPI_COMM_NULL, 100, 0, NULL, NULL, &loop));
    CHECK(loop == NULL);
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_begin(MPI_COMM_WORLD, 100, 0, out, NULL, &loop));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_begin(MPI_COMM_WORLD, 100, (size_t)1 << 31U, out, NULL, &loop));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_begin(MPI_COMM_WORLD, SIZE_MAX / 2, 8, out, NULL, &loop));
    if (rank == 0)
        EXPECT_STATUS(WQ_ERR_NULL, wq_loop_begin(MPI_COMM_WORLD, 100, 8, NULL, NULL, &loop));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_begin_to(MPI_COMM_WORLD, 100, 8, NULL, NULL, NULL, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_next(NULL, &first, &count));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_done(NULL, 0, 1, out));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_fail(NULL, 0, 1, "x"));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_finish(NULL, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_destroy(NULL));

    /* Calls out of order on a good loop; static_block without re-issue so that every rank gets a
     * range (with it, a rank slow to start may find its block copied and delivered by the others). */
    wq_options* options = NULL;
    wq_options_create(&options);
    wq_options_set(options, "strategy", "static_block");
    wq_options_set(options, "reissue", "off");
    EXPECT_STATUS(WQ_OK,
                  wq_loop_begin(MPI_COMM_WORLD, 100, sizeof(double), rank == 0 ? out : NULL, options, &loop));
    EXPECT_STATUS(WQ_ERR_STATE, wq_loop_done(loop, 0, 1, out));
    EXPECT_STATUS(WQ_ERR_STATE, wq_loop_finish(loop, NULL));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_next(loop, NULL, &count));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_next(loop, &first, NULL));
    EXPECT_STATUS(WQ_OK, wq_loop_next(loop, &first, &count));
    CHECK(count > 0);
    EXPECT_STATUS(WQ_ERR_STATE, wq_loop_next(loop, &first, &count));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_done(loop, first + 1, count, out));
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_loop_done(loop, first, count + 1, out));
    EXPECT_STATUS(WQ_ERR_NULL, wq_loop_done(loop, first, count, NULL));
    double values[100] = {0};
    EXPECT_STATUS(WQ_OK, wq_loop_done(loop, first, count, values));
    while (wq_loop_next(loop, &first, &count) == WQ_OK && count > 0)
        EXPECT_STATUS(WQ_OK, wq_loop_done(loop, first, count, values));
    EXPECT_STATUS(WQ_OK, wq_loop_next(loop, &first, &count)); /* over, and stays so */
    CHECK(count == 0);
    wq_report* report = NULL;
    EXPECT_STATUS(WQ_OK, wq_loop_finish(loop, &report));
    EXPECT_STATUS(WQ_ERR_STATE, wq_loop_finish(loop, NULL));
    EXPECT_STATUS(WQ_ERR_STATE, wq_loop_next(loop, &first, &count));
    EXPECT_STATUS(WQ_OK, wq_loop_destroy(loop));
    report_refusals(report);
    if (rank != 0)
        EXPECT_STATUS(WQ_ERR_STATE, wq_report_write_trace(report, "trace.json"));
    EXPECT_STATUS(WQ_OK, wq_report_destroy(report));

    /* Options that differ between ranks, or that the ranks cannot do: WQ_ERR_CONFIG on every rank. */
    wq_options_set(options, "fingerprint", rank == 0 ? "zero" : "other");
    if (size == 1)
        wq_options_set(options, "coordinator", "dedicated");
    EXPECT_STATUS(WQ_ERR_CONFIG, wq_loop_begin(MPI_COMM_WORLD, 100, 0, NULL, options, &loop));
    CHECK(loop == NULL);
    wq_options_set(options, "fingerprint", "");
    wq_options_set(options, "coordinator", "auto");
    wq_options_set(options, "checkpoint", "/nonexistent-folder/journal");
    EXPECT_STATUS(WQ_ERR_CONFIG, wq_map(MPI_COMM_WORLD, 100, 0, body_ok, NULL, NULL, options, NULL));
    wq_options_set(options, "checkpoint", "");

    /* A range failed without retries: WQ_ERR_FAILED on rank 0, WQ_ERR_ABORTED elsewhere, from
     * wq_loop_next and again from wq_loop_finish. */
    EXPECT_STATUS(WQ_OK, wq_loop_begin(MPI_COMM_WORLD, 100, 0, NULL, options, &loop));
    int status = WQ_OK;
    while ((status = wq_loop_next(loop, &first, &count)) == WQ_OK && count > 0) {
        if (first == 0)
            EXPECT_STATUS(WQ_OK, wq_loop_fail(loop, first, count, "item zero is cursed"));
        else
            EXPECT_STATUS(WQ_OK, wq_loop_done(loop, first, count, NULL));
    }
    const int expected = rank == 0 ? WQ_ERR_FAILED : WQ_ERR_ABORTED;
    CHECK(status == expected);
    CHECK(strstr(wq_error_message(), "item zero is cursed") != NULL);
    EXPECT_STATUS(expected, wq_loop_next(loop, &first, &count));
    EXPECT_STATUS(expected, wq_loop_finish(loop, NULL));
    EXPECT_STATUS(WQ_OK, wq_loop_destroy(loop));

    /* A trace that cannot be written: WQ_ERR_IO on rank 0 after the run, WQ_OK elsewhere. */
    wq_options_set(options, "trace", "/nonexistent-folder/trace.json");
    EXPECT_STATUS(rank == 0 ? WQ_ERR_IO : WQ_OK,
                  wq_map(MPI_COMM_WORLD, 100, 0, body_ok, NULL, NULL, options, NULL));
    wq_options_set(options, "trace", "");

    /* wq_map's own NULLs. */
    EXPECT_STATUS(WQ_ERR_NULL, wq_map(MPI_COMM_WORLD, 100, 0, NULL, NULL, NULL, options, NULL));
    if (rank == 0) {
        EXPECT_STATUS(WQ_ERR_NULL, wq_map(MPI_COMM_WORLD, 100, 8, body_ok, NULL, NULL, options, NULL));
        EXPECT_STATUS(WQ_ERR_NULL,
                      wq_map_to(MPI_COMM_WORLD, 100, 8, body_ok, NULL, NULL, NULL, options, NULL));
    }
    EXPECT_STATUS(WQ_ERR_ARGUMENT, wq_map(MPI_COMM_NULL, 100, 0, body_ok, NULL, NULL, options, NULL));
    wq_options_destroy(options);
}

int main(int argc, char** argv) {
    wq_test_init(argc, argv);
    int rank = 0;
    int size = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    CHECK(strcmp(wq_status_name(WQ_OK), "WQ_OK") == 0);
    CHECK(strcmp(wq_status_name(WQ_ERR_INTERNAL), "WQ_ERR_INTERNAL") == 0);
    CHECK(strcmp(wq_status_name(99), "unknown status") == 0);
    options_refusals();
    loop_refusals(rank, size);
    return wq_test_finish("c_api_test");
}
