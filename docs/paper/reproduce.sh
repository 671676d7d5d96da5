#!/bin/sh
# Regenerates docs/paper/ (docs/paper/README.md): the fair sweep of
# scenes/paper_drawer.toml, the same sweep with one thing changed at a time (the
# ablation), and the report with its claims and ablation tables.
# Usage: docs/paper/reproduce.sh [WORK_DIR] [JOBS]   (after `cargo build --release`)
set -eu
MECHLAB=${MECHLAB:-target/release/mechlab}
SCENE=scenes/paper_drawer.toml
WORK=${1:-sweeps-paper}
JOBS=${2:-2}
mkdir -p "$WORK"

# sweep NAME [--over ...]: the fair sweep with the given changes, into WORK/NAME
sweep() {
    name=$1
    shift
    # Exit code 1 (a run did not open) is a result the report shows, not a failure.
    "$MECHLAB" sweep "$SCENE" --jobs "$JOBS" --out "$WORK/$name" "$@" >"$WORK/$name.log" || {
        code=$?
        [ $code -eq 1 ] || exit $code
        echo "note: not every run of $name opened (see $WORK/$name.log)" >&2
    }
}

sweep fair
sweep no-armature --over robot.armature=0.0
sweep no-joint-friction --over robot.joint_friction=0.0
sweep ideal-sensing --over 'sensing={}'
sweep no-guide-play --over mechanism.play=0.0
SLIP='slip = { normal_force = 20.0, friction = 0.3 }'
sweep no-grasp-slip --over 'grasp={kind = "compliant", approach = [0.0, 0.0, -1.0], linear_stiffness = 5000.0, angular_stiffness = 50.0}'
sweep rigid-grasp --over "grasp={kind = \"rigid\", approach = [0.0, 0.0, -1.0], $SLIP}"
sweep true-tangent --over 'controller.estimator={kind = "fixed", direction = [0.0, 0.0, 1.0]},{kind = "velocity_filter", direction = [0.0, 0.0, 1.0], time_constant = 0.5}'
# The comparison before the fair baseline: one kappa and lambda = 1/s for both strategies.
sweep unmatched --over 'matched={"controller.orientation_gain" = 1.0}' \
    --over robot.stiffness=40.0,100.0,200.0 --over controller.kappa=5.0,10.0,15.0 \
    --over controller.strategy=hierarchical,conflicting

"$MECHLAB" report "$WORK/fair" --out docs/paper \
    --ablation "no armature=$WORK/no-armature" \
    --ablation "no joint friction=$WORK/no-joint-friction" \
    --ablation "ideal sensing=$WORK/ideal-sensing" \
    --ablation "no guide play=$WORK/no-guide-play" \
    --ablation "no grasp slip=$WORK/no-grasp-slip" \
    --ablation "rigid grasp=$WORK/rigid-grasp" \
    --ablation "d on the true tangent=$WORK/true-tangent" \
    --ablation "one κ and λ (unmatched speed)=$WORK/unmatched" >/dev/null
echo "docs/paper/report.md written from the sweeps in $WORK"
