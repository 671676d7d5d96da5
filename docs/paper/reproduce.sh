#!/bin/sh
# Regenerates docs/paper/ (docs/paper/README.md): the paper's protocol (both
# strategies at the same K and kappa, scenes/paper_drawer.toml's [sweep]), the
# same sweep with one factor changed at a time (eq. 11's lambda, the grasp's
# misalignment, the tilt of d), the speed-matched comparison
# (docs/paper/matched.toml), each physical effect of the scene switched off, and the report with its claims and factor tables. A sweep whose results are in WORK_DIR already is not run again.
# Usage: docs/paper/reproduce.sh [WORK_DIR] [JOBS]   (after `cargo build --release`)
set -eu
MECHLAB=${MECHLAB:-target/release/mechlab}
SCENE=scenes/paper_drawer.toml
WORK=${1:-sweeps-paper}
JOBS=${2:-2}
mkdir -p "$WORK"

# sweep NAME SCENE [--over ...]: the sweep with the given changes, into WORK/NAME
sweep() {
    name=$1 scene=$2
    shift 2
    [ -f "$WORK/$name/results.csv" ] && return 0
    # Exit code 1 (a run did not open) is a result the report shows, not a failure.
    "$MECHLAB" sweep "$scene" --jobs "$JOBS" --out "$WORK/$name" "$@" >"$WORK/$name.log" || {
        code=$?
        [ $code -eq 1 ] || exit $code
        echo "note: not every run of $name opened (see $WORK/$name.log)" >&2
    }
}

# compared LAMBDA: the hierarchy with 1/s and the conflicting strategy with LAMBDA
compared() {
    echo "compared={\"controller.strategy\" = \"hierarchical\", \"controller.orientation_gain\" = 1.0},{\"controller.strategy\" = \"conflicting\", \"controller.orientation_gain\" = $1}"
}
# estimators X Z: both estimators starting from d = (X, 0, Z)
estimators() {
    echo "controller.estimator={kind = \"fixed\", direction = [$1, 0.0, $2]},{kind = \"velocity_filter\", direction = [$1, 0.0, $2], time_constant = 0.5, min_speed = 0.001}"
}

sweep paper "$SCENE"
for lambda in 1.0 3.0 30.0 100.0; do
    sweep "lambda-$lambda" "$SCENE" --over "$(compared $lambda)"
done
sweep misalignment-3 "$SCENE" --over grasp.misalignment=3.0
sweep misalignment-5 "$SCENE" --over grasp.misalignment=5.0
sweep tilt-0 "$SCENE" --over "$(estimators 0.0 1.0)"
sweep tilt-0.5 "$SCENE" --over "$(estimators -0.0087265 0.9999619)"
# The speed-matched comparison: the scene with matched.toml's [sweep] instead of its own.
sed '/^\[sweep\]/,$d' "$SCENE" >"$WORK/paper_drawer_matched.toml"
sed -n '/^\[sweep\]/,$p' docs/paper/matched.toml >>"$WORK/paper_drawer_matched.toml"
sweep matched "$WORK/paper_drawer_matched.toml"
# The physical effects of the scene, each switched off in turn.
sweep no-armature "$SCENE" --over robot.armature=0.0
sweep no-joint-friction "$SCENE" --over robot.joint_friction=0.0
sweep ideal-sensing "$SCENE" --over 'sensing={}'
sweep no-guide-play "$SCENE" --over mechanism.play=0.0
SLIP='slip = { normal_force = 20.0, friction = 0.3 }'
sweep no-grasp-slip "$SCENE" --over 'grasp={kind = "compliant", approach = [0.0, 0.0, -1.0], linear_stiffness = 5000.0, angular_stiffness = 50.0}'
sweep rigid-grasp "$SCENE" --over "grasp={kind = \"rigid\", approach = [0.0, 0.0, -1.0], $SLIP}"

"$MECHLAB" report "$WORK/paper" --out docs/paper \
    --ablation "λ 1/s=$WORK/lambda-1.0" \
    --ablation "λ 3/s=$WORK/lambda-3.0" \
    --ablation "λ 30/s=$WORK/lambda-30.0" \
    --ablation "λ 100/s=$WORK/lambda-100.0" \
    --ablation "θ0 3°=$WORK/misalignment-3" \
    --ablation "θ0 5°=$WORK/misalignment-5" \
    --ablation "d tilted 0°=$WORK/tilt-0" \
    --ablation "d tilted 0.5°=$WORK/tilt-0.5" \
    --ablation "matched speed=$WORK/matched" \
    --ablation "no armature=$WORK/no-armature" \
    --ablation "no joint friction=$WORK/no-joint-friction" \
    --ablation "ideal sensing=$WORK/ideal-sensing" \
    --ablation "no guide play=$WORK/no-guide-play" \
    --ablation "no grasp slip=$WORK/no-grasp-slip" \
    --ablation "rigid grasp=$WORK/rigid-grasp" >/dev/null
echo "docs/paper/report.md written from the sweeps in $WORK"
