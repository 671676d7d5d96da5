#!/usr/bin/env python3
"""Per-class contact table of a suite's results.csv: scenes, opened, runs with a
contact, runs ended `contact:`, median and largest peak_contact_force, and the
objects of the first contacts. Usage: scripts/contact_table.py DIR/results.csv"""
import collections
import csv
import statistics
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
classes = sorted({r["class"] for r in rows}) + ["all"]
print("| class | scenes | opened | with contact | ended `contact:` | peak contact median [N] | max [N] | first contacts with |")
print("|---|---:|---:|---:|---:|---:|---:|---|")
for c in classes:
    rs = [r for r in rows if c in ("all", r["class"])]
    peaks = [float(r["peak_contact_force"]) for r in rs]
    touched = [r for r in rs if r["first_contact"]]
    ended = sum((r["abort_reason"] or "").startswith("contact:") for r in rs)
    what = collections.Counter(r["first_contact"].split(" / ")[1] for r in touched)
    kinds = ", ".join(f"{k} {n}" for k, n in what.most_common())
    print(
        f"| {c} | {len(rs)} | {sum(r['outcome'] == 'opened' for r in rs)} | {len(touched)} | {ended} "
        f"| {statistics.median(peaks):.1f} | {max(peaks):.1f} | {kinds} |"
    )
