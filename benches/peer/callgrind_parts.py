#!/usr/bin/env python3
"""Instructions per step of a `mechlab run`, by part, from a callgrind profile.

    valgrind --tool=callgrind --callgrind-out-file=cg.out target/release/mechlab \
        run scenes/drawer_vertical.toml --set sim.duration=1 --json
    python3 benches/peer/callgrind_parts.py cg.out [more.out ...]

Reads `callgrind_annotate --inclusive=yes --tree=caller`: each part is a function's
inclusive count divided by the number of world steps (1050 in 1 s, 50 of them
settling) or of controller ticks (1000).
"""

import re
import subprocess
import sys

WORLD_STEP = r"mechlab_sim::World<_>::step$"
TICK = r"Controller<_>>::tick_with$"
# (label, function name pattern, counted per the calls of this pattern).
PARTS = [
    ("whole run loop, per control step (run::run)", r"mechlab::run::run$", TICK),
    ("world step (Rapier + joint torques)", WORLD_STEP, WORLD_STEP),
    ("  Rapier step", r"PhysicsWorld::step$", WORLD_STEP),
    ("    multibody mass matrix (update_mass_matrix)", r"Multibody::update_mass_matrix$", WORLD_STEP),
    ("    multibody forward kinematics", r"Multibody::forward_kinematics$", WORLD_STEP),
    ("    accelerations (update_acceleration)", r"Multibody::update_acceleration$", WORLD_STEP),
    ("    joint constraints (run_worker: build, update, solve)", r"worker::run_worker$", WORLD_STEP),
    ("controller tick", TICK, TICK),
    ("impedance law (FK, inertia diagonal, gravity)", r"JointImpedance<_>::torque(_at)?$", WORLD_STEP),
    ("sensing (Sensed::new: FK, J, (J^T)^+)", r"state::Sensed<_>::new$", WORLD_STEP),
]


def inclusive_and_calls(profile):
    """{function: (inclusive instructions, calls)} from the caller tree."""
    out = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--tree=caller", "--threshold=100", profile],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    result = {}
    callers = []
    for line in out.splitlines():
        caller = re.match(r"\s*([\d,]+) \([^)]*\)\s+<\s+.*?\((\d[\d,]*)x\)", line)
        if caller:
            callers.append(int(caller.group(2).replace(",", "")))
            continue
        own = re.match(r"\s*([\d,]+) \([^)]*\)\s+\*\s+\S*?:(.*?)(?: \[.*\])?$", line)
        if own:
            name = own.group(2).strip()
            result.setdefault(name, (int(own.group(1).replace(",", "")), sum(callers)))
        callers = []
    return result


def main():
    profiles = sys.argv[1:]
    if not profiles:
        sys.exit(__doc__)
    tables = [inclusive_and_calls(p) for p in profiles]
    print("| part | " + " | ".join(profiles) + " |")
    print("| --- |" + " ---: |" * len(profiles))
    for label, pattern, per in PARTS:
        cells = []
        for table in tables:
            found = [(v, n) for name, (v, n) in table.items() if re.search(pattern, name)]
            total = sum(v for v, _ in found)
            calls = max((n for name, (_, n) in table.items() if re.search(per, name)), default=0)
            cells.append(f"{total / calls / 1e3:.1f} k ({calls}x)" if calls else "-")
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
