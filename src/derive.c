/* derive.c: the derived numbers of a scene, in one place. */
#include "derive.h"

#include <math.h>
#include <string.h>

void derive_from(const scene_t *s, const material_props *mp, derived_t *d)
{
    memset(d, 0, sizeof *d);
    double a = s->lattice.a, L = s->plate.size;
    d->mp = *mp;
    material_bond_stiffness(mp, a, &d->kn, &d->kt);
    d->omega_max = material_omega_max(d->kn, d->kt);
    d->dt = s->dynamics.dt_factor * a / mp->cr;
    d->zeta_per_s = s->dynamics.zeta * 2.0 * mp->cr / L;
    d->dt_max = material_dt_max(d->omega_max, d->zeta_per_s);
    d->dt_factor_max = d->dt_max * mp->cr / a;
    d->tn_per_step = 2.0 * d->dt * mp->cr / L;
    /* 1e-9: a t_end that is a whole number of steps must not gain one from round-off. */
    d->steps = (int64_t)ceil(s->dynamics.t_end / d->tn_per_step - 1e-9);
    d->row_pitch = LATTICE_SIN60 * a;
    d->node_area = LATTICE_SIN60 * a * a;
    d->eps_b_min = s->fracture.eps_b * (1.0 - fabs(s->fracture.eps_b_scatter));
    d->rho_cr2 = s->material.rho * mp->cr * mp->cr;
    if (s->fracture.on)
        d->tough = scene_toughness(s, mp);
}

err_code derive_scene(const scene_t *s, derived_t *d, err_t *e)
{
    material_props mp;
    err_code rc = material_derive(&s->material, &mp, e);
    if (rc)
        return rc;
    derive_from(s, &mp, d);
    return ERR_OK;
}

err_code derive_check_dt(const scene_t *s, const derived_t *d, err_t *e)
{
    if (d->dt < d->dt_max)
        return ERR_OK;
    double undamped = 2.0 / d->omega_max;
    if (d->dt < undamped) {
        /* Stable without damping: the damping term is what breaks the limit.  The largest
         * stable zeta at this dt solves omega^2 dt^2 + 2 zeta dt = 4. */
        double zmax = (4.0 - d->omega_max * d->omega_max * d->dt * d->dt) / (2.0 * d->dt);
        return err_set_at(e, ERR_DT_UNSTABLE, s->path, 0, "dynamics.zeta",
                          "zeta %.6g (%.6g 1/s) makes the damped Verlet update unstable at dt_factor %.9g: "
                          "its limit 4 / (zeta + sqrt(zeta^2 + 4 omega_max^2)) = %.6g s is dt_factor %.9g "
                          "(%.9g undamped); expected dt_factor below %.9g, or zeta below %.6g",
                          s->dynamics.zeta, d->zeta_per_s, s->dynamics.dt_factor, d->dt_max,
                          d->dt_factor_max, undamped * d->mp.cr / s->lattice.a, d->dt_factor_max,
                          zmax * s->plate.size / (2.0 * d->mp.cr));
    }
    return err_set_at(e, ERR_DT_UNSTABLE, s->path, 0, "dynamics.dt_factor",
                      "dt_factor %.9g (dt = %.6g s) is at or beyond the stability limit of the damped "
                      "Verlet update, dt_factor %.9g (dt_max = %.6g s; omega_max = %.6g rad/s, zeta = %.6g "
                      "1/s); expected dt_factor below %.9g",
                      s->dynamics.dt_factor, d->dt, d->dt_factor_max, d->dt_max, d->omega_max, d->zeta_per_s,
                      d->dt_factor_max);
}
