#!/bin/sh
# bench/accuracy.sh: the accuracy-cost and mesh-independence sweeps of docs/accuracy.md.
# usage: bench/accuracy.sh RUPERT_BINARY OUT_DIR [STUDY...]   (studies: spacing static disk dt tol mesh)
set -u
R=${1:?rupert binary}; O=${2:?output folder}; shift 2
S=$(cd "$(dirname "$0")/.." && pwd)/scenes
studies=${*:-spacing static disk dt tol mesh}
for s in $studies; do
  case $s in
  spacing) "$R" sweep "$S/paper/case2.yaml" --out "$O/spacing" --force \
             --vary lattice.a=4e-4,2e-4,1e-4 --metric STATIC,SOLVER,FRACTURE,WAVES,ENERGY ;;
  static)  "$R" sweep "$S/paper/case2.yaml" --out "$O/static" --force --stage static --no-cache \
             --vary lattice.a=4e-4,2e-4,1e-4,5e-5 --metric sigma_e_max_MPa,bond_strain_max,SOLVER ;;
  disk)    "$R" sweep "$S/verify/disk-quadratic.yaml" --out "$O/disk" --force --stage static --no-cache \
             --vary lattice.a=4e-4,2e-4,1e-4,5e-5 --metric STATIC,SOLVER ;;
  dt)      "$R" sweep "$S/paper/case2.yaml" --out "$O/dt" --force --set lattice.a=2e-4 \
             --vary dynamics.dt_factor=0.1,0.2,0.3,0.45 --metric FRACTURE,WAVES,ENERGY ;;
  tol)     "$R" sweep "$S/verify/disk-quadratic.yaml" --out "$O/tol" --force --stage static --no-cache \
             --vary static.solver=pcg-mg,pcg-jacobi,cg --vary static.tol=1e-4,1e-6,1e-8,1e-10,1e-12 \
             --metric STATIC,SOLVER ;;
  mesh)    "$R" sweep "$S/paper/case2.yaml" --out "$O/mesh" --force --set lattice.a=2e-4 \
             --set fracture.eps_b_scatter=0.01 --vary lattice.angle=0,15,30 --vary fracture.seed=1,2,3,4,5 \
             --metric FRACTURE,CRACKS,ENERGY
           "$R" sweep "$S/paper/case2.yaml" --out "$O/mesh-exact" --force --set lattice.a=2e-4 \
             --vary lattice.angle=0,15,30,60 --metric FRACTURE,CRACKS,ENERGY ;;
  *) echo "unknown study $s" >&2; exit 2 ;;
  esac
done
