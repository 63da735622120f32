#!/usr/bin/python3
"""mpi_compare.py A B [KEY...]: whether two run folders hold the same results bit for bit.

Every dataset and attribute of run.h5, static.h5 and analysis/analysis.h5 (values compared
as bytes, so -0.0, NaN payloads and the last bit count), and every number and string of
summary.json except the ones that say how it ran: wall times, rates, ranks and threads.
Further KEYs of summary.json (last component, e.g. from_cache) are left out too.
Exit 0 when equal, 1 with the first differences listed."""
import json
import os
import sys

import h5py
import numpy as np

# summary.json keys that measure the run, not its result.
HOW_IT_RAN = {"ranks", "threads", "seconds", "solver_seconds", "node_steps_per_second", "seconds_halo",
              "seconds_gather", "seconds_output", "halo_bytes_per_step", "levels_split",
              "seconds_output_wait", "output_waits", "seconds_writer", "seconds_snapshot_copy",
              "snapshot_copy_bytes_per_node", "writer_lent_steps",
              "peak_bytes_static", "peak_bytes_dynamic", "peak_bytes", "peak_bytes_per_node"}


def same_value(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == object or b.dtype == object:  # variable-length strings: by value
        return a.shape == b.shape and a.tolist() == b.tolist()
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def h5_items(path):
    """name -> ('d', array) or ('a', value) for every dataset and attribute of a file."""
    out = {}
    with h5py.File(path, "r") as f:
        def attrs(name, obj):
            for k, v in obj.attrs.items():
                out["%s@%s" % (name, k)] = ("a", np.array(v))
        attrs("/", f)

        def visit(name, obj):
            attrs(name, obj)
            if isinstance(obj, h5py.Dataset):
                out[name] = ("d", obj[()])
        f.visititems(visit)
    return out


def compare_h5(pa, pb, diffs):
    a, b = h5_items(pa), h5_items(pb)
    for k in sorted(set(a) | set(b)):
        if k not in a or k not in b:
            diffs.append("%s: %s only in %s" % (os.path.basename(pa), k, pa if k in a else pb))
        elif not same_value(a[k][1], b[k][1]):
            diffs.append("%s: %s differs" % (os.path.basename(pa), k))
    return len(a)


def flat(js, prefix=""):
    out = {}
    if isinstance(js, dict):
        for k, v in js.items():
            out.update(flat(v, prefix + k + "."))
    elif isinstance(js, list):
        for i, v in enumerate(js):
            out.update(flat(v, prefix + "%d." % i))
    else:
        out[prefix[:-1]] = js
    return out


def compare_summary(pa, pb, diffs, skip):
    with open(pa) as fa, open(pb) as fb:
        a, b = flat(json.load(fa)), flat(json.load(fb))
    for k in sorted(set(a) | set(b)):
        if k.split(".")[-1] in HOW_IT_RAN | skip:
            continue
        if a.get(k, "<absent>") != b.get(k, "<absent>") or repr(a.get(k)) != repr(b.get(k)):
            diffs.append("summary.json: %s: %r against %r" % (k, a.get(k, "<absent>"), b.get(k, "<absent>")))


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    da, db = sys.argv[1], sys.argv[2]
    diffs, compared = [], {}
    for rel in ("run.h5", "static.h5", "analysis/analysis.h5"):
        pa, pb = os.path.join(da, rel), os.path.join(db, rel)
        if os.path.exists(pa) != os.path.exists(pb):
            diffs.append("%s only in one folder" % rel)
        elif os.path.exists(pa):
            compared[rel] = compare_h5(pa, pb, diffs)
    if not os.path.exists(os.path.join(da, "run.h5")):
        diffs.append("no run.h5 in %s" % da)
    compare_summary(os.path.join(da, "summary.json"), os.path.join(db, "summary.json"), diffs, set(sys.argv[3:]))
    for d in diffs[:20]:
        print("  " + d)
    if len(diffs) > 20:
        print("  ... %d differences in all" % len(diffs))
    if not diffs:
        print("  the same: " + ", ".join("%s (%d datasets and attributes)" % kv for kv in compared.items()))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
