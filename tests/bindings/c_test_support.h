/* What the C tests share: CHECK, which records a failure with its line on this rank, and
 * wq_test_finish(), which gathers every rank's failures so that each rank returns the same status. */
#ifndef WQ_C_TEST_SUPPORT_H
#define WQ_C_TEST_SUPPORT_H

#include <mpi.h>
#include <stdio.h>

static int wq_test_failures = 0;

#define CHECK(condition)                                                                          \
    do {                                                                                          \
        if (!(condition)) {                                                                       \
            int rank_ = 0;                                                                        \
            MPI_Comm_rank(MPI_COMM_WORLD, &rank_);                                                \
            fprintf(stderr, "rank %d: %s:%d: CHECK(%s) failed (%s)\n", rank_, __FILE__, __LINE__, \
                    #condition, wq_error_message());                                              \
            ++wq_test_failures;                                                                   \
        }                                                                                         \
    } while (0)

/* Every rank's failures summed: 0 on every rank only if none failed anywhere. */
static int wq_test_finish(const char* name) {
    int total = 0;
    int rank = 0;
    MPI_Allreduce(&wq_test_failures, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (rank == 0)
        printf("%s: %s (%d failed checks)\n", name, total == 0 ? "passed" : "FAILED", total);
    MPI_Finalize();
    return total == 0 ? 0 : 1;
}

/* MPI at the level named by argv[1] ("multiple", "serialized", "funneled", "single"; default multiple). */
static void wq_test_init(int argc, char** argv) {
    int level = MPI_THREAD_MULTIPLE;
    int provided = 0;
    if (argc > 1) {
        const char* name = argv[1];
        level = name[0] == 's' && name[1] == 'e' ? MPI_THREAD_SERIALIZED
                : name[0] == 'f'                 ? MPI_THREAD_FUNNELED
                : name[0] == 's'                 ? MPI_THREAD_SINGLE
                                                 : MPI_THREAD_MULTIPLE;
    }
    MPI_Init_thread(&argc, &argv, level, &provided);
}

#endif
