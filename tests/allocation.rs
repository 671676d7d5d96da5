//! The per-tick code allocates nothing: controller ticks (both strategies),
//! the impedance law, the sensing of the simulated world and the metrics.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use mechlab::commands::prepare;
use mechlab::control::Measurement;
use mechlab::control::strategy::build_controller;
use mechlab::robot::JointVector;
use mechlab::run::{Sensed, perpendicular};
use mechlab::scene::Override;
use mechlab::setup::{AnySetup, RunModel};
use mechlab::sim::World;
use nalgebra::Vector3;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn ticks_impedance_and_sensing_allocate_nothing() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/door.toml");
    for (strategy, orientation, nullspace) in [
        ("hierarchical", "align", "joint_centering"),
        ("hierarchical", "caging", "torque_minimization"),
        ("hierarchical", "hold", "none"),
        ("hierarchical", "comply", "joint_centering"),
        ("conflicting", "align", "none"),
        ("hold", "align", "none"),
    ] {
        let sets: Vec<Override> = [
            format!("controller.strategy={strategy}"),
            format!("controller.orientation={orientation}"),
            format!("controller.nullspace={nullspace}"),
        ]
        .iter()
        .map(|s| Override::parse(s).unwrap())
        .collect();
        let AnySetup::Seven(setup) = prepare(&scene, &sets).unwrap() else {
            panic!("the bundled LWR has 7 joints")
        };
        let mut controller = build_controller(RunModel::new(&setup).strategy, setup.robot.clone(), &setup.q0);
        let measured = Measurement {
            q: setup.q0 + JointVector::repeat(0.01),
            qd: JointVector::repeat(0.05),
        };
        let mut q_v = setup.q0;
        controller.tick(&measured, &mut q_v).unwrap();
        let n = allocations_during(|| {
            for _ in 0..100 {
                controller.tick(&measured, &mut q_v).unwrap();
            }
        });
        assert_eq!(
            n, 0,
            "{strategy}/{orientation}/{nullspace}: {n} allocations in 100 ticks"
        );
    }

    // Ideal sensing, and the encoder model of `[sensing]` with a grasp that can slip.
    let effects: Vec<Override> = [
        "sensing.delay=1",
        "sensing.encoder_noise=1e-5",
        "sensing.encoder_resolution=1e-6",
        "grasp.slip.friction=0.5",
    ]
    .iter()
    .map(|s| Override::parse(s).unwrap())
    .collect();
    for sets in [&[][..], &effects[..]] {
        let AnySetup::Seven(setup) = prepare(&scene, sets).unwrap() else {
            panic!("the bundled LWR has 7 joints")
        };
        let world = World::new(&setup);
        let model = RunModel::new(&setup);
        let n = allocations_during(|| {
            for _ in 0..100 {
                let sensed = Sensed::new(&model, &world, &setup.q0);
                let m = &sensed.measured;
                std::hint::black_box(world.grasp_force());
                std::hint::black_box(model.impedance.torque(&setup.robot, &m.q, &m.qd, &setup.q0));
                std::hint::black_box(perpendicular(&sensed.force(), &Vector3::z()));
            }
        });
        assert_eq!(
            n,
            0,
            "sensing, impedance and metrics ({} effect keys): {n} allocations in 100 steps",
            sets.len()
        );
    }
}
