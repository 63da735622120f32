/* prestress.h: the static stage, the residually stressed plate (docs/model.md §3-4). */
#ifndef RUPERT_PRESTRESS_H
#define RUPERT_PRESTRESS_H

#include <signal.h>
#include <stdbool.h>

#include "derive.h"
#include "field.h"
#include "lattice.h"
#include "material.h"
#include "scene.h"
#include "solve.h"

typedef struct prestress_t {
    size_t n;
    /* The per-node fields below are arrays of the plate's n nodes of which only nodes
     * [lo, hi) are held (window.h; docs/scaling.md, Memory per rank): the whole plate, or,
     * split over the ranks (prestress_solve_ranks), this rank's rows [k0, k1), two halo rows
     * either side and the dynamic state's padding beyond them.  The displacement, T and e
     * are exact on all of [lo, hi); the stresses on the own rows. */
    size_t lo, hi;
    int k0, k1;                /* this rank's rows */
    int ranks;                 /* 1, or the ranks the fields are split over */
    int *row0;                 /* split: ranks + 1 entries, each rank's first row */
    double *ux, *uy;           /* equilibrium displacement, m (computational frame) */
    double *T, *e;             /* T*_i = 2 (lambda + mu) e_i (Pa) and e_i */
    double *sxx, *syy, *sxy;   /* residual stress, Pa (computational frame) */
    float *smax, *smin, *angle;/* principal residual stresses (Pa), angle to the plate x axis */
    field_extremes ext;        /* extremes (positions in the computational frame) */
    double bond_strain_max;    /* largest max-principal total bond strain */
    double bond_strain_max_elastic; /* the same for the elastic strain */
    size_t bond_strain_max_bond;
    solve_stats stats;         /* of the solve (or of the cached solve) */
    bool from_cache;
    char cache_path[1024];
    double U, U_spring;        /* stored and spring energy of the static state, J/m */
    bool loaded;               /* a boundary section loaded the static stage */
    double reaction[4][2];     /* the force of each edge's grip or traction on the plate,
                                * N/m, plate frame (top, bottom, left, right; boundary.h) */
} prestress_t;

/* Key of everything the static solution depends on (material, plate, lattice, profile,
 * solver and tolerance), as 16 hex digits. */
void prestress_cache_key(const scene_t *s, char key[17]);

/* Solves the static stage of the scene on the (intact) lattice.  cache_dir: where solutions
 * are kept and looked up (NULL: no cache).  stop (may be NULL): when *stop becomes non-zero
 * the solve ends with ERR_INTERRUPTED.  Everything is owned by ps; prestress_free. */
err_code prestress_solve(const scene_t *s, const lattice_t *lat, const material_props *mp,
                         const char *cache_dir, const volatile sig_atomic_t *stop, prestress_t *ps,
                         err_t *e);
/* The same, with split: every rank of an MPI run calls it with the same arguments, the
 * multigrid solve is split over their rows (solve_opts.split, docs/scaling.md) and, when
 * the solve splits its fine level (solve_split_ranks) and no boundary section loads the
 * plate, so are the fields: each rank holds its rows and halos only (lo, hi above).  With
 * the cache, rank 0 looks it up and says whether it found the solution; then every rank
 * reads its part of it.  The extremes, the largest bond strains and the energies are the
 * plate's on every rank, and every number the one-rank answer bit for bit. */
err_code prestress_solve_ranks(const scene_t *s, const lattice_t *lat, const material_props *mp,
                               const char *cache_dir, const volatile sig_atomic_t *stop, bool split,
                               prestress_t *ps, err_t *e);
void prestress_free(prestress_t *ps);
/* Frees the per-node fields (displacement, T, e, stresses) and keeps the rest (extremes,
 * energies, solver statistics): what a run still reports once the dynamic stage holds its
 * own copies. */
void prestress_free_fields(prestress_t *ps);
/* Frees the stress fields only (sxx, syy, sxy and the principal stresses), once static.h5 is
 * written: the dynamic stage starts from the displacement, T and e. */
void prestress_free_stresses(prestress_t *ps);

/* Writes static.h5 (positions, displacement, residual stress tensor and principal values,
 * eigenstrain, bonds with states, the scene and its derived constants as attributes, as
 * snap_write_scene writes them) at path.  Every rank of an MPI run calls it: fields split
 * over the ranks are written by each rank for its own rows; whole ones by rank 0 alone. */
err_code prestress_write(const prestress_t *ps, const scene_t *s, const lattice_t *lat,
                         const derived_t *d, const char *scene_yaml, const char *path, err_t *e);

#endif
