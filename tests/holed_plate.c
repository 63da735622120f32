/* holed_plate.c: a plate with a hole and the bonds a straight cut crosses. */
#include "holed_plate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "material.h"
#include "testlib.h"

scene_t t_plate(plate_shape shape, double size, double a)
{
    scene_t s;
    memset(&s, 0, sizeof s);
    s.plate.shape = shape;
    s.plate.size = size;
    s.lattice.a = a;
    s.material = material_glass();
    return s;
}

void t_drill(lattice_t *lat, double r)
{
    for (size_t i = 0; i < lat->n; i++)
        if (hypot(lat->x[i], lat->y[i]) < r)
            lattice_remove_node(lat, i);
}

void t_holed_plate(lattice_t *lat, double size, double a, double hole_r)
{
    scene_t s = t_plate(PLATE_SQUARE, size, a);
    lattice_create(lat, &s, NULL);
    t_drill(lat, hole_r);
}

void t_random_damage(lattice_t *lat)
{
    t_holed_plate(lat, 4e-3, 0.1e-3, 0.5e-3);
    t_seed(12345);
    for (size_t b = 0; b < 3 * lat->n; b++)
        if (lat->bond[b] == BOND_INTACT && t_rand_uniform() < 0.55)
            lattice_cut_bond(lat, b, BOND_BROKEN);
}

/* Where segment P Q (a bond) crosses segment A B (the cut): the parameter along A B, or -1. */
static double cross(double px, double py, double qx, double qy, double ax, double ay, double bx,
                    double by)
{
    double rx = qx - px, ry = qy - py, sx = bx - ax, sy = by - ay;
    double den = rx * sy - ry * sx;
    if (fabs(den) < 1e-30)
        return -1;
    double t = ((ax - px) * sy - (ay - py) * sx) / den; /* along the bond */
    double u = ((ax - px) * ry - (ay - py) * rx) / den; /* along the cut */
    return t >= 0 && t <= 1 && u >= 0 && u <= 1 ? u : -1;
}

static int cmp_hit(const void *a, const void *b)
{
    const t_hit *x = a, *y = b;
    if (x->u != y->u)
        return (x->u > y->u) - (x->u < y->u);
    return (x->bond > y->bond) - (x->bond < y->bond);
}

size_t t_cut(const lattice_t *lat, double ax, double ay, double bx, double by, t_hit *h, size_t cap)
{
    size_t n = 0;
    double len = hypot(bx - ax, by - ay);
    for (size_t b = 0; b < 3 * lat->n && n < cap; b++) {
        if (lat->bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(lat, b, &i, &j);
        double u = cross(lat->x[i], lat->y[i], lat->x[j], lat->y[j], ax, ay, bx, by);
        if (u >= 0)
            h[n++] = (t_hit){(int64_t)b, u * len};
    }
    qsort(h, n, sizeof *h, cmp_hit);
    return n;
}
