/* metrics.c: accuracy measures of a run folder read from its HDF5 files (docs/accuracy.md). */
#include "metrics.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "eigen.h"
#include "material.h"
#include "scene.h"
#include "snap.h"

static int cmp_double(const void *p, const void *q)
{
    double a = *(const double *)p, b = *(const double *)q;
    return (a > b) - (a < b);
}

/* The resolved scene stored in an HDF5 file. */
static err_code file_scene(const char *h5, scene_t *s, material_props *mp, err_t *e)
{
    err_code rc = snap_read_scene(h5, s, e);
    if (rc == ERR_OK && mp)
        rc = material_derive(&s->material, mp, e);
    return rc;
}

/* A whole 1-D dataset, malloc'ed. */
static err_code read_all(const char *h5, const char *dset, snap_type t, size_t elem, void **buf,
                         size_t *n, err_t *e)
{
    err_code rc = snap_dataset_length(h5, dset, n, e);
    if (rc)
        return rc;
    *buf = malloc((*n ? *n : 1) * elem);
    if (!*buf)
        return err_set(e, ERR_NOMEM, "no memory for %s of %s", dset, h5);
    rc = snap_read(h5, dset, t, *buf, *n, e);
    if (rc) {
        free(*buf);
        *buf = NULL;
    }
    return rc;
}

/* --- the disk closed form ------------------------------------------------------------- */

err_code metrics_disk_error(const char *run_dir, metrics_disk *m, err_t *e)
{
    memset(m, 0, sizeof *m);
    m->centre = m->ring = m->rim = m->rms = NAN;
    char h5[1100];
    snprintf(h5, sizeof h5, "%s/static.h5", run_dir);
    scene_t s;
    material_props mp;
    err_code rc = file_scene(h5, &s, &mp, e);
    if (rc)
        return rc;
    if (s.plate.shape != PLATE_DISK)
        return err_set(e, ERR_SCENE_INCONSISTENT, "%s: the closed-form disk error needs a disk plate", run_dir);
    double *x = NULL, *y = NULL, *sxx = NULL, *syy = NULL, *sxy = NULL;
    int64_t *bi = NULL;
    size_t n = 0, n2, nb;
    if ((rc = read_all(h5, "lattice/x", SNAP_F64, sizeof(double), (void **)&x, &n, e)) ||
        (rc = read_all(h5, "lattice/y", SNAP_F64, sizeof(double), (void **)&y, &n2, e)) ||
        (rc = read_all(h5, "static/sxx", SNAP_F64, sizeof(double), (void **)&sxx, &n2, e)) ||
        (rc = read_all(h5, "static/syy", SNAP_F64, sizeof(double), (void **)&syy, &n2, e)) ||
        (rc = read_all(h5, "static/sxy", SNAP_F64, sizeof(double), (void **)&sxy, &n2, e)) ||
        (rc = read_all(h5, "lattice/bond_i", SNAP_I64, sizeof(int64_t), (void **)&bi, &nb, e)))
        goto done;
    if (nb != 3 * n) {
        rc = err_set(e, ERR_HDF5, "%s: %zu bond slots for %zu nodes", h5, nb, n);
        goto done;
    }
    /* A node with all six bonds present is interior; one bond slot per direction k = 0..2
     * is stored at the node and directions 3..5 at the neighbour, so count both ends. */
    uint8_t *deg = calloc(n, 1);
    int64_t *bj = NULL;
    size_t nb2;
    if (!deg || (rc = read_all(h5, "lattice/bond_j", SNAP_I64, sizeof(int64_t), (void **)&bj, &nb2, e))) {
        free(deg);
        if (!rc)
            rc = err_set(e, ERR_NOMEM, "no memory");
        goto done;
    }
    for (size_t b = 0; b < nb; b++)
        if (bi[b] >= 0 && bj[b] >= 0)
            deg[bi[b]]++, deg[bj[b]]++;
    free(bj);

    /* Classical disk (docs/model.md §3b) in 2D constants, for any e(r):
     * sigma_r = 2 mu beta [e_mean/2 - F/r^2], sigma_t = 2 mu beta [e_mean/2 + F/r^2 - e],
     * F(r) = int_0^r e s ds, plus the uniform shift -2 (l + mu) kappa e_mean / (2 (l + mu) + kappa).
     * F is tabulated by Simpson's rule, fine enough that its error is far below the lattice's. */
    double b = 0.5 * s.plate.size;
    eigen_profile p = eigen_profile_of(&s);
    enum { NT = 4096 };
    double F[NT + 1];
    double hgrid = b / NT;
    F[0] = 0.0;
    for (int k = 0; k < NT; k++) {
        double r0 = k * hgrid, r1 = r0 + 0.5 * hgrid, r2 = r0 + hgrid;
        F[k + 1] = F[k] + hgrid / 6.0 * (p.fn(&p, r0) * r0 + 4.0 * p.fn(&p, r1) * r1 + p.fn(&p, r2) * r2);
    }
    double lam = mp.lambda, mu = mp.mu, kap = mp.kappa;
    double beta = 2.0 * (lam + mu) / (lam + 2.0 * mu);
    double emean = 2.0 * F[NT] / (b * b);
    double shift = -2.0 * (lam + mu) * kap * emean / (2.0 * (lam + mu) + kap);
    double c2 = 2.0 * mu * beta;
    double e0c = p.fn(&p, 0.0);
    /* F(r)/r^2 -> e(0)/2 as r -> 0 */
    m->sigma0_Pa = c2 * (0.5 * emean - 0.5 * e0c) + shift;
    double a = s.lattice.a, sref = fabs(m->sigma0_Pa);
    size_t ic = 0;
    double rc0 = INFINITY, rs = 0, rr = 0, ms = 0, mr = 0, sq = 0;
    size_t nin = 0;
    for (size_t i = 0; i < n; i++) {
        double r = hypot(x[i], y[i]);
        if (r < rc0)
            rc0 = r, ic = i;
        if (r == 0.0)
            continue;
        double t = fmin(r / hgrid, (double)NT);
        int k = (int)t;
        if (k >= NT)
            k = NT - 1;
        double Fr = F[k] + (t - k) * (F[k + 1] - F[k]);
        double srx = c2 * (0.5 * emean - Fr / (r * r)) + shift;
        double stx = c2 * (0.5 * emean + Fr / (r * r) - p.fn(&p, r)) + shift;
        double c = x[i] / r, sn = y[i] / r;
        double stt = sxx[i] * sn * sn + syy[i] * c * c - 2.0 * sxy[i] * sn * c;
        double srr = sxx[i] * c * c + syy[i] * sn * sn + 2.0 * sxy[i] * sn * c;
        double srt = (syy[i] - sxx[i]) * sn * c + sxy[i] * (c * c - sn * sn);
        if (r > b - 2.5 * a && r <= b - 1.5 * a)
            rs += stt, rr += stx, m->nring++;
        if (deg[i] < 6)
            ms += stt, mr += stx, m->nrim++;
        if (r <= b - 3.0 * a) {
            double dr = srr - srx, dt = stt - stx;
            sq += dr * dr + dt * dt + 2.0 * srt * srt;
            nin++;
        }
    }
    free(deg);
    m->centre = fmax(fmax(fabs(sxx[ic] - m->sigma0_Pa), fabs(syy[ic] - m->sigma0_Pa)), fabs(sxy[ic])) / sref;
    m->ring = m->nring ? fabs(rs - rr) / fabs(rr) : NAN;
    m->rim = m->nrim ? fabs(ms - mr) / fabs(mr) : NAN;
    m->rms = nin ? sqrt(sq / (double)nin) / sref : NAN;
done:
    free(x), free(y), free(sxx), free(syy), free(sxy), free(bi);
    return rc;
}

/* --- wave fronts ------------------------------------------------------------------------ */

enum { NSECT = 36 };

/* Median over sectors of the largest radius where |f| > thr; NaN when fewer than half the
 * sectors see the front. */
static double front_radius(const double *f, const double *r, const double *phi, const uint8_t *ok,
                           size_t n, double thr)
{
    double rmax[NSECT];
    for (int k = 0; k < NSECT; k++)
        rmax[k] = -1.0;
    for (size_t i = 0; i < n; i++) {
        if (!ok[i] || !(fabs(f[i]) > thr))
            continue;
        int k = (int)((phi[i] + M_PI) / (2.0 * M_PI) * NSECT);
        k = k < 0 ? 0 : k >= NSECT ? NSECT - 1 : k;
        if (r[i] > rmax[k])
            rmax[k] = r[i];
    }
    int seen = 0;
    double v[NSECT];
    for (int k = 0; k < NSECT; k++)
        if (rmax[k] >= 0.0)
            v[seen++] = rmax[k];
    if (seen < NSECT / 2)
        return NAN;
    /* sectors that never saw the front count as radius 0 */
    for (int k = seen; k < NSECT; k++)
        v[k] = 0.0;
    qsort(v, NSECT, sizeof v[0], cmp_double);
    return 0.5 * (v[NSECT / 2 - 1] + v[NSECT / 2]);
}

/* Least-squares slope of r against t; the rms misfit in *rms. */
static double fit_slope(const double *t, const double *r, int n, double *rms)
{
    if (n < 3) {
        *rms = NAN;
        return NAN;
    }
    double st = 0, sr = 0, stt = 0, str = 0;
    for (int k = 0; k < n; k++)
        st += t[k], sr += r[k], stt += t[k] * t[k], str += t[k] * r[k];
    double d = n * stt - st * st;
    double slope = (n * str - st * sr) / d, icpt = (sr - slope * st) / n;
    double q = 0;
    for (int k = 0; k < n; k++) {
        double dr = r[k] - (icpt + slope * t[k]);
        q += dr * dr;
    }
    *rms = sqrt(q / n);
    return slope;
}

err_code metrics_waves_measure(const char *run_dir, const metrics_waves_opts *o, metrics_waves *m,
                               err_t *e)
{
    memset(m, 0, sizeof *m);
    m->cP = m->cS = m->rP_fit_rms = m->rS_fit_rms = NAN;
    char h5[1100];
    snprintf(h5, sizeof h5, "%s/run.h5", run_dir);
    scene_t s;
    material_props mp;
    err_code rc = file_scene(h5, &s, &mp, e);
    if (rc)
        return rc;
    m->cl = mp.cl, m->cs = mp.cs, m->cr = mp.cr;
    double thresh = o && o->thresh > 0 ? o->thresh : 1e-2;
    double a = s.lattice.a;
    double r_min = o && o->r_min > 0 ? o->r_min : 0.5 * s.impact.hole_diameter + 4.0 * a;
    double r_lim = 0.85 * 0.5 * s.plate.size;

    double *x = NULL, *y = NULL, *r = NULL, *phi = NULL, *vx = NULL, *vy = NULL, *dv = NULL, *cv = NULL;
    int64_t *bi = NULL, *bj = NULL;
    uint8_t *st = NULL, *full = NULL;
    snap_info *snaps = NULL;
    double *tP = NULL, *rP = NULL, *tS = NULL, *rS = NULL;
    size_t n = 0, n2, nb = 0, nsnap = 0;
    if ((rc = read_all(h5, "lattice/x", SNAP_F64, sizeof(double), (void **)&x, &n, e)) ||
        (rc = read_all(h5, "lattice/y", SNAP_F64, sizeof(double), (void **)&y, &n2, e)) ||
        (rc = read_all(h5, "lattice/bond_i", SNAP_I64, sizeof(int64_t), (void **)&bi, &nb, e)) ||
        (rc = read_all(h5, "lattice/bond_j", SNAP_I64, sizeof(int64_t), (void **)&bj, &n2, e)) ||
        (rc = snap_list(h5, &snaps, &nsnap, e)))
        goto done;
    r = malloc(n * sizeof *r), phi = malloc(n * sizeof *phi), vx = malloc(n * sizeof *vx);
    vy = malloc(n * sizeof *vy), dv = malloc(n * sizeof *dv), cv = malloc(n * sizeof *cv);
    st = malloc(nb ? nb : 1), full = malloc(n);
    tP = malloc((nsnap + 1) * sizeof *tP), rP = malloc((nsnap + 1) * sizeof *rP);
    tS = malloc((nsnap + 1) * sizeof *tS), rS = malloc((nsnap + 1) * sizeof *rS);
    if (!r || !phi || !vx || !vy || !dv || !cv || !st || !full || !tP || !rP || !tS || !rS) {
        rc = err_set(e, ERR_NOMEM, "no memory for the wave-front measure of %s", h5);
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        r[i] = hypot(x[i], y[i]), phi[i] = atan2(y[i], x[i]);
    for (size_t k = 0; k < nsnap; k++) {
        if (snaps[k].step == 0)
            continue;
        if ((rc = snap_read_field(h5, snaps[k].step, "vx", vx, n, e)) ||
            (rc = snap_read_field(h5, snaps[k].step, "vy", vy, n, e)) ||
            (rc = snap_read_field(h5, snaps[k].step, "bond_state", st, nb, e)))
            goto done;
        /* grad v = (1/(3a)) sum_j (v_j - v_i) (x) r_ij at a node with its six bonds
         * (sum_j r r = 3 I there); bonds are visited once and added to both ends. */
        memset(full, 0, n);
        memset(dv, 0, n * sizeof *dv);
        memset(cv, 0, n * sizeof *cv);
        for (size_t b = 0; b < nb; b++) {
            if (bi[b] < 0 || bj[b] < 0 || st[b] != BOND_INTACT)
                continue;
            size_t i = (size_t)bi[b], j = (size_t)bj[b];
            double rx = (x[j] - x[i]) / a, ry = (y[j] - y[i]) / a;
            double dx = vx[j] - vx[i], dy = vy[j] - vy[i];
            /* div: dx rx + dy ry; curl: dy rx - dx ry; both even in the bond's sense */
            double d = dx * rx + dy * ry, c = dy * rx - dx * ry;
            dv[i] += d, dv[j] += d, cv[i] += c, cv[j] += c;
            full[i]++, full[j]++;
        }
        double dmax = 0, cmax = 0;
        for (size_t i = 0; i < n; i++) {
            full[i] = full[i] == 6 && r[i] >= r_min;
            if (full[i]) {
                dmax = fmax(dmax, fabs(dv[i]));
                cmax = fmax(cmax, fabs(cv[i]));
            }
        }
        if (dmax > 0) {
            double f = front_radius(dv, r, phi, full, n, thresh * dmax);
            if (f > r_min && f < r_lim)
                tP[m->nP] = snaps[k].t, rP[m->nP++] = f;
        }
        if (cmax > 0) {
            double f = front_radius(cv, r, phi, full, n, thresh * cmax);
            if (f > r_min && f < r_lim)
                tS[m->nS] = snaps[k].t, rS[m->nS++] = f;
        }
    }
    m->cP = fit_slope(tP, rP, m->nP, &m->rP_fit_rms);
    m->cS = fit_slope(tS, rS, m->nS, &m->rS_fit_rms);
done:
    free(x), free(y), free(r), free(phi), free(vx), free(vy), free(dv), free(cv);
    free(bi), free(bj), free(st), free(full), free(snaps), free(tP), free(rP), free(tS), free(rS);
    return rc;
}

/* --- crack directions --------------------------------------------------------------------- */

err_code metrics_crack_angles(const char *run_dir, double r_min, double r_max, metrics_cracks *m,
                              err_t *e)
{
    memset(m, 0, sizeof *m);
    m->c6 = m->s6 = m->r6 = m->c4 = NAN;
    char h5[1100];
    snprintf(h5, sizeof h5, "%s/run.h5", run_dir);
    scene_t s;
    err_code rc = file_scene(h5, &s, NULL, e);
    if (rc)
        return rc;
    m->angle_deg = s.lattice.angle_deg;
    if (r_min <= 0)
        r_min = 0.5 * s.impact.hole_diameter + 2.0 * s.lattice.a;
    break_rec *br = NULL;
    size_t nbr = 0;
    if ((rc = snap_read_breaks(h5, &br, &nbr, e)))
        return rc;
    double th = s.lattice.angle_deg * M_PI / 180.0, c6 = 0, s6 = 0, c4 = 0;
    for (size_t k = 0; k < nbr; k++) {
        double rr = hypot(br[k].x, br[k].y);
        if (rr <= r_min || rr >= r_max)
            continue;
        double ph = atan2(br[k].y, br[k].x);
        c6 += cos(6.0 * (ph - th)), s6 += sin(6.0 * (ph - th)), c4 += cos(4.0 * ph);
        double rel = fmod((ph - th) * 180.0 / M_PI, 60.0);
        if (rel < 0)
            rel += 60.0;
        int bin = (int)(rel / (60.0 / METRICS_ANGLE_BINS));
        m->hist[bin < METRICS_ANGLE_BINS ? bin : METRICS_ANGLE_BINS - 1] += 1.0;
        m->n++;
    }
    free(br);
    if (m->n) {
        m->c6 = c6 / m->n, m->s6 = s6 / m->n, m->c4 = c4 / m->n;
        m->r6 = hypot(m->c6, m->s6);
        for (int k = 0; k < METRICS_ANGLE_BINS; k++)
            m->hist[k] /= (double)m->n;
    }
    return ERR_OK;
}
