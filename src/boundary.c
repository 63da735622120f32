/* boundary.c: grips and tractions on the edges of a square or rectangular plate (docs/model.md §4a). */
#include "boundary.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"

const char *boundary_side_name(int side)
{
    static const char *const names[] = {"top", "bottom", "left", "right"};
    return side >= 0 && side < BOUNDARY_SIDES ? names[side] : "?";
}

void boundary_free(boundary_t *bnd)
{
    free(bnd->side), free(bnd->fix), free(bnd->fdx), free(bnd->fdy);
    free(bnd->upx), free(bnd->upy), free(bnd->tfx), free(bnd->tfy);
    memset(bnd, 0, sizeof *bnd);
}

/* Plate-frame vector to the computational frame (the inverse of lattice_vec_to_plate). */
static void to_comp(const lattice_t *lat, double px, double py, double *x, double *y)
{
    if (lat->angle == 0.0) {
        *x = px, *y = py;
        return;
    }
    double c = cos(lat->angle), s = sin(lat->angle);
    *x = c * px + s * py;
    *y = -s * px + c * py;
}

err_code boundary_create(boundary_t *bnd, const lattice_t *lat, const scene_t *s, err_t *e)
{
    memset(bnd, 0, sizeof *bnd);
    size_t n = lat->n;
    bnd->n = n;
    bnd->side = malloc(n), bnd->fix = calloc(n, 1);
    bnd->fdx = calloc(n, sizeof(double)), bnd->fdy = calloc(n, sizeof(double));
    bnd->upx = calloc(n, sizeof(double)), bnd->upy = calloc(n, sizeof(double));
    bnd->tfx = calloc(n, sizeof(double)), bnd->tfy = calloc(n, sizeof(double));
    if (!bnd->side || !bnd->fix || !bnd->fdx || !bnd->fdy || !bnd->upx || !bnd->upy || !bnd->tfx ||
        !bnd->tfy) {
        boundary_free(bnd);
        return err_set(e, ERR_NOMEM, "cannot allocate the boundary of %zu nodes", n);
    }
    double half = 0.5 * s->plate.size, half_y = 0.5 * scene_plate_height(s), a = lat->a;
    for (size_t i = 0; i < n; i++) {
        bnd->side[i] = -1;
        bool outline = false;
        for (int d = 0; d < 6 && !outline; d++)
            outline = lattice_neighbor(lat, i, d) < 0;
        if (!outline)
            continue;
        double px, py;
        lattice_to_plate(lat, lat->x[i], lat->y[i], &px, &py);
        int sd = py >= half_y - a ? BOUNDARY_TOP : py <= -half_y + a ? BOUNDARY_BOTTOM
                 : px <= -half + a ? BOUNDARY_LEFT : px >= half - a ? BOUNDARY_RIGHT : -1;
        if (sd < 0)
            continue;
        bnd->side[i] = (int8_t)sd;
        bnd->count[sd]++;
    }
    /* Plate-frame axes in the computational frame. */
    double ex[2], ey[2];
    to_comp(lat, 1, 0, &ex[0], &ex[1]);
    to_comp(lat, 0, 1, &ey[0], &ey[1]);
    bool held_x = false, held_y = false;
    double m = s->material.rho * lat->node_area, L = s->plate.size, H = scene_plate_height(s);
    for (size_t i = 0; i < n; i++) {
        int sd = bnd->side[i];
        if (sd < 0)
            continue;
        const scene_edge *g = &s->boundary.edge[sd];
        if (g->kind == EDGE_GRIP) {
            bnd->grips = true;
            double vx = g->has_ux ? g->ux : 0, vy = g->has_uy ? g->uy : 0;
            bnd->upx[i] = vx * ex[0] + vy * ey[0];
            bnd->upy[i] = vx * ex[1] + vy * ey[1];
            if (g->has_ux && g->has_uy) {
                bnd->fix[i] = 2;
            } else {
                bnd->fix[i] = 1;
                const double *f = g->has_ux ? ey : ex;
                bnd->fdx[i] = f[0], bnd->fdy[i] = f[1];
            }
            held_x = held_x || g->has_ux;
            held_y = held_y || g->has_uy;
        } else if (g->kind == EDGE_TRACTION) {
            bnd->tractions = true;
            /* The edge's force t times its length (L for top and bottom, H for left and
             * right) in equal shares, per unit mass. */
            double share = (sd == BOUNDARY_TOP || sd == BOUNDARY_BOTTOM ? L : H) / (double)bnd->count[sd] / m;
            double fx = g->tx * share, fy = g->ty * share;
            bnd->tfx[i] = fx * ex[0] + fy * ey[0];
            bnd->tfy[i] = fx * ex[1] + fy * ey[1];
        }
    }
    if (bnd->grips) {
        if (!held_x)
            bnd->null_x[bnd->nnull] = ex[0], bnd->null_y[bnd->nnull++] = ex[1];
        if (!held_y)
            bnd->null_x[bnd->nnull] = ey[0], bnd->null_y[bnd->nnull++] = ey[1];
    }
    return ERR_OK;
}

/* Removes from (vx, vy) its components along the unresisted translations (over the nodes
 * that have bonds; the null directions are orthonormal). */
static void project(const boundary_t *bnd, const lattice_t *lat, double *vx, double *vy)
{
    for (int q = 0; q < bnd->nnull; q++) {
        double tx = bnd->null_x[q], ty = bnd->null_y[q], s = 0;
        size_t cnt = 0;
        for (size_t i = 0; i < lat->n; i++)
            if (lat->mask[i]) {
                s += vx[i] * tx + vy[i] * ty;
                cnt++;
            }
        if (!cnt)
            continue;
        s /= (double)cnt;
        for (size_t i = 0; i < lat->n; i++)
            if (lat->mask[i]) {
                vx[i] -= s * tx;
                vy[i] -= s * ty;
            }
    }
}

/* v onto the free subspace of each node. */
static void restrict_free(const boundary_t *bnd, size_t n, double *vx, double *vy)
{
    for (size_t i = 0; i < n; i++) {
        if (bnd->fix[i] == 2) {
            vx[i] = vy[i] = 0;
        } else if (bnd->fix[i] == 1) {
            double p = vx[i] * bnd->fdx[i] + vy[i] * bnd->fdy[i];
            vx[i] = p * bnd->fdx[i];
            vy[i] = p * bnd->fdy[i];
        }
    }
}

static double dot(size_t n, const double *ax, const double *ay, const double *bx, const double *by)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += ax[i] * bx[i] + ay[i] * by[i];
    return s;
}

err_code boundary_solve(const boundary_t *bnd, const lattice_t *lat, double kn, double kt,
                        const double *bx, const double *by, double scale, double *ux,
                        double *uy, const solve_opts *o, solve_stats *st, err_t *e)
{
    double t0 = clock_seconds();
    size_t n = lat->n;
    double tol = o && o->tol > 0 ? o->tol : 1e-10;
    int max_iter = o && o->max_iter > 0 ? o->max_iter : 20000;
    double *w = malloc(10 * n * sizeof(double));
    if (!w)
        return err_set(e, ERR_NOMEM, "cannot allocate the boundary solve of %zu nodes", n);
    double *rx = w, *ry = w + n, *zx = w + 2 * n, *zy = w + 3 * n, *px = w + 4 * n, *py = w + 5 * n;
    double *qx = w + 6 * n, *qy = w + 7 * n, *fx = w + 8 * n, *fy = w + 9 * n;
    /* The load and the start: held components at their values, free ones at zero. */
    for (size_t i = 0; i < n; i++) {
        fx[i] = (bx ? bx[i] : 0) + scale * bnd->tfx[i];
        fy[i] = (by ? by[i] : 0) + scale * bnd->tfy[i];
        ux[i] = scale * bnd->upx[i];
        uy[i] = scale * bnd->upy[i];
    }
    /* The 2x2 diagonal block of each node's stencil, inverted on its free subspace. */
    double *dinv = malloc(4 * n * sizeof(double));
    if (!dinv) {
        free(w);
        return err_set(e, ERR_NOMEM, "cannot allocate the boundary solve of %zu nodes", n);
    }
    for (size_t i = 0; i < n; i++) {
        double D[3] = {0, 0, 0};
        for (int d = 0; d < 6; d++)
            if (lat->mask[i] >> d & 1) {
                double x = lattice_dir_x[d], y = lattice_dir_y[d];
                D[0] += (kn - kt) * x * x + kt, D[1] += (kn - kt) * x * y, D[2] += (kn - kt) * y * y + kt;
            }
        double *r = dinv + 4 * i;
        r[0] = r[1] = r[2] = r[3] = 0;
        if (bnd->fix[i] == 1) {
            double fxd = bnd->fdx[i], fyd = bnd->fdy[i];
            double dd = fxd * (D[0] * fxd + D[1] * fyd) + fyd * (D[1] * fxd + D[2] * fyd);
            if (dd > 0)
                r[0] = fxd * fxd / dd, r[1] = r[2] = fxd * fyd / dd, r[3] = fyd * fyd / dd;
        } else if (bnd->fix[i] == 0) {
            double det = D[0] * D[2] - D[1] * D[1], tr = D[0] + D[2];
            if (det > 1e-12 * tr * tr)
                r[0] = D[2] / det, r[1] = r[2] = -D[1] / det, r[3] = D[0] / det;
            else if (tr > 0)
                r[0] = D[0] / (tr * tr), r[1] = r[2] = D[1] / (tr * tr), r[3] = D[2] / (tr * tr);
        }
    }
    lattice_apply_stiffness(lat, kn, kt, ux, uy, qx, qy);
    for (size_t i = 0; i < n; i++)
        rx[i] = fx[i] - qx[i], ry[i] = fy[i] - qy[i];
    restrict_free(bnd, n, rx, ry);
    project(bnd, lat, rx, ry);
    double r0 = sqrt(dot(n, rx, ry, rx, ry)), rn = r0, rz = 0;
    int it = 0;
    err_code rc = ERR_OK;
    if (r0 > 0) {
        for (; it < max_iter; it++) {
            if (o && o->stop && *o->stop)
                break;
            for (size_t i = 0; i < n; i++) {
                const double *m = dinv + 4 * i;
                zx[i] = m[0] * rx[i] + m[1] * ry[i];
                zy[i] = m[2] * rx[i] + m[3] * ry[i];
            }
            project(bnd, lat, zx, zy);
            double rz1 = dot(n, rx, ry, zx, zy);
            double beta = it ? rz1 / rz : 0;
            rz = rz1;
            for (size_t i = 0; i < n; i++)
                px[i] = zx[i] + beta * px[i], py[i] = zy[i] + beta * py[i];
            lattice_apply_stiffness(lat, kn, kt, px, py, qx, qy);
            restrict_free(bnd, n, qx, qy);
            double pq = dot(n, px, py, qx, qy);
            if (!(pq > 0))
                break;
            double alpha = rz / pq;
            for (size_t i = 0; i < n; i++) {
                ux[i] += alpha * px[i], uy[i] += alpha * py[i];
                rx[i] -= alpha * qx[i], ry[i] -= alpha * qy[i];
            }
            rn = sqrt(dot(n, rx, ry, rx, ry));
            if (rn <= tol * r0) {
                it++;
                break;
            }
        }
        /* The residual recomputed from scratch. */
        lattice_apply_stiffness(lat, kn, kt, ux, uy, qx, qy);
        for (size_t i = 0; i < n; i++)
            rx[i] = fx[i] - qx[i], ry[i] = fy[i] - qy[i];
        restrict_free(bnd, n, rx, ry);
        project(bnd, lat, rx, ry);
        rn = sqrt(dot(n, rx, ry, rx, ry));
        if (!(rn <= 10 * tol * r0) && o && o->stop && *o->stop)
            rc = err_set(e, ERR_INTERRUPTED,
                         "interrupted in the static stage: solver pcg-jacobi-grips at relative residual "
                         "%.3g after %d iterations (target %.3g); nothing of the static stage is kept",
                         rn / r0, it, tol);
        else if (!(rn <= 10 * tol * r0))
            rc = err_set(e, ERR_SOLVE,
                         "the static solve with grips reached a relative residual of %.3g after %d "
                         "iterations, not static.tol = %.3g; expected convergence (raise "
                         "static.max_iter)",
                         rn / r0, it, tol);
    }
    if (st) {
        memset(st, 0, sizeof *st);
        st->method = "pcg-jacobi-grips";
        st->iterations = it;
        st->residual_initial = 1.0;
        st->relative_residual = r0 > 0 ? rn / r0 : 0;
        st->seconds = clock_seconds() - t0;
        st->levels = 1;
        st->bytes = 14 * n * sizeof(double);
    }
    free(w), free(dinv);
    return rc;
}

void boundary_reactions(const boundary_t *bnd, const lattice_t *lat, double kn, double kt,
                        double rho, const double *bx, const double *by, const double *ux,
                        const double *uy, double F[BOUNDARY_SIDES][2])
{
    memset(F, 0, sizeof(double) * 2 * BOUNDARY_SIDES);
    double m = rho * lat->node_area;
    const long *off;
    for (size_t i = 0; i < lat->n; i++) {
        int sd = bnd->side[i];
        if (sd < 0 || (!bnd->fix[i] && bnd->tfx[i] == 0 && bnd->tfy[i] == 0))
            continue;
        /* (A u)_i over the node's intact bonds. */
        off = lat->row_off[lat->row_of[i]];
        double ax = 0, ay = 0;
        for (int d = 0; d < 6; d++)
            if (lat->mask[i] >> d & 1) {
                size_t j = (size_t)((long)i + off[d]);
                double dx = ux[j] - ux[i], dy = uy[j] - uy[i], rx = lattice_dir_x[d], ry = lattice_dir_y[d];
                double dn = (kn - kt) * (dx * rx + dy * ry);
                ax -= dn * rx + kt * dx;
                ay -= dn * ry + kt * dy;
            }
        double gx = m * (ax - (bx ? bx[i] : 0)), gy = m * (ay - (by ? by[i] : 0));
        double pxv, pyv;
        lattice_vec_to_plate(lat, gx, gy, &pxv, &pyv);
        F[sd][0] += pxv;
        F[sd][1] += pyv;
    }
}
