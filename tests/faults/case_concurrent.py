"""A second run into a folder that a run is writing: refused at once (exit 2, naming the
first run's pid), with nothing of its own written there; rupert analyze of the folder
meanwhile is refused the same way.  The first run's files stay its own."""
import os
import subprocess
import time

import faultlib as fl

s = fl.Suite(__file__)
LONG = ["--set", "lattice.a=3e-4", "--set", "dynamics.t_end=50", "--no-frames", "--no-cache"]

with s.scratch() as tmp:
    out = tmp + "/run"
    first = subprocess.Popen([fl.RUPERT, "run", fl.COARSE, "--out", out] + LONG, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    # Wait until the first run writes its dynamic stage.
    for _ in range(600):
        if os.path.exists(out + "/run.h5"):
            break
        time.sleep(0.05)
    for second, what in ((["run", fl.COARSE, "--out", out, "--set", "scene.name=intruder", "--no-cache",
                           "--set", "dynamics.t_end=0.2"], "a second run"),
                         (["run", fl.COARSE, "--out", out, "--force", "--set", "scene.name=intruder",
                           "--no-cache", "--set", "dynamics.t_end=0.2"], "a second run with --force"),
                         (["analyze", out], "rupert analyze")):
        r = s.rupert(second)
        s.check(r.rc == 2 and "OUTPUT_BUSY" in r.stderr and ("pid %d" % first.pid) in r.stderr and r.seconds < 10,
                "%s into the folder of a running run is refused at once, naming its pid %d" % (what, first.pid),
                "%r: %s" % (r, r.stderr.strip()[-300:]))
    first.send_signal(2)
    first.wait(timeout=120)
    err = first.stderr.read().decode("utf-8", "replace")
    r = fl.Result(["run"], first.returncode, err, "", 0, "SIGINT", False)
    with open(out + "/scene.yaml", encoding="utf-8") as fh:
        mine = "intruder" not in fh.read()
    s.fault("the first run, interrupted after the refusals", r, out, exit=1, interrupted=True,
            expect=lambda r, o: [] if mine else ["scene.yaml is the second run's"])
    s.check(not os.path.exists(out + "/.rupert-lock"), "the run removes its lock file as it ends")
    r = s.rupert(["run", fl.COARSE, "--out", out, "--force", "--no-cache", "--no-frames",
                  "--set", "dynamics.t_end=0.2"])
    s.fault("a run into the folder once the first has ended", r, out, exit=0)
s.done()
