/* restart.c: finding and checking restart points before a run writes anything. */
#include "restart.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "derive.h"
#include "lattice.h"
#include "snap.h"
#include "step.h"

bool restart_physics_key(const char *path)
{
    static const char *const sections[] = {"material.", "plate.", "lattice.", "prestress.",
                                           "static.", "impact.", "fracture.", "dynamics."};
    if (!strcmp(path, "dynamics.t_end") || !strcmp(path, "dynamics.series_every"))
        return false;
    for (size_t k = 0; k < sizeof sections / sizeof sections[0]; k++)
        if (!strncmp(path, sections[k], strlen(sections[k])))
            return true;
    return false;
}

/* Whether snapshot step of h5 holds a whole restart point of n nodes: its state/ group
 * with the last attribute step_save writes, and u_{n-1} of the right length. */
static bool complete(const char *h5, int64_t step, size_t n, size_t *len_out)
{
    char g[64], p[96];
    snprintf(g, sizeof g, "snapshots/%06lld/state", (long long)step);
    snprintf(p, sizeof p, "%s/ux_prev", g);
    err_t e = {0};
    size_t len = 0;
    double v;
    if (snap_dataset_length(h5, p, &len, &e) || step_read_attr(h5, g, "H0", &v, &e))
        return false;
    if (len_out)
        *len_out = len;
    return n == 0 || len == n;
}

err_code restart_last(const char *h5, int64_t *step, err_t *e)
{
    snap_info *si = NULL;
    size_t ns = 0;
    err_code rc = snap_list(h5, &si, &ns, e);
    if (rc) {
        char cause[sizeof e->msg];
        snprintf(cause, sizeof cause, "%s", e->msg);
        return err_set(e, ERR_RESTART, "%s holds no restart point (%s)", h5, cause);
    }
    for (size_t k = ns; k-- > 0;)
        if (complete(h5, si[k].step, 0, NULL)) {
            *step = si[k].step;
            free(si);
            return ERR_OK;
        }
    free(si);
    return err_set(e, ERR_RESTART, "%s holds no complete restart point (%zu snapshots)", h5, ns);
}

err_code restart_check(const char *h5, int64_t step, const scene_t *s, err_t *e)
{
    size_t n = lattice_count_nodes(s), len = 0;
    if (!complete(h5, step, 0, &len)) {
        char g[64];
        snprintf(g, sizeof g, "/snapshots/%06lld/state", (long long)step);
        err_t ee = {0};
        size_t dummy;
        char p[96];
        snprintf(p, sizeof p, "%s/ux_prev", g);
        if (snap_dataset_length(h5, p, &dummy, &ee))
            return err_set(e, ERR_RESTART, "%s has no restart point at step %lld (%s)", h5, (long long)step, ee.msg);
        return err_set(e, ERR_RESTART, "%s: the restart point at step %lld is incomplete (%s has no H0)", h5,
                       (long long)step, g);
    }
    if (len != n)
        return err_set(e, ERR_RESTART, "%s holds %zu nodes at step %lld, the scene has %zu: not the same scene", h5, len,
                       (long long)step, n);
    scene_t was;
    err_t es = {0};
    if (snap_read_scene(h5, &was, &es))
        return err_set(e, ERR_RESTART, "%s: the scene of its run cannot be read back: %s", h5, es.msg);
    /* Every physics key that differs, with both values. */
    char msg[sizeof e->msg] = "";
    size_t used = 0;
    int ndiff = 0;
    for (int i = 0; scene_key(i); i++) {
        const char *key = scene_key(i);
        if (!restart_physics_key(key))
            continue;
        char a[256], b[256];
        scene_key_text(&was, i, a, sizeof a);
        scene_key_text(s, i, b, sizeof b);
        if (!strcmp(a, b))
            continue;
        if (used < sizeof msg)
            used += (size_t)snprintf(msg + used, sizeof msg - used, "%s%s (%s in the run, %s now)",
                                     ndiff ? ", " : "", key, a, b);
        ndiff++;
    }
    if (ndiff)
        return err_set(e, ERR_RESTART, "%s was run with other physics: %d key%s differ%s: %s; a restart keeps "
                       "the physics of its run (only dynamics.t_end, dynamics.series_every and the output, "
                       "render and analysis keys may change)",
                       h5, ndiff, ndiff == 1 ? "" : "s", ndiff == 1 ? "s" : "", msg);
    derived_t d;
    if (s->dynamics.on && derive_scene(s, &d, e) == ERR_OK && d.steps < step)
        return err_set_at(e, ERR_RESTART, s->path, 0, "dynamics.t_end",
                          "dynamics.t_end = %g ends at step %lld, before the restart point at step %lld; "
                          "expected a t_end of at least %.6g",
                          s->dynamics.t_end, (long long)d.steps, (long long)step, (double)step * d.tn_per_step);
    return ERR_OK;
}
