#!/usr/bin/env python3
"""Does `mechlab check` refuse what the controller can do, or pass what it cannot?

For each seed, `mechlab generate` writes its scenes with the path check bypassed
(MECHLAB_SKIP_PATH_CHECK=1, a test-only switch), so the draws the check would
re-draw are kept. Every scene, and every bundled one, is then checked (without
the bypass) and run (with it, so a refused scene runs from the start it would
have had). A false refusal: check refused, the run opened. A false pass: check
passed, the run ended at a joint limit or out of reach (what the check is about).

Usage: scripts/check_agreement.py [--seeds 7001,7002] [--count 200] [--jobs 2]
       [--mechlab target/release/mechlab] [--work DIR]
Exit 0 when both counts are zero, 1 otherwise.
"""

import argparse
import csv
import glob
import os
import subprocess
import sys
import tempfile

KINEMATIC = ("joint", "limit", "reach", "singular")


def check(mechlab, scene):
    """(passed, the refusal's reason or '')."""
    out = subprocess.run([mechlab, "check", scene], capture_output=True, text=True)
    if out.returncode == 0:
        return True, ""
    if out.returncode == 2:
        return False, out.stderr.strip().splitlines()[-1] if out.stderr.strip() else ""
    sys.exit(f"check {scene}: exit {out.returncode}: {out.stderr}")


def suite(mechlab, scenes, out_dir, jobs, env):
    subprocess.run(
        [mechlab, "suite", *scenes, "--jobs", str(jobs), "--out", out_dir],
        capture_output=True,
        text=True,
        env=env,
    )
    with open(os.path.join(out_dir, "results.csv"), newline="") as f:
        return {os.path.basename(row["file"]): row for row in csv.DictReader(f)}


def kinematic(reason):
    return any(word in reason.lower() for word in KINEMATIC)


def tally(label, scenes, mechlab, out_dir, jobs, env):
    results = suite(mechlab, scenes, out_dir, jobs, env)
    counts = {"scenes": 0, "refused": 0, "false refusals": 0, "passed": 0, "false passes": 0}
    notes = []
    for scene in scenes:
        passed, reason = check(mechlab, scene)
        row = results[os.path.basename(scene)]
        opened = row["outcome"] == "opened"
        counts["scenes"] += 1
        if passed:
            counts["passed"] += 1
            if not opened and kinematic(row["abort_reason"]):
                counts["false passes"] += 1
                notes.append(f"  false pass: {scene}: {row['outcome']}: {row['abort_reason']}")
        else:
            counts["refused"] += 1
            if opened:
                counts["false refusals"] += 1
                notes.append(f"  false refusal: {scene}: {reason}")
            else:
                notes.append(f"  refused, and the run failed too: {scene}: {row['outcome']}: {row['abort_reason']}")
    print(f"{label}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    for note in notes:
        print(note)
    return counts


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="7001,7002")
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--mechlab", default="target/release/mechlab")
    parser.add_argument("--work", default=None)
    args = parser.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="check-agreement-")
    bypass = dict(os.environ, MECHLAB_SKIP_PATH_CHECK="1")
    total = {"false refusals": 0, "false passes": 0}
    for seed in args.seeds.split(","):
        gen = os.path.join(work, f"gen{seed}")
        subprocess.run(
            [args.mechlab, "generate", "--count", str(args.count), "--seed", seed, "--out", gen],
            check=True,
            capture_output=True,
            env=bypass,
        )
        scenes = sorted(glob.glob(os.path.join(gen, "*.toml")))
        counts = tally(f"seed {seed}", scenes, args.mechlab, os.path.join(work, f"suite{seed}"), args.jobs, bypass)
        for key in total:
            total[key] += counts[key]
    bundled = sorted(glob.glob("scenes/*.toml"))
    counts = tally("bundled scenes", bundled, args.mechlab, os.path.join(work, "bundled"), args.jobs, bypass)
    for key in total:
        total[key] += counts[key]
    print(f"total: false refusals {total['false refusals']}, false passes {total['false passes']} (work: {work})")
    return 0 if total["false refusals"] == 0 and total["false passes"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
