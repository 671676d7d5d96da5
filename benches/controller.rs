//! One controller tick: `hierarchical` (4 priority levels: wrench, twist,
//! swing, joint centering; n = 7) and `conflicting` (eq. 9-11).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use mechlab::commands::prepare;
use mechlab::control::Measurement;
use mechlab::control::strategy::build_controller;
use mechlab::robot::JointVector;
use mechlab::run::strategy_config;
use mechlab::scene::Override;
use mechlab::setup::AnySetup;

fn bench_tick(c: &mut Criterion) {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/door.toml");
    for strategy in ["hierarchical", "conflicting"] {
        let AnySetup::Seven(setup) = prepare(
            &scene,
            &[Override::parse(&format!("controller.strategy={strategy}")).unwrap()],
        )
        .unwrap() else {
            panic!("the bundled LWR has 7 joints")
        };
        let mut controller = build_controller(strategy_config(&setup), setup.robot.clone(), &setup.q0);
        let measured = Measurement {
            q: setup.q0 + JointVector::repeat(0.01),
            qd: JointVector::repeat(0.02),
        };
        let mut q_v = setup.q0;
        c.bench_function(&format!("tick/{strategy}"), |b| {
            b.iter(|| {
                controller.tick(&measured, &mut q_v).unwrap();
                q_v
            })
        });
    }
}

criterion_group!(benches, bench_tick);
criterion_main!(benches);
