#!/usr/bin/env python3
"""glass_tables.py: the tables of docs/validation.md from the sweeps of bench/glass.sh.
usage: bench/glass_tables.py OUT_DIR
Crack speeds: the median of the consecutive-bond speeds (analysis bond_v_over_cr_median), the
median of the crack tips' least-squares speeds (analysis v_over_cr_median), the median of
the 10-bond window speeds of the traced chains (analysis/fig8_speed_window_chain*.csv), and the
median over primary cracks at least 5 mm long of each crack's mean speed, its length over the
time from its first to its last bond (analysis/crack_chains.csv)."""
import csv, glob, json, math, os, statistics, sys

O = sys.argv[1]

def med(v):
    v = [x for x in v if math.isfinite(x)]
    return statistics.median(v) if v else math.nan

def speeds(run):
    an = f"{run}/analysis"
    win = []
    for f in glob.glob(f"{an}/fig8_speed_window_chain*.csv"):
        win += [float(r["v_over_cr"]) for r in csv.DictReader(open(f))]
    L = json.load(open(f"{run}/summary.json"))
    prim = []
    p = f"{an}/crack_chains.csv"
    if os.path.exists(p):
        for r in csv.DictReader(open(p)):
            dt = float(r["tn_last"]) - float(r["tn_first"])
            if r["primary"] == "1" and float(r["length_mm"]) >= 5 and dt > 0:
                prim.append(float(r["length_mm"]) * 2 / (60.0 * dt))  # v / c_r = ds 2 / (L dtn), L in mm
    return med(win), med(prim), len(prim)

def f(v, fmt):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt % v

rows = []
for ct in (30, 45, 60):
    p = f"{O}/ct{ct}/sweep.csv"
    if not os.path.exists(p):
        continue
    for r in csv.DictReader(open(p)):
        if r["status"] != "ok":
            continue
        run = f"{O}/ct{ct}/{r['run']}"
        d = json.load(open(f"{run}/summary.json"))
        an, st = d["analysis"], d["static"]
        fr = d.get("fracture", {})
        w, pm, npm = speeds(run)
        rows.append(dict(ct=ct, faces=r["fracture.crack_faces"], a=float(r["lattice.a_m"]) * 1e3,
                         eps_b=fr.get("eps_b", math.nan), strength=fr.get("strength_MPa", math.nan),
                         CT=st["sigma_e_max_MPa"], U0=st["stored_energy_J_per_m"], nodes=d["nodes"],
                         wall=float(r["wall_s"]), frag=an["fragments"], A=an["A_mean_mm2"],
                         b=an["b_per_mm2"] if an["b_per_mm2"] is not None else math.nan,
                         nc=[float(r[k]) for k in ("Nc_0.25", "Nc_0.45", "Nc_0.75")],
                         prim=an["primary_cracks"], br=an["branches"], broken=d["dynamic"]["bonds_broken"],
                         v1=an["bond_v_over_cr_median"] if an.get("bond_v_over_cr_median") is not None else math.nan,
                         vt=an["v_over_cr_median"] if an.get("v_over_cr_median") is not None else math.nan,
                         vw=w, vp=pm, npm=npm, cr=d["c_r"]))

for faces in ("free", "study"):
    sel = [r for r in rows if r["faces"] == faces]
    if not sel:
        continue
    print(f"#### crack faces {faces}\n")
    print("| CT (MPa) | a (mm) | eps_b | E' eps_b (MPa) | U0 (J/m) | nodes | wall (s) | fragments | A_mean (mm²) | "
          "b (1/mm²) | N_c(0.25) | N_c(0.45) | N_c(0.75) | primary | branches | broken bonds | v/c_r bonds | "
          "v/c_r tips | v/c_r window | primary mean v/c_r (n) | primary mean v (m/s) |")
    print("|" + "---|" * 21)
    for r in sorted(sel, key=lambda r: (r["ct"], -r["a"])):
        print("| " + " | ".join([f(r["CT"], "%.1f"), f(r["a"], "%.2g"), f(r["eps_b"], "%.5f"), f(r["strength"], "%.1f"),
                                 f(r["U0"], "%.3g"), f(r["nodes"], "%d"), f(r["wall"], "%.0f"), f(r["frag"], "%d"),
                                 f(r["A"], "%.3g"), f(r["b"], "%.3g")] + [f(x, "%.0f") for x in r["nc"]] +
                                [f(r["prim"], "%d"), f(r["br"], "%d"), f(r["broken"], "%d"), f(r["v1"], "%.3f"),
                                 f(r["vt"], "%.3f"), f(r["vw"], "%.3f"), f(r["vp"], "%.3f") + " (%d)" % r["npm"],
                                 f(r["vp"] * r["cr"], "%.0f")]) + " |")
    print()
    # Each scene runs at its coarsest usable spacing and a finer one: the slopes go over the
    # three coarse runs and over the three fine ones (and over the runs at a common spacing).
    for r in sel:
        r["level"] = sorted({q["a"] for q in sel if q["ct"] == r["ct"]}, reverse=True).index(r["a"])
    groups = [("coarsest usable spacing of each scene", lambda r: r["level"] == 0),
              ("finer spacing of each scene", lambda r: r["level"] == 1)]
    groups += [(f"a = {a:.2g} mm", lambda r, a=a: r["a"] == a) for a in sorted({r["a"] for r in sel}, reverse=True)]
    for what, keep in groups:
        pts = [(math.log(r["U0"]), math.log(r["CT"]), math.log(r["frag"])) for r in sel if keep(r) and r["frag"] > 1]
        if len([r for r in sel if keep(r)]) < 2:
            continue
        if len(pts) < 2:
            print(f"{what}: fewer than two runs with more than one fragment, no slope\n")
            continue
        def slope(i):
            xs, ys = [p[i] for p in pts], [p[2] for p in pts]
            mx, my = statistics.mean(xs), statistics.mean(ys)
            return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        print(f"{what}: log-log slope of fragments against U0 {slope(0):.2f}, against CT {slope(1):.2f} "
              f"({len(pts)} runs)\n")
