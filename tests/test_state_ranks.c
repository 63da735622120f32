/* test_state_ranks.c: each MPI rank holds the dynamic state of its own rows and halos only
 * (docs/scaling.md, Memory per rank).  Case 2 at a = 0.2 mm (104,447 nodes), run alone and
 * under mpirun -np 2 and 3.  On every rank a state split over the ranks (step_init_ranks)
 * and a whole-plate state (step_init, on a lattice of its own) step 30 steps through the
 * strike; then
 *   - the split state's owned nodes hold the whole state's u_n and u_{n-1} bit for bit, and
 *     its energy sample is the whole state's;
 *   - it holds the rows [own0 - 2, own1 + 2) and no others;
 *   - its bytes (step_state_bytes) are the whole state's less the per-node arrays (u_n,
 *     u_{n-1}, the loads, T, e: 8 B each, the breaking measure 4 B) of every node it does
 *     not hold, within a page an array: on 2 ranks each rank's dynamic arrays are then about
 *     half a one-rank run's, the halo and padding accounted for;
 *   - no page of its u_n beyond its rows, halos and padding is resident (mincore), where the
 *     whole state's every page is: a state allocated whole on every rank fails here. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "par.h"
#include "step.h"
#include "test_plate.h"

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    scene_t s;
    material_props mp;
    lattice_t lat, lat1;
    prestress_t ps;
    err_t e = {0};
    const char *sets[] = {"lattice.a=2e-4"};
    if (!t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e) == ERR_OK, "scene", "%s",
                 e.msg) ||
        !plate_setup(&s, &mp, &lat, &ps) ||
        !t_check(lattice_create(&lat1, &s, &e) == ERR_OK, "a second lattice", "%s", e.msg))
        return par_max_int(t_done());
    step_state st, w;
    bool ok = t_check(step_init_ranks(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, true, &e) == ERR_OK,
                      "the state split over the ranks", "%s", e.msg) &&
              t_check(step_init(&w, &lat1, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) == ERR_OK, "the whole state",
                      "%s", e.msg);
    /* The bytes before any step (the break lists, which grow with a step's breaks, equal). */
    size_t bs = ok ? step_state_bytes(&st) : 0, bw = ok ? step_state_bytes(&w) : 0;
    size_t nb = 0, nw = 0;
    series_rec rs = {0}, rw = {0};
    for (int k = 0; ok && k < 30; k++)
        ok = t_check(step_advance(&st, k == 29, &rs, &nb, &e) == ERR_OK, "30 split steps", "%s", e.msg) &&
             t_check(step_advance(&w, k == 29, &rw, &nw, &e) == ERR_OK, "30 whole steps", "%s", e.msg);
    if (ok) {
        size_t lo, hi, diff = 0;
        step_own_nodes(&st, &lo, &hi);
        for (size_t i = lo; i < hi; i++) {
            const double a[4] = {st.ux[i], st.uy[i], st.uxp[i], st.uyp[i]}, b[4] = {w.ux[i], w.uy[i], w.uxp[i], w.uyp[i]};
            diff += memcmp(a, b, sizeof a) != 0;
        }
        t_check(diff == 0, "the split state's own nodes are the whole state's, bit for bit",
                "rank %d: %zu of its %zu nodes differ", par_rank(), diff, hi - lo);
        t_check(memcmp(&rs.K, &rw.K, sizeof rs.K) == 0 && memcmp(&rs.V, &rw.V, sizeof rs.V) == 0 &&
                    memcmp(&rs.residual, &rw.residual, sizeof rs.residual) == 0,
                "the energy sample is the whole state's, bit for bit", "K %.17g / %.17g, V %.17g / %.17g", rs.K,
                rw.K, rs.V, rw.V);

        int r0 = st.own0 >= 2 ? st.own0 - 2 : 0, r1 = st.own1 + 2 <= lat.nrows ? st.own1 + 2 : lat.nrows;
        t_check(st.hold0 == lat.row_start[r0] && st.hold1 == lat.row_start[r1],
                "each rank holds its rows and two halo rows each side", "rank %d holds [%zu, %zu), expected [%zu, %zu)",
                par_rank(), st.hold0, st.hold1, lat.row_start[r0], lat.row_start[r1]);

        /* Each array is indexed -pad .. n + pad - 1 and backed over the held nodes and pad
         * either side: elements [b0, b1) from its start. */
        size_t n = st.n, pad = st.pad, held = st.hold1 - st.hold0, np = n + 2 * pad;
        size_t b0 = st.hold0, b1 = st.hold1 + 2 * pad < np ? st.hold1 + 2 * pad : np;
        size_t per = 4 * 8 + 4 + (st.fcx ? 4 * 8 : 0) + (st.fex ? 2 * 8 : 0), narr = 5 + (st.fcx ? 4 : 0) + (st.fex ? 2 : 0);
        double expect = (double)bw - (double)per * (double)(np - (b1 - b0));
        double slack = (double)narr * 3.0 * (double)sysconf(_SC_PAGESIZE);
        t_check(fabs((double)bs - expect) <= slack, "the split state's bytes are the whole state's less the nodes it does not hold",
                "rank %d: %zu B against %.0f expected (whole %zu, %zu held nodes of %zu, %zu B a node)", par_rank(), bs,
                expect, bw, held, n, per);
        if (par_size() == 2) {
            double dyn_s = (double)per * (double)(b1 - b0), dyn_w = (double)per * (double)np;
            t_check(dyn_s < 0.6 * dyn_w, "on 2 ranks each rank's per-node arrays are about half the plate's",
                    "rank %d: %.0f B against %.0f for the whole plate", par_rank(), dyn_s, dyn_w);
        }

        /* Residency of u_n beyond the backed part (none), and of the whole state's (all). */
        size_t res = 0, all = 0, r2 = 0, a2 = 0, r, a;
        const double *base = st.ux - pad;
        t_resident(base, base + b0, &r, &a), res += r, all += a;
        t_resident(base + b1, base + np, &r, &a), res += r, all += a;
        t_resident(w.ux - pad, w.ux + n + pad, &r2, &a2);
        t_check(res == 0, "no page of u_n beyond the rank's rows, halos and padding is resident",
                "rank %d: %zu of %zu pages resident", par_rank(), res, all);
        t_check(a2 > 0 && r2 == a2, "every page of the whole state's u_n is resident (the check can fail)",
                "%zu of %zu", r2, a2);
        if (par_size() > 1)
            t_check(all > 0, "a rank of several has pages of u_n beyond its rows", "rank %d: %zu pages", par_rank(), all);
        if (par_root())
            printf("%d rank(s): %zu nodes; rank 0 holds %zu, step_state_bytes %zu against %zu whole (%.1f and %.1f B/node)\n",
                   par_size(), n, held, bs, bw, (double)bs / (double)n, (double)bw / (double)n);
    }
    step_free(&st);
    step_free(&w);
    prestress_free(&ps);
    lattice_destroy(&lat);
    lattice_destroy(&lat1);
    int status = par_max_int(t_done());
    par_finalize();
    return status;
}
