"""The cost of stepping from Python against the Rust step: drawer_vertical with
its built-in controller, run to its end by `mechlab run` (the Rust loop), by
`Simulation.step()` one step per call, and by `Simulation.step(1000)`. Each is run
`--repeat` times, interleaved; the fastest of each is compared. Exits 1 when one
step per call costs more than 2x the Rust step or step(1000) more than 1.1x.

    python scripts/bench_python_step.py [--repeat 3] [--mechlab target/release/mechlab]
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import mechlab

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "drawer_vertical.toml"


def rust_step(binary):
    out = subprocess.run([binary, "run", SCENE, "--json"], capture_output=True, text=True, check=False)
    summary = json.loads(out.stdout)
    return summary["wall_time_s"] / summary["steps"], summary["steps"]


def python_step(scene, chunk):
    # As `mechlab run`'s wall time, from building the world (and settling it) on.
    started = time.perf_counter()
    sim = mechlab.Simulation(scene)
    if chunk == 1:
        while not sim.step():
            pass
    else:
        while not sim.step(chunk):
            pass
    elapsed = time.perf_counter() - started
    return elapsed / sim.steps, sim.steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--mechlab", default=str(ROOT / "target" / "release" / "mechlab"))
    args = parser.parse_args()
    scene = mechlab.load_scene(SCENE)
    best = {"rust": float("inf"), "step(1)": float("inf"), "step(1000)": float("inf")}
    steps = set()
    for _ in range(args.repeat):
        for name, measure in [
            ("rust", lambda: rust_step(args.mechlab)),
            ("step(1)", lambda: python_step(scene, 1)),
            ("step(1000)", lambda: python_step(scene, 1000)),
        ]:
            per_step, n = measure()
            best[name] = min(best[name], per_step)
            steps.add(n)
    rust = best["rust"]
    print(f"drawer_vertical, {sorted(steps)} steps, fastest of {args.repeat}:")
    for name, limit in [("rust", None), ("step(1)", 2.0), ("step(1000)", 1.1)]:
        ratio = best[name] / rust
        bound = f" (at most {limit}x)" if limit else ""
        print(f"  {name:>10}: {best[name] * 1e6:7.1f} us per step, {ratio:.3f}x the Rust step{bound}")
    sim = mechlab.Simulation(scene)
    calls = 100_000
    started = time.perf_counter()
    for _ in range(calls):
        sim.opening
    print(f"  one call from Python into the module (sim.opening): {(time.perf_counter() - started) / calls * 1e6:.2f} us")
    ok = best["step(1)"] <= 2.0 * rust and best["step(1000)"] <= 1.1 * rust and len(steps) == 1
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
