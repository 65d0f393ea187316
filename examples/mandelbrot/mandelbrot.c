/* The Mandelbrot image of wq_mandelbrot (mandelbrot.cpp) from C, through <wq/wq.h>: the same
 * rows, bit for bit, so the PGM files of the two are identical. Rows are computed in libwq's loop
 * (wq_loop_next / wq_loop_done) and land in rank 0's image array; any libwq option can be given as
 * --NAME VALUE with the names of wq_options_set() (the path tracer's flags).
 *
 *   mpirun -np 4 wq_mandelbrot_c --width 1200 --height 800 --output mandelbrot.pgm
 *   mpirun -np 3 wq_mandelbrot_c --strategy work_stealing --check   # compares with a serial run
 */
#include <mpi.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <wq/wq.h>

typedef struct settings {
    int width;
    int height;
    int max_iter;
} settings;

/* The escape counts of one row of the view [-2.2, 1] x [-1.2, 1.2], as mandelbrot_row() in C++. */
static void mandelbrot_row(const settings* s, size_t row, uint16_t* counts) {
    const double y = 1.2 - 2.4 * ((double)row + 0.5) / s->height;
    for (int column = 0; column < s->width; ++column) {
        const double x = -2.2 + 3.2 * (column + 0.5) / s->width;
        double zr = 0.0;
        double zi = 0.0;
        int n = 0;
        while (n < s->max_iter && zr * zr + zi * zi <= 4.0) {
            const double t = zr * zr - zi * zi + x;
            zi = 2.0 * zr * zi + y;
            zr = t;
            ++n;
        }
        counts[column] = (uint16_t)n;
    }
}

static int parse_int(const char* text, int low, int high, int* out) {
    char* end = NULL;
    const long value = strtol(text, &end, 10);
    if (*text == '\0' || *end != '\0' || value < low || value > high)
        return 0;
    *out = (int)value;
    return 1;
}

static void usage(void) {
    printf(
        "wq_mandelbrot_c: a Mandelbrot image over MPI with libwq's C API\n"
        "  --width PX        image width (default 800)\n"
        "  --height PX       image height, the items (default 600)\n"
        "  --max-iter N      iterations before a point counts as inside, 1..65535 (default 2000)\n"
        "  --output FILE     write the image as a PGM file\n"
        "  --check           compare with a serial computation on rank 0; exit 1 if they differ\n"
        "  --threading L     MPI threading level: multiple (default), serialized, funneled, single\n"
        "  --NAME VALUE      any libwq option by its wq_options_set() name: --strategy work_stealing,\n"
        "                    --chunk gss, --coordinator inline, --retries 1, ...\n");
}

/* The level --threading asks for (before MPI starts, so read straight from argv). */
static int threading_level(int argc, char** argv) {
    for (int i = 1; i + 1 < argc; ++i) {
        if (strcmp(argv[i], "--threading") != 0)
            continue;
        const char* name = argv[i + 1];
        return strcmp(name, "single") == 0       ? MPI_THREAD_SINGLE
               : strcmp(name, "funneled") == 0   ? MPI_THREAD_FUNNELED
               : strcmp(name, "serialized") == 0 ? MPI_THREAD_SERIALIZED
                                                 : MPI_THREAD_MULTIPLE;
    }
    return MPI_THREAD_MULTIPLE;
}

/* Reads the command line into `s`, the other options into `options`, the rest into the pointers;
 * returns 0 to go on, else the exit status (2: bad input, with one sentence on rank 0's stderr). */
static int parse(int argc, char** argv, int rank, settings* s, wq_options* options, const char** output,
                 int* check, int* help) {
    for (int i = 1; i < argc; ++i) {
        const char* flag = argv[i];
        if (strcmp(flag, "--help") == 0) {
            *help = 1;
            continue;
        }
        if (strcmp(flag, "--check") == 0) {
            *check = 1;
            continue;
        }
        if (strncmp(flag, "--", 2) != 0 || i + 1 >= argc) {
            if (rank == 0)
                fprintf(stderr, "wq_mandelbrot_c: '%s' is not a flag with a value (see --help)\n", flag);
            return 2;
        }
        const char* value = argv[++i];
        int ok = 1;
        if (strcmp(flag, "--width") == 0)
            ok = parse_int(value, 1, 1 << 16, &s->width);
        else if (strcmp(flag, "--height") == 0)
            ok = parse_int(value, 1, 1 << 16, &s->height);
        else if (strcmp(flag, "--max-iter") == 0)
            ok = parse_int(value, 1, 65535, &s->max_iter);
        else if (strcmp(flag, "--output") == 0)
            *output = value;
        else if (strcmp(flag, "--threading") == 0)
            ok = strcmp(value, "single") == 0 || strcmp(value, "funneled") == 0 ||
                 strcmp(value, "serialized") == 0 || strcmp(value, "multiple") == 0;
        else if (wq_options_set(options, flag + 2, value) != WQ_OK) {
            if (rank == 0)
                fprintf(stderr, "wq_mandelbrot_c: %s\n", wq_error_message());
            return 2;
        }
        if (!ok) {
            if (rank == 0)
                fprintf(stderr,
                        "wq_mandelbrot_c: %s does not take '%s' (width and height 1..65536, max-iter "
                        "1..65535, threading single, funneled, serialized or multiple)\n",
                        flag, value);
            return 2;
        }
    }
    return 0;
}

static int write_pgm(const char* path, const settings* s, const uint16_t* image) {
    FILE* file = fopen(path, "wb");
    if (file == NULL)
        return 0;
    fprintf(file, "P5\n%d %d\n255\n", s->width, s->height);
    for (size_t i = 0; i < (size_t)s->width * (size_t)s->height; ++i) {
        const int n = image[i];
        fputc(n >= s->max_iter ? 0 : 255 - (n * 7) % 256, file);
    }
    return fclose(file) == 0;
}

int main(int argc, char** argv) {
    int provided = 0;
    MPI_Init_thread(&argc, &argv, threading_level(argc, argv), &provided);
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);

    settings s = {800, 600, 2000};
    wq_options* options = NULL;
    wq_options_create(&options);
    const char* output = NULL;
    int check = 0;
    int help = 0;
    int status = parse(argc, argv, rank, &s, options, &output, &check, &help);
    if (status != 0 || help) {
        if (help && rank == 0)
            usage();
        wq_options_destroy(options);
        MPI_Finalize();
        return status;
    }

    const size_t row_bytes = (size_t)s.width * sizeof(uint16_t);
    uint16_t* image = rank == 0 ? malloc(row_bytes * (size_t)s.height) : NULL;
    uint16_t* rows = malloc(row_bytes * (size_t)s.height); /* room for the largest range */
    wq_loop* loop = NULL;
    status = wq_loop_begin(MPI_COMM_WORLD, (size_t)s.height, row_bytes, image, options, &loop);
    if (status == WQ_OK) {
        size_t first = 0;
        size_t count = 0;
        while ((status = wq_loop_next(loop, &first, &count)) == WQ_OK && count > 0) {
            for (size_t k = 0; k < count; ++k)
                mandelbrot_row(&s, first + k, rows + k * (size_t)s.width);
            if ((status = wq_loop_done(loop, first, count, rows)) != WQ_OK)
                break;
        }
        const int finished = wq_loop_finish(loop, NULL);
        if (status == WQ_OK)
            status = finished;
        wq_loop_destroy(loop);
    }
    int exit_status = 0;
    if (status != WQ_OK) {
        /* One sentence on rank 0 (the others' say only that the run was aborted). */
        if (rank == 0 || status == WQ_ERR_CONFIG)
            fprintf(stderr, "wq_mandelbrot_c: %s\n", wq_error_message());
        exit_status = status == WQ_ERR_CONFIG ? 2 : 1;
    } else if (rank == 0) {
        if (check) {
            for (size_t row = 0; row < (size_t)s.height && exit_status == 0; ++row) {
                mandelbrot_row(&s, row, rows);
                if (memcmp(rows, image + row * (size_t)s.width, row_bytes) != 0) {
                    fprintf(stderr, "wq_mandelbrot_c: row %zu differs from the serial computation\n", row);
                    exit_status = 1;
                }
            }
            if (exit_status == 0)
                printf("wq_mandelbrot_c: %d rows match the serial computation\n", s.height);
        }
        if (output != NULL && exit_status == 0 && !write_pgm(output, &s, image)) {
            fprintf(stderr, "wq_mandelbrot_c: cannot write %s\n", output);
            exit_status = 2;
        }
    }
    free(rows);
    free(image);
    wq_options_destroy(options);
    MPI_Finalize();
    return exit_status;
}
