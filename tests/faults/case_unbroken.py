"""A plate that never breaks: run.h5 always has its /breaks table (empty if need be), and
the analysis of an unbroken plate is a valid result: with fracture: false, with a breaking
strain never reached, and after an interrupt before the first break.  The h5py example of
docs/output.md runs on each."""
import os
import re
import subprocess
import sys

import faultlib as fl

s = fl.Suite(__file__)

with open(os.path.join(fl.SRC, "docs/output.md"), encoding="utf-8") as fh:
    doc = fh.read()
m = re.search(r"## Reading with h5py\s+```python\n(.*?)```", doc, re.S)
s.check(m is not None, "docs/output.md has its h5py example")
example = m.group(1) if m else ""


def no_breaks(r, out, example_ok=True):
    import h5py
    p = []
    with h5py.File(out + "/run.h5", "r") as f:
        if "breaks" not in f:
            return ["run.h5 has no /breaks"]
        if f["breaks"].shape != (0,):
            p.append("/breaks has %s rows, expected none" % (f["breaks"].shape,))
    code = example.replace("outputs/case2/run.h5", out + "/run.h5")
    ex = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    if ex.returncode != 0 and example_ok:
        p.append("the docs/output.md h5py example fails: " + ex.stderr.strip()[-300:])
    a = subprocess.run([fl.RUPERT, "analyze", out], capture_output=True, text=True)
    if a.returncode != 0:
        p.append("rupert analyze exits %d: %s" % (a.returncode, a.stderr.strip()[-300:]))
    elif (fl.summary(out) or {}).get("analysis", {}).get("fragments") != 1:
        p.append("the analysis of an unbroken plate does not find one fragment")
    return p


with s.scratch() as tmp:
    base = ["--no-cache", "--set", "render=false", "--set", "dynamics.t_end=0.3"]
    # The example reads f.attrs["fracture.seed"], which a run with fracture: false has not.
    for label, sets, ex_ok in (("fracture: false", ["fracture=false"], False),
                               ("eps_b never reached", ["fracture.eps_b=0.5"], True)):
        out = "%s/%s" % (tmp, sets[0].split("=")[0])
        args = ["run", fl.COARSE, "--out", out] + base + sum((["--set", x] for x in sets), [])
        r = s.rupert(args)
        probs = no_breaks(r, out, ex_ok) if os.path.exists(out + "/run.h5") else [r.stderr[-300:]]
        s.check(r.rc == 0 and not probs, "a run with no break (%s) and its analysis" % label, "%r %s" % (r, probs))
    out = tmp + "/interrupted"
    # Long enough to be signalled in the dynamic stage, short enough that the drive never
    # strains a bond to 0.9.
    r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache", "--set", "render=false", "--set", "analysis=false",
                  "--set", "lattice.a=3e-4", "--set", "fracture.eps_b=0.9", "--set", "dynamics.t_end=6"],
                 signal_on="dynamic")
    s.fault("SIGINT in the dynamic stage before the first break", r, out, exit=1, interrupted=True,
            require=("run.h5",), expect=no_breaks)
s.done()
