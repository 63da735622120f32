"""SIGINT and SIGTERM after the dynamic stage, while the figure panels are drawn, the
analysis written and the queued frames drawn and encoded: the handlers stay for the whole
run, so rupert exits 1 with summary.json saying "interrupted": true, run.h5 complete, the
movie finished (playable: its moov atom written) with the frames drawn, frames/ numbered
without gaps, and analysis/ either whole or absent."""
import os
import signal

import faultlib as fl

s = fl.Suite(__file__)

SHORT = ["--no-cache", "--set", "dynamics.t_end=0.6"]
# Frames that take long to draw: 4K and one every 2 steps, so that the stream is still
# drawing when the dynamic stage ends.
HEAVY = ["--set", "render.width=3840", "--set", "render.height=2160", "--set", "render.every=2"]


def analysis_whole_or_absent(r, out):
    a = os.path.join(out, "analysis")
    sm = fl.summary(out) or {}
    if os.path.isdir(a) and "analysis" not in sm:
        return ["analysis/ was written but summary.json has no analysis section"]
    return []


def run_h5_complete(r, out):
    import h5py
    with h5py.File(out + "/run.h5", "r") as f:
        steps = sorted(int(k) for k in f["snapshots"])
        sm = fl.summary(out) or {}
        want = sm.get("dynamic", {}).get("steps")
        return [] if steps and steps[-1] == want else ["run.h5 ends at step %s, the run at %s" % (steps[-1:], want)]


def frames_dropped(r, out):
    return [] if "frames dropped" in r.stderr else ["no frames were dropped: the signal came after the frames were done"]


with s.scratch() as tmp:
    cases = [
        ("panels", signal.SIGINT, SHORT, ("movie.mp4",), None),
        ("analysis", signal.SIGINT, SHORT + ["--set", "render=false"], (), None),
        ("analysis", signal.SIGTERM, SHORT + ["--set", "render=false"], (), None),
        ("frames", signal.SIGINT, SHORT + HEAVY + ["--set", "analysis=false"], ("movie.mp4",), frames_dropped),
        ("frames", signal.SIGTERM, SHORT + HEAVY + ["--set", "analysis=false"], ("movie.mp4",), frames_dropped),
    ]
    for k, (stage, sig, args, need, extra) in enumerate(cases):
        out = "%s/%d-%s" % (tmp, k, stage)
        r = s.rupert(["run", fl.COARSE, "--out", out] + args, signal_on=stage, sig=sig)

        if "hold the 0 drawn" in r.stderr:
            # Signalled before the stream drew its first frame (a loaded machine): the queued
            # frames are dropped and there is no movie to finish; frames/ must then be empty.
            need = ()
            fr = os.path.join(out, "frames")
            s.check(not os.path.isdir(fr) or not os.listdir(fr), "no frame drawn, none left in frames/",
                    r.stderr[-300:])

        def expect(r, out, extra=extra):
            return run_h5_complete(r, out) + analysis_whole_or_absent(r, out) + (extra(r, out) if extra else [])
        s.fault("%s during the %s stage" % (sig.name, stage), r, out, exit=1, interrupted=True,
                require=("run.h5", "summary.json") + need, expect=expect)
        s.check(r.signalled is not None, "the %s stage was reached and signalled" % stage, r.stderr[-400:])
s.done()
