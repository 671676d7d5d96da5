//! The arm's rigid bodies: the lumped mass properties and the shapes of every link
//! placed in them.

use super::chain::Placement;
use crate::inertia::{combine, impossible_moments, link_inertial, regularised};
use crate::problems::Problems;
use crate::shapes::{Element, ElementKind, MeshSource, shapes, visual_shapes};
use crate::tree::pose;
use mechlab_input::bounds::MASS_RANGE;
use mechlab_input::shown;
use mechlab_kinematics::{Inertial, Link};

/// The rigid bodies named `names` (base first): every placed link's mass and shapes,
/// in its body's frame, and the warnings of the moving bodies whose lumped inertia
/// had to be regularised (see [`checked`]); problems go to `problems`.
pub(super) fn bodies(
    urdf: &urdf_rs::Robot,
    placement: &Placement,
    names: &[&str],
    meshes: Option<&MeshSource>,
    problems: &mut Problems,
) -> (Vec<Link>, Vec<String>) {
    let mut bodies: Vec<Link> = names
        .iter()
        .map(|name| Link {
            name: name.to_string(),
            inertial: Inertial::massless(),
            visuals: Vec::new(),
            collisions: Vec::new(),
        })
        .collect();
    // The links with mass in each body, for messages.
    let mut massive: Vec<Vec<&str>> = vec![Vec::new(); bodies.len()];
    for link in &urdf.links {
        let Some(&b) = placement.body_of.get(link.name.as_str()) else {
            continue;
        };
        let frame = placement.frame_of[link.name.as_str()];
        let body = &mut bodies[b];
        body.inertial = combine(&body.inertial, &link_inertial(link, &frame));
        if link.inertial.mass.value > 0.0 {
            massive[b].push(&link.name);
        }
        for visual in &link.visual {
            let shown = problems.note(visual_shapes(urdf, &link.name, visual, &frame, meshes));
            body.visuals.extend(shown.into_iter().flatten());
        }
        for collision in &link.collision {
            let element = Element {
                link: &link.name,
                kind: ElementKind::Collision,
            };
            let placed = frame * pose(&collision.origin);
            let built = problems.note(shapes(element, &collision.geometry, placed, None, meshes));
            body.collisions.extend(built.into_iter().flatten());
        }
    }
    let warnings = checked(&mut bodies, &massive, problems);
    (bodies, warnings)
}

/// Every body's inertia physical, every moving body's mass at least the engine's
/// least and its inertia one the engine can invert (else regularised, with the
/// warnings given back); `massive` holds each body's links with mass, for messages.
fn checked(bodies: &mut [Link], massive: &[Vec<&str>], problems: &mut Problems) -> Vec<String> {
    let mut warnings = Vec::new();
    for (i, (body, links)) in bodies.iter_mut().zip(massive).enumerate() {
        let inertial = &body.inertial;
        if let Some(reason) = impossible_moments(&inertial.inertia).filter(|_| inertial.mass > 0.0) {
            problems.push(match links.as_slice() {
                [one] => format!("link '{one}' <inertial>: {reason}"),
                many => format!("links '{}' lumped into one body: {reason}", many.join("', '")),
            });
            continue;
        }
        if i == 0 {
            continue;
        }
        let others: Vec<&str> = links.iter().copied().filter(|l| *l != body.name).collect();
        let what = if others.is_empty() {
            format!("link '{}'", body.name)
        } else {
            format!("link '{}' with '{}' fixed to it", body.name, others.join("', '"))
        };
        if inertial.mass <= 0.0 {
            problems.push(format!("{what} moves but has no mass; give it an <inertial>"));
        } else if inertial.mass < MASS_RANGE.0 {
            problems.push(format!(
                "{what} moves with {} kg, less than the {} kg the engine resolves",
                shown(inertial.mass),
                shown(MASS_RANGE.0)
            ));
        } else if let Some((regularised, warning)) = regularised(&what, inertial) {
            body.inertial = regularised;
            warnings.push(warning);
        }
    }
    warnings
}
