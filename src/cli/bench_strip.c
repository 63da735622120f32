/* bench_strip.c: `rupert bench strip`: the dynamic-fracture strip (src/dynfrac.c) at full
 * size, its crack speed and energy per unit crack against G / G_c (docs/validation.md). */
#include <math.h>
#include <stdio.h>

#include "cli.h"
#include "dynfrac.h"

int bench_strip(double W, double L_over_W, double a)
{
    static const double gs[] = {0.8, 0.9, 1.0, 1.05, 1.1, 1.2, 1.5, 2.0, 3.0, 4.0};
    const int ng = (int)(sizeof gs / sizeof gs[0]);
    printf("bench strip: W = %g mm, L = %g mm, a = %g mm, flaw W/4 from the left edge, grips uy = +-d (ux free),\n"
           "  zeta 0.1 per 2 c_r / W; G = sigma^2 W / (2 M) measured on the unflawed strip; v over the middle\n"
           "  half of the ligament (up to the first branch), and over its two halves; energies per unit crack\n"
           "  over the same stretch\n",
           W * 1e3, L_over_W * W * 1e3, a * 1e3);
    printf("| G/G_c | G (J/m^2) | sigma (MPa) | broken | v/c_r | v/c_r, 1st and 2nd half | front v/c_r | "
           "front, 1st and 2nd half | c_r (1 - G_c/G) / c_r | "
           "branch at x (mm) | v before branch / c_r | branches | bonds/a | Gamma_bonds/G_c | Gamma_damp/G_c | "
           "dK/dx / G_c | released/G | s |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int k = 0; k < ng; k++) {
        strip_case c = {.W = W, .L_over_W = L_over_W, .a = a, .g = gs[k], .zeta = -1};
        strip_result r;
        err_t e = {0};
        if (strip_run(&c, &r, &e)) {
            cli_print_error(&e);
            return 1;
        }
        char v[64] = "-", vh[64] = "-", br[32] = "-", vb[32] = "-", en[160] = "- | - | - | - | -";
        if (r.v > 0)
            snprintf(v, sizeof v, "%.3f +- %.3f", r.v / r.cr, r.v_err / r.cr);
        if (r.v1 > 0 && r.v2 > 0)
            snprintf(vh, sizeof vh, "%.3f, %.3f", r.v1 / r.cr, r.v2 / r.cr);
        char vf[32] = "-", vfh[64] = "-";
        if (r.vf > 0)
            snprintf(vf, sizeof vf, "%.3f", r.vf / r.cr);
        if (r.vf1 > 0 && r.vf2 > 0)
            snprintf(vfh, sizeof vfh, "%.3f, %.3f", r.vf1 / r.cr, r.vf2 / r.cr);
        if (r.branched)
            snprintf(br, sizeof br, "%.2f", r.x_branch * 1e3);
        if (r.v_branch > 0)
            snprintf(vb, sizeof vb, "%.3f", r.v_branch / r.cr);
        if (r.ran)
            snprintf(en, sizeof en, "%.2f | %.3f | %.3f | %.3f | %.3f", r.bonds_per_a, r.Gamma_bonds / r.G_c,
                     r.Gamma_damp / r.G_c, r.Gamma_kin / r.G_c, r.release / r.G);
        printf("| %.2f | %.2f | %.2f | %lld | %s | %s | %s | %s | %.3f | %s | %s | %d | %s | %.0f |\n", gs[k], r.G,
               r.sigma / 1e6, (long long)r.broken, v, vh, vf, vfh, r.v_theory / r.cr, br, vb, r.branches, en,
               r.seconds);
        fflush(stdout);
        if (k == 0)
            printf("<!-- nodes %zu, G_c %.3f J/m^2, eps_b %.5g, c_r %.1f m/s -->\n", r.nodes, r.G_c, r.eps_b, r.cr);
    }
    return 0;
}
