/**
 * @file
 * libwq's C API (C11; no C++ in this header): dynamic load balancing of a loop over items
 * 0..N-1 whose iterations are independent but cost unequal amounts of time, over the ranks of an
 * MPI communicator. Two ways in:
 *
 * - wq_map() / wq_map_to(): libwq calls your body on ranges of items and gathers their
 *   fixed-size results on rank 0 (into an array, or a sink called as they arrive);
 * - the loop, for code that cannot become a callback (DLS4LB's DLS_StartChunk/DLS_EndChunk style):
 * @code
 *   wq_loop *loop;
 *   if (wq_loop_begin(MPI_COMM_WORLD, n, sizeof(double), out, opts, &loop) != WQ_OK) ...
 *   size_t first, count;
 *   while (wq_loop_next(loop, &first, &count) == WQ_OK && count > 0) {
 *       for (size_t i = 0; i < count; ++i) buffer[i] = f(first + i);
 *       wq_loop_done(loop, first, count, buffer);
 *   }
 *   int status = wq_loop_finish(loop, NULL);   // the run's status: WQ_OK, or why it failed
 *   wq_loop_destroy(loop);
 * @endcode
 *
 * Every function returns a wq_status; WQ_OK is 0. After any other status, wq_error_message() gives
 * the sentence that explains it (on the calling thread, until its next libwq call). NULL handles
 * and pointers, and out-of-range arguments, are refused with a status, never a crash. Runs are
 * collective: every rank of the communicator makes the same calls with the same items and options.
 * libwq makes every MPI call from the calling thread, at any MPI threading level; with
 * MPI_THREAD_MULTIPLE rank 0's coordinator also gets a thread of its own (option "coordinator").
 * MPI must be initialised before the first run and finalised after the last.
 *
 * Link with -lwq_c (pkg-config wq-c, CMake target wq::c).
 */
#ifndef WQ_WQ_H
#define WQ_WQ_H

#include <mpi.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** What a call did. Keep the values: the Fortran module repeats them. */
typedef enum wq_status {
    WQ_OK = 0,                 /**< Done. */
    WQ_ERR_NULL = 1,           /**< A handle or pointer argument was NULL. */
    WQ_ERR_ARGUMENT = 2,       /**< An argument was out of range (a size, a range not given out). */
    WQ_ERR_UNKNOWN_OPTION = 3, /**< wq_options_set(): no option has that name. */
    WQ_ERR_BAD_VALUE = 4,      /**< wq_options_set(): the value is not one the option takes. */
    WQ_ERR_CONFIG = 5,         /**< The run's options are invalid or differ between ranks (every rank). */
    WQ_ERR_FAILED = 6,         /**< Rank 0: a body failed (after its retries); the message says where. */
    WQ_ERR_ABORTED = 7,        /**< The other ranks: the run was aborted because of a failure elsewhere. */
    WQ_ERR_STATE = 8,          /**< A call out of order (wq_loop_next() before wq_loop_done(), ...). */
    WQ_ERR_MPI = 9,            /**< MPI failed, or the ranks' messages did not fit the protocol. */
    WQ_ERR_IO = 10,            /**< A file (checkpoint journal, trace, costs) could not be written. */
    WQ_ERR_INTERNAL = 11       /**< Anything else (out of memory, a libwq bug): the message says what. */
} wq_status;

/** The sentence explaining the last status other than WQ_OK returned on this thread ("" if none). */
const char* wq_error_message(void);
/** The name of a status ("WQ_OK", "WQ_ERR_NULL", ...; "unknown status" for any other value). */
const char* wq_status_name(int status);

/* ---------------------------------------------------------------------------------------------- */
/** A run's options, set by name (below). Not shared between threads while being set. */
typedef struct wq_options wq_options;

/** Makes options with every default (master_worker, chunk policy awf-c, ...). */
int wq_options_create(wq_options** options);
/** Frees options made by wq_options_create(). */
int wq_options_destroy(wq_options* options);
/**
 * Sets the option `name` to `value`, both text, with the path tracer's flag names and values
 * (docs/BINDINGS.md, "Option names"): "strategy" (static_block, static_cyclic, random, master_worker,
 * work_stealing, adaptive), "chunk" (ss, fixed:K, gss, tss, fac2, wf:W0,W1,..., awf-b, awf-c, af),
 * "prefetch", "group-size", "grain", "seed", "coordinator" (auto, thread, inline, dedicated),
 * "checkpoint" (a journal file), "resume" and "reissue" (true/false, on/off, yes/no, 1/0),
 * "checkpoint-interval" (seconds), "trace" (a Chrome trace file rank 0 writes at the end), "costs"
 * (a CSV file of each item's time), "retries", "max-message-bytes", "silent-rank-s" and
 * "fingerprint". An unknown name is WQ_ERR_UNKNOWN_OPTION, a value it does not take
 * WQ_ERR_BAD_VALUE; the options are then unchanged.
 */
int wq_options_set(wq_options* options, const char* name, const char* value);
/**
 * The value of option `name` as text, in `buffer` of `size` bytes (NUL-terminated); `*length`, if
 * not NULL, receives its length. WQ_ERR_ARGUMENT if it does not fit (then `*length` says how long it is).
 */
int wq_options_get(const wq_options* options, const char* name, char* buffer, size_t size, size_t* length);

/* ---------------------------------------------------------------------------------------------- */
/** What a run measured: complete on rank 0, only the rank's own entry elsewhere. */
typedef struct wq_report wq_report;

/** One rank's share of a run (wq::RankStats). Fixed layout: the Fortran module mirrors it. */
typedef struct wq_rank_stats {
    int32_t rank;             /**< The rank. */
    int32_t reserved;         /**< Padding, 0. */
    uint64_t items;           /**< Items it computed. */
    uint64_t chunks;          /**< Ranges it computed. */
    double busy_s;            /**< Time between being given ranges and reporting them done. */
    double idle_s;            /**< The rest of its wall time. */
    double wall_s;            /**< Its wall time in the run. */
    double cpu_s;             /**< CPU time of its process during the run. */
    uint64_t messages;        /**< Messages it sent. */
    uint64_t result_bytes;    /**< Result bytes it sent. */
    uint64_t peak_rss_bytes;  /**< Its process's peak resident set. */
    uint64_t reissued_items;  /**< Items it was handed again because another rank held them. */
    uint64_t duplicate_items; /**< Rank 0: this rank's results dropped as second copies. */
} wq_rank_stats;

/** Frees a report. */
int wq_report_destroy(wq_report* report);
/** The number of entries of wq_report_rank(): every rank on rank 0, 1 elsewhere. */
int wq_report_ranks(const wq_report* report, int* count);
/** Entry `index` (0..count-1; on rank 0 the rank itself) into `*stats`. */
int wq_report_rank(const wq_report* report, int index, wq_rank_stats* stats);
/** The run's wall time in seconds (rank 0: the coordinator's). */
int wq_report_wall_s(const wq_report* report, double* seconds);
/** Rank 0: how many failures were retried, and how many items came from a resumed checkpoint. */
int wq_report_retries(const wq_report* report, size_t* retries);
int wq_report_replayed_items(const wq_report* report, size_t* items);
/** Rank 0, with option "trace": the run's events as a Chrome trace (for ui.perfetto.dev) in `path`. */
int wq_report_write_trace(const wq_report* report, const char* path);
/** Rank 0, with option "costs" (or "trace"): "item,rank,seconds" lines in `path`, one per item. */
int wq_report_write_costs(const wq_report* report, const char* path);

/* ---------------------------------------------------------------------------------------------- */
/**
 * A body: computes items first..first+count-1 and writes their results, `result_bytes` each, in
 * item order, to `results` (NULL when the run has no results). Returns 0, or non-zero if it
 * failed: like a C++ exception, the range is then given to another rank (option "retries"), or
 * the run ends with WQ_ERR_FAILED on rank 0 and WQ_ERR_ABORTED elsewhere. May be called on ranges
 * of any size, one item at a time on rank 0 when its coordinator runs inline.
 */
typedef int (*wq_body)(size_t first, size_t count, void* results, void* user);
/**
 * Rank 0's sink: the results of items first..first+count-1 (result_bytes each, in item order), as
 * they arrive, each item exactly once. Returns 0, or non-zero to abort the run (WQ_ERR_FAILED).
 */
typedef int (*wq_sink)(size_t first, size_t count, const void* results, void* user);

/**
 * Runs `body` over items 0..items-1 on the ranks of `comm`; rank 0's `output` (items * result_bytes
 * bytes; may be NULL elsewhere, or everywhere when result_bytes is 0) receives every result in its
 * slot; with result_bytes 0 no work is re-issued (as wq::for_each: the body acts by its effects).
 * `options` may be NULL (defaults). `report`, if not NULL, receives a report to free with
 * wq_report_destroy() (also when the run fails, if it got that far; else NULL).
 */
int wq_map(MPI_Comm comm, size_t items, size_t result_bytes, wq_body body, void* user, void* output,
           const wq_options* options, wq_report** report);
/** Like wq_map(), but rank 0's results go to `sink` (called with `sink_user`) as they arrive. */
int wq_map_to(MPI_Comm comm, size_t items, size_t result_bytes, wq_body body, void* user, wq_sink sink,
              void* sink_user, const wq_options* options, wq_report** report);

/* ---------------------------------------------------------------------------------------------- */
/** A loop in pull style (wq::Loop): begin, then next/done for every range, then finish. */
typedef struct wq_loop wq_loop;

/**
 * Begins a loop over items 0..items-1 on the ranks of `comm` (collective). With result_bytes > 0,
 * wq_loop_done() takes each range's results and rank 0's `output` (items * result_bytes bytes)
 * receives them in their slots; with 0, the loop keeps its results where they are computed,
 * `output` must be NULL, and no range is re-issued (option "reissue" is taken as false: what the
 * ranks keep would hold a copied item twice). On WQ_OK `*loop` is the new loop, else NULL
 * (WQ_ERR_CONFIG on every rank for bad options).
 */
int wq_loop_begin(MPI_Comm comm, size_t items, size_t result_bytes, void* output, const wq_options* options,
                  wq_loop** loop);
/** Like wq_loop_begin(), but rank 0's results go to `sink` as they arrive. */
int wq_loop_begin_to(MPI_Comm comm, size_t items, size_t result_bytes, wq_sink sink, void* sink_user,
                     const wq_options* options, wq_loop** loop);
/**
 * The next range for this rank: WQ_OK with `*count` > 0 for items *first..*first+*count-1, or
 * WQ_OK with `*count` 0 once this rank's share is over; the run's error status (WQ_ERR_FAILED,
 * WQ_ERR_ABORTED, ...) if it failed. Waits without spinning. A range may be one given to another
 * rank before (retries; re-issue, in a loop with results): its results must not depend on which
 * rank computes it.
 */
int wq_loop_next(wq_loop* loop, size_t* first, size_t* count);
/** Reports the range wq_loop_next() gave computed, with its results (NULL if the loop has none). */
int wq_loop_done(wq_loop* loop, size_t first, size_t count, const void* results);
/** Reports the range failed with `message` (may be NULL): retried elsewhere, or the run's error. */
int wq_loop_fail(wq_loop* loop, size_t first, size_t count, const char* message);
/**
 * Ends the loop (collective), once wq_loop_next() gave `*count` 0 or an error; returns the run's
 * status. `report`, if not NULL, receives its report (NULL if the run failed).
 */
int wq_loop_finish(wq_loop* loop, wq_report** report);
/** Frees a loop. One not finished fails every range it would be given, so the other ranks do not hang. */
int wq_loop_destroy(wq_loop* loop);

/* ---------------------------------------------------------------------------------------------- */
/* For the Fortran module: the same calls with a Fortran communicator handle (MPI_Comm_c2f). */
int wq_map_f(MPI_Fint comm, size_t items, size_t result_bytes, wq_body body, void* user, void* output,
             const wq_options* options, wq_report** report);
int wq_loop_begin_f(MPI_Fint comm, size_t items, size_t result_bytes, void* output, const wq_options* options,
                    wq_loop** loop);

#ifdef __cplusplus
}
#endif

#endif /* WQ_WQ_H */
