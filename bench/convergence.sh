#!/bin/sh
# bench/convergence.sh: study case 2 at a fixed fracture energy against lattice spacing, in both
# crack-face readings, beside the fixed-eps_b series (docs/accuracy.md, "Convergence at fixed
# fracture energy").  Tables and observed orders: bench/convergence_tables.py OUT.
# usage: bench/convergence.sh RUPERT_BINARY OUT_DIR [PART...]
#   gc      fracture.G_c fixed at the value eps_b = 0.003 implies at a = 0.1 mm;
#           a = 0.2, 0.141, 0.1, 0.071, 0.05 mm (a ratio of sqrt 2), study and free
#   gc035   the same at a = 0.035 mm (3.33 M nodes, 2,263 steps)
#   eps     the contrast: fracture.eps_b = 0.003 at every spacing, a = 0.4 ... 0.071 mm
#   check   (after gc) a = 0.1 mm given as fracture.eps_b = 0.003 against the gc run there (the
#           G_c it implies): every fracture number of the two summary.json files must agree
# Every run uses --threads 2; run one part at a time on a shared machine.
set -eu
R=${1:?rupert binary}; O=${2:?output folder}; shift 2
S=$(cd "$(dirname "$0")/.." && pwd)/scenes/paper/case2.yaml
parts=${*:-gc eps check}
# G_c = C E' eps_b^2 a at a = 0.1 mm, eps_b = 0.003, to full precision, from the scene's E, nu and
# the C that rupert check prints (E' = 4 mu (lambda + mu) / (lambda + 2 mu), plane strain)
GC=$("$R" check "$S" | python3 -c '
import re, sys
t = sys.stdin.read()
g = lambda k: float(re.search(r"^ *" + k + r": *([0-9.eE+-]+)", t, re.M).group(1))
E, nu, C = g("E"), g("nu"), g("toughness_C")
lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
print(repr(C * 4 * mu * (lam + mu) / (lam + 2 * mu) * 1e-4 * 0.003 ** 2))') ||
  { echo "convergence.sh: no E, nu or toughness_C in the output of rupert check $S" >&2; exit 1; }
echo "fracture.G_c = $GC J/m^2"
A5=2e-4,1.41421356e-4,1e-4,7.0710678e-5,5e-5
for p in $parts; do
  case $p in
  gc)    "$R" sweep "$S" --out "$O/gc" --force --threads 2 --set fracture.G_c="$GC" \
           --vary fracture.crack_faces=study,free --vary lattice.a=$A5 --metric FRACTURE,ENERGY ;;
  gc035) "$R" sweep "$S" --out "$O/gc035" --force --threads 2 --set fracture.G_c="$GC" \
           --vary fracture.crack_faces=study,free --vary lattice.a=3.5355339e-5 --metric FRACTURE,ENERGY ;;
  eps)   "$R" sweep "$S" --out "$O/eps" --force --threads 2 \
           --vary fracture.crack_faces=study,free --vary lattice.a=4e-4,2e-4,1.41421356e-4,1e-4,7.0710678e-5 \
           --metric FRACTURE,ENERGY ;;
  check) "$R" sweep "$S" --out "$O/check" --force --threads 2 --vary lattice.a=1e-4 --set fracture.eps_b=0.003 \
           --metric FRACTURE,ENERGY
         python3 - "$O/check/a=1e-4/summary.json" "$O/gc/crack_faces=study_a=1e-4/summary.json" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
keys = [("fracture", "eps_b"), ("dynamic", "bonds_broken"), ("dynamic", "stored_energy_final_J_per_m"),
        ("dynamic", "spring_energy_final_J_per_m"), ("dynamic", "energy_budget_residual"), ("analysis", "fragments"),
        ("analysis", "A_mean_mm2"), ("analysis", "b_per_mm2"), ("analysis", "primary_cracks"), ("analysis", "branches")]
bad = 0
for s, k in keys:
    x, y = a[s][k], b[s][k]
    print(f"{s}.{k}: eps_b {x!r}, G_c {y!r}{'' if x == y else '  DIFFERENT'}")
    bad += x != y
sys.exit(1 if bad else 0)
PY
         ;;
  *) echo "unknown part $p" >&2; exit 2 ;;
  esac
done
