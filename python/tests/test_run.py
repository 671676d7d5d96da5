import json
import subprocess

import pytest

import mechlab

SHORT = {"sim.duration": 0.3}


def test_run_returns_the_json_summary(root):
    scene = mechlab.load_scene(root / "scenes" / "door.toml", overrides=SHORT)
    summary = mechlab.run(scene)
    assert summary["scene"] == "door"
    assert summary["outcome"] == "timeout"
    assert summary["steps"] == 300
    assert len(summary["q0"]) == 7


def test_run_writes_the_trace_it_is_asked_for(root, tmp_path):
    scene = mechlab.load_scene(root / "scenes" / "door.toml", overrides=SHORT)
    trace = tmp_path / "door.csv"
    mechlab.run(scene, trace=trace)
    lines = trace.read_text().splitlines()
    assert lines[0].startswith("t,q0,")
    assert len(lines) == 301


def test_an_output_that_is_an_input_is_refused(root):
    path = root / "scenes" / "door.toml"
    scene = mechlab.load_scene(path, overrides=SHORT)
    with pytest.raises(mechlab.SceneError, match="--trace"):
        mechlab.run(scene, trace=path)


def test_stepping_from_python_gives_the_cli_summary_bit_for_bit(root, mechlab_bin):
    """drawer_vertical with its built-in controller, stepped 1 and 1000 at a time."""
    path = root / "scenes" / "drawer_vertical.toml"
    cli = subprocess.run([mechlab_bin, "run", path, "--json"], capture_output=True, text=True)
    expected = json.loads(cli.stdout)
    del expected["wall_time_s"]
    sim = mechlab.Simulation(mechlab.load_scene(path))
    for _ in range(500):
        sim.step()
    while not sim.step(1000):
        pass
    summary = sim.summary()
    del summary["wall_time_s"]
    assert summary == expected
    assert summary["outcome"] == "opened"
