"""A suite's results.csv with pandas: opened share and time to open per class,
and one figure (time to open against peak grasp force, one colour per class).

    mechlab generate --count 8 --seed 1 --out gen
    mechlab suite gen --out suite
    python examples/python/analyse_suite.py suite/results.csv suite.png
"""

import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def analyse(results_csv, figure_png):
    runs = pd.read_csv(results_csv)
    if "class" not in runs or runs["class"].isna().all():
        runs["class"] = "all"
    runs["opened"] = runs["outcome"] == "opened"
    table = runs.groupby("class").agg(
        runs=("opened", "size"),
        opened=("opened", "mean"),
        time_to_open_median=("time_to_open", "median"),
        peak_force_median=("peak_force_measured", "median"),
        rms_f_perp_measured=("rms_f_perp_measured", "mean"),
    )
    figure, axes = plt.subplots(figsize=(6, 4))
    for name, group in runs.groupby("class"):
        axes.scatter(group["peak_force_measured"], group["time_to_open"], label=name)
    axes.set_xlabel("peak grasp force [N]")
    axes.set_ylabel("time to open [s]")
    axes.legend()
    figure.tight_layout()
    figure.savefig(figure_png)
    return table


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    table = analyse(sys.argv[1], sys.argv[2])
    print(table.to_string(float_format=lambda x: f"{x:.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
