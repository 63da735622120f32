#!/bin/sh
# bench/stream.sh: what streaming frames costs a run.  Runs a scene (default the main job,
# scenes/case2.yaml: 81 frames of 1280 x 720, PNG frames and the movie) alternately with
# frames, with frames but no PNG files, and with --no-frames, and prints each run and the
# medians: the whole run's wall time, the dynamic stage's seconds (summary.json), CPU time,
# and the overheads against the runs without frames: the ratio of each run to the run
# without frames of the same round, median over the rounds (steadier on a shared machine
# than the ratio of the medians).
# usage: bench/stream.sh RUPERT_BINARY [REPEATS (default 5)] [SCENE] [-- extra run options]
set -eu
R=${1:?rupert binary}; N=${2:-5}; S=${3:-$(cd "$(dirname "$0")/.." && pwd)/scenes/case2.yaml}
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
T=$(mktemp -d /tmp/rupert-stream.XXXXXX)
trap 'rm -rf "$T"' EXIT
for k in $(seq "$N"); do
  for mode in frames nopng none; do
    case $mode in
    frames) extra="" ;;
    nopng)  extra="--set render.png=false" ;;
    none)   extra="--no-frames" ;;
    esac
    # shellcheck disable=SC2086
    /usr/bin/time -f "%e %U %S" -o "$T/time" "$R" run "$S" --out "$T/run" --force --quiet $extra "$@" \
      >/dev/null 2>"$T/err" || { cat "$T/err" >&2; exit 1; }
    python3 - "$T" "$mode" "$k" <<'EOF'
import json, sys
t, mode, k = sys.argv[1:]
wall, user, sys_ = map(float, open(t + "/time").read().split()[-3:])
dyn = json.load(open(t + "/run/summary.json"))["dynamic"]["seconds"]
load = open("/proc/loadavg").read().split()[0]
open(t + "/rows", "a").write(f"{mode} {wall} {dyn} {user + sys_}\n")
print(f"run {k} {mode:6s} wall {wall:6.2f} s  dynamic {dyn:6.2f} s  cpu {user + sys_:6.2f} s  (load {load})")
EOF
  done
done
python3 - "$T" <<'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1] + "/rows")]
modes = ("frames", "nopng", "none")
med = {m: [statistics.median(float(r[c]) for r in rows if r[0] == m) for c in (1, 2, 3)] for m in modes}
rounds = [rows[i:i + 3] for i in range(0, len(rows), 3)]
def overhead(m, c):
    return 100 * (statistics.median(float(r[modes.index(m)][c]) / float(r[2][c]) for r in rounds) - 1)
print("medians            wall (s)  dynamic (s)  cpu (s)  wall overhead  dynamic overhead")
for m, name in (("frames", "frames and PNG"), ("nopng", "frames, no PNG"), ("none", "no frames")):
    w, d, c = med[m]
    print(f"{name:17s} {w:9.2f} {d:12.2f} {c:8.2f} {overhead(m, 1):13.0f} % {overhead(m, 2):15.0f} %")
EOF
