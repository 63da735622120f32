# output_schema.py: docs/output.md against the files of a real run, in both directions.
# Usage: python3 output_schema.py docs/output.md RUN_DIR
# Reads every table of the HDF5 part of the docs (a heading naming an object, then tables
# whose first column is `dataset`, `member` or `attribute`) and walks static.h5 and run.h5:
# each documented dataset, member and attribute must be in the files with its type, shape
# and unit (rows marked "(only ...)" may be absent), and each one in the files must be in the
# docs.  Prints one line per mismatch and a summary; exits 1 on any mismatch.
import re
import sys

import h5py
import numpy as np

docs, run_dir = sys.argv[1], sys.argv[2]
text = open(docs).read().split("\n## summary.json")[0]

# --- the docs -------------------------------------------------------------------------
# objects[(file, path)] = {"dataset": {name: row}, "member": ..., "attribute": ...}
HEAD = {
    "Root attributes": [("static.h5", "/"), ("run.h5", "/")],
    "/lattice": [("static.h5", "/lattice"), ("run.h5", "/lattice")],
    "/static": [("static.h5", "/static")],
    "/breaks": [("run.h5", "/breaks")],
    "/series": [("run.h5", "/series")],
    "/snapshots/NNNNNN": [("run.h5", "/snapshots/*")],
    "/snapshots/NNNNNN/state": [("run.h5", "/snapshots/*/state")],
}
objects, where, kind = {}, None, None
for line in text.split("\n"):
    m = re.match(r"#+ (\S+(?: attributes)?)", line)
    if m:
        h = m.group(1).rstrip(":")
        where = HEAD.get(h)
        kind = None
        continue
    if where is None or not line.startswith("|"):
        kind = None if not line.startswith("|") else kind
        continue
    cells = [c.strip() for c in line.strip("|").split("|")]
    if cells[0] in ("dataset", "member", "attribute"):
        kind = cells[0]
        continue
    if kind is None or set(cells[0]) <= set("-"):
        continue
    names = re.findall(r"`([^`]+)`", cells[0])
    row = {"type": cells[1], "unit": cells[2], "optional": "(only" in cells[3]}
    for w in where:
        for n in names:
            objects.setdefault(w, {}).setdefault(kind, {})[n] = row

bad = []
checked = 0


def fail(msg):
    bad.append(msg)
    print("mismatch: " + msg)


def dtype_name(dt):
    if h5py.check_string_dtype(dt) is not None or dt.kind in "OSU":
        return "string"
    if dt == np.bool_:
        return "boolean"
    return str(dt)


def shape_text(shape, n):
    dims = []
    for d in shape:
        dims.append("n" if d == n else "3n" if d == 3 * n else str(d))
    return "[" + ", ".join(dims) + "]"


def compare(fname, path, obj, doc, n):
    """One HDF5 object against its documented datasets, members and attributes."""
    global checked
    tag = "%s:%s" % (fname, path)
    if isinstance(obj, h5py.Group) and path != "/":
        have = {k for k, v in obj.items() if isinstance(v, h5py.Dataset)}
        want = doc.get("dataset", {})
        for k in sorted(have - set(want)):
            fail("%s/%s is in the file, not in the docs" % (tag, k))
        for k, row in sorted(want.items()):
            if k not in have:
                if not row["optional"]:
                    fail("%s/%s is in the docs, not in the file" % (tag, k))
                continue
            d = obj[k]
            got = "%s %s" % (dtype_name(d.dtype), shape_text(d.shape, n))
            checked += 1
            if got != row["type"]:
                fail("%s/%s: the file has %s, the docs say %s" % (tag, k, got, row["type"]))
            u = d.attrs.get("units")
            if u is None or (u.decode() if isinstance(u, bytes) else u) != row["unit"]:
                fail("%s/%s: units attribute %r, the docs say %r" % (tag, k, u, row["unit"]))
            # "Storage and speed": every dataset of a snapshot is chunked, shuffled, deflated.
            if path.startswith("/snapshots/") and d.size > 0:
                checked += 1
                if d.chunks is None or not d.shuffle or d.compression != "gzip":
                    fail("%s/%s: chunks %s, shuffle %s, compression %s; the docs say chunked, "
                         "shuffled and deflated" % (tag, k, d.chunks, d.shuffle, d.compression))
    elif isinstance(obj, h5py.Dataset) and obj.dtype.names is not None:
        want = doc.get("member", {})
        names = obj.dtype.names
        units = list(obj.attrs.get("units", []))
        units = [u.decode() if isinstance(u, bytes) else u for u in units]
        for k in names:
            if k not in want:
                fail("%s member %s is in the file, not in the docs" % (tag, k))
        for k, row in want.items():
            if k not in names:
                fail("%s member %s is in the docs, not in the file" % (tag, k))
                continue
            i = names.index(k)
            checked += 1
            if str(obj.dtype[k]) != row["type"]:
                fail("%s member %s: the file has %s, the docs say %s" % (tag, k, obj.dtype[k], row["type"]))
            if len(units) != len(names) or units[i] != row["unit"]:
                fail("%s member %s: unit %r, the docs say %r" % (tag, k, units[i] if i < len(units) else None,
                                                                row["unit"]))
    want = doc.get("attribute", {})
    for k in obj.attrs:
        if k == "units" and isinstance(obj, h5py.Dataset):
            continue
        if path == "/" and "." in k:
            continue  # scene values: checked below
        if path == "/" and k in SECTIONS:
            continue
        if k not in want:
            fail("%s attribute %s is in the file, not in the docs" % (tag, k))
    for k, row in want.items():
        if k not in obj.attrs:
            if not row["optional"]:
                fail("%s attribute %s is in the docs, not in the file" % (tag, k))
            continue
        v = obj.attrs[k]
        got = dtype_name(np.asarray(v).dtype) if not isinstance(v, str) else "string"
        checked += 1
        if got != row["type"]:
            fail("%s attribute %s: the file has %s, the docs say %s" % (tag, k, got, row["type"]))


# The sections that can be switched off, each a boolean root attribute: the list the
# root-attribute text gives ("Each section that can be switched off (`a`, `b`, ...)").
m = re.search(r"Each section that can be switched off\s*\(([^)]*)\)", text)
SECTIONS = tuple(re.findall(r"`([a-z_]+)`", m.group(1))) if m else ()
if not SECTIONS:
    fail("the docs list no sections that can be switched off")
for fname in ("static.h5", "run.h5"):
    f = h5py.File("%s/%s" % (run_dir, fname), "r")
    n = f["lattice/x"].shape[0]
    seen = set()

    def visit(name, obj):
        seen.add("/" + name)

    f.visititems(visit)
    for (fn, path), doc in objects.items():
        if fn != fname:
            continue
        if "*" in path:
            parent, rest = path.split("*")
            paths = ["%s%s%s" % (parent, k, rest) for k in f[parent.rstrip("/")]]
        else:
            paths = [path]
        for p in paths:
            if p not in f:
                fail("%s:%s is in the docs, not in the file" % (fname, p))
                continue
            compare(fname, p, f[p], doc, n)
            seen.discard(p)
            if isinstance(f[p], h5py.Group):
                for k in f[p]:
                    seen.discard(p.rstrip("/") + "/" + k)
    for p in sorted(seen):
        if isinstance(f[p], h5py.Dataset) or not any(
                re.fullmatch(op.replace("*", "[^/]+"), p) for fn, op in objects if fn == fname):
            if isinstance(f[p], h5py.Group) and p == "/snapshots":
                continue
            fail("%s:%s is in the file, in no table of the docs" % (fname, p))
    # Scene values with their own types, as the root-attribute text promises.
    a = f.attrs
    want_types = {"fracture.seed": np.uint64, "static.max_iter": np.int64, "output.static_h5": np.bool_,
                  "material.E": np.float64, "output.snapshot_times": np.float64}
    for k, t in want_types.items():
        checked += 1
        if k not in a or np.asarray(a[k]).dtype != t:
            fail("%s: scene value %s is %s, expected %s" % (fname, k, np.asarray(a.get(k)).dtype, t.__name__))
    for k in ("scene.name", "prestress.profile"):
        checked += 1
        v = a.get(k)
        if not isinstance(v, str) or v.startswith('"'):
            fail("%s: scene value %s is %r, expected a string without quotes" % (fname, k, v))
    for k in SECTIONS:
        checked += 1
        if k not in a or np.asarray(a[k]).dtype != np.bool_:
            fail("%s: section flag %s missing or not a boolean" % (fname, k))

print("output_schema: %d documented items checked, %d mismatches" % (checked, len(bad)))
sys.exit(1 if bad or checked == 0 else 0)
