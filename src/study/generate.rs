//! `mechlab generate`: random scene files of household mechanisms for the
//! bundled LWR, as a benchmark. A scene's mechanism (class, mass, friction,
//! damping, spring, latch, size, travel) is drawn once and never re-drawn; its
//! placement (where it stands, how it faces the arm, the grasp's approach) is
//! re-drawn until the arm can put its tool on the handle and follow the whole
//! opening within its joint limits ([`crate::reach::follow_opening`]). The
//! distribution is in the README; each file's header comment names its draws.
//! Scene i depends only on the seed, i and the classes, not on the count.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::exit::{Exit, emit};
use crate::files::{OutputListing, StagedDir};
use crate::random::{Random, SplitMix64};
use crate::reach::{PathOptions, follow_opening};
use crate::robot::{AnyRobot, JointVector, RobotModel, robot_from_urdf};
use crate::scene::{BUNDLED_URDF, Scene, parse_toml};
use crate::setup::AnySetup;
use crate::study::pipeline::StudyError;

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

/// Where a door's hinge line runs, seen from the arm facing the front.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Hinge {
    Left,
    Right,
    /// A flap or lid: the hinge line horizontal above the handle.
    Top,
}

impl Hinge {
    fn name(self) -> &'static str {
        match self {
            Hinge::Left => "left",
            Hinge::Right => "right",
            Hinge::Top => "top",
        }
    }
}

/// What the mechanism is: drawn once per scene, never re-drawn.
#[derive(Clone, Debug)]
struct Mechanism {
    class: Class,
    mass: f64,
    friction: f64,
    damping: f64,
    spring: f64,
    /// `stop.opening` [m or rad].
    opening: f64,
    /// Doors: handle distance from the hinge line [m].
    radius: f64,
    hinge: Hinge,
    /// Sliding doors: slides to the arm's right (else left).
    slides_right: bool,
    /// Latched doors: (release [N m], engage [rad]).
    latch: Option<(f64, f64)>,
}

/// Beyond `stop.opening` the range leaves this much room before the end stop [m], [rad].
const PRISMATIC_RANGE_ROOM: f64 = 0.05;
const REVOLUTE_RANGE_ROOM: f64 = 0.2;

impl Mechanism {
    fn draw(class: Class, rng: &mut SplitMix64) -> Mechanism {
        let base = Mechanism {
            class,
            mass: rng.uniform(0.2, 5.0),
            friction: 0.0,
            damping: 0.0,
            spring: 0.0,
            opening: 0.0,
            radius: 0.0,
            hinge: Hinge::Left,
            slides_right: false,
            latch: None,
        };
        let prismatic = |rng: &mut SplitMix64| Mechanism {
            friction: rng.uniform(0.0, 10.0),
            damping: rng.uniform(0.0, 5.0),
            opening: rng.uniform(0.15, 0.35),
            ..base.clone()
        };
        let door = |rng: &mut SplitMix64, hinges: &[Hinge]| Mechanism {
            friction: rng.uniform(0.0, 3.0),
            damping: rng.uniform(0.0, 1.0),
            radius: rng.uniform(0.2, 0.6),
            hinge: hinges[rng.index(hinges.len())],
            opening: rng.uniform(50f64.to_radians(), 90f64.to_radians()),
            ..base.clone()
        };
        match class {
            Class::Drawer => {
                let drawer = prismatic(rng);
                let spring = if rng.chance(1.0 / 3.0) {
                    rng.uniform(5.0, 40.0)
                } else {
                    0.0
                };
                Mechanism { spring, ..drawer }
            }
            Class::SlidingDoor => Mechanism {
                slides_right: rng.chance(0.5),
                ..prismatic(rng)
            },
            Class::Door => door(rng, &[Hinge::Left, Hinge::Right, Hinge::Top]),
            Class::LatchedDoor => Mechanism {
                latch: Some((rng.uniform(1.0, 8.0), rng.uniform(0.02, 0.05))),
                ..door(rng, &[Hinge::Left, Hinge::Right])
            },
        }
    }

    fn revolute(&self) -> bool {
        self.radius > 0.0
    }
}

/// Where the mechanism stands and how the arm grasps it: re-drawn until reachable.
#[derive(Clone, Debug)]
struct Placement {
    /// Handle: azimuth about the base axis [rad], distance from the shoulder [m],
    /// elevation seen from the shoulder [rad].
    azimuth: f64,
    distance: f64,
    elevation: f64,
    /// The front's normal turned this far from facing the base axis, about z [rad].
    yaw: f64,
    /// Drawers: the opening direction raised this far above horizontal [rad].
    tilt: f64,
    /// The approach this far off minus the handle normal [rad], towards `approach_turn`.
    approach_off: f64,
    approach_turn: f64,
}

impl Placement {
    fn draw(mechanism: &Mechanism, rng: &mut SplitMix64) -> Placement {
        Placement {
            azimuth: rng.uniform(-180f64.to_radians(), 180f64.to_radians()),
            distance: rng.uniform(0.4, 0.95),
            elevation: rng.uniform(-30f64.to_radians(), 45f64.to_radians()),
            yaw: rng.uniform(-60f64.to_radians(), 60f64.to_radians()),
            tilt: if mechanism.class == Class::Drawer {
                rng.uniform(-45f64.to_radians(), 45f64.to_radians())
            } else {
                0.0
            },
            approach_off: rng.uniform(0.0, 30f64.to_radians()),
            approach_turn: rng.uniform(0.0, std::f64::consts::TAU),
        }
    }
}

/// The geometry a mechanism and its placement give, in world coordinates.
struct Geometry {
    handle: Vector3<f64>,
    /// Opening direction (prismatic) or hinge axis (revolute).
    axis: Unit<Vector3<f64>>,
    hinge: Option<Vector3<f64>>,
    approach: Unit<Vector3<f64>>,
    /// The handle normal: out of the front, towards the arm.
    normal: Unit<Vector3<f64>>,
}

fn geometry(m: &Mechanism, p: &Placement) -> Geometry {
    let z = Vector3::z();
    let horizontal = p.distance * p.elevation.cos();
    let handle = Vector3::new(
        horizontal * p.azimuth.cos(),
        horizontal * p.azimuth.sin(),
        SHOULDER_HEIGHT + p.distance * p.elevation.sin(),
    );
    let facing = Vector3::new(-p.azimuth.cos(), -p.azimuth.sin(), 0.0);
    let front = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw) * facing;
    // The arm's right, looking at the front.
    let right = z.cross(&front).normalize();
    let normal = Unit::new_normalize(front * p.tilt.cos() + z * p.tilt.sin());
    let (axis, hinge) = if m.revolute() {
        let (hinge, line) = match m.hinge {
            Hinge::Left => (handle - right * m.radius, z),
            Hinge::Right => (handle + right * m.radius, z),
            Hinge::Top => (handle + z * m.radius, right),
        };
        // Opening (positive rotation) moves the handle out along the normal.
        let sign = line.cross(&(handle - hinge)).dot(&normal).signum();
        (Unit::new_normalize(line * sign), Some(hinge))
    } else if m.class == Class::SlidingDoor {
        (Unit::new_normalize(if m.slides_right { right } else { -right }), None)
    } else {
        (normal, None)
    };
    // The handle's normal: out of the front, or for a sliding door gripped at its edge,
    // the sliding direction. The approach leans off it towards `approach_turn`.
    let (grip, across) = if m.class == Class::SlidingDoor {
        (axis.into_inner(), normal.into_inner())
    } else {
        (normal.into_inner(), right)
    };
    let off = across * p.approach_turn.cos() + grip.cross(&across) * p.approach_turn.sin();
    let approach = Unit::new_normalize(-grip * p.approach_off.cos() + off * p.approach_off.sin());
    Geometry {
        handle,
        axis,
        hinge,
        approach,
        normal,
    }
}

/// `[x, y, z]` with `digits` decimals (no negative zeros).
fn vector(v: &Vector3<f64>, digits: usize) -> String {
    let round = |x: f64| {
        let scale = 10f64.powi(digits as i32);
        (x * scale).round() / scale + 0.0
    };
    format!(
        "[{:.digits$}, {:.digits$}, {:.digits$}]",
        round(v.x),
        round(v.y),
        round(v.z)
    )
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

/// The scene file's text. It has no `initial_q`: the workbench chooses the start.
fn scene_text(header: &str, name: &str, m: &Mechanism, g: &Geometry) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "{header}class = \"{}\"\nname = \"{name}\"", m.class);
    let travel = if m.revolute() { m.opening * m.radius } else { m.opening };
    let _ = writeln!(t, "\n[sim]\nduration = {:.1}", BREAKAWAY_S + travel / MEAN_SPEED);
    let _ = writeln!(t, "\n[robot]\nstiffness = {STIFFNESS:.1}");
    let kind = if m.revolute() { "revolute" } else { "prismatic" };
    let _ = writeln!(t, "\n[mechanism]\nkind = \"{kind}\"\naxis = {}", vector(&g.axis, 6));
    if let Some(hinge) = g.hinge {
        let _ = writeln!(t, "hinge = {}", vector(&hinge, 4));
    }
    let room = if m.revolute() {
        REVOLUTE_RANGE_ROOM
    } else {
        PRISMATIC_RANGE_ROOM
    };
    let _ = writeln!(
        t,
        "handle = {}\nmass = {:.3}\nrange = [0.0, {:.4}]\nfriction = {:.3}\ndamping = {:.3}\nspring = {:.3}",
        vector(&g.handle, 4),
        m.mass,
        m.opening + room,
        m.friction,
        m.damping,
        m.spring
    );
    if let Some((release, engage)) = m.latch {
        let _ = writeln!(t, "\n[mechanism.latch]\nrelease = {release:.3}\nengage = {engage:.4}");
    }
    let _ = writeln!(t, "\n[grasp]\napproach = {}", vector(&g.approach, 6));
    // The first guess: straight back out of the handle, never the true tangent.
    let _ = writeln!(
        t,
        "\n[controller.estimator]\nkind = \"velocity_filter\"\ndirection = {}",
        vector(&-g.approach.into_inner(), 6)
    );
    let _ = writeln!(t, "\n[stop]\nopening = {:.4}", m.opening);
    t
}

/// The header comment: class, the mechanism's draws and the placement's.
fn header(seed: u64, index: usize, m: &Mechanism, p: &Placement, g: &Geometry, attempts: usize) -> String {
    let deg = f64::to_degrees;
    let mut h = format!(
        "# Generated by `mechlab generate --seed {seed}` (mechlab {}), scene {index}: class {}.\n",
        env!("CARGO_PKG_VERSION"),
        m.class
    );
    let what = match m.class {
        Class::Drawer => format!(
            "opening {:.3} m along the handle normal; mass {:.3} kg, friction {:.3} N, damping {:.3} N s/m, \
             return spring {:.3} N/m",
            m.opening, m.mass, m.friction, m.damping, m.spring
        ),
        Class::SlidingDoor => format!(
            "slides {:.3} m to the arm's {}, gripped at its edge (the handle normal is the sliding direction); \
             mass {:.3} kg, friction {:.3} N, damping {:.3} N s/m",
            m.opening,
            if m.slides_right { "right" } else { "left" },
            m.mass,
            m.friction,
            m.damping
        ),
        Class::Door | Class::LatchedDoor => format!(
            "hinge {}, handle {:.3} m from it, opening {:.1} deg; mass {:.3} kg, friction {:.3} N m, damping {:.3} N m \
             s/rad{}",
            m.hinge.name(),
            m.radius,
            deg(m.opening),
            m.mass,
            m.friction,
            m.damping,
            m.latch
                .map(|(release, engage)| format!("; latch releases at {release:.3} N m within {engage:.4} rad"))
                .unwrap_or_default()
        ),
    };
    let _ = writeln!(h, "# Mechanism (drawn once): {what}.");
    let _ = writeln!(
        h,
        "# Placement (draw {attempts}): handle at azimuth {:.1} deg, {:.3} m from the shoulder at elevation \
         {:.1} deg; front turned {:.1} deg from facing the base, tilted {:.1} deg; approach {:.1} deg off the handle normal \
         {}.",
        deg(p.azimuth),
        p.distance,
        deg(p.elevation),
        deg(p.yaw),
        deg(p.tilt),
        deg(p.approach_off),
        vector(&g.normal, 3)
    );
    h
}

/// A placed scene: its file text and how many placements were drawn.
struct Placed {
    text: String,
    attempts: usize,
}

/// Draws scene `index` and places it; `None` if no placement in [`MAX_PLACEMENTS`] works.
fn place_scene<const N: usize>(
    robot: &RobotModel<N>,
    seed: u64,
    index: usize,
    kinds: &[Class],
    file: &Path,
) -> Option<Placed> {
    let mut rng = SplitMix64::stream(seed, index as u64);
    let mut furniture = super::furniture::stream(seed, index);
    let mechanism = Mechanism::draw(kinds[index % kinds.len()], &mut rng);
    let name = format!("gen{seed}-{index:04}-{}", mechanism.class);
    let path_options = PathOptions {
        limit_margin: LIMIT_MARGIN,
        min_manipulability: MIN_MANIPULABILITY,
        ..PathOptions::default()
    };
    for attempt in 1..=MAX_PLACEMENTS {
        let placement = Placement::draw(&mechanism, &mut rng);
        let g = geometry(&mechanism, &placement);
        let head = header(seed, index, &mechanism, &placement, &g, attempt);
        let text = scene_text(&head, &name, &mechanism, &g) + &furniture_text(&mut furniture, &mechanism, &g);
        // The same validation `check` does (start pose and opening path included), then
        // the stricter margins of a placement along the path from the start it chose.
        let checked = parse_toml(file, &text)
            .and_then(|table| Scene::from_table(file, &table))
            .and_then(AnySetup::new);
        let Ok(setup) = checked else { continue };
        let q0 = JointVector::<N>::from_column_slice(&setup.q0());
        let scene = setup.scene();
        if follow_opening(robot, &scene.mechanism, &q0, scene.stop.opening, &path_options).is_ok() {
            return Some(Placed {
                text,
                attempts: attempt,
            });
        }
    }
    None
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
    let placed: Vec<Option<Placed>> = names
        .par_iter()
        .enumerate()
        .map(|(i, name)| {
            let file = out.join(name);
            match &robot {
                AnyRobot::Six(r) => place_scene(r, args.seed, i, &kinds, &file),
                AnyRobot::Seven(r) => place_scene(r, args.seed, i, &kinds, &file),
            }
        })
        .collect();
    let cannot_write = |e: std::io::Error| StudyError::cannot_write(out, &e);
    let mut placements = Vec::new();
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
    }
    let manifest = GenerateManifest {
        mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: args.seed,
        count: args.count,
        kinds: kinds.clone(),
        files: names,
        placements,
    };
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises") + "\n";
    std::fs::write(staged.path().join(GENERATE_MANIFEST), text)
        .and_then(|()| staged.commit())
        .map_err(cannot_write)?;
    Ok(manifest)
}
