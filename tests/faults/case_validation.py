"""Bad input is refused before any work (exit 2, nothing written), with the file, line,
key, what was wrong and what was expected: the inputs that passed validation before and
then hung, blew up or wrote files that do not load."""
import os
import subprocess
import time

import faultlib as fl

s = fl.Suite(__file__)


def run(args, timeout=60):
    t0 = time.time()
    try:
        p = subprocess.run([fl.RUPERT] + args, capture_output=True, text=True, errors="replace", timeout=timeout)
        return p.returncode, p.stderr, time.time() - t0
    except subprocess.TimeoutExpired:
        return None, "timed out", time.time() - t0


def refused(label, args, *words, out=None):
    rc, err, sec = run(args)
    missing = [w for w in words if w not in err]
    written = out is not None and os.path.exists(out)
    s.check(rc == 2 and not missing and not written, label,
            "exit %s after %.1f s; missing %s; %s\n      %s" % (rc, sec, missing, "files written" if written else "",
                                                            err.strip()[-400:]))


with s.scratch() as tmp:
    C = fl.COARSE
    o = tmp + "/out"
    # Item 8: the damping term's stability limit.
    refused("dynamics.zeta 150: DT_UNSTABLE at its line, naming dynamics.zeta, before any work",
            ["run", C, "--out", o, "--set", "dynamics.zeta=150"], "DT_UNSTABLE", "--set:1: dynamics.zeta",
            "expected dt_factor below", out=o)
    with open(tmp + "/damped.yaml", "w") as f:
        f.write("base: %s\ndynamics:\n  zeta: 150\n" % C)
    refused("dynamics.zeta 150 in a file: the message names the file and line 3",
            ["check", tmp + "/damped.yaml"], "damped.yaml:3: dynamics.zeta")
    rc, err, _ = run(["check", C, "--set", "dynamics.zeta=0", "--set", "dynamics.dt_factor=0.48313"])
    import re
    m = re.search(r"dt_factor ([\d.]+) \(dt = .*limit of the damped Verlet update, dt_factor ([\d.]+)", err)
    s.check(rc == 2 and m and m.group(1) != m.group(2),
            "dt_factor just past the limit: both numbers printed with the digits that tell them apart",
            err.strip()[-300:])
    rc, err, _ = run(["check", C, "--set", "dynamics.zeta=29"])
    s.check(rc == 0, "dynamics.zeta 29, just inside the damped limit at dt_factor 0.45, is accepted", err[-300:])
    # Item 10: overflowing moduli and snapshot schedules.
    refused("material.E 1e308 is refused at material.E", ["run", C, "--out", o, "--set", "material.E=1e308"],
            "SCENE_RANGE", "material.E", "expected E / rho", out=o)
    refused("material.E 1e-300 is refused at material.E, not at impact.udot_r",
            ["check", C, "--set", "material.E=1e-300"], "--set:1: material.E")
    rc, err, _ = run(["check", C, "--set", "lattice.a=1e-300"])
    s.check(rc == 2 and "SCENE_TOO_LARGE" in err and ">= inf" not in err and "expected a >= 8" in err,
            "lattice.a 1e-300: the message gives the finest spacing that fits, a number", err.strip()[-300:])
    for v in ("1e-300", "1e-9"):
        refused("output.snapshot_every %s (more than one snapshot per step) is refused" % v,
                ["run", C, "--out", o, "--set", "output.snapshot_every=" + v], "output.snapshot_every",
                "expected snapshot_every >=", out=o)
    # Item 12: a tolerance double precision cannot reach.
    refused("static.tol 1e-300 is refused", ["check", C, "--set", "static.tol=1e-300"], "static.tol", "1e-14")
    # Item 11: a FIFO as the scene or its base does not hang.
    os.mkfifo(tmp + "/fifo.yaml")
    rc, err, sec = run(["run", tmp + "/fifo.yaml", "--out", o], timeout=20)
    s.check(rc == 2 and "not a regular file" in err and sec < 10, "a FIFO as the scene is refused at once",
            "exit %s after %.1f s: %s" % (rc, sec, err.strip()[-200:]))
    with open(tmp + "/fifo-base.yaml", "w") as f:
        f.write("base: fifo.yaml\n")
    rc, err, sec = run(["check", tmp + "/fifo-base.yaml"], timeout=20)
    s.check(rc == 2 and "not a regular file" in err and "fifo-base.yaml:1" in err and sec < 10,
            "a FIFO as base: is refused at once, at its line", "exit %s after %.1f s: %s" % (rc, sec, err.strip()[-200:]))
    # Smaller ones.
    refused("render.width 8194 (past the renderer's 8192) is refused at validation",
            ["run", C, "--out", o, "--set", "render.width=8194"], "render.width", "8192", out=o)
    rc, err, _ = run(["check", C, "--set", "render.width=8192"])
    s.check(rc == 0, "render.width 8192, the renderer's limit, is accepted", err[-200:])
    refused("a 129th --set=K=V is refused, not dropped",
            ["check", C] + ["--set=lattice.a=6e-4"] * 129, "at most 128")
    refused("non-UTF-8 in --set scene.description is refused",
            ["check", C, "--set", "scene.description=caf\udce9"], "scene.description", "UTF-8")
    for text, what in (("size: !!str 0.06", "!!str makes a string"), ("size: !foo 0.06", "an unknown tag")):
        with open(tmp + "/tag.yaml", "w") as f:
            f.write("base: %s\nplate:\n  %s\n" % (C, text))
        refused("plate.%s is refused (%s)" % (text, what), ["check", tmp + "/tag.yaml"], "tag.yaml:3", "plate.size")
    for word in ("yes", "no"):
        rc, err, _ = run(["check", C, "--set", "render=" + word])
        s.check(rc == 0, "render: %s is a switch, as yes and no are elsewhere" % word, err[-200:])
    # --window: NaN, and windows outside the plate, exit 2 before any frame.
    r = tmp + "/run"
    rc, err, _ = run(["run", C, "--out", r, "--no-cache", "-q", "--set", "dynamics.t_end=0.1", "--set", "render=false",
                      "--set", "analysis=false"])
    s.check(rc == 0, "a short run to render from", err[-200:])
    for wdw in ("nan,0,1,1", "0,0,inf,1", "0.5,0.5,0.6,0.6", "-1,-1,-0.5,-0.5"):
        rout = tmp + "/render-" + wdw.replace(",", "_")
        refused("--window %s is refused" % wdw, ["render", r, "--window", wdw, "--size", "64x48", "--out", rout],
                "--window", out=rout)
    rc, err, _ = run(["render", r, "--window", "-0.01,-0.01,0.01,0.01", "--size", "64x48", "-q", "--out", tmp + "/rok"])
    s.check(rc == 0, "a window inside the plate renders", err[-200:])
    # render.window in a scene: the same check, at validation, with the scene's line.
    for wdw in ("[0.5, 0.5, 0.6, 0.6]", "[-1, -1, -0.5, -0.5]"):
        with open(tmp + "/win.yaml", "w") as f:
            f.write("base: %s\nrender:\n  window: %s\n" % (C, wdw))
        refused("render.window %s outside the plate is refused at its line" % wdw,
                ["run", tmp + "/win.yaml", "--out", o], "SCENE_RANGE", "win.yaml:3: render.window",
                "outside the plate", out=o)
    rc, err, _ = run(["check", C, "--set", "render.window=[-0.01, -0.01, 0.01, 0.01]"])
    s.check(rc == 0, "a render.window inside the plate is accepted", err[-200:])
    # EPS_B_TOO_LOW is found after the static stage, and still names the file and line.
    with open(tmp + "/weak.yaml", "w") as f:
        f.write("base: %s\nfracture:\n  eps_b: 0.0001\n" % C)
    refused("EPS_B_TOO_LOW names the file and line of fracture.eps_b",
            ["run", tmp + "/weak.yaml", "--out", o, "--no-cache"], "EPS_B_TOO_LOW", "weak.yaml:3: fracture.eps_b",
            out=o)
    with open(tmp + "/weakgc.yaml", "w") as f:
        f.write("base: %s\nfracture:\n  G_c: 1\n" % C)
    refused("EPS_B_TOO_LOW of a G_c scene names its line and the spacing it needs",
            ["run", tmp + "/weakgc.yaml", "--out", o, "--no-cache"], "weakgc.yaml:3: fracture.G_c",
            "needs lattice.a <=", "finer lattice.a", out=o)
    refused("EPS_B_TOO_LOW from --set names the --set",
            ["run", C, "--out", o, "--no-cache", "--set", "fracture.eps_b=0.0001"], "--set:1: fracture.eps_b", out=o)
s.done()
