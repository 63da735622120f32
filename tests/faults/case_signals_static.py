"""SIGINT and SIGTERM during the static stage: the solver checks the flag at every
iteration, so rupert stops at once (well before the solve would end), exits 1, keeps
nothing half-solved (no static.h5, no cache entry) and says "interrupted": true."""
import os
import signal

import faultlib as fl

s = fl.Suite(__file__)

# Plain CG on a finer lattice: a solve of many seconds.
SLOW = ["--set", "lattice.a=2e-4", "--set", "static.solver=cg"]

with s.scratch() as tmp:
    ref = s.rupert(["run", fl.COARSE, "--out", tmp + "/ref", "--no-cache", "--stage", "static"] + SLOW)
    s.check(ref.rc == 0, "the uninterrupted static stage succeeds", ref)
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = "%s/%s" % (tmp, sig.name)
        r = s.rupert(["run", fl.COARSE, "--out", out] + SLOW, signal_on="static", sig=sig, delay=0.5)

        def expect(r, out, ref=ref):
            p = []
            if os.path.exists(out + "/static.h5"):
                p.append("static.h5 written for an unfinished solve")
            if os.path.isdir(tmp + "/.cache") and os.listdir(tmp + "/.cache"):
                p.append("a cache entry was stored for an unfinished solve")
            if r.seconds > 0.5 * ref.seconds + 1.0:
                p.append("stopped after %.1f s; the whole solve takes %.1f s" % (r.seconds, ref.seconds))
            if "interrupted in the static stage" not in r.stderr:
                p.append("the message does not say the static stage was interrupted")
            return p
        s.fault("%s during the static solve" % sig.name, r, out, exit=1, interrupted=True,
                require=("summary.json", "scene.yaml"), expect=expect)
s.done()
