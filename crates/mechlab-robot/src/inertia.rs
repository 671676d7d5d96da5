//! Link inertias: the checks of a link's own `<inertial>`, the mass properties of
//! links lumped into one body, and the regularisation of a moving body whose lumped
//! inertia the engine cannot invert.

use nalgebra::{Isometry3, Matrix3, Vector3};

use crate::tree::pose;
use mechlab_input::shown;
use mechlab_kinematics::Inertial;

/// The least principal moment of inertia of a body with mass [kg m^2] (a 1 g bead of
/// 0.1 mm has 1e-11): the engine inverts it in f32.
pub const MIN_INERTIA: f64 = 1e-12;

/// A moving body whose least principal moment lies below [`MIN_INERTIA`] has every
/// moment below m r^2 raised to m r^2 with this r [m]: the moments of a ball of
/// 1.6 cm radius (0.4 m (1.6 cm)^2), negligible beside any arm link's.
pub const REGULARISATION_RADIUS: f64 = 0.01;

/// The inertia tensor of a link's `<inertial>`, in the `<inertial>`'s own frame.
fn local_tensor(link: &urdf_rs::Link) -> Matrix3<f64> {
    let t = &link.inertial.inertia;
    Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz)
}

/// "(principal moments a, b, c)" for messages.
fn moments_text(eig: &Vector3<f64>) -> String {
    format!("(principal moments {:.3e}, {:.3e}, {:.3e})", eig[0], eig[1], eig[2])
}

/// Why an inertia tensor cannot be that of any body: a negative principal moment, or
/// moments that break the triangle inequality (a + b >= c), within a tolerance
/// relative to its size. A zero or point inertia is possible.
pub fn impossible_moments(tensor: &Matrix3<f64>) -> Option<String> {
    let eig = tensor.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = 1e-12 * (a.abs() + b.abs() + c.abs()).max(1e-12);
    let reason = if eig.min() < -tol {
        "inertia has a negative principal moment"
    } else if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        "inertia violates the triangle inequality"
    } else {
        return None;
    };
    Some(format!("{reason} {}", moments_text(&eig)))
}

/// [`impossible_moments`] of a link's own `<inertial>`; a link with mass 0 has no
/// inertia to check.
pub fn physical_problem(link: &urdf_rs::Link) -> Option<String> {
    if link.inertial.mass.value <= 0.0 {
        return None;
    }
    impossible_moments(&local_tensor(link)).map(|reason| format!("link '{}' <inertial>: {reason}", link.name))
}

/// Why the engine cannot use a link's inertia as a body of its own (an articulated
/// object's link): not positive definite, a moment below [`MIN_INERTIA`], or not
/// physical.
pub fn own_body_problem(link: &urdf_rs::Link) -> Option<String> {
    if link.inertial.mass.value <= 0.0 {
        return None;
    }
    let eig = local_tensor(link).symmetric_eigenvalues();
    let err = |reason: String| Some(format!("link '{}' <inertial>: {reason}", link.name));
    if eig.min() <= 0.0 {
        return err(format!("inertia is not positive definite {}", moments_text(&eig)));
    }
    if eig.min() < MIN_INERTIA {
        return err(format!(
            "a principal moment of inertia is below {MIN_INERTIA:e} kg m^2 {}; the engine cannot invert it in f32",
            moments_text(&eig)
        ));
    }
    physical_problem(link)
}

/// A link's inertial expressed in the frame `frame` places the link in.
pub fn link_inertial(link: &urdf_rs::Link, frame: &Isometry3<f64>) -> Inertial {
    let placed = frame * pose(&link.inertial.origin);
    let r = placed.rotation.to_rotation_matrix();
    Inertial {
        mass: link.inertial.mass.value,
        com: placed.translation.vector,
        inertia: r.matrix() * local_tensor(link) * r.matrix().transpose(),
    }
}

/// Two rigidly joined mass distributions as one (parallel-axis theorem).
pub fn combine(a: &Inertial, b: &Inertial) -> Inertial {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return Inertial::massless();
    }
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    let shift = |i: &Inertial| {
        let r = i.com - com;
        i.inertia + i.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose())
    };
    Inertial {
        mass,
        com,
        inertia: shift(a) + shift(b),
    }
}

/// A moving body's inertial with its principal moments raised as
/// [`REGULARISATION_RADIUS`] states, and a warning naming the body (`what`, e.g.
/// "link 'wrist'"), if its least moment lies below [`MIN_INERTIA`]; `None` when the
/// engine can use it as it is.
pub fn regularised(what: &str, inertial: &Inertial) -> Option<(Inertial, String)> {
    let eigen = inertial.inertia.symmetric_eigen();
    if inertial.mass <= 0.0 || eigen.eigenvalues.min() >= MIN_INERTIA {
        return None;
    }
    let floor = inertial.mass * REGULARISATION_RADIUS * REGULARISATION_RADIUS;
    let raised = eigen.eigenvalues.map(|moment| moment.max(floor));
    let v = eigen.eigenvectors;
    let tensor = v * Matrix3::from_diagonal(&raised) * v.transpose();
    let warning = format!(
        "{what} has an inertia the engine cannot invert {}; each principal moment below m (1 cm)^2 = {} kg m^2 \
         is raised to it",
        moments_text(&eigen.eigenvalues),
        shown(floor)
    );
    let inertia = (tensor + tensor.transpose()) * 0.5;
    Some((
        Inertial {
            inertia,
            ..inertial.clone()
        },
        warning,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(mass: f64, moments: [f64; 3]) -> urdf_rs::Link {
        let [ixx, iyy, izz] = moments;
        let text = format!(
            "<robot name=\"r\"><link name=\"l\"><inertial><mass value=\"{mass}\"/>\
             <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/></inertial></link></robot>"
        );
        urdf_rs::read_from_string(&text).unwrap().links.remove(0)
    }

    #[test]
    fn point_inertias_are_physical_broken_ones_are_not() {
        assert_eq!(physical_problem(&link(1e-4, [0.0; 3])), None);
        assert_eq!(physical_problem(&link(0.0, [1.0, 0.0, 0.0])), None);
        assert_eq!(physical_problem(&link(1.0, [0.0, 1.0, 1.0])), None);
        let negative = physical_problem(&link(1.0, [1.0, 1.0, -0.1])).unwrap();
        assert!(
            negative.starts_with("link 'l' <inertial>: inertia has a negative"),
            "{negative}"
        );
        let triangle = physical_problem(&link(1.0, [0.1, 0.1, 1.0])).unwrap();
        assert!(triangle.contains("violates the triangle inequality"), "{triangle}");
        assert!(
            own_body_problem(&link(1.0, [0.0; 3]))
                .unwrap()
                .contains("not positive definite")
        );
    }

    #[test]
    fn a_singular_body_is_raised_to_the_stated_floor_and_a_good_one_is_kept() {
        let point = Inertial {
            mass: 2.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, 1e-3, 1e-3)),
        };
        let (raised, warning) = regularised("link 'hand'", &point).unwrap();
        let expected = Matrix3::from_diagonal(&Vector3::new(2e-4, 1e-3, 1e-3));
        assert!((raised.inertia - expected).amax() < 1e-15, "{}", raised.inertia);
        assert!(warning.starts_with("link 'hand' "), "{warning}");
        assert!(warning.contains("= 0.0002 kg m^2"), "{warning}");
        let good = Inertial {
            inertia: Matrix3::identity() * 1e-6,
            ..point
        };
        assert!(regularised("link 'hand'", &good).is_none());
    }
}
