#!/usr/bin/env python3
"""merge.py — fold the results of a partial sweep (bench.py --out OTHER --scenes/--sections ...)
into the main results directory: the rows of each CSV are appended to the CSV of the same name
(created if missing; the header must match), and its run_info.json runs are added to the list.
Lets a sweep be split into parts that run at different times or side by side.
usage: merge.py DEST_DIR SRC_DIR [SRC_DIR...]"""
import csv
import json
import os
import sys


def main():
    dest, srcs = sys.argv[1], sys.argv[2:]
    os.makedirs(dest, exist_ok=True)
    info_path = os.path.join(dest, "run_info.json")
    info = json.load(open(info_path)) if os.path.exists(info_path) else {}
    runs = info.get("runs", [])
    for src in srcs:
        for name in sorted(os.listdir(src)):
            if not name.endswith(".csv"):
                continue
            with open(os.path.join(src, name)) as f:
                rows = list(csv.reader(f))
            if not rows:
                continue
            target = os.path.join(dest, name)
            if os.path.exists(target) and os.path.getsize(target) > 0:
                with open(target) as f:
                    head = next(csv.reader(f), None)
                if head != rows[0]:
                    sys.exit(f"merge: {name}: columns differ between {src} and {dest}")
                with open(target, "a", newline="") as f:
                    csv.writer(f).writerows(rows[1:])
            else:
                with open(target, "w", newline="") as f:
                    csv.writer(f).writerows(rows)
            print(f"merge: {name}: +{len(rows) - 1} rows from {src}")
        sp = os.path.join(src, "run_info.json")
        if os.path.exists(sp):
            si = json.load(open(sp))
            runs += si.get("runs", [si])
            for k, v in si.items():
                if k != "runs" and k not in info:
                    info[k] = v
            if "load_after" in si:
                info["load_after"] = si["load_after"]
            info.setdefault("load_during", [])
            info["load_during"] = info["load_during"] + [x for r in si.get("runs", [si]) for x in r.get("load_during", [])]
    info["runs"] = runs
    info["elapsed_s"] = round(sum(r.get("elapsed_s", 0) for r in runs), 1)
    with open(info_path, "w") as f:
        json.dump(info, f, indent=1)


if __name__ == "__main__":
    main()
