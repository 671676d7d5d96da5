//! One full step of `drawer_vertical` with `hold` and with the scene's
//! `hierarchical` controller (physics + sensing + impedance + controller +
//! metrics), and its parts, to show where the time goes.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use mechlab::commands::prepare;
use mechlab::run::Run;
use mechlab::scene::Override;
use mechlab::setup::{AnySetup, RunModel};
use mechlab::sim::World;

/// Steps of a hierarchical run timed before a fresh run starts (the drawer opens after about 33 000).
const OPENING_STEPS: u64 = 20_000;

fn bench_step(c: &mut Criterion) {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/drawer_vertical.toml");
    let AnySetup::Seven(setup) = prepare(&scene, &[Override::parse("controller.strategy=hold").unwrap()]).unwrap()
    else {
        panic!("the bundled LWR has 7 joints")
    };
    let AnySetup::Seven(hierarchical) = prepare(&scene, &[]).unwrap() else {
        panic!("the bundled LWR has 7 joints")
    };

    let mut run = Run::new(&setup);
    c.bench_function("drawer_vertical/full step (hold)", |b| b.iter(|| run.advance()));
    // Steps of an opening in progress: a fresh run (not timed) every OPENING_STEPS steps.
    c.bench_function("drawer_vertical/full step (hierarchical)", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            let mut run = Run::new(&hierarchical);
            for i in 0..iters {
                if i > 0 && i % OPENING_STEPS == 0 {
                    run = Run::new(&hierarchical);
                }
                let started = Instant::now();
                black_box(run.advance());
                total += started.elapsed();
            }
            total
        })
    });

    let mut world = World::new(&setup);
    let impedance = RunModel::new(&setup).impedance;
    let measured = world.measure();
    let tau = impedance
        .torque(&setup.robot, &measured.q, &measured.qd, &setup.q0)
        .torque;
    c.bench_function("drawer_vertical/physics step (Rapier)", |b| b.iter(|| world.step(&tau)));
    c.bench_function("drawer_vertical/sensing", |b| {
        b.iter(|| (world.measure(), world.mechanism_state(), world.grasp_force()))
    });
    c.bench_function("drawer_vertical/impedance law", |b| {
        b.iter(|| impedance.torque(&setup.robot, &measured.q, &measured.qd, &setup.q0))
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
