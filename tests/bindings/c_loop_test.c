/* The C API's loop and map under MPI, at 1-4 ranks and every threading level (CMakeLists.txt): for
 * every strategy (master_worker with several chunk policies, and in groups), rank 0's results are
 * the serial ones bit for bit and every item reaches it once; the loop calls MPI itself between
 * its ranges; a failed range is retried and delivered once; without retries the run fails on every
 * rank with the body's message; the report counts every item. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <wq/wq.h>

#include "c_test_support.h"

enum { kItems = 1000 };

/* A result that is a pure function of the item: its bits show any mix-up. */
static double value_of(size_t item) {
    double x = 0.0;
    for (size_t k = 0; k < 1 + item % 7; ++k)
        x += 1.0 / (double)(item + k + 1);
    return x;
}

static int square_body(size_t first, size_t count, void* results, void* user) {
    double* out = results;
    int* calls = user;
    for (size_t i = 0; i < count; ++i)
        out[i] = value_of(first + i);
    ++*calls;
    return 0;
}

/* Fails the first call on this rank that holds item 321 (so each rank fails it at most once). */
static int flaky_body(size_t first, size_t count, void* results, void* user) {
    int* failed_once = user;
    if (!*failed_once && first <= 321 && 321 < first + count) {
        *failed_once = 1;
        return 7;
    }
    return square_body(first, count, results, &(int){0});
}

static int always_fails_at_500(size_t first, size_t count, void* results, void* user) {
    (void)user;
    if (first <= 500 && 500 < first + count)
        return 3;
    double* out = results;
    for (size_t i = 0; i < count; ++i)
        out[i] = value_of(first + i);
    return 0;
}

static int sink_counts(size_t first, size_t count, const void* results, void* user) {
    int* seen = user;
    const double* values = results;
    for (size_t i = 0; i < count; ++i) {
        if (values[i] == value_of(first + i))
            ++seen[first + i];
        else
            seen[first + i] = -1000;
    }
    return 0;
}

static int all_serial(const double* results) {
    for (size_t i = 0; i < kItems; ++i) {
        if (memcmp(&results[i], &(double){value_of(i)}, sizeof(double)) != 0)
            return 0;
    }
    return 1;
}

static void one_case(const char* strategy, const char* chunk, const char* group_size, int rank) {
    wq_options* options = NULL;
    CHECK(wq_options_create(&options) == WQ_OK);
    CHECK(wq_options_set(options, "strategy", strategy) == WQ_OK);
    CHECK(wq_options_set(options, "chunk", chunk) == WQ_OK);
    CHECK(wq_options_set(options, "group-size", group_size) == WQ_OK);

    /* The loop, with MPI calls of the caller's own between ranges. */
    double* out = rank == 0 ? calloc(kItems, sizeof(double)) : NULL;
    wq_loop* loop = NULL;
    CHECK(wq_loop_begin(MPI_COMM_WORLD, kItems, sizeof(double), out, options, &loop) == WQ_OK);
    size_t first = 0;
    size_t count = 0;
    size_t computed = 0;
    double buffer[kItems];
    int status = WQ_OK;
    while ((status = wq_loop_next(loop, &first, &count)) == WQ_OK && count > 0) {
        int flag = 0;
        MPI_Iprobe(MPI_ANY_SOURCE, 12345, MPI_COMM_SELF, &flag, MPI_STATUS_IGNORE);
        for (size_t i = 0; i < count; ++i)
            buffer[i] = value_of(first + i);
        computed += count;
        CHECK(wq_loop_done(loop, first, count, buffer) == WQ_OK);
    }
    CHECK(status == WQ_OK);
    wq_report* report = NULL;
    CHECK(wq_loop_finish(loop, &report) == WQ_OK);
    CHECK(wq_loop_destroy(loop) == WQ_OK);
    unsigned long long total = computed;
    unsigned long long all = 0;
    MPI_Allreduce(&total, &all, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    CHECK(all >= kItems); /* re-issued ranges may be computed twice */
    if (rank == 0) {
        CHECK(all_serial(out));
        int ranks = 0;
        CHECK(wq_report_ranks(report, &ranks) == WQ_OK);
        int size = 0;
        MPI_Comm_size(MPI_COMM_WORLD, &size);
        CHECK(ranks == size);
        uint64_t items = 0;
        for (int r = 0; r < ranks; ++r) {
            wq_rank_stats stats;
            CHECK(wq_report_rank(report, r, &stats) == WQ_OK);
            CHECK(stats.rank == r);
            items += stats.items;
        }
        CHECK(items >= kItems);
    }
    CHECK(wq_report_destroy(report) == WQ_OK);

    /* wq_map_to: every item reaches the sink once, with its value. */
    int* seen = rank == 0 ? calloc(kItems, sizeof(int)) : NULL;
    int calls = 0;
    CHECK(wq_map_to(MPI_COMM_WORLD, kItems, sizeof(double), square_body, &calls,
                    rank == 0 ? sink_counts : NULL, seen, options, NULL) == WQ_OK);
    if (rank == 0) {
        for (size_t i = 0; i < kItems; ++i) {
            if (seen[i] != 1) {
                CHECK(seen[i] == 1);
                break;
            }
        }
    }
    free(seen);
    free(out);
    if (rank == 0)
        printf("  %s/%s groups %s: ok\n", strategy, chunk, group_size);
    CHECK(wq_options_destroy(options) == WQ_OK);
}

int main(int argc, char** argv) {
    wq_test_init(argc, argv);
    int rank = 0;
    int size = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);

    const char* strategies[] = {"static_block", "static_cyclic", "random", "work_stealing", "adaptive"};
    for (size_t s = 0; s < sizeof strategies / sizeof *strategies; ++s)
        one_case(strategies[s], "awf-c", "0", rank);
    const char* chunks[] = {"ss", "fixed:13", "gss", "tss", "fac2", "awf-b", "awf-c", "af"};
    for (size_t c = 0; c < sizeof chunks / sizeof *chunks; ++c)
        one_case("master_worker", chunks[c], "0", rank);
    if (size >= 3)
        one_case("master_worker", "fac2", "2", rank);

    /* wq_map into an array, a range failing once on each rank it reaches, with a retry left for
     * each: the serial results. */
    wq_options* options = NULL;
    CHECK(wq_options_create(&options) == WQ_OK);
    CHECK(wq_options_set(options, "retries", "4") == WQ_OK);
    double* out = rank == 0 ? calloc(kItems, sizeof(double)) : NULL;
    int failed_once = 0;
    wq_report* report = NULL;
    CHECK(wq_map(MPI_COMM_WORLD, kItems, sizeof(double), flaky_body, &failed_once, out, options, &report) ==
          WQ_OK);
    if (rank == 0) {
        CHECK(all_serial(out));
        size_t retries = 0;
        CHECK(wq_report_retries(report, &retries) == WQ_OK);
        CHECK(retries >= 1 && retries <= (size_t)size);
    }
    wq_report_destroy(report);

    /* Without retries, a failing body is the run's error on every rank, with its message on rank 0. */
    CHECK(wq_options_set(options, "retries", "0") == WQ_OK);
    const int status =
        wq_map(MPI_COMM_WORLD, kItems, sizeof(double), always_fails_at_500, NULL, out, options, NULL);
    CHECK(status == (rank == 0 ? WQ_ERR_FAILED : WQ_ERR_ABORTED));
    if (rank == 0)
        CHECK(strstr(wq_error_message(), "the body returned 3 for") != NULL);
    free(out);
    CHECK(wq_options_destroy(options) == WQ_OK);
    return wq_test_finish("c_loop_test");
}
