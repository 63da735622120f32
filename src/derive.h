/* derive.h: every number that follows from a scene, computed once (docs/model.md §1, §2, §6).
 *
 * The run, `rupert check`, the analysis, the paper workflow and the bond views read these
 * fields; none of them recomputes dt, the step count, the stiffnesses or the thresholds. */
#ifndef RUPERT_DERIVE_H
#define RUPERT_DERIVE_H

#include <stdint.h>

#include "error.h"
#include "lattice.h"
#include "material.h"
#include "scene.h"

typedef struct derived_t {
    material_props mp;    /* Lame constants, wave speeds c_l, c_s, c_r (m/s) */
    double kn, kt;        /* bond stiffnesses per unit mass, 1/s^2 */
    double omega_max;     /* highest angular frequency of the network, rad/s */
    double dt;            /* time step dynamics.dt_factor a / c_r, s */
    double dt_max;        /* damped Verlet limit 4 / (zeta + sqrt(zeta^2 + 4 omega_max^2)), s */
    double dt_factor_max; /* the same as a dt_factor: dt_max c_r / a */
    double tn_per_step;   /* normalised time per step, 2 dt c_r / L */
    int64_t steps;        /* steps to dynamics.t_end: ceil(t_end / tn_per_step) */
    double zeta_per_s;    /* damping rate dynamics.zeta 2 c_r / L, 1/s */
    double row_pitch;     /* h = sqrt(3)/2 a, m */
    double node_area;     /* A0 = sqrt(3)/2 a^2, m^2 per unit thickness */
    double eps_b_min;     /* lowest breaking strain of any bond: eps_b (1 - |scatter|) */
    double rho_cr2;       /* stress unit of the normalised output rho c_r^2, Pa */
    toughness_t tough;    /* the breaking threshold at lattice.a as eps_b, G_c, K_Ic and
                           * strength (fracture on; docs/model.md §5a) */
} derived_t;

/* Derives everything from the scene; fails only as material_derive does (a material the
 * network cannot represent). */
err_code derive_scene(const scene_t *s, derived_t *d, err_t *e);

/* The same from material constants already derived from s->material (no failure). */
void derive_from(const scene_t *s, const material_props *mp, derived_t *d);

/* ERR_DT_UNSTABLE, naming dynamics.dt_factor (or dynamics.zeta, when the damping alone
 * breaks the limit) and the limit, when dt >= dt_max (damped Verlet is stable for
 * dt < 4 / (zeta + sqrt(zeta^2 + 4 omega_max^2)), docs/model.md §6).  The scene file's line is
 * not known here: scene validation gives it. */
err_code derive_check_dt(const scene_t *s, const derived_t *d, err_t *e);

#endif
