"""A closed stderr pipe (`rupert run ... 2>&1 | head -n 2`): SIGPIPE is ignored, the
failed progress writes cost nothing, and the run finishes with all its files."""
import faultlib as fl

s = fl.Suite(__file__)

with s.scratch() as tmp:
    out = tmp + "/pipe"
    r = s.rupert(["run", fl.COARSE, "--out", out, "--no-cache", "--set", "dynamics.t_end=0.6"],
                 close_stderr_after=2)
    s.fault("stderr closed after 2 lines", r, out, exit=0, interrupted=False,
            require=("run.h5", "static.h5", "summary.json", "movie.mp4", "analysis/analysis.h5"))
s.done()
