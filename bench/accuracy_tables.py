#!/usr/bin/env python3
"""accuracy_tables.py: markdown tables of docs/accuracy.md from the sweep.csv files of bench/accuracy.sh.
usage: bench/accuracy_tables.py OUT_DIR"""
import csv, math, statistics, sys

O = sys.argv[1]
def rd(name): return list(csv.DictReader(open(f"{O}/{name}/sweep.csv")))
def f(x, fmt="%.4g"):
    try:
        v = float(x)
    except ValueError:
        return x
    return "-" if math.isnan(v) else fmt % v
def table(rows, cols, heads):
    print("| " + " | ".join(heads) + " |")
    print("|" + "---|" * len(heads))
    for r in rows:
        print("| " + " | ".join(f(r[c]) if c in r else "-" for c in cols) + " |")
    print()
def orders(rows, key, col):
    out = []
    for p, q in zip(rows, rows[1:]):
        e0, e1 = abs(float(p[col])), abs(float(q[col]))
        out.append("%.2f" % (math.log(e0 / e1) / math.log(float(p[key]) / float(q[key]))) if e0 > 0 and e1 > 0 else "-")
    return ", ".join(out)

print("### spacing, case 2 (full run)\n")
sp = rd("spacing")
table(sp, ["lattice.a_m", "nodes", "wall_s", "dynamic_s", "peak_MB", "fragments", "A_mean_mm2", "b_per_mm2",
           "Nc_0.25", "Nc_0.45", "Nc_0.75", "t_last_break", "broken_bonds", "cP_over_cl", "cS_over_cs", "budget_residual"],
      ["a (m)", "nodes", "wall (s)", "dynamic (s)", "peak (MB)", "fragments", "A_mean (mm²)", "b (1/mm²)",
       "N_c(0.25)", "N_c(0.45)", "N_c(0.75)", "t_last_break", "broken bonds", "c_P/c_l", "c_S/c_s", "budget residual"])
for c in ["cP_over_cl", "cS_over_cs"]:
    for r in sp: r[c + "_e"] = abs(float(r[c]) - 1)
    print(f"observed order of |{c} - 1|: " + orders(sp, "lattice.a_m", c + "_e") + "\n")
print("### spacing, case 2 (static stage)\n")
st = rd("static")
table(st, ["lattice.a_m", "nodes", "wall_s", "solver_s", "peak_MB", "iterations", "sigma_e_max_MPa", "bond_strain_max",
           "rel_sigma_e_max_MPa", "rel_bond_strain_max"],
      ["a (m)", "nodes", "wall (s)", "solver (s)", "peak (MB)", "iterations", "sigma_e_max (MPa)", "bond strain max",
       "rel. diff sigma_e_max", "rel. diff bond strain"])
print("### spacing, disk against the closed form\n")
dk = rd("disk")
table(dk, ["lattice.a_m", "nodes", "wall_s", "solver_s", "peak_MB", "centre_err", "ring_err", "rim_err", "rms_err"],
      ["a (m)", "nodes", "wall (s)", "solver (s)", "peak (MB)", "centre", "ring (2a in)", "rim nodes", "interior rms"])
for c in ["centre_err", "ring_err", "rim_err", "rms_err"]:
    print(f"observed order of {c}: " + orders(dk, "lattice.a_m", c) + "\n")
print("### time step, case 2 at a = 0.2 mm\n")
dt = rd("dt")
table(dt, ["dynamics.dt_factor", "wall_s", "dynamic_s", "fragments", "A_mean_mm2", "b_per_mm2", "Nc_0.45", "t_last_break",
           "broken_bonds", "rel_fragments", "rel_A_mean_mm2", "rel_broken_bonds", "cP_over_cl", "cS_over_cs", "budget_residual"],
      ["dt_factor", "wall (s)", "dynamic (s)", "fragments", "A_mean (mm²)", "b (1/mm²)", "N_c(0.45)", "t_last_break",
       "broken bonds", "rel fragments", "rel A_mean", "rel broken", "c_P/c_l", "c_S/c_s", "budget residual"])
print("### static tolerance and solver, disk at a = 0.1 mm\n")
tl = rd("tol")
table(tl, ["static.solver", "static.tol", "iterations", "residual", "solver_s", "wall_s", "centre_err", "rms_err",
           "rel_sigma_e_max_MPa", "rel_bond_strain_max"],
      ["solver", "tol", "iterations", "final residual", "solver (s)", "wall (s)", "centre err", "rms err",
       "rel sigma_e_max", "rel bond strain"])
for name in ["mesh", "mesh-exact"]:
    try:
        ms = rd(name)
    except OSError:
        continue
    print(f"### mesh independence ({name}), case 2 at a = 0.2 mm\n")
    table(ms, [k for k in ms[0] if k.startswith("lattice.angle") or k.startswith("fracture.seed")] +
          ["fragments", "A_mean_mm2", "b_per_mm2", "Nc_0.45", "broken_bonds", "crack_c6", "crack_r6", "crack_c4"],
          [k for k in ms[0] if k.startswith("lattice.angle") or k.startswith("fracture.seed")] +
          ["fragments", "A_mean (mm²)", "b (1/mm²)", "N_c(0.45)", "broken bonds", "c6", "r6", "c4"])
    if name == "mesh":
        print("| angle | " + " | ".join(["fragments", "A_mean (mm²)", "b (1/mm²)", "broken bonds", "c6", "r6"]) + " |")
        print("|---|" + "---|" * 6)
        for ang in sorted({r["lattice.angle_deg"] for r in ms}, key=float):
            g = [r for r in ms if r["lattice.angle_deg"] == ang]
            cells = []
            for c in ["fragments", "A_mean_mm2", "b_per_mm2", "broken_bonds", "crack_c6", "crack_r6"]:
                v = [float(r[c]) for r in g]
                cells.append("%.4g ± %.2g" % (statistics.mean(v), statistics.stdev(v)))
            print(f"| {ang} | " + " | ".join(cells) + " |")
        print()
