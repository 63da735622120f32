#!/usr/bin/env python3
"""glass_tables_check.py SRC: bench/glass_tables.py on a made-up sweep of one run reads each
speed from its own key: the consecutive-bond median from analysis.bond_v_over_cr_median, the
tips' median from analysis.v_over_cr_median (whose meaning changed, docs/output.md)."""
import json, os, subprocess, sys, tempfile

src = sys.argv[1]
with tempfile.TemporaryDirectory() as o:
    run = os.path.join(o, "ct30", "r1")
    os.makedirs(os.path.join(run, "analysis"))
    with open(os.path.join(o, "ct30", "sweep.csv"), "w") as f:
        f.write("fracture.crack_faces,lattice.a_m,run,status,wall_s,Nc_0.25,Nc_0.45,Nc_0.75\n"
                "free,2e-4,r1,ok,3.5,1,2,3\n")
    an = {"fragments": 5, "A_mean_mm2": 700.0, "b_per_mm2": None, "primary_cracks": 4, "branches": 2,
          "bond_v_over_cr_median": 0.123, "v_over_cr_median": 0.789}
    json.dump({"analysis": an, "static": {"sigma_e_max_MPa": 30.0, "stored_energy_J_per_m": 3.0},
               "fracture": {"eps_b": 0.0004, "strength_MPa": 30.4}, "nodes": 104447,
               "dynamic": {"bonds_broken": 999}, "c_r": 3141.5}, open(os.path.join(run, "summary.json"), "w"))
    out = subprocess.run([sys.executable, os.path.join(src, "bench", "glass_tables.py"), o], capture_output=True,
                         text=True, check=True).stdout
    head = next(l for l in out.splitlines() if l.startswith("| CT"))
    row = next(l for l in out.splitlines() if l.startswith("| 30.0"))
    cells = dict(zip([c.strip() for c in head.split("|")], [c.strip() for c in row.split("|")]))
    ok = cells.get("v/c_r bonds") == "0.123" and cells.get("v/c_r tips") == "0.789"
    print(("ok   " if ok else "FAIL ") + "glass_tables.py: bonds median %s (want 0.123), tips median %s (want 0.789)"
          % (cells.get("v/c_r bonds", cells.get("v/c_r single")), cells.get("v/c_r tips")))
    sys.exit(0 if ok else 1)
