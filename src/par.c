/* par.c: the ranks of an MPI run, or one rank without MPI (docs/scaling.md). */
#define _GNU_SOURCE /* sched_getaffinity */
#include "par.h"

#include <sched.h>

#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clock.h"

int par_cores(void)
{
    cpu_set_t cs;
    CPU_ZERO(&cs);
    return sched_getaffinity(0, sizeof cs, &cs) == 0 ? CPU_COUNT(&cs) : 0;
}

void par_split_rows(const size_t *row_start, int nrows, int R, int *row0)
{
    size_t n = row_start[nrows];
    int k = 0;
    for (int r = 0; r <= R; r++) {
        size_t target = (size_t)((double)n * r / R);
        while (k < nrows && row_start[k] < target)
            k++;
        row0[r] = r == R ? nrows : k;
    }
}

#ifdef RUPERT_MPI
#include <mpi.h>

static int joined, rank_, size_ = 1;

void par_init(int *argc, char ***argv)
{
    if (!getenv("OMPI_COMM_WORLD_SIZE") && !getenv("PMI_SIZE") && !getenv("PMIX_RANK"))
        return;
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    joined = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

void par_finalize(void)
{
    if (!joined)
        return;
    /* A barrier that sleeps: MPI's own would spin while rank 0 finishes its outputs. */
    MPI_Request rq;
    MPI_Ibarrier(MPI_COMM_WORLD, &rq);
    for (int done = 0;;) {
        MPI_Test(&rq, &done, MPI_STATUS_IGNORE);
        if (done)
            break;
        struct timespec ts = {0, 2000000};
        nanosleep(&ts, NULL);
    }
    MPI_Finalize();
    joined = 0;
}

void par_abort(int status)
{
    if (joined && size_ > 1)
        MPI_Abort(MPI_COMM_WORLD, status);
    exit(status);
}

int par_rank(void) { return rank_; }
int par_size(void) { return size_; }

void par_barrier(void)
{
    if (size_ > 1)
        MPI_Barrier(MPI_COMM_WORLD);
}

bool par_any(bool v)
{
    int x = v, y = x;
    if (size_ > 1)
        MPI_Allreduce(&x, &y, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD);
    return y != 0;
}

int par_max_int(int v)
{
    int y = v;
    if (size_ > 1)
        MPI_Allreduce(&v, &y, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return y;
}

int par_bcast_int(int v)
{
    if (size_ > 1)
        MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return v;
}

int par_first_best(double v, bool largest)
{
    if (size_ < 2)
        return 0;
    double *all = malloc((size_t)size_ * sizeof *all);
    if (!all)
        par_abort(1);
    MPI_Allgather(&v, 1, MPI_DOUBLE, all, 1, MPI_DOUBLE, MPI_COMM_WORLD);
    int best = 0;
    for (int r = 1; r < size_; r++)
        if (largest ? all[r] > all[best] : all[r] < all[best])
            best = r;
    free(all);
    return best;
}

void par_bcast_bytes(void *buf, size_t bytes, int root)
{
    if (size_ > 1)
        MPI_Bcast(buf, (int)bytes, MPI_BYTE, root, MPI_COMM_WORLD);
}

bool par_allgather(const double *mine, size_t n, double **out, size_t *cap, size_t *counts)
{
    int R = size_, c = (int)n;
    int *cnt = malloc(2 * (size_t)R * sizeof *cnt);
    if (!cnt)
        return false;
    int *dsp = cnt + R;
    if (R > 1)
        MPI_Allgather(&c, 1, MPI_INT, cnt, 1, MPI_INT, MPI_COMM_WORLD);
    else
        cnt[0] = c;
    size_t total = 0;
    for (int r = 0; r < R; r++) {
        dsp[r] = (int)total;
        counts[r] = (size_t)cnt[r];
        total += (size_t)cnt[r];
    }
    if (total > *cap || !*out) {
        size_t nc = total > 64 ? total : 64;
        double *p = realloc(*out, nc * sizeof *p);
        if (!p) {
            free(cnt);
            return false;
        }
        *out = p, *cap = nc;
    }
    if (R > 1)
        MPI_Allgatherv(mine, c, MPI_DOUBLE, *out, cnt, dsp, MPI_DOUBLE, MPI_COMM_WORLD);
    else if (n)
        memcpy(*out, mine, n * sizeof *mine);
    free(cnt);
    return true;
}

/* Counts and displacements of blocks lo[r] .. lo[r+1] (int: MPI's counts). */
static void blocks(const size_t *lo, int *cnt, int *dsp)
{
    for (int r = 0; r < size_; r++)
        cnt[r] = (int)(lo[r + 1] - lo[r]), dsp[r] = (int)lo[r];
}

void par_allgather_inplace(double *a, const size_t *lo)
{
    if (size_ < 2)
        return;
    int cnt[size_], dsp[size_];
    blocks(lo, cnt, dsp);
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, a, cnt, dsp, MPI_DOUBLE, MPI_COMM_WORLD);
}

void par_halo(double *const *arrs, int narr, const size_t send_dn[2], const size_t recv_dn[2],
              const size_t send_up[2], const size_t recv_up[2])
{
    if (size_ < 2)
        return;
    MPI_Request rq[4 * 8];
    int nr = 0;
    for (int k = 0; k < narr && k < 8; k++) {
        double *a = arrs[k];
        if (rank_ > 0) {
            MPI_Irecv(a + recv_dn[0], (int)(recv_dn[1] - recv_dn[0]), MPI_DOUBLE, rank_ - 1, 2 * k,
                      MPI_COMM_WORLD, &rq[nr++]);
            MPI_Isend(a + send_dn[0], (int)(send_dn[1] - send_dn[0]), MPI_DOUBLE, rank_ - 1, 2 * k + 1,
                      MPI_COMM_WORLD, &rq[nr++]);
        }
        if (rank_ < size_ - 1) {
            MPI_Irecv(a + recv_up[0], (int)(recv_up[1] - recv_up[0]), MPI_DOUBLE, rank_ + 1, 2 * k + 1,
                      MPI_COMM_WORLD, &rq[nr++]);
            MPI_Isend(a + send_up[0], (int)(send_up[1] - send_up[0]), MPI_DOUBLE, rank_ + 1, 2 * k,
                      MPI_COMM_WORLD, &rq[nr++]);
        }
    }
    MPI_Waitall(nr, rq, MPI_STATUSES_IGNORE);
}

/* par_reduce_f32's combination, for MPI's callback (only the main thread calls MPI). */
static void (*reduce_f32_fn)(const float *in, float *inout, size_t n);

static void reduce_f32_op(void *in, void *inout, int *len, MPI_Datatype *type)
{
    (void)type;
    reduce_f32_fn(in, inout, (size_t)*len);
}

void par_reduce_f32(float *a, size_t n, void (*combine)(const float *in, float *inout, size_t n))
{
    if (size_ < 2)
        return;
    MPI_Op op;
    reduce_f32_fn = combine;
    MPI_Op_create(reduce_f32_op, 0, &op); /* not commutative: MPI combines in rank order */
    /* in pieces of at most 2^30 floats: MPI's counts are int */
    for (size_t o = 0; o < n; o += (size_t)1 << 30) {
        int c = (int)(n - o < ((size_t)1 << 30) ? n - o : (size_t)1 << 30);
        MPI_Reduce(rank_ == 0 ? MPI_IN_PLACE : a + o, a + o, c, MPI_FLOAT, op, 0, MPI_COMM_WORLD);
    }
    MPI_Op_free(&op);
}

void par_exchange(double *const *arrs, int narr, const size_t *lo, const size_t (*need)[2])
{
    if (size_ < 2)
        return;
    int nmax = 4 * (size_ - 1) * narr, nr = 0;
    MPI_Request *rq = malloc((size_t)(nmax > 0 ? nmax : 1) * sizeof *rq);
    if (!rq)
        par_abort(1);
    const size_t mine0 = lo[rank_], mine1 = lo[rank_ + 1];
    for (int k = 0; k < narr; k++)
        for (int q = 0; q < size_; q++) {
            if (q == rank_)
                continue;
            /* what q owns of my need, and what q needs of my block */
            size_t r0 = need[rank_][0] > lo[q] ? need[rank_][0] : lo[q];
            size_t r1 = need[rank_][1] < lo[q + 1] ? need[rank_][1] : lo[q + 1];
            size_t s0 = need[q][0] > mine0 ? need[q][0] : mine0;
            size_t s1 = need[q][1] < mine1 ? need[q][1] : mine1;
            if (r1 > r0)
                MPI_Irecv(arrs[k] + r0, (int)(r1 - r0), MPI_DOUBLE, q, k, MPI_COMM_WORLD, &rq[nr++]);
            if (s1 > s0)
                MPI_Isend(arrs[k] + s0, (int)(s1 - s0), MPI_DOUBLE, q, k, MPI_COMM_WORLD, &rq[nr++]);
        }
    MPI_Waitall(nr, rq, MPI_STATUSES_IGNORE);
    free(rq);
}

double par_seconds(void) { return joined ? MPI_Wtime() : clock_seconds(); }

#else /* one rank, no MPI */

void par_init(int *argc, char ***argv) {}
void par_finalize(void) {}
void par_abort(int status) { exit(status); }
int par_rank(void) { return 0; }
int par_size(void) { return 1; }
void par_barrier(void) {}
bool par_any(bool v) { return v; }
int par_max_int(int v) { return v; }
int par_bcast_int(int v) { return v; }
int par_first_best(double v, bool largest) { return 0; }
void par_bcast_bytes(void *buf, size_t bytes, int root) {}

bool par_allgather(const double *mine, size_t n, double **out, size_t *cap, size_t *counts)
{
    if (n > *cap || !*out) {
        size_t nc = n > 64 ? n : 64;
        double *p = realloc(*out, nc * sizeof *p);
        if (!p)
            return false;
        *out = p, *cap = nc;
    }
    if (n)
        memcpy(*out, mine, n * sizeof *mine);
    counts[0] = n;
    return true;
}

void par_allgather_inplace(double *a, const size_t *lo) {}
void par_exchange(double *const *arrs, int narr, const size_t *lo, const size_t (*need)[2]) {}
void par_halo(double *const *arrs, int narr, const size_t send_dn[2], const size_t recv_dn[2],
              const size_t send_up[2], const size_t recv_up[2])
{
}
void par_reduce_f32(float *a, size_t n, void (*combine)(const float *in, float *inout, size_t n)) {}
double par_seconds(void) { return clock_seconds(); }

#endif
