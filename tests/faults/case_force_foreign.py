"""--force on folders that hold files no rupert run wrote: nothing of them is removed.

--force removes only what the folder's manifest (.rupert-manifest) lists, never follows a
symbolic link, and refuses the working folder and a folder that holds the scene being run.
Each refusal exits 2 and leaves every file as it was (compared byte for byte)."""
import os
import shutil

import faultlib as fl

s = fl.Suite(__file__)
SHORT = ["--set", "dynamics.t_end=0.2", "--no-frames", "--no-cache"]



def unchanged(folder, before):
    def f(r, out):
        after = fl.tree(folder)
        gone = sorted(set(before) - set(after))
        changed = sorted(k for k in before if k in after and after[k] != before[k])
        added = sorted(set(after) - set(before))
        problems = []
        if gone:
            problems.append("removed: %s" % ", ".join(gone[:8]))
        if changed:
            problems.append("changed: %s" % ", ".join(changed[:8]))
        if added:
            problems.append("added: %s" % ", ".join(added[:8]))
        return problems
    return f


def says(*words):
    def f(r, out):
        return [] if all(w in r.stderr for w in words) else ["the message lacks %s: %s" % (words, r.stderr.strip()[-300:])]
    return f


def both(*fs):
    return lambda r, out: [p for f in fs for p in f(r, out)]


def scene_copy(path):
    """The coarse scene, standalone (its base: made absolute), at path."""
    with open(fl.COARSE, encoding="utf-8") as fh:
        text = fh.read().replace("base: ../paper/case2.yaml",
                                 "base: " + os.path.join(fl.SRC, "scenes/paper/case2.yaml"))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


with s.scratch() as tmp:
    nothing = tmp + "/none"  # refusals leave no outputs to validate: their folders are compared whole

    # The repro: a working folder with .git, data/thesis.tex and the scene itself.
    p = tmp + "/p"
    os.makedirs(p + "/.git")
    os.makedirs(p + "/data")
    with open(p + "/.git/HEAD", "w") as fh:
        fh.write("ref: refs/heads/main\n")
    with open(p + "/data/thesis.tex", "w") as fh:
        fh.write("x\n")
    scene_copy(p + "/scene.yaml")
    before = fl.tree(p)
    r = s.rupert(["run", "scene.yaml", "--out", ".", "--force"] + SHORT, cwd=p)
    s.fault("--force --out . in a folder with .git, data/ and the scene", r, nothing, exit=2,
            expect=both(unchanged(p, before), says("working folder")))

    # The same folder from outside: it holds the scene being run.
    r = s.rupert(["run", p + "/scene.yaml", "--out", p, "--force"] + SHORT)
    s.fault("--force into the folder that holds the scene being run", r, nothing, exit=2,
            expect=both(unchanged(p, before), says("holds the scene being run")))

    # A folder with a scene.yaml (not the one run) and unrelated files: no manifest, no removal.
    q = tmp + "/q"
    os.makedirs(q + "/notes")
    scene_copy(q + "/scene.yaml")
    with open(q + "/notes/a.txt", "w") as fh:
        fh.write("keep\n")
    with open(q + "/summary.json", "w") as fh:
        fh.write("{}\n")
    before = fl.tree(q)
    r = s.rupert(["run", fl.COARSE, "--out", q, "--force"] + SHORT)
    s.fault("--force into a folder with scene.yaml, summary.json and notes, but no manifest", r, nothing,
            exit=2, expect=both(unchanged(q, before), says("OUTPUT_FOREIGN", ".rupert-manifest")))

    # A run folder: --force replaces it, and its manifest lists exactly what is there.
    run = tmp + "/run"
    r = s.rupert(["run", fl.COARSE, "--out", run] + SHORT)
    s.fault("a run into a new folder", r, run, exit=0, require=(".rupert-manifest", "run.h5"))
    r = s.rupert(["run", fl.COARSE, "--out", run, "--force"] + SHORT)
    s.fault("--force replaces a run folder that holds only what its manifest lists", r, run, exit=0,
            require=(".rupert-manifest", "run.h5", "scene.yaml"))

    # A file added to the run folder afterwards: --force refuses, and removes nothing.
    with open(run + "/notes.txt", "w") as fh:
        fh.write("mine\n")
    before = fl.tree(run)
    r = s.rupert(["run", fl.COARSE, "--out", run, "--force"] + SHORT)
    s.fault("--force on a run folder that also holds a file of the user's", r, nothing, exit=2,
            expect=both(unchanged(run, before), says("notes.txt", "nothing is removed")))
    os.remove(run + "/notes.txt")

    # A symbolic link in the run folder, to a file outside: refused, neither link nor target touched.
    victim = tmp + "/victim.txt"
    with open(victim, "w") as fh:
        fh.write("precious\n")
    os.remove(run + "/scene.yaml")
    os.symlink(victim, run + "/scene.yaml")
    before = fl.tree(run)
    r = s.rupert(["run", fl.COARSE, "--out", run, "--force"] + SHORT)
    s.fault("--force on a run folder whose scene.yaml became a link to a file outside", r, nothing, exit=2,
            expect=both(unchanged(run, before), says("symbolic link")))
    s.check(open(victim).read() == "precious\n", "the link's target outside is untouched")
    os.remove(run + "/scene.yaml")
    with open(run + "/scene.yaml", "w") as fh:
        fh.write("placeholder: 1\n")

    # A listed folder replaced by a link to a folder outside: nothing is removed through it.
    outside = tmp + "/outside"
    os.makedirs(outside)
    with open(outside + "/fig3_area_distribution.csv", "w") as fh:
        fh.write("a,b\n1,2\n")
    shutil.rmtree(run + "/analysis", ignore_errors=True)
    os.symlink(outside, run + "/analysis")
    before, obefore = fl.tree(run), fl.tree(outside)
    r = s.rupert(["run", fl.COARSE, "--out", run, "--force"] + SHORT)
    s.fault("--force on a run folder whose analysis/ became a link to a folder outside", r, nothing, exit=2,
            expect=both(unchanged(run, before), unchanged(outside, obefore)))
    os.remove(run + "/analysis")

    # A manifest that names a path outside the folder: refused as a whole.
    with open(run + "/.rupert-manifest", "a") as fh:
        fh.write("../victim.txt\n")
    before = fl.tree(run)
    r = s.rupert(["run", fl.COARSE, "--out", run, "--force"] + SHORT)
    s.fault("--force with a manifest that names ../victim.txt", r, nothing, exit=2,
            expect=both(unchanged(run, before), says("not a path inside the folder")))
    s.check(os.path.exists(victim), "the file the manifest named outside is still there")
    shutil.rmtree(run)

    # --out a symbolic link to a run folder: the run there is replaced, the link stays a link.
    real = tmp + "/real"
    r = s.rupert(["run", fl.COARSE, "--out", real] + SHORT)
    os.symlink(real, tmp + "/link")
    r = s.rupert(["run", fl.COARSE, "--out", tmp + "/link", "--force"] + SHORT + ["--set", "dynamics.t_end=0.25"])
    sm = fl.summary(real) or {}
    s.fault("--force with --out a symbolic link to a run folder", r, real, exit=0,
            expect=lambda r, out: ([] if os.path.islink(tmp + "/link") else ["the link was replaced"]) +
            ([] if abs(sm.get("dynamic", {}).get("t_end", 0) - 0.25) < 1e-12 else
             ["the run in the link's target was not replaced (t_end %s)" % sm.get("dynamic", {}).get("t_end")]))
s.done()
