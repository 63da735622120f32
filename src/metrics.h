/* metrics.h: accuracy measures of a finished run folder that need its HDF5 data (the closed-
 * form disk error, measured wave-front speeds, the directions of cracks near the hole), for
 * convergence and mesh-independence studies (docs/accuracy.md).
 *
 * Every function reads RUN_DIR/static.h5 or RUN_DIR/run.h5 (positions in the plate frame,
 * metres from the plate centre, which is also the impact point) and the resolved scene
 * stored in it; results come back in small structs whose unmeasurable fields are NaN.
 */
#ifndef RUPERT_METRICS_H
#define RUPERT_METRICS_H

#include <stdbool.h>
#include <stddef.h>

#include "error.h"

/* The static residual stress against the classical disk solution plus the lattice's
 * uniform shift at the disk's mean eigenstrain (docs/model.md §3b).  Exact for any profile
 * on a disk; the shipped check scenes use `power` with m = 2 (e = e0 (r/b)^2) and `uniform`. */
typedef struct metrics_disk {
    double centre;      /* largest |sigma_ab - exact_ab| at the centre node / |exact sigma_rr(0)| */
    double ring;        /* |mean - exact mean| of the hoop stress on the ring b-2.5a < r <= b-1.5a,
                           over |exact mean| */
    double rim;         /* the same for the rim nodes (those missing a bond) */
    double rms;         /* rms over nodes with r <= b - 3a of the tensor error (Frobenius), over
                           |exact sigma_rr(0)|: the interior error in one number */
    double sigma0_Pa;   /* exact sigma_rr = sigma_tt at the centre, Pa */
    size_t nring, nrim;
} metrics_disk;

/* Fills m from RUN_DIR/static.h5.  A scene that is not a disk gives ERR_SCENE_INCONSISTENT
 * (the closed form does not apply); a missing file ERR_IO or ERR_HDF5. */
err_code metrics_disk_error(const char *run_dir, metrics_disk *m, err_t *e);

/* P and S front speeds measured from the velocity snapshots of RUN_DIR/run.h5.  At each
 * snapshot the divergence and the curl of the velocity are evaluated at every node with six
 * intact bonds (least squares over its bonds); the front radius in each of 36 sectors
 * about the impact point is the largest radius where |div v| (P) or |curl v| (S) exceeds
 * thresh times that snapshot's largest value, and the snapshot's front is the median over
 * sectors.  The speed is the least-squares slope of front radius against time over the
 * snapshots whose front lies between r_min (beyond the hole) and 0.85 of the half plate
 * (before it reaches an edge). */
typedef struct metrics_waves {
    double cP, cS;            /* measured speeds, m/s (NaN: fewer than 3 usable snapshots) */
    double cl, cs, cr;        /* the material's speeds, m/s */
    int nP, nS;               /* snapshots in each fit */
    double rP_fit_rms, rS_fit_rms; /* rms misfit of the lines, m */
} metrics_waves;

typedef struct metrics_waves_opts {
    double thresh;            /* fraction of the snapshot's largest |div| or |curl| (1e-2) */
    double r_min;             /* m; 0: the hole radius + 4 a */
} metrics_waves_opts;

err_code metrics_waves_measure(const char *run_dir, const metrics_waves_opts *o, metrics_waves *m,
                               err_t *e);

/* Directions of the cracks near the hole, from the break log: the polar angle phi of every
 * broken bond's midpoint with r_min < r < r_max about the impact point.  Radial cracks that
 * follow the lattice put phi on the lattice's 60-degree directions (bond rows at 0 mod 60
 * or the zigzag rows at 30 mod 60 relative to lattice.angle), so the six-fold moment
 * c6 = mean cos 6 (phi - angle) is near +1 or -1 for lattice-bound paths and near 0, within
 * about 1/sqrt(number of cracks), for paths that ignore the lattice. */
#define METRICS_ANGLE_BINS 12 /* 5-degree bins of (phi - angle) mod 60 */
typedef struct metrics_cracks {
    size_t n;                 /* broken bonds counted */
    double c6, s6;            /* mean cos and sin of 6 (phi - angle) */
    double r6;                /* hypot(c6, s6) */
    double c4;                /* mean cos 4 phi: alignment with the square plate's axes */
    double hist[METRICS_ANGLE_BINS]; /* fraction of the bonds per bin, bin k = [5k, 5k+5) deg */
    double angle_deg;         /* the run's lattice.angle */
} metrics_cracks;

/* r_min <= 0: the hole radius + 2 a. */
err_code metrics_crack_angles(const char *run_dir, double r_min, double r_max, metrics_cracks *m,
                              err_t *e);

#endif
