//! A scene made ready to run: its robot model loaded and the start pose solved.

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3};

use crate::error::InputError;
use crate::robot::{
    IkOptions, JointVector, PackagePath, RobotModel, ToolTarget, UrdfKey, UrdfProblem, load_robot, resolve,
    robot_from_urdf, rotation_from_rpy, solve_tool_target,
};
use crate::scene::{BUNDLED_URDF, Scene, UrdfSource};

/// Everything `run` checks before it simulates (`mechlab check` stops here).
#[derive(Clone, Debug)]
pub struct Setup {
    pub scene: Scene,
    pub robot: Arc<RobotModel>,
    /// Start configuration: the tool point on the handle, z along `grasp.approach`.
    pub q0: JointVector,
}

impl Setup {
    pub fn new(scene: Scene) -> Result<Setup, InputError> {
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

        let target = ToolTarget {
            position: scene.mechanism.handle,
            z_axis: scene.grasp.approach,
        };
        let q0 = solve_tool_target(&robot, &settings.initial_q, &target, &IkOptions::default()).map_err(|failure| {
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
            q0,
        })
    }
}
