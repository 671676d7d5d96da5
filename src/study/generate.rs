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

use crate::commands::{EXIT_OPENED, emit};
use crate::error::InputError;
use crate::reach::{PathOptions, follow_opening};
use crate::robot::{AnyRobot, JointVector, RobotModel, robot_from_urdf};
use crate::scene::{BUNDLED_URDF, Scene, parse_toml};
use crate::setup::AnySetup;
use crate::study::batch::StudyError;
use crate::study::store::{OutputListing, StagedDir, write_text};

/// The manifest of a generated folder: what `generate` refuses to overwrite unless present.
pub const GENERATE_MANIFEST: &str = "generate.json";
/// The classes of mechanism, as the `class` key names them.
pub const CLASSES: [&str; 4] = ["drawer", "door", "sliding_door", "latched_door"];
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
    /// `--kind drawer,door,...`: the classes to draw from; default all.
    pub kinds: Option<String>,
}

/// `generate.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GenerateManifest {
    pub mechlab_version: String,
    pub seed: u64,
    pub count: usize,
    pub kinds: Vec<String>,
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

/// SplitMix64: a small generator with good statistics; one stream per scene.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The stream of scene `index` under `seed`.
    pub fn for_scene(seed: u64, index: u64) -> Rng {
        let mut mix = Rng(seed);
        let base = mix.next_u64();
        Rng(base ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }

    /// One of `n` choices, uniformly.
    pub fn index(&mut self, n: usize) -> usize {
        ((self.uniform(0.0, 1.0) * n as f64) as usize).min(n - 1)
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
    class: &'static str,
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
    fn draw(class: &'static str, rng: &mut Rng) -> Mechanism {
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
        let prismatic = |rng: &mut Rng| Mechanism {
            friction: rng.uniform(0.0, 10.0),
            damping: rng.uniform(0.0, 5.0),
            opening: rng.uniform(0.15, 0.35),
            ..base.clone()
        };
        let door = |rng: &mut Rng, hinges: &[Hinge]| Mechanism {
            friction: rng.uniform(0.0, 3.0),
            damping: rng.uniform(0.0, 1.0),
            radius: rng.uniform(0.2, 0.6),
            hinge: hinges[rng.index(hinges.len())],
            opening: rng.uniform(50f64.to_radians(), 90f64.to_radians()),
            ..base.clone()
        };
        match class {
            "drawer" => {
                let drawer = prismatic(rng);
                let spring = if rng.chance(1.0 / 3.0) {
                    rng.uniform(5.0, 40.0)
                } else {
                    0.0
                };
                Mechanism { spring, ..drawer }
            }
            "sliding_door" => Mechanism {
                slides_right: rng.chance(0.5),
                ..prismatic(rng)
            },
            "door" => door(rng, &[Hinge::Left, Hinge::Right, Hinge::Top]),
            _ => Mechanism {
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
    fn draw(mechanism: &Mechanism, rng: &mut Rng) -> Placement {
        Placement {
            azimuth: rng.uniform(-180f64.to_radians(), 180f64.to_radians()),
            distance: rng.uniform(0.4, 0.95),
            elevation: rng.uniform(-30f64.to_radians(), 45f64.to_radians()),
            yaw: rng.uniform(-60f64.to_radians(), 60f64.to_radians()),
            tilt: if mechanism.class == "drawer" {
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
    } else if m.class == "sliding_door" {
        (Unit::new_normalize(if m.slides_right { right } else { -right }), None)
    } else {
        (normal, None)
    };
    // The handle's normal: out of the front, or for a sliding door gripped at its edge,
    // the sliding direction. The approach leans off it towards `approach_turn`.
    let (grip, across) = if m.class == "sliding_door" {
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
        "drawer" => format!(
            "opening {:.3} m along the handle normal; mass {:.3} kg, friction {:.3} N, damping {:.3} N s/m, \
             return spring {:.3} N/m",
            m.opening, m.mass, m.friction, m.damping, m.spring
        ),
        "sliding_door" => format!(
            "slides {:.3} m to the arm's {}, gripped at its edge (the handle normal is the sliding direction); \
             mass {:.3} kg, friction {:.3} N, damping {:.3} N s/m",
            m.opening,
            if m.slides_right { "right" } else { "left" },
            m.mass,
            m.friction,
            m.damping
        ),
        _ => format!(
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
    kinds: &[&'static str],
    file: &Path,
) -> Option<Placed> {
    let mut rng = Rng::for_scene(seed, index as u64);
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
        let text = scene_text(&head, &name, &mechanism, &g);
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

/// The classes of `--kind`, in the order given.
fn parse_kinds(out: &Path, kinds: Option<&str>) -> Result<Vec<&'static str>, InputError> {
    let Some(text) = kinds else {
        return Ok(CLASSES.to_vec());
    };
    let mut chosen = Vec::new();
    for word in text.split(',').map(str::trim) {
        let class = CLASSES.iter().find(|c| **c == word).ok_or_else(|| {
            InputError::new(
                out,
                "--kind",
                format!("\"{word}\" is not one of {}", CLASSES.join(", ")),
            )
        })?;
        if chosen.contains(class) {
            return Err(InputError::new(
                out,
                "--kind",
                format!("\"{word}\" is given more than once"),
            ));
        }
        chosen.push(*class);
    }
    Ok(chosen)
}

/// `mechlab generate`: returns the exit code.
pub fn generate_command(args: &GenerateArgs) -> i32 {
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
            EXIT_OPENED
        }
        Err(e) => e.report(),
    }
}

fn generate(args: &GenerateArgs) -> Result<GenerateManifest, StudyError> {
    let out = &args.out;
    if args.count == 0 || args.count > MAX_COUNT {
        return Err(InputError::new(out, "--count", format!("{} is not from 1 to {MAX_COUNT}", args.count)).into());
    }
    let kinds = parse_kinds(out, args.kinds.as_deref())?;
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
        write_text(&staged.path().join(name), &scene.text).map_err(cannot_write)?;
        placements.push(scene.attempts);
    }
    let manifest = GenerateManifest {
        mechlab_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: args.seed,
        count: args.count,
        kinds: kinds.iter().map(|k| k.to_string()).collect(),
        files: names,
        placements,
    };
    let text = serde_json::to_string_pretty(&manifest).expect("a manifest serialises") + "\n";
    write_text(&staged.path().join(GENERATE_MANIFEST), &text)
        .and_then(|()| staged.commit())
        .map_err(cannot_write)?;
    Ok(manifest)
}
