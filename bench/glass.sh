#!/bin/sh
# bench/glass.sh: soda-lime glass at its measured toughness (scenes/glass/, docs/validation.md):
# centre tensions of about 30, 45 and 60 MPa, each at the coarsest usable spacing (0.2, 0.141
# and 0.071 mm) and a finer one (0.1, 0.1 and 0.05 mm), in both crack-face readings; then the
# largest lattice of this machine.
# Tables: bench/glass_tables.py OUT.
# usage: bench/glass.sh RUPERT_BINARY OUT_DIR [PART...]
#   ct      the three scenes x their two spacings x {study, free}
#   limits  the largest usable spacing of each scene under both strain measures (the refusal
#           after the static stage says "needs lattice.a <= X")
#   total   ct30 under both strain measures at a = 25 um, the coarsest spacing on the ladder
#           that the total-strain reading allows (a <= 31 um), on the study's 60 mm plate (6.66 M
#           nodes) and on a half-size one (plate, hole and R scaled together, 1.67 M nodes),
#           under /usr/bin/time -v
#   big     ct60 at a = 15 um (18.5 M nodes) to 2 t c_r / L = 0.02, under /usr/bin/time -v:
#           bytes per node, node-steps per second
set -u
R=${1:?rupert binary}; O=${2:?output folder}; shift 2
S=$(cd "$(dirname "$0")/.." && pwd)/scenes/glass
parts=${*:-ct limits total big}
for p in $parts; do
  case $p in
  ct)     for spec in 30:2e-4,1e-4 45:1.41421356e-4,1e-4 60:7.0710678e-5,5e-5; do
            ct=${spec%%:*}
            "$R" sweep "$S/ct$ct.yaml" --out "$O/ct$ct" --force --threads 2 \
              --vary fracture.crack_faces=study,free --vary lattice.a=${spec#*:} --metric FRACTURE,ENERGY
          done ;;
  limits) for ct in 30 45 60; do for m in total elastic; do
            printf 'ct%s %s: ' $ct $m
            "$R" run "$S/ct$ct.yaml" --set fracture.measure=$m --set lattice.a=2.4e-3 --out "$O/limit-$ct-$m" \
              --force --quiet 2>&1 | grep -o 'largest [a-z]* bond strain[^:]*, [0-9.e-]*\|needs lattice.a <= [0-9.e+-]*' \
              | tr '\n' ' '
            echo
          done; done ;;
  total)  for m in total elastic; do
            for sz in 0.06:2.4e-3:full 0.03:1.2e-3:half; do
              L=${sz%%:*}; rest=${sz#*:}; D=${rest%%:*}; tag=${rest#*:}
              /usr/bin/time -v "$R" run "$S/ct30.yaml" --set lattice.a=2.5e-5 --set fracture.measure=$m \
                --set plate.size=$L --set impact.hole_diameter=$D --out "$O/$tag-ct30-$m" --force --threads 2 \
                --no-frames --quiet 2> "$O/$tag-ct30-$m.time"
              grep -E 'Maximum resident|Elapsed' "$O/$tag-ct30-$m.time"
            done
          done ;;
  big)    /usr/bin/time -v "$R" run "$S/ct60.yaml" --set lattice.a=1.5e-5 --set dynamics.t_end=0.02 \
            --set analysis=false --set output.static_h5=false --out "$O/big" --force --threads 2 --no-cache \
            > "$O/big.log" 2> "$O/big.time"
          grep -E 'Maximum resident|Elapsed' "$O/big.time"
          python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print('nodes', d['nodes'], \
'static s', d['static']['seconds'], 'dynamic s', d['dynamic']['seconds'], 'steps', d['dynamic']['steps'], \
'node-steps/s', d['dynamic']['node_steps_per_second'])" "$O/big/summary.json" ;;
  *) echo "unknown part $p" >&2; exit 2 ;;
  esac
done
