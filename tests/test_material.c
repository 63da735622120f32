/* test_material.c: wave speeds, Rayleigh root and bond stiffnesses against published values. */
#include <math.h>

#include "material.h"
#include "testlib.h"

int main(void)
{
    err_t e = {0};
    material_t g = material_glass();
    material_props p;
    t_check(material_derive(&g, &p, &e) == ERR_OK, "glass defaults are accepted", "%s", e.msg);
    t_close(p.cl, 5577.7, 0.05, "c_l of glass, plane strain (docs/model.md §1: 5577.7 m/s)");
    t_close(p.cs, 3415.7, 0.05, "c_s of glass (docs/model.md §1: 3415.7 m/s)");
    t_close(p.eta, 0.91100, 5e-6, "c_r/c_s at nu = 0.2, plane strain (0.91100)");
    double q = p.cs / p.cl, eta = p.eta, e2 = eta * eta;
    double res = (2 - e2) * (2 - e2) - 4 * sqrt(1 - e2) * sqrt(1 - e2 * q * q);
    t_check(fabs(res) < 1e-12, "Rayleigh equation residual at the root is below 1e-12", "%.3g", res);
    t_close(p.kappa, 4.861e9, 1e6, "kappa = (mu - lambda)/2 = 4.861 GPa (docs/model.md §3b)");

    material_t g25 = g;
    g25.nu = 0.25;
    t_check(material_derive(&g25, &p, &e) == ERR_OK, "nu = 0.25 (k_t = 0) is the edge, accepted", "%s", "");
    t_close(p.eta, 0.91940, 5e-6, "c_r/c_s at nu = 0.25, plane strain (0.91940)");
    double kn, kt;
    material_bond_stiffness(&p, 1e-4, &kn, &kt);
    t_check(kt == 0.0, "k_t vanishes at nu = 1/4 in plane strain", "k_t = %g", kt);

    material_t bad = g;
    bad.nu = 0.3;
    t_check(material_derive(&bad, &p, &e) == ERR_SCENE_UNSTABLE_NETWORK,
            "nu = 0.3 in plane strain is refused as an unstable network", "%s", e.msg);
    bad.plane = PLANE_STRESS;
    t_check(material_derive(&bad, &p, &e) == ERR_OK, "nu = 0.3 in plane stress is allowed (<= 1/3)", "%s", "");

    /* omega_max against the closed forms at the zone corner and edge centre. */
    material_derive(&g, &p, &e);
    material_bond_stiffness(&p, 1e-4, &kn, &kt);
    double w = material_omega_max(kn, kt);
    double wm = sqrt(fmax(6 * kn + 2 * kt, 4.5 * (kn + kt)));
    t_rel(w, wm, 1e-9, "highest network frequency = max(M point, K point) closed forms");
    return t_done();
}
