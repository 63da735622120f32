/* test_static_rotation.c: the rotated lattice (lattice.angle, docs/model.md §2).  Angle 0 is
 * the unrotated lattice bit for bit; at 60 degrees the triangular lattice maps onto itself
 * about the pivot node, so the plate holds the same node set, relabelled, and the same
 * static stage. */
#include <stdlib.h>

#include "test_static_common.h"

static const char *PLATE =
    "plate: {shape: square, size: 0.02}\n"
    "lattice: {a: 1.0e-4}\n"
    "prestress: {profile: study, eps0: 0.002, m: 5, R_over_L: 0.84}\n";

typedef struct pnode {
    long ky, kx;      /* position on the quarter-spacing grid (nodes sit on half-spacings, off-centre): the sort key */
    double x, y;      /* plate frame, m */
    double smax, smin; /* principal residual stresses, Pa */
} pnode;

static int cmp_pnode(const void *p, const void *q)
{
    const pnode *a = p, *b = q;
    if (a->ky != b->ky)
        return a->ky < b->ky ? -1 : 1;
    return a->kx < b->kx ? -1 : a->kx > b->kx;
}

/* The nodes of a solved plate in the plate frame, sorted by position. */
static pnode *sorted_nodes(const plate_case *pc)
{
    const lattice_t *lat = &pc->lat;
    pnode *v = malloc(lat->n * sizeof *v);
    for (size_t i = 0; i < lat->n; i++) {
        double px, py;
        lattice_to_plate(lat, lat->x[i], lat->y[i], &px, &py);
        v[i] = (pnode){lround(4.0 * py / lat->h), lround(4.0 * px / lat->a), px, py,
                       pc->ps.smax[i], pc->ps.smin[i]};
    }
    qsort(v, lat->n, sizeof *v, cmp_pnode);
    return v;
}

static bool same_lattice_bits(const lattice_t *p, const lattice_t *q)
{
    return p->n == q->n && p->nrows == q->nrows && p->nbonds == q->nbonds &&
           !memcmp(p->x, q->x, p->n * sizeof *p->x) && !memcmp(p->y, q->y, p->n * sizeof *p->y) &&
           !memcmp(p->bond, q->bond, 3 * p->n) && !memcmp(p->mask, q->mask, p->n) &&
           !memcmp(p->row_off, q->row_off, (size_t)p->nrows * sizeof *p->row_off);
}

int main(void)
{
    plate_case p0, pz, pm, p60;
    const char *zero[] = {"lattice.angle=0"}, *mzero[] = {"lattice.angle=-0.0"}, *sixty[] = {"lattice.angle=60"};
    if (!pc_solve(&p0, PLATE, NULL, 0, NULL) || !pc_solve(&pz, PLATE, zero, 1, NULL) ||
        !pc_solve(&pm, PLATE, mzero, 1, NULL) || !pc_solve(&p60, PLATE, sixty, 1, NULL))
        return t_done();

    t_check(same_lattice_bits(&p0.lat, &pz.lat) && same_lattice_bits(&p0.lat, &pm.lat),
            "lattice.angle = 0 and -0: the unrotated lattice bit for bit", "%zu nodes", p0.lat.n);
    t_check(pc_same_bits(&p0, &pz) && pc_same_bits(&p0, &pm),
            "lattice.angle = 0 and -0: the unrotated static stage bit for bit", "%d iterations",
            pz.ps.stats.iterations);

    t_check(p60.lat.n == p0.lat.n && p60.lat.nbonds == p0.lat.nbonds,
            "60 degrees: the same node and bond counts", "%zu / %zu nodes, %zu / %zu bonds", p60.lat.n,
            p0.lat.n, p60.lat.nbonds, p0.lat.nbonds);
    if (p60.lat.n == p0.lat.n) {
        pnode *u = sorted_nodes(&p0), *r = sorted_nodes(&p60);
        size_t n = p0.lat.n, keys = 0;
        double dpos = 0, dsmax = 0, dsmin = 0, sref = 0;
        for (size_t i = 0; i < n; i++) {
            keys += u[i].ky != r[i].ky || u[i].kx != r[i].kx;
            dpos = fmax(dpos, hypot(u[i].x - r[i].x, u[i].y - r[i].y));
            dsmax = fmax(dsmax, fabs(u[i].smax - r[i].smax));
            dsmin = fmax(dsmin, fabs(u[i].smin - r[i].smin));
            sref = fmax(sref, fmax(fabs(u[i].smax), fabs(u[i].smin)));
        }
        double a = p0.lat.a;
        /* Positions: one rotation of coordinates of size L, relative round-off ~1e-16 L. */
        t_check(keys == 0 && dpos <= 1e-12 * p0.s.plate.size,
                "60 degrees: the same sorted plate-frame positions", "%zu keys differ, max |dx| = %.3e a",
                keys, dpos / a);
        /* Stresses: two solves of the same system in another node order, each to relative
         * residual tol; their difference is of the order of sqrt(N) tol of the stress scale
         * (test_static: sqrt(N kappa) tol bounds each) -- here well below 1e-6. */
        double mx0 = p0.ps.ext.smax, mx60 = p60.ps.ext.smax;
        t_check(fabs(mx0 - mx60) <= 1e-6 * fabs(mx0) && fabs(p0.ps.ext.smin - p60.ps.ext.smin) <= 1e-6 * sref,
                "60 degrees: the same static maximum and minimum principal stress",
                "max %.9g vs %.9g MPa (relative %.3e), min %.9g vs %.9g MPa", mx0 * 1e-6, mx60 * 1e-6,
                fabs(mx0 - mx60) / fabs(mx0), p0.ps.ext.smin * 1e-6, p60.ps.ext.smin * 1e-6);
        t_check(dsmax <= 1e-6 * sref && dsmin <= 1e-6 * sref,
                "60 degrees: the same principal stresses node by node", "max differences %.3e, %.3e of %.4g MPa",
                dsmax / sref, dsmin / sref, sref * 1e-6);
        free(u), free(r);
    }
    pc_free(&p0), pc_free(&pz), pc_free(&pm), pc_free(&p60);
    return t_done();
}
