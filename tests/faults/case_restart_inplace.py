"""Restarts in place: an interrupted (or killed) run continues in its folder with
`rupert run --continue DIR`, appending, and ends bit-identical to a run that never stopped.
The restart point is read and checked before the folder is touched: `--restart DIR/run.h5:S
--out DIR --force` and a restart with changed physics are refused, and DIR stays as it was."""
import hashlib
import os
import signal
import subprocess
import time

import faultlib as fl

s = fl.Suite(__file__)
ARGS = ["--set", "dynamics.t_end=1.2", "--set", "lattice.a=4e-4", "--no-frames", "--no-cache"]


def tree(folder):
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in files:
            p = os.path.join(root, name)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, folder)] = hashlib.sha256(fh.read()).hexdigest()
    return out


def same_as(ref):
    """The continued run.h5 holds the uninterrupted one's break log, series and final state."""
    def f(r, out):
        import h5py
        import numpy as np
        problems = []
        with h5py.File(out + "/run.h5", "r") as a, h5py.File(ref + "/run.h5", "r") as b:
            for t in ("breaks", "series"):
                if not np.array_equal(a[t][()], b[t][()]):
                    problems.append("/%s differs from the uninterrupted run's (%d and %d rows)" % (t, len(a[t]), len(b[t])))
            last = sorted(b["snapshots"].keys())[-1]
            if last not in a["snapshots"]:
                problems.append("no final snapshot %s" % last)
            else:
                for k in ("ux", "uy", "bond_state", "state/ux_prev", "state/uy_prev"):
                    if not np.array_equal(a["snapshots"][last][k][()], b["snapshots"][last][k][()]):
                        problems.append("snapshot %s/%s differs" % (last, k))
            if not np.array_equal(a["lattice/bond_state0"][()], b["lattice/bond_state0"][()]):
                problems.append("lattice/bond_state0 differs")
        return problems
    return f


def unchanged(folder, before):
    return lambda r, out: [] if tree(folder) == before else ["%s changed" % folder]


with s.scratch() as tmp:
    ref = tmp + "/ref"
    r = s.rupert(["run", fl.COARSE, "--out", ref] + ARGS)
    s.fault("the uninterrupted run", r, ref, exit=0)

    # SIGINT in the dynamic stage, then --continue.
    d = tmp + "/d"
    r = s.rupert(["run", fl.COARSE, "--out", d] + ARGS, signal_on="dynamic")
    s.fault("SIGINT in the dynamic stage", r, d, exit=1, interrupted=True)
    before = tree(d)

    # The repro: --restart from the folder's own run.h5 with --force.
    import h5py
    with h5py.File(d + "/run.h5", "r") as f:
        last = int(sorted(f["snapshots"].keys())[-1])
    r = s.rupert(["run", fl.COARSE, "--restart", "%s/run.h5:%d" % (d, last), "--out", d, "--force"] + ARGS)
    s.fault("--restart DIR/run.h5:S --out DIR --force", r, d, exit=2,
            expect=lambda r, out: unchanged(d, before)(r, out) + ([] if "--continue" in r.stderr else ["no hint to --continue"]))

    # Changed physics: refused, naming both keys.
    r = s.rupert(["run", "--continue", d, "--set", "fracture.eps_b=0.01", "--set", "impact.udot_r=100"])
    s.fault("--continue with fracture.eps_b and impact.udot_r changed", r, d, exit=2,
            expect=lambda r, out: unchanged(d, before)(r, out) +
            ([] if "fracture.eps_b" in r.stderr and "impact.udot_r" in r.stderr else ["the keys are not named"]))

    r = s.rupert(["run", "--continue", d])
    s.fault("--continue after SIGINT", r, d, exit=0, interrupted=False, expect=same_as(ref))

    # Continuing a finished run: nothing left to run, nothing lost.
    before = tree(d)
    r = s.rupert(["run", "--continue", d])
    s.fault("--continue of a finished run", r, d, exit=0, interrupted=False, expect=same_as(ref))

    # SIGKILL in the dynamic stage: the last complete restart point is taken up.
    k = tmp + "/k"
    p = subprocess.Popen([fl.RUPERT, "run", fl.COARSE, "--out", k, "--set", "output.snapshot_every=0.1"] + ARGS,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    for line in p.stderr:
        if line.startswith(b"rupert: dynamic "):
            break
    time.sleep(0.5)
    p.send_signal(signal.SIGKILL)
    p.wait()
    r = s.rupert(["run", "--continue", k, "--set", "output.snapshot_every=0.1"])
    s.fault("--continue after SIGKILL in the dynamic stage", r, k, exit=0, interrupted=False, expect=same_as(ref))
s.done()
