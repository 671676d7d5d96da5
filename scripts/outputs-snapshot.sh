#!/usr/bin/env bash
# Writes what mechlab computes, without wall times, into DIR: the --json summary of every
# bundled scene, the fair paper sweep's results.csv and a 40-scene generated suite's
# results.csv. Run it before and after a refactor and `diff -r` the two directories:
# they must be identical.
#   scripts/outputs-snapshot.sh DIR [MECHLAB]
set -euo pipefail
out=${1:?usage: outputs-snapshot.sh DIR [MECHLAB]}
mechlab=${2:-target/release/mechlab}
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Wall-clock fields differ run to run; everything else must not.
strip_json() { python3 -c '
import json, sys
for line in sys.stdin:
    d = json.loads(line)
    print(json.dumps({k: v for k, v in d.items() if "wall" not in k}))'; }
strip_csv() { python3 -c '
import csv, sys
rows = list(csv.reader(sys.stdin))
drop = [i for i, h in enumerate(rows[0]) if "wall" in h]
w = csv.writer(sys.stdout, lineterminator="\n")
for r in rows:
    w.writerow([v for i, v in enumerate(r) if i not in drop])'; }
for scene in scenes/*.toml; do
    name=$(basename "$scene" .toml)
    "$mechlab" run "$scene" --json | strip_json >"$out/$name.json" || true
done
"$mechlab" sweep scenes/paper_drawer.toml --jobs 2 --out "$work/paper" >/dev/null
strip_csv <"$work/paper/results.csv" >"$out/paper-results.csv"
"$mechlab" generate --count 40 --seed 5 --out "$work/gen" >/dev/null
"$mechlab" suite "$work/gen" --jobs 2 --out "$work/suite" >/dev/null || true
sed "s|$work/||g" "$work/suite/results.csv" | strip_csv >"$out/suite-results.csv"
