#!/bin/sh
# snap_ranks.sh PROGRAM MPIEXEC WORK_DIR: test_snap_ranks's snapshot, written by 1 rank
# (no mpirun), 2 and 3 ranks, each rank its own rows with the rest of its plate NaN, holds
# the same data and attributes in every file (h5diff exit 0); h5diff finds one bit changed.
set -u
prog=$1 mpiexec=$2 work=$3/snap_ranks.out
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
rm -rf "$work" && mkdir -p "$work" || exit 1
fails=0
check() { # check STATUS WHAT
    if [ "$1" -eq 0 ]; then echo "ok   $2"; else echo "FAIL $2"; fails=$((fails + 1)); fi
}
"$prog" "$work/r1.h5" >"$work/r1.log" 2>&1
st=$?
[ $st -eq 0 ] || cat "$work/r1.log"
check $st "one rank writes the snapshot"
for np in 2 3; do
    $mpiexec --oversubscribe --bind-to none -np $np "$prog" "$work/r$np.h5" >"$work/r$np.log" 2>&1
    st=$?
    [ $st -eq 0 ] || cat "$work/r$np.log"
    check $st "$np ranks write their rows of the snapshot, and none receives the others'"
    h5diff "$work/r1.h5" "$work/r$np.h5" >"$work/diff$np.log" 2>&1
    st=$?
    [ $st -eq 0 ] || head -20 "$work/diff$np.log"
    check $st "$np ranks: every dataset and attribute of the one-rank file (h5diff)"
done
cp "$work/r3.h5" "$work/flipped.h5"
/usr/bin/python3 - "$work/flipped.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r+") as f:
    d = f["snapshots/000040/state/uy_prev"]
    u = d[()]
    u.view(np.uint64)[len(u) // 3] ^= np.uint64(1)
    d[...] = u
PY
h5diff "$work/r1.h5" "$work/flipped.h5" >/dev/null 2>&1
[ $? -eq 1 ]
check $? "h5diff finds one bit changed in u_{n-1}"
[ $fails -eq 0 ] && echo "test_snap_ranks: all passed" || echo "test_snap_ranks: $fails failed"
[ $fails -eq 0 ]
