/* flaw.c: initial flaws cut into the network before the static stage. */
#include "flaw.h"

#include <math.h>

/* The flaw's ends in the computational frame: the plate frame rotated back by the
 * lattice angle (lattice_to_plate is the forward rotation about the plate centre). */
static void flaw_ends(const lattice_t *lat, const scene_flaw *f, double p[4])
{
    double th = f->angle_deg * M_PI / 180.0, h = 0.5 * f->length;
    double ex = f->angle_deg == 0.0 ? 1.0 : cos(th), ey = f->angle_deg == 0.0 ? 0.0 : sin(th);
    double q[4] = {f->x - h * ex, f->y - h * ey, f->x + h * ex, f->y + h * ey};
    double c = lat->angle == 0.0 ? 1.0 : cos(lat->angle), s = lat->angle == 0.0 ? 0.0 : sin(lat->angle);
    for (int k = 0; k < 2; k++) {
        p[2 * k] = c * q[2 * k] + s * q[2 * k + 1];
        p[2 * k + 1] = -s * q[2 * k] + c * q[2 * k + 1];
    }
}

/* Side of point (x, y) to the line a-b: +1 or -1, 0 counted as +1. */
static int side(const double p[4], double x, double y)
{
    double d = (p[2] - p[0]) * (y - p[1]) - (p[3] - p[1]) * (x - p[0]);
    return d >= 0 ? 1 : -1;
}

static bool crosses(const double p[4], double x0, double y0, double x1, double y1)
{
    if (side(p, x0, y0) == side(p, x1, y1))
        return false;
    /* The bond's line separates the flaw's ends (ties to the bond's positive side too). */
    double q[4] = {x0, y0, x1, y1};
    return side(q, p[0], p[1]) != side(q, p[2], p[3]);
}

bool flaw_crosses(const lattice_t *lat, const scene_flaw *f, double x0, double y0, double x1,
                  double y1)
{
    double p[4];
    flaw_ends(lat, f, p);
    return crosses(p, x0, y0, x1, y1);
}

bool flaw_bond(const lattice_t *lat, const scene_t *s, size_t b)
{
    size_t i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    for (int q = 0; q < s->n_flaws; q++)
        if (flaw_crosses(lat, &s->flaws[q], lat->x[i], lat->y[i], lat->x[j], lat->y[j]))
            return true;
    return false;
}

size_t flaw_cut(lattice_t *lat, const scene_t *s)
{
    size_t cut = 0;
    for (int q = 0; q < s->n_flaws; q++) {
        double p[4];
        flaw_ends(lat, &s->flaws[q], p);
        double x0 = fmin(p[0], p[2]) - lat->a, x1 = fmax(p[0], p[2]) + lat->a;
        double y0 = fmin(p[1], p[3]) - lat->a, y1 = fmax(p[1], p[3]) + lat->a;
        for (size_t i = 0; i < lat->n; i++) {
            if (lat->x[i] < x0 || lat->x[i] > x1 || lat->y[i] < y0 || lat->y[i] > y1)
                continue;
            for (int k = 0; k < 3; k++) {
                size_t b = 3 * i + (size_t)k;
                if (lat->bond[b] != BOND_INTACT)
                    continue;
                size_t a, j;
                lattice_bond_nodes(lat, b, &a, &j);
                if (crosses(p, lat->x[i], lat->y[i], lat->x[j], lat->y[j])) {
                    lattice_cut_bond(lat, b, BOND_REMOVED);
                    cut++;
                }
            }
        }
    }
    return cut;
}
