"""totals.py: the totals of the fault-injection suite, from the results each case left in
FOLDER (tests/faults.cmake runs it after the cases).  Exits 1 if any fault left an invalid
file or any check failed."""
import glob
import json
import os
import sys

folder = sys.argv[1]
rows = []
for path in sorted(glob.glob(os.path.join(folder, "*.json"))):
    with open(path, encoding="utf-8") as fh:
        rows.append(json.load(fh))
inj = sum(r["injected"] for r in rows)
val = sum(r["valid"] for r in rows)
failed = [(r["case"], f) for r in rows for f in r["failed"]]
for r in rows:
    print("  %-28s %4d faults injected, %4d left valid files, %3d other checks" % (r["case"], r["injected"], r["valid"], r["checks"]))
print("faults: %d cases, %d faults injected, %d left valid files, %d checks failed" % (len(rows), inj, val, len(failed)))
for case, what in failed:
    print("  FAILED in %s: %s" % (case, what))
sys.exit(1 if failed or not rows else 0)
