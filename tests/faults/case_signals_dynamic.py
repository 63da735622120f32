"""SIGINT and SIGTERM during the dynamic stage: exit 1, every file valid, summary.json
saying "interrupted": true, run.h5 ending with a snapshot (a restart point)."""
import signal

import faultlib as fl

s = fl.Suite(__file__)


def ends_with_snapshot(r, out):
    import h5py
    with h5py.File(out + "/run.h5", "r") as f:
        return [] if len(f["snapshots"]) >= 1 else ["run.h5 holds no snapshot"]


with s.scratch() as tmp:
    for sig in (signal.SIGINT, signal.SIGTERM):
        for delay in (0.0, 1.0):
            out = "%s/%s-%g" % (tmp, sig.name, delay)
            r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache", "--no-frames",
                          "--set", "dynamics.t_end=200"], signal_on="dynamic", sig=sig, delay=delay)
            s.fault("%s %.1f s into the dynamic stage" % (sig.name, delay), r, out, exit=1, interrupted=True,
                    require=("run.h5", "static.h5", "summary.json", "scene.yaml"), expect=ends_with_snapshot)
s.done()
