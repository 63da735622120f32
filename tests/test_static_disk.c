/* test_static_disk.c: the lattice's residual stress in a disk of radius b with e = e0 (r/b)^2
 * against the closed form of docs/model.md §3b (classical disk plus the uniform shift at the
 * disk's mean eigenstrain), at a = b/75, b/150, b/300, with the observed order. */
#include <stdlib.h>

#include "test_static_common.h"

/* b = 30 mm; profile power, m = 2, R = b (R_over_L = 0.5 with plate.size = 2 b). */
static const char *DISK =
    "plate: {shape: disk, size: 0.06}\n"
    "lattice: {a: 1.0e-4}\n"
    "prestress: {profile: power, eps0: 0.002, m: 2, R_over_L: 0.5}\n";

typedef struct disk_err {
    double a;
    size_t n;
    double centre;     /* relative error of the centre node's stress */
    double ring;       /* relative error of the ring-mean hoop stress, ring 2a inside the rim */
    double ring_max;   /* largest node-wise relative hoop-stress error on the ring */
    double ring_rms;   /* its RMS over the ring */
    double rim_mean;   /* relative error of the rim-mean hoop stress */
    double rim_hoop;   /* largest relative hoop-stress error on the rim nodes */
    double rim_radial; /* largest |sigma_rr - sigma_rr(b)| on the rim, relative to |sigma_tt(b)| */
    size_t nring, nrim;
    int iterations;
    double seconds;
} disk_err;

static bool disk(double a, disk_err *out)
{
    char set[64];
    snprintf(set, sizeof set, "lattice.a=%.17g", a);
    const char *sets[] = {set};
    plate_case pc;
    if (!pc_solve(&pc, DISK, sets, 1, NULL))
        return false;
    const lattice_t *lat = &pc.lat;
    double lam = pc.mp.lambda, mu = pc.mp.mu, kap = pc.mp.kappa;
    double b = 0.5 * pc.s.plate.size, e0 = pc.s.prestress.eps0;
    /* Closed form (docs/model.md §3b): E2 = 4 mu (l + m)/(l + 2 mu); e_mean = (2/b^2) int_0^b e r dr
     * = e0/2; shift = -2 (l + m) kappa e_mean / (2 (l + m) + kappa). */
    double E2 = 4.0 * mu * (lam + mu) / (lam + 2.0 * mu);
    double emean = 0.5 * e0;
    double shift = -2.0 * (lam + mu) * kap * emean / (2.0 * (lam + mu) + kap);
    double sc = 0.25 * E2 * e0 + shift;
#define SIG_T(r) (0.25 * E2 * e0 * (1.0 - 3.0 * (r) * (r) / (b * b)) + shift)
#define SIG_R(r) (0.25 * E2 * e0 * (1.0 - (r) * (r) / (b * b)) + shift)
    memset(out, 0, sizeof *out);
    out->a = a;
    out->n = lat->n;
    out->iterations = pc.ps.stats.iterations;
    out->seconds = pc.ps.stats.seconds;
    size_t ic = 0;
    double rc = INFINITY, sq = 0, rs = 0, rr = 0, ms = 0, mr = 0;
    for (size_t i = 0; i < lat->n; i++) {
        double x = lat->x[i], y = lat->y[i], r = hypot(x, y);
        if (r < rc)
            rc = r, ic = i;
        if (r == 0.0)
            continue;
        double c = x / r, s = y / r;
        double stt = pc.ps.sxx[i] * s * s + pc.ps.syy[i] * c * c - 2.0 * pc.ps.sxy[i] * s * c;
        double srr = pc.ps.sxx[i] * c * c + pc.ps.syy[i] * s * s + 2.0 * pc.ps.sxy[i] * s * c;
        if (r > b - 2.5 * a && r <= b - 1.5 * a) {
            double d = fabs(stt - SIG_T(r)) / fabs(SIG_T(r));
            out->ring_max = fmax(out->ring_max, d);
            sq += d * d;
            rs += stt, rr += SIG_T(r);
            out->nring++;
        }
        if (lat->mask[i] != 0x3f) {
            out->rim_hoop = fmax(out->rim_hoop, fabs(stt - SIG_T(r)) / fabs(SIG_T(r)));
            ms += stt, mr += SIG_T(r);
            out->rim_radial = fmax(out->rim_radial, fabs(srr - SIG_R(b)) / fabs(SIG_T(b)));
            out->nrim++;
        }
    }
    out->ring_rms = out->nring ? sqrt(sq / (double)out->nring) : NAN;
    out->ring = fabs(rs - rr) / fabs(rr);
    out->rim_mean = fabs(ms - mr) / fabs(mr);
    out->centre = fmax(fmax(fabs(pc.ps.sxx[ic] - sc), fabs(pc.ps.syy[ic] - sc)), fabs(pc.ps.sxy[ic])) / sc;
    printf("  a = b/%.0f: %zu nodes, %d iterations, %.2f s; centre node at r = %.2g a: sigma = (%.4f, %.4f, %.2g) MPa, "
           "closed form %.4f MPa\n",
           b / a, lat->n, out->iterations, out->seconds, rc / a, pc.ps.sxx[ic] * 1e-6, pc.ps.syy[ic] * 1e-6,
           pc.ps.sxy[ic] * 1e-6, sc * 1e-6);
    printf("    centre error %.4e; ring r = b - 2a (%zu nodes): ring-mean hoop error %.4e, node-wise max %.4e, rms %.4e; "
           "rim (%zu nodes): rim-mean hoop error %.4e, node-wise max %.4e, radial |sigma_rr - sigma_rr(b)| / |sigma_tt(b)| max %.4e\n",
           out->centre, out->nring, out->ring, out->ring_max, out->ring_rms, out->nrim, out->rim_mean, out->rim_hoop,
           out->rim_radial);
#undef SIG_T
#undef SIG_R
    bool ok = rc == 0.0;
    pc_free(&pc);
    return ok;
}

int main(void)
{
    const double b = 0.03, div[3] = {75, 150, 300};
    disk_err d[3];
    for (int k = 0; k < 3; k++)
        if (!disk(b / div[k], &d[k])) {
            t_check(false, "the disk is centred on a node", "a = b/%.0f", div[k]);
            return t_done();
        }
    /* The convergence claim: 1% at a = b/300 (docs/model.md §3b), errors falling with a.  The ring
     * is the band b - 2.5 a < r <= b - 1.5 a; its hoop stress is the ring mean against the
     * ring mean of the closed form.  Node by node the ring scatters by a few percent about
     * that mean (the staircase rim's disturbance, decaying inward over a few spacings), and
     * that scatter does not fall with a; it is printed. */
    t_check(d[2].centre <= 0.01, "disk e0 (r/b)^2, a = b/300: centre stress within 1% of the closed form",
            "%.4e", d[2].centre);
    t_check(d[2].ring <= 0.01, "disk e0 (r/b)^2, a = b/300: hoop stress on the ring 2a inside the rim within 1%",
            "ring-mean error %.4e over %zu nodes (node-wise max %.4e, rms %.4e)", d[2].ring, d[2].nring,
            d[2].ring_max, d[2].ring_rms);
    for (int k = 0; k < 2; k++) {
        char name[200];
        snprintf(name, sizeof name, "the centre and ring errors fall from a = b/%.0f to b/%.0f", div[k], div[k + 1]);
        t_check(d[k + 1].centre < d[k].centre && d[k + 1].ring < d[k].ring, name,
                "centre %.3e -> %.3e, ring %.3e -> %.3e", d[k].centre, d[k + 1].centre, d[k].ring, d[k + 1].ring);
    }
    for (int k = 0; k < 2; k++)
        printf("  observed order b/%.0f -> b/%.0f: centre %.2f, ring mean %.2f, ring node-wise max %.2f, "
               "ring rms %.2f, rim mean %.2f\n",
               div[k], div[k + 1], log2(d[k].centre / d[k + 1].centre), log2(d[k].ring / d[k + 1].ring),
               log2(d[k].ring_max / d[k + 1].ring_max), log2(d[k].ring_rms / d[k + 1].ring_rms),
               log2(d[k].rim_mean / d[k + 1].rim_mean));
    /* The rim itself is a staircase: each rim node sits on a facet of the lattice, not on the
     * circle, and the facet, not the circle, is traction-free, so the hoop stress there is off
     * by an amount that does not fall with a (about 7% on average, tens of percent at single
     * nodes; docs/model.md §3b).  Reported; the mean is bounded so that a regression at the
     * boundary (a wrong boundary load, a wrong one-sided strain) still shows. */
    t_check(d[2].rim_mean <= 0.10, "rim nodes at a = b/300: rim-mean hoop stress within 10% (staircase boundary)",
            "rim-mean error %.4e, node-wise max %.4e over %zu rim nodes", d[2].rim_mean, d[2].rim_hoop, d[2].nrim);
    return t_done();
}
