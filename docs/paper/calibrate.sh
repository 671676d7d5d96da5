#!/bin/sh
# Finds the speed-matched comparison of scenes/paper_drawer.toml (the secondary
# table) and prints its `matched` sweep entry for docs/paper/matched.toml
# (docs/paper/README.md):
# - the conflicting strategy's orientation gain lambda is the first of GAINS
#   (default: the headline's 10/s) with which its RMS orientation error stays
#   within ORIENTATION_TOLERANCE [rad] of the hierarchy's at every (K, kappa);
# - at each (K, kappa) its kappa is scaled until its time in motion (from the
#   drawer's first millimetre to the opening) is within TIME_TOLERANCE of the
#   hierarchy's: the same speed during motion (it goes about as kappa).
# The hierarchy keeps the paper's kappa and HIERARCHY_GAIN.
# Usage: docs/paper/calibrate.sh [SCENE]   (after `cargo build --release`)
set -eu
MECHLAB=${MECHLAB:-target/release/mechlab}
SCENE=${1:-scenes/paper_drawer.toml}
GAINS=${GAINS:-10}
ORIENTATION_TOLERANCE=0.005
TIME_TOLERANCE=0.03
HIERARCHY_GAIN=1.0
PAIRS="40:5 40:10 40:15 100:5 100:10 100:15 200:5 200:10 200:15"

# run STRATEGY K KAPPA [GAIN]: prints "time_in_motion rms_orientation_error"
TRACE=$(mktemp)
trap 'rm -f "$TRACE"' EXIT
run() {
    gain=${4:+--set controller.orientation_gain=$4}
    # shellcheck disable=SC2086
    json=$("$MECHLAB" run "$SCENE" --json --set controller.strategy="$1" \
        --set robot.stiffness="$2" --set controller.kappa="$3" $gain \
        --trace "$TRACE" --trace-every 10) || {
        echo "error: $1 at K = $2, kappa = $3 did not open: $json" >&2
        exit 1
    }
    # The first traced time at which the drawer has risen 1 mm.
    start=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "mech_pos") c = i; next }
        $c >= 0.001 { print $1; exit }' "$TRACE")
    echo "$json" | sed -n 's/.*"time_to_open":\([^,]*\),.*"rms_orientation_error":\([^,]*\),.*/\1 \2/p' |
        awk -v start="$start" '{ print $1 - start, $2 }'
}

calc() { awk "BEGIN { print $1 }"; }

hierarchy=""
for pair in $PAIRS; do
    k=${pair%:*} kappa=${pair#*:}
    hierarchy="$hierarchy $pair:$(run hierarchical "$k" "$kappa" "$HIERARCHY_GAIN" | tr ' ' ':')"
done

for gain in $GAINS; do
    entries="" fits=yes
    for cell in $hierarchy; do
        IFS=: read -r k kappa t_h e_h <<EOF
$cell
EOF
        kappa_c=$(calc "$kappa / 4")
        for _ in 1 2 3 4 5 6; do
            set -- $(run conflicting "$k" "$kappa_c" "$gain")
            t_c=$1 e_c=$2
            ratio=$(calc "$t_c / $t_h")
            if [ "$(calc "($ratio - 1) ^ 2 <= $TIME_TOLERANCE ^ 2")" = 1 ]; then break; fi
            kappa_c=$(calc "$kappa_c * $ratio")
        done
        echo "lambda = $gain, K = $k, kappa = $kappa: hierarchy $t_h s in motion, $e_h rad;" \
            "conflicting kappa $kappa_c: $t_c s in motion, $e_c rad" >&2
        if [ "$(calc "$e_c <= $e_h + $ORIENTATION_TOLERANCE")" != 1 ]; then fits=no; break; fi
        entries="$entries
  { \"robot.stiffness\" = $k.0, \"controller.strategy\" = \"hierarchical\", \"controller.kappa\" = $kappa.0, \"controller.orientation_gain\" = $HIERARCHY_GAIN },
  { \"robot.stiffness\" = $k.0, \"controller.strategy\" = \"conflicting\", \"controller.kappa\" = $(calc "int($kappa_c * 1000 + 0.5) / 1000"), \"controller.orientation_gain\" = $gain },"
    done
    if [ $fits = yes ]; then
        echo "matched = [$entries"
        echo "]"
        exit 0
    fi
done
echo "error: no gain of $GAINS holds the orientation as well as the hierarchy" >&2
exit 1
