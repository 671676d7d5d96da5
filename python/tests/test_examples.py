import importlib.util
import subprocess
import sys

import pytest


def load(root, name):
    spec = importlib.util.spec_from_file_location(name, root / "examples" / "python" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_python_cartesian_impedance_opens_the_door(root):
    run = subprocess.run(
        [sys.executable, root / "examples" / "python" / "custom_controller.py"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert '"outcome": "opened"' in run.stdout
    assert '"strategy": "external"' in run.stdout


def test_analyse_suite_tables_and_plots_a_results_csv(root, tmp_path):
    pytest.importorskip("pandas")
    results = tmp_path / "results.csv"
    results.write_text(
        "file,class,outcome,time_to_open,peak_force_measured,rms_f_perp_measured\n"
        "a.toml,door,opened,10.0,20.0,1.0\n"
        "b.toml,door,timeout,,30.0,2.0\n"
        "c.toml,drawer,opened,5.0,10.0,0.5\n"
    )
    figure = tmp_path / "suite.png"
    table = load(root, "analyse_suite").analyse(results, figure)
    assert table.loc["door", "runs"] == 2
    assert table.loc["door", "opened"] == pytest.approx(0.5)
    assert table.loc["drawer", "time_to_open_median"] == pytest.approx(5.0)
    assert figure.stat().st_size > 1000
