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
    d->dt_max = 2.0 / d->omega_max;
    d->dt_factor_max = d->dt_max * mp->cr / a;
    d->tn_per_step = 2.0 * d->dt * mp->cr / L;
    /* 1e-9: a t_end that is a whole number of steps must not gain one from round-off. */
    d->steps = (int64_t)ceil(s->dynamics.t_end / d->tn_per_step - 1e-9);
    d->zeta_per_s = s->dynamics.zeta * 2.0 * mp->cr / L;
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
    return err_set_at(e, ERR_DT_UNSTABLE, s->path, 0, "dynamics.dt_factor",
                      "dt = %.4g s (dt_factor %.4g) is beyond the Verlet stability limit "
                      "2/omega_max = %.4g s (omega_max = %.4g rad/s, dt_factor %.4f); "
                      "expected dt_factor below %.4f",
                      d->dt, s->dynamics.dt_factor, d->dt_max, d->omega_max, d->dt_factor_max,
                      d->dt_factor_max);
}
