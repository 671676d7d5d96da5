#!/usr/bin/env python3
"""Plants each bug of MUTANTS in turn, runs the whole test suite, and reports which
tests catch it: a check that the tests have teeth (docs/testing.md keeps the result).

Usage: scripts/mutants.py [--only N,N,...] [--out FILE.md]

Each mutant replaces one exact piece of source text that must occur exactly once.
The source is restored after every mutant, also on Ctrl-C. The files a mutant
touches must have no uncommitted changes.
"""

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# (file, text as it is, text with the bug, what the bug is)
MUTANTS = [
    ("src/run/columns.rs",
     "Column::FPerpEst => s.f_perp_est,\n            Column::FPerpMeas => s.f_perp_meas,",
     "Column::FPerpEst => s.f_perp_meas,\n            Column::FPerpMeas => s.f_perp_est,",
     "the per-step columns' f_perp_est and f_perp_meas values swapped"),
    ("crates/mechlab-control/src/limits.rs",
     "if self.active[i] || !model.is_limited(i) {",
     "if true || self.active[i] || !model.is_limited(i) {",
     "the joint-limit level switched off"),
    ("crates/mechlab-scene/src/lib.rs",
     "-self.release * x / self.engage",
     "-0.5 * self.release * x / self.engage",
     "the latch gives way at half its release force"),
    ("crates/mechlab-control/src/estimator.rs",
     "let alpha = 1.0 - (-dt / time_constant).exp();",
     "let alpha = 1.0;",
     "the velocity filter's low-pass removed"),
    ("crates/mechlab-control/src/hierarchy.rs",
     "Some(sigma / (sigma * sigma + damping))",
     "Some(1.0 / sigma)",
     "the damped inverse not damped"),
    ("crates/mechlab-control/src/strategy.rs",
     "} else if cfg.orientation == OrientationMode::Hold {",
     "} else if cfg.orientation == OrientationMode::Comply {",
     "orientation = \"hold\" ignored (the tool aligns instead)"),
    ("crates/mechlab-control/src/strategy.rs",
     "        NullspaceMode::TorqueMinimization => stack.push(Task::new(\n"
     "            TaskType::JointTorque,",
     "        NullspaceMode::TorqueMinimization => stack.push(Task::new(\n"
     "            TaskType::JointPosition,",
     "nullspace = \"torque_minimization\" ignored (it centres the joints)"),
    ("src/run/mod.rs",
     "time_to_open: (outcome == Outcome::Opened).then_some(sim_time),",
     "time_to_open: (outcome == Outcome::Opened).then_some(sim_time - model.dt),",
     "time_to_open one period early"),
    ("src/run/metrics.rs",
     "(self.mode != OrientationMode::Comply).then(|| (self.sum_sq / steps).sqrt())",
     "(self.mode != OrientationMode::Comply).then(|| self.sum_sq / steps)",
     "rms_orientation_error without the square root"),
    ("src/run/mod.rs",
     "grasp: GraspForce::new(model.force_window),",
     "grasp: GraspForce::new(model.force_window / 2),",
     "the peak force averaged over half its window"),
    ("src/run/state.rs",
     "None => state.sensed.force(),",
     "None => start.force(),",
     "f_est from the instant before the step, not the one after"),
    ("src/run/columns.rs",
     "return out.extend([p.x, p.y, p.z, r.w, r.i, r.j, r.k]);",
     "return out.extend([p.x, p.y, p.z, r.i, r.j, r.k, r.w]);",
     "the per-step columns' tool quaternion in x, y, z, w order"),
    ("src/record/mod.rs",
     "stream.set_duration_secs(SIM_TIME, t);",
     "stream.set_duration_secs(SIM_TIME, t * 1.001);",
     "the recording's sim_time 0.1 % fast"),
    ("src/commands.rs",
     "Exit::of_runs(summary.outcome == Outcome::Opened)",
     "Exit::of_runs(summary.outcome != Outcome::Timeout)",
     "a diverged or aborted run exits 0"),
    ("crates/mechlab-scene/src/schema/de.rs",
     "Problem::Reason(reason) => (joined(key, error.below), reason),",
     "Problem::Reason(reason) => (\"value\".to_string(), reason),",
     "a value of the wrong type names `value`, not its key"),
    ("src/study/compare.rs",
     "(Some(c), Some(h)) if c > 0.0 => Some(100.0 * (h - c) / c),",
     "(Some(c), Some(h)) if c > 0.0 => Some(100.0 * (h - c) / h),",
     "the report's reductions taken relative to the hierarchy's force"),
]

RUNNING = re.compile(r"^\s+Running (?:unittests )?(\S+)")
FAILED = re.compile(r"^test (\S+) \.\.\. FAILED")


def run_suite(timeout_s):
    """Runs `cargo test --release --no-fail-fast`: (compiled, failing tests, seconds)."""
    started = time.time()
    try:
        # One stream, so that each test's result follows the `Running` line of its binary.
        result = subprocess.run(
            ["cargo", "test", "--release", "--no-fail-fast"],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return True, ["(the suite did not finish within the time limit)"], time.time() - started
    output = result.stdout
    compiled = "could not compile" not in output
    failing, binary = [], "?"
    for line in output.splitlines():
        running = RUNNING.match(line)
        if running:
            binary = Path(running.group(1)).stem
        failed = FAILED.match(line)
        if failed:
            failing.append(f"{binary}::{failed.group(1)}")
    return compiled, failing, time.time() - started


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", help="comma-separated mutant numbers (1-based)")
    parser.add_argument("--out", help="also write the table to this Markdown file")
    parser.add_argument("--timeout", type=float, default=1200, help="seconds per suite run")
    args = parser.parse_args()
    chosen = range(1, len(MUTANTS) + 1)
    if args.only:
        chosen = [int(n) for n in args.only.split(",")]
    for number in chosen:
        path, before, _, what = MUTANTS[number - 1]
        count = (ROOT / path).read_text().count(before)
        if count != 1:
            sys.exit(f"mutant {number} ({what}): its text occurs {count} times in {path}")
        dirty = subprocess.run(["git", "diff", "--quiet", "--", path], cwd=ROOT)
        if dirty.returncode != 0:
            sys.exit(f"{path} has uncommitted changes: commit or stash them first")

    rows = []
    for number in chosen:
        path, before, after, what = MUTANTS[number - 1]
        file = ROOT / path
        original = file.read_text()
        try:
            file.write_text(original.replace(before, after))
            compiled, failing, seconds = run_suite(args.timeout)
        finally:
            file.write_text(original)
        if not compiled:
            verdict = "did not compile"
        elif failing:
            verdict = "caught"
        else:
            verdict = "**survived**"
        rows.append((number, what, path, verdict, failing))
        print(f"{number:2}. {what}: {verdict} in {seconds:.0f} s", file=sys.stderr)
        for test in failing:
            print(f"      {test}", file=sys.stderr)

    lines = ["| # | planted bug | file | result | failing tests |", "|---|---|---|---|---|"]
    for number, what, path, verdict, failing in rows:
        tests = "<br>".join(f"`{t}`" for t in failing) or "none"
        lines.append(f"| {number} | {what} | `{path}` | {verdict} | {tests} |")
    table = "\n".join(lines) + "\n"
    print(table)
    if args.out:
        Path(args.out).write_text(table)
    survived = sum(1 for row in rows if row[3] != "caught")
    sys.exit(1 if survived else 0)


if __name__ == "__main__":
    main()
