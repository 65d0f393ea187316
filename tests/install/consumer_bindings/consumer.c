/* A C program built against an installed libwq: the squares of 0..999 through wq_map on the
 * ranks of MPI_COMM_WORLD; rank 0 prints their sum and checks it (332833500). */
#include <stdio.h>

#include <wq/wq.h>

static int square(size_t first, size_t count, void* results, void* user) {
    (void)user;
    long* out = results;
    for (size_t i = 0; i < count; ++i)
        out[i] = (long)((first + i) * (first + i));
    return 0;
}

int main(int argc, char** argv) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_MULTIPLE, &provided);
    int rank = 0;
    int size = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    static long squares[1000];
    const int status = wq_map(MPI_COMM_WORLD, 1000, sizeof(long), square, NULL, squares, NULL, NULL);
    int ok = status == WQ_OK;
    if (!ok)
        fprintf(stderr, "wq_c_consumer: %s\n", wq_error_message());
    if (rank == 0 && ok) {
        long sum = 0;
        for (int i = 0; i < 1000; ++i)
            sum += squares[i];
        printf("c: ranks %d sum %ld\n", size, sum);
        ok = sum == 332833500L;
    }
    MPI_Finalize();
    return ok ? 0 : 1;
}
