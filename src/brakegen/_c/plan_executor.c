/*
 * plan_executor.c: runs an index program over many designs, one design at a time — the fused
 * path of brakegen.ritz_assembly (brakegen/block_library.py loads it; `make blocks` builds it
 * into build/brakegen_blocks.so beside the generated block kernels).
 *
 * Hand-written and generic: it knows kernels only as function pointers with the batch
 * signature of the generated C (f(points, in[points][arguments], out[points][outputs])) and
 * everything else as integer indices and constants the Python planner builds once per layout
 * (brakegen.ritz_assembly._build_program). Nothing here knows a matrix, a block kind or a brake.
 *
 * Per design d (design-outer: the design's scratch stays in L1/L2, each output is written to
 * memory once, front to back):
 *
 *   1. calls: for each call c, gather its arguments in[p][a] = values[d][arguments[c][p][a]]
 *      (into its own part of `inputs`) and run its kernel over its points into
 *      x[x_offset[c] ..] (out[p][o] as the kernel writes it) — with `reuse`, not if every
 *      value-table row it reads (its distinct rows, listed in `call_rows`: a few hundred of a
 *      call's thousands of arguments) is bit for bit the last design's: then so are its
 *      arguments, a kernel is a pure function of them, and its outputs in x are still the last
 *      design's (a study that varies a few parameters reruns only the kernels that read them,
 *      and compares ~1600 table entries per design, not the ~9000 gathered arguments);
 *   2. operations, in order, each on one region: the derived part of x (target -1, at
 *      x + base), part of the staging buffer (target -2, at staging + base) or output m of
 *      design d (target m >= 0, outputs[m] + d * strides[m]); an operation marked `once` runs
 *      for the first design only (what it writes stays: the zeros no other operation touches);
 *      with `reuse`, a TERMS or OUTER operation that lists the calls it reads (directly or
 *      through derived values; fields 8, 9) is not rerun when none of them ran for this design
 *      — what it wrote into x or the staging buffer is still the last design's, and its
 *      numbers would be the same (a study of materials recomputes the few products that read
 *      the kernels of E and I, not the drum's gap and slip products):
 *      ZERO   runs (first, length; pairs in `lists`): region[first .. first + length - 1] = 0;
 *      TERMS  entries e: region[dst[e]] = sum over its terms t (in order) of
 *             (x[f0] * x[f1]) * x[f2] (factors[t] = f0, f1, f2; start[e] .. start[e + 1] - 1);
 *      OUTER  a block of rows p and columns q (index lists r, a, k, b, c one after the other in
 *             `lists`): region[r[p] + k[q]] = (x[a[p]] * x[b[q]]) * x[c[p * columns + q]];
 *      COPY   output m of design d = `size` doubles of the staging buffer from `from`; with
 *             `sparse` (the caller's promise: the outputs hold zero wherever the program writes
 *             nothing — its structural zeros, left by an earlier run of the same program) only
 *             the runs of written positions (pairs in `lists`), widened to whole 64-byte lines;
 *             not at all where `kept` (NULL, or a flag per output) is set for output m — the
 *             caller's promise that every design's output m holds this program's numbers
 *             already (brakegen.ritz_assembly.Buffers: the value-table rows output m depends on
 *             are those of the designs whose output m the buffers hold, for every design).
 *      A factor that is 1 points at a constant 1.0 of x. The planner makes a region's ZERO,
 *      TERMS and OUTER entries distinct and complete; it builds each output in its own part of
 *      the staging buffer (which stays in cache: its zeros are written once per call, its other
 *      entries once per design) and COPYs it out (whole, or its written runs), so each output
 *      entry reaches memory at most once.
 *
 * The constants (coefficients, 1.0, 0.0) sit in x at constants_at; they are copied in once.
 * An operation may read derived entries an earlier one (or an earlier entry of its own) wrote.
 * With `stream` set, COPY writes with non-temporal stores where the target has them (SSE2:
 * the outputs of a large batch bypass the caches they would only be evicted from, and no
 * line is read before it is written); the values are the same either way.
 * No allocation, no state: re-entrant, the caller owns every buffer (thread-safe for disjoint
 * buffers). C99; build without fast-math (the sums and products round as NumPy's).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

/* The interface version of brakegen_plan_run (checked by brakegen/block_library.py). */
#define BRAKEGEN_PLAN_ABI_VERSION 4

/* The operations (the first field of each row of `operations`). */
enum { BRAKEGEN_PLAN_ZERO = 0, BRAKEGEN_PLAN_TERMS = 1, BRAKEGEN_PLAN_OUTER = 2, BRAKEGEN_PLAN_COPY = 3 };

typedef void (*brakegen_plan_kernel)(size_t n, const double *in, double *out);

int brakegen_plan_abi_version(void);
void brakegen_plan_run(size_t n_designs, const double *values, size_t n_rows,
                       size_t n_calls, const brakegen_plan_kernel *kernels, const int64_t *calls,
                       const int32_t *arguments, const int32_t *call_rows, double *inputs, size_t n_inputs,
                       double *x, const double *constants, size_t n_constants, size_t constants_at,
                       size_t n_operations, const int64_t *operations,
                       const int32_t *dst, const int32_t *start, const int32_t *factors, const int32_t *lists,
                       double *staging, double *const *outputs, const int64_t *strides, unsigned char *ran,
                       const unsigned char *kept, int stream, int sparse, int reuse);

int brakegen_plan_abi_version(void)
{
    return BRAKEGEN_PLAN_ABI_VERSION;
}

/* A "kernel" of one argument and one output per point, the argument itself: it puts values of
 * the table into x (the stiffness factors the planner takes out of the kernels whose outputs
 * are proportional to them; as a call, it reruns only when they change). */
void brakegen_plan_value_batch(size_t n, const double *in, double *out);

void brakegen_plan_value_batch(size_t n, const double *in, double *out)
{
    memcpy(out, in, n * sizeof(double));
}

/* in[i] = v[rows[i]] (restrict: the compiler may vectorise the gather). */
static void gather(double *restrict in, const double *restrict v, const int32_t *restrict rows, int64_t n)
{
    int64_t i;
    for (i = 0; i < n; ++i) {
        in[i] = v[rows[i]];
    }
}

/* Whether any of the n rows `rows` of the value table differs between v and last (bit for
 * bit, as memcmp: -0.0 differs from 0.0, a NaN equals the same NaN). */
static int rows_changed(const double *restrict v, const double *restrict last, const int32_t *restrict rows,
                        int64_t n)
{
    uint64_t changed = 0;
    int64_t i;
    for (i = 0; i < n; ++i) {
        uint64_t now, was;
        memcpy(&now, v + rows[i], sizeof now);
        memcpy(&was, last + rows[i], sizeof was);
        changed |= now ^ was;
    }
    return changed != 0;
}

static void terms(double *region, const double *x, int64_t e0, int64_t n,
                  const int32_t *dst, const int32_t *start, const int32_t *factors)
{
    int64_t e;
    for (e = e0; e < e0 + n; ++e) {
        int32_t t = start[e];
        const int32_t end = start[e + 1];
        const int32_t *f = factors + 3 * (int64_t)t;
        double sum = (x[f[0]] * x[f[1]]) * x[f[2]];
        for (++t; t < end; ++t) {
            f += 3;
            sum += (x[f[0]] * x[f[1]]) * x[f[2]];
        }
        region[dst[e]] = sum;
    }
}

/* One row of an OUTER block with consecutive columns into a region that overlaps neither x
 * nor xb (restrict: the compiler may vectorise it). */
static void dense_row(double *restrict row, double xa, const double *restrict xb, const double *restrict x,
                      const int32_t *restrict cp, int64_t columns)
{
    int64_t q;
    for (q = 0; q < columns; ++q) {
        row[q] = (xa * xb[q]) * x[cp[q]];
    }
}

/* The block's column factors x[b[q]] go to xb first (the same for every row). `dense`: its
 * columns are consecutive and its region is not x. */
static void outer(double *region, const double *x, int64_t rows, int64_t columns, const int32_t *lists,
                  int dense, double *xb)
{
    const int32_t *r = lists, *a = r + rows, *k = a + rows, *b = k + columns, *c = b + columns;
    int64_t p, q;
    for (q = 0; q < columns; ++q) {
        xb[q] = x[b[q]];
    }
    for (p = 0; p < rows; ++p) {
        const double xa = x[a[p]];
        const int32_t *cp = c + p * columns;
        if (dense) {
            dense_row(region + r[p] + k[0], xa, xb, x, cp, columns);
        } else {
            double *row = region + r[p];
            for (q = 0; q < columns; ++q) {
                row[k[q]] = (xa * xb[q]) * x[cp[q]];
            }
        }
    }
}

static void copy_out(double *out, const double *from, size_t n, int stream)
{
#if defined(__SSE2__)
    if (stream) {
        size_t i = 0;
        if (((uintptr_t)out & 15) && n) { /* (outputs are 8-byte aligned: at most one double first) */
            out[0] = from[0];
            i = 1;
        }
        for (; i + 2 <= n; i += 2) {
            _mm_stream_pd(out + i, _mm_loadu_pd(from + i));
        }
        for (; i < n; ++i) {
            out[i] = from[i];
        }
        return;
    }
#endif
    (void)stream;
    memcpy(out, from, n * sizeof(double));
}

/* The runs (first, length; n pairs) of an output of `size` doubles, widened to the 64-byte
 * lines of `out` they touch (clipped to the output) and merged: copied from `from` (whose
 * entries outside the runs are the zeros the output holds there already), so that every line
 * written is written whole (a streamed store of part of a line costs a read of it). */
static void copy_runs(double *out, const double *from, int64_t size, const int32_t *run, int64_t n, int stream)
{
    const int64_t mis = (int64_t)(((uintptr_t)out / sizeof(double)) % 8); /* out[-mis] starts a line */
    int64_t i = 0;
    while (i < n) {
        int64_t lo = run[2 * i], hi = lo + run[2 * i + 1];
        lo -= (lo + mis) % 8;
        hi += (8 - (hi + mis) % 8) % 8;
        for (++i; i < n && run[2 * i] - (run[2 * i] + mis) % 8 <= hi; ++i) {
            const int64_t end = run[2 * i] + run[2 * i + 1];
            const int64_t up = end + (8 - (end + mis) % 8) % 8;
            hi = up > hi ? up : hi;
        }
        lo = lo < 0 ? 0 : lo;
        hi = hi > size ? size : hi;
        copy_out(out + lo, from + lo, (size_t)(hi - lo), stream);
    }
}

/*
 * n_designs designs, values[d * n_rows + r] their value tables.
 * calls[6 c ..]: points, arguments per point, offset of its rows in `arguments`, offset of its
 * outputs in x, offset of its distinct rows in `call_rows` and their number; inputs: n_inputs
 * doubles for every call's arguments (its part at its offset in `arguments`), then room for
 * the widest OUTER block's columns.
 * operations[10 k ..]: operation, target, then ZERO: runs, -, offset of its pairs in `lists`;
 * TERMS: entries, first entry; OUTER: rows, columns, offset of its lists in `lists`, and in
 * field 6 1 if its columns are consecutive; COPY: size, from (in staging), offset of its runs
 * in `lists`, and in field 6 their number. Field 5: base (targets -1, -2); field 7: 1 if `once`;
 * fields 8, 9: the offset in `lists` of the calls the operation reads and their number, or
 * -1 in field 9: run it for every design (a target m >= 0 must have -1).
 * ran: room for n_calls flags (whether each call ran for the current design).
 */
void brakegen_plan_run(size_t n_designs, const double *values, size_t n_rows,
                       size_t n_calls, const brakegen_plan_kernel *kernels, const int64_t *calls,
                       const int32_t *arguments, const int32_t *call_rows, double *inputs, size_t n_inputs,
                       double *x, const double *constants, size_t n_constants, size_t constants_at,
                       size_t n_operations, const int64_t *operations,
                       const int32_t *dst, const int32_t *start, const int32_t *factors, const int32_t *lists,
                       double *staging, double *const *outputs, const int64_t *strides, unsigned char *ran,
                       const unsigned char *kept, int stream, int sparse, int reuse)
{
    size_t d, c, k;
    memcpy(x + constants_at, constants, n_constants * sizeof(double));
    for (d = 0; d < n_designs; ++d) {
        const double *v = values + d * n_rows;
        for (c = 0; c < n_calls; ++c) {
            const int64_t *call = calls + 6 * c;
            double *in = inputs + call[2];
            ran[c] = 0;
            if (d > 0 && reuse && !rows_changed(v, v - n_rows, call_rows + call[4], call[5])) {
                continue; /* the same inputs as the last design's: its outputs in x are still these */
            }
            ran[c] = 1;
            gather(in, v, arguments + call[2], call[0] * call[1]);
            kernels[c]((size_t)call[0], in, x + call[3]);
        }
        for (k = 0; k < n_operations; ++k) {
            const int64_t *op = operations + 10 * k;
            double *region = op[1] == -1 ? x + op[5] : op[1] == -2 ? staging + op[5]
                             : outputs[op[1]] + (int64_t)d * strides[op[1]];
            if (op[7] && d > 0) {
                continue;
            }
            if (d > 0 && reuse && op[9] >= 0) {
                const int32_t *reads = lists + op[8];
                int64_t i, any = 0;
                for (i = 0; i < op[9]; ++i) {
                    any |= ran[reads[i]];
                }
                if (!any) {
                    continue; /* none of its calls ran: what it wrote is still the last design's */
                }
            }
            switch (op[0]) {
            case BRAKEGEN_PLAN_ZERO: {
                const int32_t *run = lists + op[4];
                int64_t i;
                for (i = 0; i < op[2]; ++i) {
                    memset(region + run[2 * i], 0, (size_t)run[2 * i + 1] * sizeof(double));
                }
                break;
            }
            case BRAKEGEN_PLAN_TERMS:
                terms(region, x, op[3], op[2], dst, start, factors);
                break;
            case BRAKEGEN_PLAN_OUTER:
                outer(region, x, op[2], op[3], lists + op[4], op[1] != -1 && op[6], inputs + n_inputs);
                break;
            case BRAKEGEN_PLAN_COPY:
                if (kept && kept[op[1]]) {
                    break; /* the caller's promise: this output holds these numbers already */
                }
                if (sparse) {
                    copy_runs(region, staging + op[3], op[2], lists + op[4], op[6], stream);
                } else {
                    copy_out(region, staging + op[3], (size_t)op[2], stream);
                }
                break;
            default:
                break;
            }
        }
    }
#if defined(__SSE2__)
    if (stream) {
        _mm_sfence(); /* the streamed stores are visible before the caller reads the outputs */
    }
#endif
}
