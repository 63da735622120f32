/* test_dynfrac.c: dynamic fracture in a strip under fixed grips (docs/model.md §6a), at a
 * coarse size (W = 10 mm, L = 4 W = 40 mm, a = 0.25 mm, 7,567 nodes; about a second per case). */
#include <math.h>
#include <stdio.h>

#include "dynfrac.h"
#include "testlib.h"

static bool run(double g, strip_result *r)
{
    strip_case c = {.W = 0.01, .L_over_W = 4, .a = 2.5e-4, .g = g, .zeta = -1};
    err_t e = {0};
    char name[96];
    snprintf(name, sizeof name, "the strip at G/G_c = %.2f runs", g);
    return t_check(strip_run(&c, r, &e) == ERR_OK, name, "%s", e.msg);
}

static void strip(void)
{
    strip_result lo, mid, hi;
    if (!run(0.8, &lo) || !run(1.2, &mid) || !run(2.0, &hi))
        return;
    /* G = sigma^2 W / (2 M), M = sigma / eps: the unflawed plate's spring energy per length. */
    double eps = 2 * mid.d / 0.01, M = mid.sigma / eps;
    t_check(fabs(mid.G - mid.sigma * mid.sigma * 0.01 / (2 * M)) <= 1e-9 * mid.G,
            "G is sigma^2 W / (2 M) of the uniform strip", "G %.6g, sigma %.4g MPa, M %.4g GPa", mid.G,
            mid.sigma / 1e6, M / 1e9);
    t_check(M > 0.9 * 72e9 / (1 - 0.22 * 0.22) && M < 72e9 / (1 - 0.22 * 0.22),
            "M is within 10% below E' (the network's uniaxial modulus, docs/model.md §4a)", "M %.4g GPa", M / 1e9);
    t_check(lo.broken == 0, "below G_c (G/G_c = 0.8) the flaw does not run: no bond breaks", "%lld broken",
            (long long)lo.broken);
    t_check(mid.nodes == 161 * 47, "the strip has round(L/a) + 1 = 161 columns of round(W/h) + 1 = 47 rows",
            "%zu nodes", mid.nodes);
    t_check(mid.ran && mid.x_tip >= 0.02 - 2 * 2.5e-4, "above G_c (G/G_c = 1.2) the crack crosses the strip",
            "tip at x = %.3g mm, %lld broken", mid.x_tip * 1e3, (long long)mid.broken);
    t_check(hi.ran, "at G/G_c = 2 the crack crosses the strip", "tip at x = %.3g mm", hi.x_tip * 1e3);
    t_check(mid.v > 0 && mid.v < mid.cr && hi.v > 0 && hi.v < hi.cr, "the crack speed is below c_r",
            "v/c_r %.3f at 1.2, %.3f at 2", mid.v / mid.cr, hi.v / hi.cr);
    t_check(mid.vf > 0 && mid.vf < mid.cr && hi.vf > 0 && hi.vf < hi.cr,
            "the crack front's speed over the middle half of the ligament is below c_r", "v_front/c_r %.3f at 1.2, %.3f at 2",
            mid.vf / mid.cr, hi.vf / hi.cr);
    /* Faster at the higher G: the front's speed over the middle half of the ligament, the
     * steady one. At this size the main tip branches after about 11 spacings of travel, so its
     * speed rests on one or two spacings (standard error up to 0.16 c_r) and its order between
     * the two cases is noise. */
    t_check(hi.vf > mid.vf, "the crack front runs faster at G/G_c = 2 than at 1.2", "%.0f against %.0f m/s "
            "(main tip %.0f +- %.0f against %.0f +- %.0f)", hi.vf, mid.vf, hi.v, hi.v_err, mid.v, mid.v_err);
    /* The energy the running crack releases per unit length, from the budget, against G. */
    const strip_result *rs[2] = {&mid, &hi};
    for (int q = 0; q < 2; q++) {
        char name[128];
        snprintf(name, sizeof name, "G/G_c = %.1f: the released energy per unit crack is G within 15%%", q ? 2.0 : 1.2);
        t_check(fabs(rs[q]->release - rs[q]->G) <= 0.15 * rs[q]->G, name, "%.3g against G = %.3g J/m^2",
                rs[q]->release, rs[q]->G);
        snprintf(name, sizeof name, "G/G_c = %.1f: the budget closes to 1e-12 G L", q ? 2.0 : 1.2);
        t_check(rs[q]->budget < 1e-12, name, "%.3g", rs[q]->budget);
    }
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"strip", strip}};
    return t_main(argc, argv, cases, 1);
}
