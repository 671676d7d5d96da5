//! `mechlab generate`: random scene files of household mechanisms for the
//! bundled LWR, as a benchmark. A scene's mechanism (class, mass, friction,
//! damping, spring, latch, size, travel) is drawn once and never re-drawn; its
//! placement (where it stands, how it faces the arm, the grasp's approach) is
//! re-drawn until the arm can put its tool on the handle and follow the whole
//! opening within its joint limits ([`crate::reach::follow_opening`]), every link
//! [`PATH_CLEARANCE`] away from the furniture and the swinging part. The
//! distribution is in the README; each file's header comment names its draws.
//! Scene i depends only on the seed, i and the classes, not on the count.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::exit::{Exit, emit};
use crate::files::{OutputListing, StagedDir};
use crate::random::SplitMix64;
use crate::reach::{PathFailure, PathOptions, PathReach};
use crate::robot::{AnyRobot, JointVector, RobotModel, robot_from_urdf};
use crate::scene::collide::{ArmShapes, Obstacle, obstacles};
use crate::scene::{BUNDLED_URDF, Scene, parse_toml};
use crate::setup::{AnySetup, SKIP_PATH_CHECK, follow_opening_clear};
use crate::study::pipeline::StudyError;

mod cabinet;
mod draw;
mod text;

use cabinet::cabinet_urdf;
use draw::{Geometry, Hinge, Mechanism, Placement, geometry};
use text::{header, scene_text};

/// The manifest of a generated folder: what `generate` refuses to overwrite unless present.
pub const GENERATE_MANIFEST: &str = "generate.json";
/// `sim.duration` of a generated scene: this long to break free [s] ...
pub const BREAKAWAY_S: f64 = 30.0;
/// ... plus the handle's travel at this mean speed [m/s].
pub const MEAN_SPEED: f64 = 0.01;
/// `robot.stiffness` of every generated scene [N m/rad].
pub const STIFFNESS: f64 = 50.0;
/// Placements drawn per scene before `generate` gives up.
pub const MAX_PLACEMENTS: usize = 2000;
/// Along the whole opening every joint keeps this far from its limits [rad].
pub const LIMIT_MARGIN: f64 = 0.1;
/// Along the whole opening the manipulability stays above this.
pub const MIN_MANIPULABILITY: f64 = 0.01;
/// Along the whole opening every arm link keeps this far from the mechanism's links
/// (the moving ones carried by the opening) and the environment [m], the tool from
/// all but the part it grasps.
pub const PATH_CLEARANCE: f64 = 0.03;
/// Height of the bundled LWR's shoulder (joints A1/A2) above its base [m].
pub const SHOULDER_HEIGHT: f64 = 0.3105;
/// Largest number of scenes in one call.
pub const MAX_COUNT: usize = 100_000;

/// Options of `mechlab generate`.
#[derive(Clone, Debug, Default)]
pub struct GenerateArgs {
    pub count: usize,
    pub seed: u64,
    pub out: PathBuf,
    /// `--kind drawer,door,...`: the classes to draw from, in turn; empty: all.
    pub kinds: Vec<Class>,
}

/// `generate.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerateManifest {
    pub mechlab_version: String,
    pub seed: u64,
    pub count: usize,
    pub kinds: Vec<Class>,
    pub files: Vec<String>,
    /// Placements drawn per scene, in file order.
    pub placements: Vec<usize>,
}

impl OutputListing for GenerateManifest {
    const LISTING: &'static str = GENERATE_MANIFEST;
    const WRITER: &'static str = "generate";
    fn listed_files(text: &str) -> Result<BTreeSet<PathBuf>, String> {
        let manifest: GenerateManifest = serde_json::from_str(text).map_err(|e| e.to_string())?;
        Ok(std::iter::once(GENERATE_MANIFEST.to_string())
            .chain(manifest.files)
            .map(PathBuf::from)
            .collect())
    }
}

/// The classes of mechanism `generate` draws, named as the `class` key names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum Class {
    Drawer,
    Door,
    SlidingDoor,
    LatchedDoor,
}

impl Class {
    pub const ALL: [Class; 4] = [Class::Drawer, Class::Door, Class::SlidingDoor, Class::LatchedDoor];

    pub fn name(self) -> &'static str {
        match self {
            Class::Drawer => "drawer",
            Class::Door => "door",
            Class::SlidingDoor => "sliding_door",
            Class::LatchedDoor => "latched_door",
        }
    }

    /// Parses a class name (one of `--kind`).
    pub fn parse(text: &str) -> Result<Class, String> {
        let word = text.trim();
        Class::ALL.into_iter().find(|c| c.name() == word).ok_or_else(|| {
            let names: Vec<&str> = Class::ALL.iter().map(|c| c.name()).collect();
            format!("\"{word}\" is not one of {}", names.join(", "))
        })
    }
}

impl std::fmt::Display for Class {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl From<Class> for &'static str {
    fn from(class: Class) -> &'static str {
        class.name()
    }
}

impl TryFrom<String> for Class {
    type Error = String;
    fn try_from(name: String) -> Result<Class, String> {
        Class::parse(&name)
    }
}

/// The furniture beyond the mechanism's own frame ([`super::furniture`]): a wall
/// beside a door hinged at its left or right.
fn furniture_text(rng: &mut SplitMix64, m: &Mechanism, g: &Geometry) -> String {
    match (m.hinge, g.hinge) {
        (Hinge::Left | Hinge::Right, Some(hinge)) if m.revolute() => {
            let toward = hinge - g.handle;
            let side = (toward - Vector3::z() * toward.z).normalize();
            super::furniture::side_wall(rng, &g.handle, &hinge, &g.normal, &side)
        }
        _ => String::new(),
    }
}

/// A placed scene: its file text, how many placements were drawn, and the name of
/// the cabinet URDF written beside it (if its mechanism is one).
struct Placed {
    text: String,
    attempts: usize,
    urdf: Option<String>,
}

/// The path check of a placement: from `q0` the tool follows `scene`'s opening with
/// `options` and every arm link keeps [`PATH_CLEARANCE`] from `obstacles` (the scene's).
pub fn placement_path<const N: usize>(
    robot: &RobotModel<N>,
    geometry: (&ArmShapes, &[Obstacle]),
    scene: &Scene,
    q0: &JointVector<N>,
    options: &PathOptions,
) -> Result<PathReach, PathFailure> {
    follow_opening_clear(robot, geometry, scene, q0, options, PATH_CLEARANCE)
}

/// Draws scene `index` and places it; `None` if no placement in [`MAX_PLACEMENTS`] works.
/// A cabinet's URDF is written beside `file` first (the placement check reads it).
fn place_scene<const N: usize>(
    robot: &RobotModel<N>,
    seed: u64,
    index: usize,
    kinds: &[Class],
    file: &Path,
) -> std::io::Result<Option<Placed>> {
    let mut rng = SplitMix64::stream(seed, index as u64);
    let mut furniture = super::furniture::stream(seed, index);
    let mechanism = Mechanism::draw(kinds[index % kinds.len()], &mut rng);
    let name = format!("gen{seed}-{index:04}-{}", mechanism.class);
    let urdf = if mechanism.cabinet {
        let urdf = file.with_extension("urdf");
        std::fs::write(&urdf, cabinet_urdf(&name, &mechanism))?;
        urdf.file_name().map(|n| n.to_string_lossy().into_owned())
    } else {
        None
    };
    let path_options = PathOptions {
        limit_margin: LIMIT_MARGIN,
        min_manipulability: MIN_MANIPULABILITY,
        ..PathOptions::default()
    };
    let arm = ArmShapes::new(robot).expect("the bundled arm's shapes are primitives");
    // The test-only switch keeps every placement whose handle the arm can reach.
    let bypassed = std::env::var_os(SKIP_PATH_CHECK).is_some();
    for attempt in 1..=MAX_PLACEMENTS {
        let placement = Placement::draw(&mechanism, &mut rng);
        let g = geometry(&mechanism, &placement);
        let head = header(seed, index, &mechanism, &placement, &g, attempt);
        let text =
            scene_text(&head, &name, &mechanism, &g, urdf.as_deref()) + &furniture_text(&mut furniture, &mechanism, &g);
        // The same validation `check` does (start pose and opening path included), then
        // the stricter margins of a placement along the path from the start it chose.
        let checked = parse_toml(file, &text)
            .and_then(|table| Scene::from_table(file, &table))
            .and_then(AnySetup::new);
        let Ok(setup) = checked else { continue };
        let q0 = JointVector::<N>::from_column_slice(&setup.q0());
        let scene = setup.scene();
        let Ok(obstacles) = obstacles(scene) else { continue };
        if bypassed || placement_path(robot, (&arm, &obstacles), scene, &q0, &path_options).is_ok() {
            return Ok(Some(Placed {
                text,
                attempts: attempt,
                urdf,
            }));
        }
    }
    Ok(None)
}

/// The text of scene `index` that `generate --seed seed` writes with the classes
/// `kinds` (empty: all) under the name `file` (a cabinet's URDF is written beside
/// it); `None` if no placement works.
pub fn generated_scene(seed: u64, index: usize, kinds: &[Class], file: &Path) -> std::io::Result<Option<String>> {
    let all = Class::ALL;
    let kinds = if kinds.is_empty() { &all[..] } else { kinds };
    let robot = robot_from_urdf(BUNDLED_URDF, "tcp", Isometry3::identity()).expect("the bundled URDF is an arm");
    let placed = match robot {
        AnyRobot::Six(r) => place_scene(&r, seed, index, kinds, file)?,
        AnyRobot::Seven(r) => place_scene(&r, seed, index, kinds, file)?,
    };
    Ok(placed.map(|placed| placed.text))
}

/// The classes of `--kind` (none: all), each at most once.
fn chosen_kinds(out: &Path, kinds: &[Class]) -> Result<Vec<Class>, InputError> {
    if kinds.is_empty() {
        return Ok(Class::ALL.to_vec());
    }
    match kinds.iter().enumerate().find(|(i, k)| kinds[..*i].contains(k)) {
        Some((_, twice)) => Err(InputError::new(
            out,
            "--kind",
            format!("\"{twice}\" is given more than once"),
        )),
        None => Ok(kinds.to_vec()),
    }
}

/// `mechlab generate`.
pub fn generate_command(args: &GenerateArgs) -> Exit {
    match generate(args) {
        Ok(manifest) => {
            let counts: Vec<String> = manifest
                .kinds
                .iter()
                .enumerate()
                .map(|(k, kind)| {
                    let n = (0..manifest.count).filter(|i| i % manifest.kinds.len() == k).count();
                    format!("{n} {kind}")
                })
                .collect();
            let counts = counts.join(", ");
            let most = manifest.placements.iter().max().copied().unwrap_or(0);
            let mean = manifest.placements.iter().sum::<usize>() as f64 / manifest.count as f64;
            emit(&format!(
                "wrote {} scenes ({counts}) to {}; placements drawn per scene: mean {mean:.1}, most {most}",
                manifest.count,
                args.out.display()
            ));
            Exit::Done
        }
        Err(e) => e.report(),
    }
}

fn generate(args: &GenerateArgs) -> Result<GenerateManifest, StudyError> {
    let out = &args.out;
    if args.count == 0 || args.count > MAX_COUNT {
        return Err(InputError::new(out, "--count", format!("{} is not from 1 to {MAX_COUNT}", args.count)).into());
    }
    let kinds = chosen_kinds(out, &args.kinds)?;
    let staged = StagedDir::create::<GenerateManifest>(out, "--out")?;
    let width = (args.count - 1).to_string().len().max(4);
    let names: Vec<String> = (0..args.count)
        .map(|i| format!("{i:0width$}-{}.toml", kinds[i % kinds.len()]))
        .collect();
    let robot = robot_from_urdf(BUNDLED_URDF, "tcp", Isometry3::identity()).expect("the bundled URDF is an arm");
    let cannot_write = |e: std::io::Error| StudyError::cannot_write(out, &e);
    let placed: Vec<Option<Placed>> = names
        .par_iter()
        .enumerate()
        .map(|(i, name)| {
            let file = staged.path().join(name);
            match &robot {
                AnyRobot::Six(r) => place_scene(r, args.seed, i, &kinds, &file),
                AnyRobot::Seven(r) => place_scene(r, args.seed, i, &kinds, &file),
            }
        })
        .collect::<std::io::Result<_>>()
        .map_err(cannot_write)?;
    let mut placements = Vec::new();
    let mut files = Vec::new();
    for (i, (name, scene)) in names.iter().zip(placed).enumerate() {
        let scene = scene.ok_or_else(|| {
            InputError::new(
                out,
                "--seed",
                format!(
                    "scene {i} ({}) found no placement within the arm's reach in {MAX_PLACEMENTS} draws",
                    kinds[i % kinds.len()]
                ),
            )
        })?;
        std::fs::write(staged.path().join(name), &scene.text).map_err(cannot_write)?;
        placements.push(scene.attempts);
        files.push(name.clone());
        files.extend(scene.urdf);
    }
    let manifest = GenerateManifest {
        mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: args.seed,
        count: args.count,
        kinds: kinds.clone(),
        files,
        placements,
    };
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises") + "\n";
    std::fs::write(staged.path().join(GENERATE_MANIFEST), text)
        .and_then(|()| staged.commit())
        .map_err(cannot_write)?;
    Ok(manifest)
}
