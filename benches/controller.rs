//! One controller tick: `hierarchical` (5 priority levels: joint limits, wrench,
//! twist, swing, joint centering; n = 7) and `conflicting` (eq. 9-11), at the
//! state the strategy reached 2 s into opening `door`.

use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use mechlab::commands::prepare;
use mechlab::control::strategy::build_controller;
use mechlab::run::Run;
use mechlab::scene::Override;
use mechlab::setup::AnySetup;
use mechlab::setup::RunModel;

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
        // A state the strategy itself reached: 2 s into opening the door.
        let mut run = Run::new(&setup);
        for _ in 0..2000 {
            run.advance();
        }
        let measured = run.world().measure();
        let q_v = *run.q_v();
        // A fresh controller for every timed tick (built outside the timing), so that
        // the same measurement over millions of ticks neither drifts q_v onto a limit
        // nor counts as a blocked exploration.
        c.bench_function(&format!("tick/{strategy}"), |b| {
            b.iter_batched(
                || {
                    let controller = build_controller(RunModel::new(&setup).strategy, setup.robot.clone(), &setup.q0);
                    (controller, q_v)
                },
                |(mut controller, mut q_v)| {
                    controller.tick(&measured, &mut q_v).unwrap();
                    q_v
                },
                BatchSize::SmallInput,
            )
        });
    }
}

criterion_group!(benches, bench_tick);
criterion_main!(benches);
