"""Read-only output folders: the run is refused at once (exit 1, the message naming the
folder and the reason), nothing is written, and nothing is left half-made."""
import os

import faultlib as fl

s = fl.Suite(__file__)
if not fl.can_mount():
    s.skip("mounting a read-only tmpfs needs root")


def names(folder, why):
    def f(r, out):
        return [] if folder in r.stderr and why in r.stderr else ["the message does not name %s and '%s'" % (folder, why)]
    return f


with s.scratch() as tmp:
    ro = tmp + "/ro"
    # A new folder on a read-only disk.
    with fl.tmpfs(ro, 1 << 20, read_only=True):
        out = ro + "/run"
        r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache"])
        s.fault("--out DIR on a read-only disk", r, out, exit=1, expect=names(out, "Read-only file system"))
        s.check(not os.path.exists(out), "nothing is made on the read-only disk")
    # An existing, empty folder on a disk made read-only after it was made.
    with fl.tmpfs(ro, 1 << 20):
        os.mkdir(ro + "/empty")
        import subprocess
        subprocess.run(["mount", "-o", "remount,ro", ro], check=True)
        out = ro + "/empty"
        r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache"])
        s.fault("--out DIR, an empty folder on a read-only disk", r, out, exit=1,
                expect=names(out, "Read-only file system"))
        s.check(os.listdir(out) == [], "the read-only folder stays empty")
s.done()
