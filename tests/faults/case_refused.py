"""Refused runs leave nothing: a run refused for bad input (DT_UNSTABLE, EPS_B_TOO_LOW, a
bad --gl, a bad --restart, an --out too long) exits 2 and leaves its output folder as it
was: a new folder is not made, an empty one stays empty, and an earlier run given --force
is kept byte for byte.  Only the static cache may have grown (EPS_B_TOO_LOW needs the
static stage)."""
import os

import faultlib as fl

s = fl.Suite(__file__)
SHORT = ["--set", "dynamics.t_end=0.2", "--no-cache"]



with s.scratch() as tmp:
    earlier = tmp + "/earlier"
    r = s.rupert(["run", fl.COARSE, "--out", earlier] + SHORT)
    s.fault("an earlier run", r, earlier, exit=0)
    snap = sorted(os.listdir(earlier))
    os.makedirs(tmp + "/src")
    import shutil
    shutil.copy(earlier + "/run.h5", tmp + "/src/run.h5")
    refusals = [
        ("DT_UNSTABLE (dynamics.dt_factor 0.9)", ["--set", "dynamics.dt_factor=0.9"], "DT_UNSTABLE"),
        ("EPS_B_TOO_LOW (fracture.eps_b 0.001)", ["--set", "fracture.eps_b=0.001"], "EPS_B_TOO_LOW"),
        ("a bad --gl", ["--gl", "vulkan"], "vulkan"),
        ("--restart of a missing file", ["--restart", tmp + "/none.h5:3"], "none.h5"),
        ("--restart of a step without a restart point", ["--restart", tmp + "/src/run.h5:7"], "step 7"),
        ("--restart with other physics", ["--restart", tmp + "/src/run.h5:0", "--set", "impact.udot_r=100"],
         "impact.udot_r"),
    ]
    with __import__("h5py").File(earlier + "/run.h5", "r") as f:
        last = int(sorted(f["snapshots"].keys())[-1])
    refusals[-1][1][1] = "%s/src/run.h5:%d" % (tmp, last)
    for what, extra, word in refusals:
        for kind in ("new", "empty", "earlier"):
            if kind == "new":
                out = tmp + "/new"
                args = ["run", fl.COARSE, "--out", out] + SHORT + extra
            elif kind == "empty":
                out = tmp + "/empty"
                os.makedirs(out, exist_ok=True)
                args = ["run", fl.COARSE, "--out", out] + SHORT + extra
            else:
                out = earlier
                args = ["run", fl.COARSE, "--out", out, "--force"] + SHORT + extra
            before = fl.tree(out) if os.path.isdir(out) else None
            r = s.rupert(args)

            def expect(r, o, before=before, word=word, out=out):
                after = fl.tree(out) if os.path.isdir(out) else None
                problems = [] if after == before else ["the folder changed: %s -> %s" % (
                    "absent" if before is None else sorted(before)[:6], "absent" if after is None else sorted(after)[:6])]
                return problems + ([] if word in r.stderr else ["the message does not name %s" % word])
            s.fault("%s into %s folder" % (what, {"new": "a new", "empty": "an empty", "earlier": "an earlier run's (--force)"}[kind]),
                    r, tmp + "/nothing", exit=2, expect=expect)
    # An --out longer than the program takes: refused, not cut.
    long = tmp + "/" + "x" * 250 + "/" + "y" * 250 + "/" + "z" * 250 + "/" + "w" * 250 + "/run"
    r = s.rupert(["run", fl.COARSE, "--out", long] + SHORT)
    s.fault("an --out of %d bytes" % len(long), r, tmp + "/nothing", exit=2,
            expect=lambda r, o: ([] if not os.path.exists(tmp + "/" + "x" * 250) else ["a folder was made"]) +
            ([] if "bytes" in r.stderr else ["the message does not give the length"]))
    s.check(sorted(os.listdir(earlier)) == snap, "the earlier run's folder holds what it held")
s.done()
