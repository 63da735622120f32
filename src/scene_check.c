/* scene_check.c: the checks of a whole scene after its keys are read: ranges, flaws, edges,
 * memory, stability, with the file and line of the key at fault (docs/scenes.md, Errors). */
#include "scene_impl.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml.h>
#include "derive.h"
#include "lattice.h" /* LATTICE_BYTES_PER_NODE */

/* ---------------------------------------------------------------------------------------
 * Validation. */

loc scene_where(const walk *w, const scene_t *s, const char *path)
{
    loc l = {s->path, 0};
    if (!w)
        return l;
    int ki = scene_find_key(path), si = scene_find_section(path);
    if (ki >= 0 && w->key[ki].file)
        return w->key[ki];
    if (si >= 0 && w->sec[si].file)
        return w->sec[si];
    /* A key not given: point at its section when that is in the file. */
    char up[PATH_LEN];
    scene_parent_of(path, up, sizeof up);
    si = scene_find_section(up);
    if (si >= 0 && w->sec[si].file)
        return w->sec[si];
    l.file = w->top;
    return l;
}

err_code scene_fail(const walk *w, const scene_t *s, err_t *e, err_code code, const char *key,
                     const char *fmt, ...)
{
    loc l = scene_where(w, s, key);
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, code, l.file, l.line, key, fmt, ap);
    va_end(ap);
    return code;
}

static void fmt_bound(char *buf, size_t size, const keydef *k)
{
    char lo[32], hi[32];
    snprintf(lo, sizeof lo, "%g", k->lo);
    snprintf(hi, sizeof hi, "%g", k->hi);
    snprintf(buf, size, "%c%s, %s%c", k->flags & F_LO_OPEN ? '(' : '[', lo, hi,
             k->flags & F_HI_OPEN ? ')' : ']');
}

static bool in_range(const keydef *k, double v)
{
    if (!isfinite(v))
        return false;
    if (k->flags & F_LO_OPEN ? !(v > k->lo) : !(v >= k->lo))
        return false;
    if (k->flags & F_HI_OPEN ? !(v < k->hi) : !(v <= k->hi))
        return false;
    return true;
}

/* Whether t is well-formed UTF-8 (no overlong forms, surrogates or code points past
 * U+10FFFF), as YAML requires of scene.yaml. */
static bool utf8_valid(const char *t)
{
    const unsigned char *p = (const unsigned char *)t;
    while (*p) {
        unsigned c = *p++;
        int more = c < 0x80 ? 0 : (c & 0xE0) == 0xC0 ? 1 : (c & 0xF0) == 0xE0 ? 2 : (c & 0xF8) == 0xF0 ? 3 : -1;
        if (more < 0)
            return false;
        unsigned cp = more == 0 ? c : more == 1 ? (c & 0x1F) : more == 2 ? (c & 0x0F) : (c & 0x07);
        for (int k = 0; k < more; k++) {
            if ((*p & 0xC0) != 0x80)
                return false;
            cp = cp << 6 | (*p++ & 0x3F);
        }
        static const unsigned least[4] = {0, 0x80, 0x800, 0x10000};
        if (cp < least[more] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
            return false;
    }
    return true;
}

static err_code check_ranges(const walk *w, const scene_t *s, err_t *e)
{
    for (int i = 0; i < scene_nkeys; i++) {
        const keydef *k = &scene_keys[i];
        char up[PATH_LEN], b[96];
        scene_parent_of(k->path, up, sizeof up);
        if (!scene_section_on(s, scene_find_section(up)) || (k->flags & F_NORANGE) ||
            ((k->flags & F_ALT) && strcmp(k->path + strlen("fracture."),
                                          toughness_input_name(s->fracture.input)) != 0))
            continue;
        const char *f = (const char *)s + k->off;
        fmt_bound(b, sizeof b, k);
        if (k->type == T_DOUBLE || k->type == T_INT) {
            double v = k->type == T_DOUBLE ? *(const double *)f : (double)*(const int *)f;
            if (!in_range(k, v))
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "%g is out of range; expected a value in %s%s%s", v, b,
                            scene_unit_of(k)[0] ? " " : "", scene_unit_of(k));
            if ((k->flags & F_EVEN) && ((int)v & 1))
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "%g is odd; expected an even number (4:2:0 video needs even sizes)", v);
        } else if (k->type == T_TIMES) {
            if (s->output.n_times < 0 || s->output.n_times > SCENE_MAX_TIMES)
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path, "%d times; expected 0 to %d",
                            s->output.n_times, SCENE_MAX_TIMES);
            for (int j = 0; j < s->output.n_times; j++) {
                double t = s->output.times[j];
                if (!in_range(k, t))
                    return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                                "time %g is out of range; expected times in %s %s", t, b,
                                scene_unit_of(k));
                if (j > 0 && !(t > s->output.times[j - 1]))
                    return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                                "time %g does not follow %g; expected strictly increasing times",
                                t, s->output.times[j - 1]);
            }
        } else if (k->type == T_RANGE) {
            if (!strcmp(s->render.range, "fixed") && !(isfinite(s->render.vmin) && isfinite(s->render.vmax) &&
                                           s->render.vmin < s->render.vmax))
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g] is empty; expected vmin < vmax", s->render.vmin,
                            s->render.vmax);
        } else if (k->type == T_WINDOW) {
            const double *v = s->render.window;
            if (s->render.window_on &&
                !(isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]) && isfinite(v[3]) &&
                  v[0] < v[2] && v[1] < v[3]))
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g, %g, %g] is empty; expected x0 < x1 and y0 < y1", v[0], v[1],
                            v[2], v[3]);
            if (s->render.window_on && !scene_window_hits_plate(s, v))
                return scene_fail(w, s, e, ERR_SCENE_RANGE, k->path,
                            "[%g, %g, %g, %g] lies outside the plate (a %s of %g x %g m about the "
                            "centre); expected a window that overlaps it, in m from the plate centre",
                            v[0], v[1], v[2], v[3], scene_shape_name(s->plate.shape), s->plate.size,
                            scene_plate_height(s));
        } else if (k->type == T_ENUM) {
            int v = *(const int *)f, n = 0;
            while (k->words[n])
                n++;
            if (v < 0 || v >= n)
                return scene_fail(w, s, e, ERR_SCENE_CHOICE, k->path, "value %d is not a known choice", v);
        } else if (k->type == T_STRING && !utf8_valid(f)) {
            return scene_fail(w, s, e, ERR_SCENE_TYPE, k->path,
                        "the text is not valid UTF-8, which scene.yaml could not be read back from; "
                        "expected UTF-8 text");
        } else if (k->type == T_WORD) {
            bool ok = false;
            for (int j = 0; k->words[j]; j++)
                ok = ok || strcmp(f, k->words[j]) == 0;
            if (!ok)
                return scene_fail(w, s, e, ERR_SCENE_CHOICE, k->path, "'%.32s' is not an allowed word", f);
        }
    }
    return ERR_OK;
}

static double physical_memory(void)
{
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? (double)pages * (double)page : INFINITY;
}

static err_code flaw_fail(const walk *w, const scene_t *s, err_t *e, int q, const char *key,
                          const char *fmt, ...) __attribute__((format(printf, 6, 7)));
static err_code flaw_fail(const walk *w, const scene_t *s, err_t *e, int q, const char *key,
                          const char *fmt, ...)
{
    char path[64];
    snprintf(path, sizeof path, "flaws[%d].%s", q, key);
    loc l = w && w->flaw[q].file ? w->flaw[q] : (loc){s->path, 0};
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, ERR_SCENE_RANGE, l.file, l.line, path, fmt, ap);
    va_end(ap);
    return ERR_SCENE_RANGE;
}

/* Each flaw inside the plate, at least one spacing long, clear of the hole. */
static err_code check_flaws(const walk *w, const scene_t *s, err_t *e)
{
    /* The lattice's outline reaches up to a/4 past the plate size: a flaw may end half a
     * spacing outside, so that it can cut through the outline (an edge crack). */
    double L = s->plate.size, H = scene_plate_height(s), a = s->lattice.a, tol = 1e-9 * L + 0.5 * a;
    for (int q = 0; q < s->n_flaws; q++) {
        const scene_flaw *f = &s->flaws[q];
        double th = f->angle_deg * M_PI / 180.0, h = 0.5 * f->length;
        double ex = cos(th), ey = sin(th);
        if (!(f->length >= a))
            return flaw_fail(w, s, e, q, "length",
                             "a flaw of %g m is shorter than the spacing a = %g m and may cut no "
                             "bond; expected length >= a",
                             f->length, a);
        if (!(fabs(f->angle_deg) <= 360))
            return flaw_fail(w, s, e, q, "angle", "%g degrees; expected an angle in [-360, 360]",
                             f->angle_deg);
        for (int k = -1; k <= 1; k += 2) {
            double px = f->x + k * h * ex, py = f->y + k * h * ey;
            bool out = s->plate.shape == PLATE_DISK ? hypot(px, py) > 0.5 * L + tol
                                                    : fabs(px) > 0.5 * L + tol || fabs(py) > 0.5 * H + tol;
            if (out && s->plate.shape == PLATE_DISK)
                return flaw_fail(w, s, e, q, fabs(px) > 0.5 * L + tol ? "x" : "y",
                                 "the flaw's end (%g, %g) m is outside the %g m disk plate; expected "
                                 "both ends within %g m (L/2 + a/2) of the plate centre",
                                 px, py, L, 0.5 * L + 0.5 * a);
            if (out)
                return flaw_fail(w, s, e, q, fabs(px) > 0.5 * L + tol ? "x" : "y",
                                 "the flaw's end (%g, %g) m is outside the %g x %g m %s plate; "
                                 "expected both ends within %g m in x and %g m in y (half the side "
                                 "plus a/2) of the plate centre",
                                 px, py, L, H, scene_shape_name(s->plate.shape), 0.5 * L + 0.5 * a,
                                 0.5 * H + 0.5 * a);
        }
        if (s->impact.on) {
            /* Distance from the plate centre (the hole's centre) to the segment. */
            double t = -(f->x * ex + f->y * ey);
            t = t < -h ? -h : t > h ? h : t;
            double d = hypot(f->x + t * ex, f->y + t * ey), R = 0.5 * s->impact.hole_diameter;
            if (d <= R)
                return flaw_fail(w, s, e, q, "x",
                                 "the flaw passes %g m from the plate centre, inside the hole of "
                                 "radius %g m; expected a flaw clear of impact.hole_diameter / 2",
                                 d, R);
        }
    }
    return ERR_OK;
}

static err_code check_boundary(const walk *w, const scene_t *s, err_t *e)
{
    if (!s->boundary.on)
        return ERR_OK;
    if (s->plate.shape == PLATE_DISK)
        return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary",
                    "a boundary section needs straight edges (top, bottom, left, right); "
                    "expected plate.shape: square or rectangle");
    if (s->boundary.ramp > 0 && !s->dynamics.on)
        return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary.ramp",
                    "boundary.ramp = %g ramps the loads in the dynamic stage, which this scene "
                    "does not have; expected a dynamics section, or ramp 0",
                    s->boundary.ramp);
    bool grip = false;
    for (int q = 0; q < 4; q++)
        grip = grip || s->boundary.edge[q].kind == EDGE_GRIP;
    if (!grip) {
        /* Tractions alone: they must balance, or there is no equilibrium (force and torque
         * of the uniform edge loads, plate frame: the top and bottom edges L long at
         * distance H/2, the left and right H long at L/2). */
        const scene_edge *g = s->boundary.edge;
        double L = s->plate.size, H = scene_plate_height(s), sc = 0;
        double fx = 0, fy = 0, tq = 0;
        for (int q = 0; q < 4; q++) {
            double tx = g[q].kind == EDGE_TRACTION ? g[q].tx : 0, ty = g[q].kind == EDGE_TRACTION ? g[q].ty : 0;
            double cx = q == 2 ? -0.5 * L : q == 3 ? 0.5 * L : 0, cy = q == 0 ? 0.5 * H : q == 1 ? -0.5 * H : 0;
            double len = q < 2 ? L : H;
            fx += tx * len, fy += ty * len, tq += cx * ty * len - cy * tx * len;
            sc += fabs(tx * len) + fabs(ty * len);
        }
        if (fabs(fx) > 1e-12 * sc || fabs(fy) > 1e-12 * sc || fabs(tq) > 1e-12 * sc * fmax(L, H))
            return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "boundary",
                        "the tractions on a plate no grip holds do not balance (net force (%g, %g) "
                        "N/m, torque %g N): it has no equilibrium; expected opposite edges with "
                        "opposite tractions, e.g. top ty = s, bottom ty = -s",
                        fx, fy, tq);
    }
    return ERR_OK;
}

err_code scene_validate_walk(const walk *w, const scene_t *s, err_t *e)
{
    err_code rc;
    if ((rc = check_ranges(w, s, e)))
        return rc;

    /* The material's own check, so its message is the one the engine gives elsewhere. */
    material_props mp;
    err_t me = {0};
    if ((rc = material_derive(&s->material, &mp, &me))) {
        loc l = scene_where(w, s, me.key);
        return err_set_at(e, rc, l.file, l.line, me.key, "%s", me.msg);
    }

    double L = s->plate.size, H = scene_plate_height(s), a = s->lattice.a;
    if (s->plate.shape == PLATE_RECTANGLE && !(s->plate.height > 0))
        return scene_fail(w, s, e, ERR_SCENE_MISSING, "plate.height",
                    "a rectangle needs its side along y; expected plate.height > 0 (m)");
    if (s->plate.shape != PLATE_RECTANGLE && s->plate.height != 0)
        return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "plate.height",
                    "plate.height = %g m is for a rectangle, and this plate is a %s; expected "
                    "plate.shape: rectangle, or no plate.height", s->plate.height,
                    scene_shape_name(s->plate.shape));
    if (a > fmin(L, H) / 4)
        return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "lattice.a",
                    "a = %g m is coarser than a quarter of the plate's shorter side %g m; expected "
                    "a <= %g m", a, fmin(L, H), fmin(L, H) / 4);
    /* Nodes from the area alone (A0 = sqrt(3)/2 a^2 each): no allocation, no row scan, and
     * the boundary's few extra nodes do not change whether it fits. */
    double area = s->plate.shape == PLATE_DISK ? M_PI * L * L / 4 : L * H;
    double nodes = area / (LATTICE_SIN60 * a * a);
    double need = nodes * LATTICE_BYTES_PER_NODE, have = physical_memory();
    if (!(need < have))
        return scene_fail(w, s, e, ERR_SCENE_TOO_LARGE, "lattice.a",
                    "a = %g m on a %g m plate makes about %.3g nodes, %.3g GB at %d bytes per "
                    "node, but the machine has %.3g GB; expected a >= %.3g m",
                    a, L, nodes, need / 1e9, LATTICE_BYTES_PER_NODE, have / 1e9,
                    sqrt(area * LATTICE_BYTES_PER_NODE / (LATTICE_SIN60 * have)));

    {
        /* Every derived constant finite and non-zero: an E of 1e308 overflows c_l^2 (and
         * writes inf), one of 1e-300 makes the wave speeds vanish. */
        derived_t d;
        derive_from(s, &mp, &d);
        double v[] = {mp.lambda, mp.mu, mp.kappa, mp.cl, mp.cs, mp.cr, d.kn, d.rho_cr2, d.omega_max,
                      mp.cl * mp.cl * s->material.rho};
        double ratio = s->material.E / s->material.rho;
        bool ok = ratio >= 1e-100 && ratio <= 1e100;
        for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
            ok = ok && isfinite(v[k]);
        ok = ok && isnormal(mp.cr) && isnormal(d.kn) && isnormal(d.omega_max) && isnormal(1.0 / d.omega_max);
        if (!ok)
            return scene_fail(w, s, e, ERR_SCENE_RANGE, "material.E",
                        "E = %g Pa with rho = %g kg/m^3 and a = %g m gives derived constants beyond "
                        "double precision (c_l = %g m/s, k_n = %g 1/s^2, rho c_r^2 = %g Pa); expected E / rho "
                        "between 1e-100 and 1e100 m^2/s^2 (glass: 2.8e7)",
                        s->material.E, s->material.rho, a, mp.cl, d.kn, d.rho_cr2);
        if (s->dynamics.on && s->output.dt_snap > 0 && s->output.dt_snap < d.tn_per_step)
            return scene_fail(w, s, e, ERR_SCENE_RANGE, "output.snapshot_every",
                        "a snapshot every %g (2 t c_r / L) is more than one per time step of %.6g; "
                        "expected snapshot_every >= %.6g, or 0 for none",
                        s->output.dt_snap, d.tn_per_step, d.tn_per_step);
    }

    if (s->dynamics.on) {
        /* The time step against the damped Verlet limit (docs/model.md §6), here so that the
         * refusal names the scene's line and comes before any work. */
        derived_t d;
        derive_from(s, &mp, &d);
        err_t de = {0};
        if ((rc = derive_check_dt(s, &d, &de))) {
            loc l = scene_where(w, s, de.key);
            return err_set_at(e, rc, l.file, l.line, de.key, "%s", de.msg);
        }
    }

    if ((rc = check_flaws(w, s, e)) || (rc = check_boundary(w, s, e)))
        return rc;
    if (s->impact.on) {
        double D = s->impact.hole_diameter;
        if (!s->dynamics.on)
            return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "impact",
                        "an impact needs the dynamic stage; expected a 'dynamics' section too "
                        "(e.g. 'dynamics: {}' for its defaults)");
        if (D >= fmin(L, H) - 2 * a)
            return scene_fail(w, s, e, ERR_SCENE_HOLE_TOO_LARGE, "impact.hole_diameter",
                        "a hole of %g m leaves no plate around it in a %g m plate; expected "
                        "hole_diameter < the plate's shorter side - 2 a = %g m",
                        D, fmin(L, H), fmin(L, H) - 2 * a);
        if (D < a)
            return scene_fail(w, s, e, ERR_SCENE_RANGE, "impact.hole_diameter",
                        "a hole of %g m is smaller than the spacing a = %g m and may hold no "
                        "node to drive; expected hole_diameter >= a",
                        D, a);
        if (!(s->impact.udot_r < mp.cl))
            return scene_fail(w, s, e, ERR_SCENE_RANGE, "impact.udot_r",
                        "a drive at %g m/s outruns the P wave; expected udot_r < c_l = %.1f m/s",
                        s->impact.udot_r, mp.cl);
    }
    if (s->render.on && s->render.bonds_view && !s->render.window_on)
        return scene_fail(w, s, e, ERR_SCENE_INCONSISTENT, "render.bonds",
                    "the bond-level view draws every bond of a window; expected render.window too, "
                    "e.g. window: [0, 0, 2e-3, 2e-3]");
    return ERR_OK;
}

err_code scene_validate(const scene_t *s, err_t *e) { return scene_validate_walk(NULL, s, e); }

