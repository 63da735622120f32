#!/usr/bin/env python3
"""convergence_tables.py: the tables of docs/accuracy.md, "Convergence at fixed fracture energy",
from the sweep.csv files of bench/convergence.sh.
usage: bench/convergence_tables.py OUT_DIR
Observed order (Richardson, from the three finest spacings h1 < h2 < h3 of one ratio r):
  R = (f3 - f2) / (f2 - f1),  p = ln R / ln r,  f_inf = f1 - (f2 - f1) / (r^p - 1).
(f = f_inf + c h^p gives R = r^p.)  R > 1 is convergence at order p > 0; R <= 0 (the differences
change sign) or 0 < R <= 1 (they grow on refinement) is no observed convergence, printed as such."""
import csv, math, os, sys

O = sys.argv[1]
METRICS = [("fragments", "fragments", "%.0f"), ("A_mean_mm2", "A_mean (mm²)", "%.3g"),
           ("b_per_mm2", "b (1/mm²)", "%.3g"), ("primary_cracks", "primary", "%.0f"),
           ("branches", "branches", "%.0f"), ("Nc_0.25", "N_c(0.25)", "%.0f"), ("Nc_0.45", "N_c(0.45)", "%.0f"),
           ("Nc_0.75", "N_c(0.75)", "%.0f"), ("v_over_cr_median", "v/c_r median", "%.3f"),
           ("broken_per_mm2", "broken bonds/mm²", "%.1f"), ("crack_mm_per_mm2", "crack mm/mm²", "%.3f")]

def rd(name):
    p = f"{O}/{name}/sweep.csv"
    return list(csv.DictReader(open(p))) if os.path.exists(p) else []

def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan

def fmt(v, f):
    return "-" if math.isnan(v) else f % v

def table(rows, title):
    print(f"#### {title}\n")
    heads = ["a (mm)", "nodes", "eps_b", "wall (s)", "peak (MB)"] + [h for _, h, _ in METRICS]
    print("| " + " | ".join(heads) + " |")
    print("|" + "---|" * len(heads))
    for r in rows:
        cells = [fmt(num(r["lattice.a_m"]) * 1e3, "%.4g"), fmt(num(r["nodes"]), "%.0f"),
                 fmt(num(r.get("eps_b", "nan")), "%.5f"), fmt(num(r["wall_s"]), "%.1f"), fmt(num(r["peak_MB"]), "%.0f")]
        cells += [fmt(num(r.get(c, "nan")), f) for c, _, f in METRICS]
        print("| " + " | ".join(cells) + " |")
    print()

def order(rows, col):
    pts = sorted((num(r["lattice.a_m"]), num(r.get(col, "nan"))) for r in rows)
    pts = [p for p in pts if not math.isnan(p[1])]
    if len(pts) < 3:
        return "-"
    (h1, f1), (h2, f2), (h3, f3) = pts[:3]
    r = h2 / h1
    if abs(h3 / h2 - r) > 1e-3 * r:
        return "spacings not of one ratio"
    if f2 == f1:
        return "equal at the two finest (%.4g)%s" % (f1, "" if f3 == f2 else ", not at the third (%.4g)" % f3)
    R = (f3 - f2) / (f2 - f1)
    if R <= 0:
        return "no (differences change sign, R = %.2f)" % R
    if R <= 1:
        return "no (differences grow on refinement, R = %.2f)" % R
    p = math.log(R) / math.log(r)
    finf = f1 - (f2 - f1) / (r ** p - 1)
    return "p = %.2f, extrapolated %.4g" % (p, finf)

def orders(rows, title):
    print(f"#### {title}: observed order from the three finest spacings\n")
    print("| metric | order |")
    print("|---|---|")
    for c, h, _ in METRICS:
        print(f"| {h} | {order(rows, c)} |")
    print()

for part, what in [("gc", "fixed G_c"), ("gc035", "fixed G_c, a = 0.035 mm"), ("eps", "fixed eps_b = 0.003")]:
    rows = rd(part)
    for faces in ("study", "free"):
        sel = [r for r in rows if r.get("fracture.crack_faces") == faces and r["status"] == "ok"]
        if not sel:
            continue
        sel.sort(key=lambda r: -num(r["lattice.a_m"]))
        if part == "eps":
            for r in sel:
                r.setdefault("eps_b", "0.003")
        table(sel, f"{what}, crack faces {faces}")
        if part == "gc":
            extra = [r for r in rd("gc035") if r.get("fracture.crack_faces") == faces and r["status"] == "ok"]
            orders(sel, f"{what}, {faces}")
            if extra:
                orders(sel + extra, f"{what}, {faces}, with a = 0.035 mm")
        elif part != "gc035":
            orders(sel, f"{what}, {faces}")
