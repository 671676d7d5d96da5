//! A scene made ready to run: its robot model loaded and the start pose solved.
//!
//! The robot's joint count N is known only once its URDF is read, so a set-up
//! scene is an [`AnySetup`] holding a [`Setup<N>`] of one supported count;
//! [`with_setup!`](crate::with_setup) runs generic code on whichever it holds.

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3};

use crate::error::InputError;
use crate::robot::{
    AnyRobot, IkOptions, JointVector, PackagePath, RobotModel, ToolTarget, UrdfKey, UrdfProblem, load_robot, resolve,
    robot_from_urdf, rotation_from_rpy, solve_tool_target,
};
use crate::scene::{BUNDLED_URDF, Scene, UrdfSource};

/// Everything `run` checks before it simulates (`mechlab check` stops here), for an arm with N joints.
#[derive(Clone, Debug)]
pub struct Setup<const N: usize> {
    pub scene: Scene,
    pub robot: Arc<RobotModel<N>>,
    /// Joint stiffness K [N m/rad], one per joint.
    pub stiffness: JointVector<N>,
    /// Start configuration: the tool point on the handle, z along `grasp.approach`.
    pub q0: JointVector<N>,
}

/// A set-up scene for a robot of one of the supported joint counts.
#[derive(Clone, Debug)]
pub enum AnySetup {
    Six(Setup<6>),
    Seven(Setup<7>),
}

/// Evaluates `$body` with `$setup` bound to the [`Setup<N>`] inside an [`AnySetup`],
/// for whichever joint count it has (the body is compiled once per count).
#[macro_export]
macro_rules! with_setup {
    ($any:expr, $setup:ident => $body:expr) => {
        match $any {
            $crate::setup::AnySetup::Six($setup) => $body,
            $crate::setup::AnySetup::Seven($setup) => $body,
        }
    };
}

impl AnySetup {
    /// Loads the scene's robot, checks the per-joint keys against it and solves the start pose.
    pub fn new(scene: Scene) -> Result<AnySetup, InputError> {
        let settings = &scene.robot;
        let base = Isometry3::from_parts(
            Translation3::from(settings.base_position),
            rotation_from_rpy(settings.base_rpy),
        );
        let packages = PackagePath::from_environment(&settings.package_path);
        let robot = match &settings.urdf {
            UrdfSource::Bundled => {
                let urdf = urdf_rs::read_from_string(BUNDLED_URDF).expect("the bundled URDF parses");
                robot_from_urdf(&urdf, &settings.tcp_link, base)
            }
            UrdfSource::File(path) => load_robot(path, &settings.tcp_link, base, &packages),
            UrdfSource::Package(uri) => {
                let path = resolve(uri, &scene.path, &packages)
                    .map_err(|u| InputError::new(&scene.path, "robot.urdf", format!("'{uri}': {u}")))?;
                load_robot(&path, &settings.tcp_link, base, &packages)
            }
        }
        .map_err(|UrdfProblem { key, reason }| {
            let key = match key {
                UrdfKey::File => "robot.urdf",
                UrdfKey::TcpLink => "robot.tcp_link",
            };
            InputError::new(&scene.path, key, reason)
        })?;
        Ok(match robot {
            AnyRobot::Six(model) => AnySetup::Six(Setup::new(scene, model)?),
            AnyRobot::Seven(model) => AnySetup::Seven(Setup::new(scene, model)?),
        })
    }

    /// The validated scene.
    pub fn scene(&self) -> &Scene {
        crate::with_setup!(self, s => &s.scene)
    }

    /// The number of actuated joints of the robot.
    pub fn joint_count(&self) -> usize {
        match self {
            AnySetup::Six(_) => 6,
            AnySetup::Seven(_) => 7,
        }
    }

    /// The start configuration, one angle per joint.
    pub fn q0(&self) -> Vec<f64> {
        crate::with_setup!(self, s => s.q0.iter().copied().collect())
    }
}

impl<const N: usize> Setup<N> {
    /// Checks `scene`'s per-joint keys against `robot` and solves the start pose.
    pub fn new(scene: Scene, robot: RobotModel<N>) -> Result<Setup<N>, InputError> {
        let settings = &scene.robot;
        let per_joint = |key: &str, values: &[f64], one_for_all: bool| -> Result<JointVector<N>, InputError> {
            match values.len() {
                1 if one_for_all => Ok(JointVector::repeat(values[0])),
                n if n == N => Ok(JointVector::from_column_slice(values)),
                n => Err(InputError::new(
                    &scene.path,
                    key,
                    format!(
                        "expected {}{N} numbers (one per joint of '{}'), found {n}",
                        if one_for_all { "one number or " } else { "" },
                        robot.name
                    ),
                )),
            }
        };
        let stiffness = per_joint("robot.stiffness", &settings.stiffness, true)?;
        let seed = per_joint("robot.initial_q", &settings.initial_q, false)?;
        let target = ToolTarget {
            position: scene.mechanism.handle,
            z_axis: scene.grasp.approach,
        };
        let q0 = solve_tool_target(&robot, &seed, &target, &IkOptions::default()).map_err(|failure| {
            InputError::new(
                &scene.path,
                "mechanism.handle",
                format!(
                    "the arm cannot put its tool point on the handle with z along grasp.approach within its joint \
                     limits, starting from robot.initial_q (closest: {:.3} m away, z off by {:.1} deg)",
                    failure.position_error,
                    failure.angle_error.to_degrees()
                ),
            )
        })?;
        Ok(Setup {
            scene,
            robot: Arc::new(robot),
            stiffness,
            q0,
        })
    }
}
