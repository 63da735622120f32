"""SIGINT and SIGTERM during the dynamic stage: exit 1, every file valid, summary.json
saying "interrupted": true, run.h5 ending with a snapshot (a restart point)."""
import signal

import faultlib as fl

s = fl.Suite(__file__)


def ends_with_snapshot(r, out):
    """run.h5's last snapshot is the state the run reached (summary.json's dynamic.steps), a
    whole restart point, and its break log reaches no step beyond it: the writer thread
    wrote everything the loop gave it before the files closed."""
    import json
    import h5py
    with open(out + "/summary.json") as fs:
        steps = json.load(fs)["dynamic"]["steps"]
    with h5py.File(out + "/run.h5", "r") as f:
        if len(f["snapshots"]) < 1:
            return ["run.h5 holds no snapshot"]
        last = max(f["snapshots"], key=int)
        g = f["snapshots"][last]
        bad = [] if int(last) == steps else ["the last snapshot is step %s, the run reached %d" % (last, steps)]
        if "state" not in g or "H0" not in g["state"].attrs:
            bad.append("the last snapshot is not a whole restart point")
        b = f["breaks"]
        if len(b) and int(b["step"][-1]) >= steps:
            bad.append("a break row at step %d, at or after the last state %d" % (int(b["step"][-1]), steps))
        return bad + fl.complete_snapshots(r, out)


# A long dynamic stage (8 s on an idle machine), so that a signal 1 s in still lands in it on
# a fast machine: a finer lattice, a slow
# drive keeps the hole inside the plate, and the free crack-face reading keeps the energy
# budget at round-off for all of it (under the study reading the residual passes its bound,
# 1e-6, near 2 t c_r / L = 38: docs/energy.md).
with s.scratch() as tmp:
    for sig in (signal.SIGINT, signal.SIGTERM):
        for delay in (0.0, 1.0):
            out = "%s/%s-%g" % (tmp, sig.name, delay)
            r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache", "--no-frames",
                          "--set", "dynamics.t_end=200", "--set", "impact.udot_r=0.5",
                          "--set", "fracture.crack_faces=free", "--set", "lattice.a=3e-4"],
                         signal_on="dynamic", sig=sig, delay=delay)
            s.fault("%s %.1f s into the dynamic stage" % (sig.name, delay), r, out, exit=1, interrupted=True,
                    require=("run.h5", "static.h5", "summary.json", "scene.yaml"), expect=ends_with_snapshot)
s.done()
