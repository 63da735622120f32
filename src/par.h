/* par.h: the ranks of an MPI run (docs/scaling.md).
 *
 * One binary for any number of ranks: started by mpirun (or any launcher that sets the
 * ranks' environment), rupert joins MPI; started alone, or built without MPI
 * (-DRUPERT_MPI=OFF), it is one rank and nothing here sends a message.  Only the main
 * thread calls MPI (MPI_THREAD_FUNNELED); OpenMP threads run inside each rank.
 */
#ifndef RUPERT_PAR_H
#define RUPERT_PAR_H

#include <stdbool.h>
#include <stddef.h>

/* Joins MPI when a launcher started this process (OMPI_COMM_WORLD_SIZE, PMI_SIZE or
 * PMIX_RANK in the environment); else, and in a build without MPI, one rank. */
void par_init(int *argc, char ***argv);
/* Leaves MPI (a no-op for one rank).  The ranks that finish first wait without spinning, so
 * that rank 0's analysis and frames after the dynamic stage keep the cores. */
void par_finalize(void);
/* Ends every rank at once, with this exit status (after an error one rank cannot share). */
void par_abort(int status);

int par_rank(void);
int par_size(void);
static inline bool par_root(void) { return par_rank() == 0; }

void par_barrier(void);
/* Whether v is true on any rank. */
bool par_any(bool v);
/* The largest of v over the ranks. */
int par_max_int(int v);
/* Rank 0's v on every rank. */
int par_bcast_int(int v);

/* The rank with the largest v (smallest with !largest), the lowest such rank on ties: with
 * each rank's best of its own rows, the first best of the plate in row order, as one rank's
 * scan with a strict comparison finds it. */
int par_first_best(double v, bool largest);
/* Rank root's bytes of buf on every rank. */
void par_bcast_bytes(void *buf, size_t bytes, int root);

/* Every rank's n doubles (n may differ per rank), concatenated in rank order into *out
 * (grown with realloc as needed, capacity *cap doubles); counts[r] gets rank r's n
 * (counts holds par_size() entries).  Returns false when out of memory. */
bool par_allgather(const double *mine, size_t n, double **out, size_t *cap, size_t *counts);
/* The same with every rank's block already in place in a: rank r's is a[lo[r] .. lo[r+1])
 * (lo holds par_size() + 1 offsets); afterwards every rank has every block. */
void par_allgather_inplace(double *a, const size_t *lo);

/* Rank 0 receives in a the combination of every rank's n floats of a: combine(in, inout, n)
 * merges in into inout element by element, and is applied in rank order (for a
 * combination whose result does not depend on the order, as a selection, any split of the
 * data over the ranks then gives the same bits).  The other ranks' a is unchanged. */
void par_reduce_f32(float *a, size_t n, void (*combine)(const float *in, float *inout, size_t n));

/* One halo exchange of array a: with the rank below (rank - 1) this rank sends
 * a[send_dn[0] .. send_dn[1]) and receives a[recv_dn[0] .. recv_dn[1]); with the rank above
 * the same with send_up and recv_up.  Empty ranges (and missing neighbours) send nothing.
 * Each of the narr arrays of arrs is exchanged; the messages run at once (Isend/Irecv). */
void par_halo(double *const *arrs, int narr, const size_t send_dn[2], const size_t recv_dn[2],
              const size_t send_up[2], const size_t recv_up[2]);

/* The rows of each rank: rank r's are [row0[r], row0[r + 1]), starting at the first row
 * whose first node is at or past r n / R (about equal node counts).  row_start holds
 * nrows + 1 offsets; row0 holds R + 1 entries. */
void par_split_rows(const size_t *row_start, int nrows, int R, int *row0);

/* The exchange of ranges of arrays that every rank holds whole: rank r owns the block
 * a[lo[r] .. lo[r + 1]) (lo: par_size() + 1 offsets) and needs a[need[r][0] .. need[r][1]),
 * which may reach into other ranks' blocks.  Each rank sends every other rank the part of
 * its own block that that rank needs, and receives the parts of its need that others own.
 * Each of the narr arrays of arrs is exchanged; the messages run at once (Isend/Irecv). */
void par_exchange(double *const *arrs, int narr, const size_t *lo, const size_t (*need)[2]);

/* The cores this process may run on (its affinity mask; 0 when unknown).  mpirun binds each
 * rank to one core by default when there are as many cores as ranks. */
int par_cores(void);

/* Seconds on MPI's clock (or the monotonic clock). */
double par_seconds(void);

#endif
