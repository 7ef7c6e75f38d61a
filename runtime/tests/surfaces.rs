//! Finite contact surfaces (issue 13 §5) against their closed forms: the push
//! k δ along a face's normal, along the direction from the nearest point at a
//! rounded edge and corner, the exact negative gradient of the penalty energy
//! ½ k δ² (finite differences), and the energy balance of a bounce.

use imp_runtime::program::{ContactGains, Surface, SurfaceShape};
use imp_runtime::world::Wall;
use nalgebra::{UnitQuaternion, Vector3};

const K: f64 = 2e4;

fn surface(shape: SurfaceShape, damping: f64, friction: f64) -> Surface {
    Surface {
        name: "s".to_string(),
        shape,
        gains: ContactGains {
            stiffness: K,
            damping,
            friction,
            viscous: 0.0,
        },
    }
}

/// A box 0.2 × 0.1 × 0.06 m about (0.5, 0.2, 0.3), turned by `rotation`,
/// rounded by 10 mm.
fn spatial_box(rotation: UnitQuaternion<f64>, damping: f64) -> (Wall, UnitQuaternion<f64>) {
    let q = rotation.quaternion();
    let shape = SurfaceShape::Box {
        center: vec![0.5, 0.2, 0.3],
        size: vec![0.2, 0.1, 0.06],
        orientation: [q.w, q.i, q.j, q.k],
        radius: 0.01,
    };
    (
        Wall::from_surface(&surface(shape, damping, 0.0), 3),
        rotation,
    )
}

fn turned() -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7)
}

const CENTER: Vector3<f64> = Vector3::new(0.5, 0.2, 0.3);

#[test]
fn on_a_face_the_push_is_stiffness_times_depth_along_its_normal() {
    let (wall, r) = spatial_box(turned(), 0.0);
    // 1.5 mm below the +y face (half-height 0.05), off its middle, at rest.
    let local = Vector3::new(0.03, 0.05 - 0.0015, -0.01);
    let x = CENTER + r * local;
    let f = wall.force(&x, &Vector3::zeros());
    let expected = r * Vector3::y() * (K * 0.0015);
    assert!((f - expected).norm() < 1e-9, "{f:?} against {expected:?}");
    assert!((wall.potential(&x) - 0.5 * K * 0.0015f64.powi(2)).abs() < 1e-12);
}

#[test]
fn at_a_rounded_edge_and_corner_the_push_is_along_the_direction_from_the_nearest_point() {
    let (wall, r) = spatial_box(turned(), 0.0);
    // The core is the box shrunk by the 10 mm rounding: half (0.09, 0.04, 0.02).
    let core = Vector3::new(0.09, 0.04, 0.02);
    // By the +x/+y edge, mid-z: the nearest core point is (0.09, 0.04, 0.005),
    // 8 mm away along (0.6, 0.8, 0): 2 mm of penetration.
    let edge_point = Vector3::new(core.x, core.y, 0.005);
    let out = Vector3::new(0.6, 0.8, 0.0);
    let x = CENTER + r * (edge_point + out * 0.008);
    let f = wall.force(&x, &Vector3::zeros());
    let expected = r * out * (K * 0.002);
    assert!(
        (f - expected).norm() < 1e-9,
        "edge: {f:?} against {expected:?}"
    );
    // Off the (+, +, +) corner along (2, 3, 6)/7, 4 mm away: 6 mm in.
    let out = Vector3::new(2.0, 3.0, 6.0) / 7.0;
    let x = CENTER + r * (core + out * 0.004);
    let f = wall.force(&x, &Vector3::zeros());
    let expected = r * out * (K * 0.006);
    assert!(
        (f - expected).norm() < 1e-9,
        "corner: {f:?} against {expected:?}"
    );
    // Clear of the rounding: nothing.
    let x = CENTER + r * (core + out * 0.0101);
    assert_eq!(wall.force(&x, &Vector3::zeros()), Vector3::zeros());
}

#[test]
fn the_push_is_the_exact_negative_gradient_of_the_penalty_energy() {
    let (wall, r) = spatial_box(turned(), 0.0);
    let h = 1e-7;
    let mut checked = 0;
    // A grid through the skin of the box: faces, edges, corners and the
    // rounding, inside and out (points within h of the core's medial planes
    // or the surface are skipped: there the gradient changes within the step).
    for i in 0..9 {
        for j in 0..9 {
            for k in 0..9 {
                let local = Vector3::new(
                    -0.105 + 0.21 * f64::from(i) / 8.0,
                    -0.055 + 0.11 * f64::from(j) / 8.0,
                    -0.035 + 0.07 * f64::from(k) / 8.0,
                ) * 1.0013;
                let x = CENTER + r * local;
                let f = wall.force(&x, &Vector3::zeros());
                let gradient = Vector3::from_fn(|a, _| {
                    let mut e = Vector3::zeros();
                    e[a] = h;
                    (wall.potential(&(x + e)) - wall.potential(&(x - e))) / (2.0 * h)
                });
                if wall.penetration(&x) > 0.012 {
                    // Deep inside the core, where medial planes lie: skip.
                    continue;
                }
                let scale = f.norm().max(1.0);
                assert!(
                    (f + gradient).norm() < 1e-5 * scale,
                    "at {local:?}: force {f:?}, −∇U {:?}",
                    -gradient
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 200, "{checked}");
}

/// Integrates a point of mass `m` under the wall's force alone (velocity
/// Verlet, symplectic for the elastic part) until it has left the surface.
fn bounce(wall: &Wall, x0: Vector3<f64>, v0: Vector3<f64>, m: f64) -> (Vector3<f64>, f64) {
    let dt = 1e-6;
    let (mut x, mut v) = (x0, v0);
    let mut touched = false;
    let mut lost = 0.0;
    for _ in 0..2_000_000 {
        let f = wall.force(&x, &v);
        let half = v + f / m * (dt / 2.0);
        x += half * dt;
        let f2 = wall.force(&x, &half);
        v = half + f2 / m * (dt / 2.0);
        // The power the damper takes: F · v minus the elastic part's.
        let (depth, n) = wall.contact(&x);
        if depth > 0.0 {
            touched = true;
            let elastic = n * (K * depth);
            lost -= (f2 - elastic).dot(&v) * dt;
        } else if touched {
            return (v, lost);
        }
    }
    panic!("never left the surface");
}

#[test]
fn a_bounce_on_a_box_face_keeps_its_energy_and_mirrors_its_velocity() {
    let (wall, r) = spatial_box(turned(), 0.0);
    let n = r * Vector3::z();
    // Falling onto the +z face at 0.3 m/s, 45° to it.
    let v0 = (r * Vector3::new(0.2, 0.0, -0.2)) * (0.3 / 0.2f64.hypot(0.2));
    let x0 = CENTER + r * Vector3::new(0.0, 0.0, 0.0301);
    let (v, _) = bounce(&wall, x0, v0, 1.0);
    let mirrored = v0 - n * (2.0 * n.dot(&v0));
    assert!((v - mirrored).norm() < 1e-6, "{v:?} against {mirrored:?}");
    assert!((v.norm() - 0.3).abs() < 1e-6);
}

#[test]
fn a_damped_bounce_loses_what_its_damper_takes() {
    // ½ m v0² = ½ m v1² + ∫ −(F − k δ n) · v dt: what the push adds to its
    // elastic part (the damper, and the clipping that keeps it from pulling)
    // is the only loss.
    let (wall, r) = spatial_box(turned(), 20.0);
    let v0 = r * Vector3::new(0.0, 0.0, -0.3);
    let x0 = CENTER + r * Vector3::new(0.01, 0.0, 0.0301);
    let (v, lost) = bounce(&wall, x0, v0, 1.0);
    let balance = 0.5 * 0.09 - 0.5 * v.norm_squared() - lost;
    assert!(lost > 1e-3, "the damper took {lost} J");
    assert!(balance.abs() < 1e-6, "energy balance off by {balance} J");
    // And the closed form of a damped spring contact: the restitution of
    // m ẍ + c ẋ + k x = 0 over half a damped period, e^(−ζπ/√(1−ζ²)).
    let zeta = 20.0 / (2.0 * (K * 1.0f64).sqrt());
    let restitution = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (v.norm() / 0.3 - restitution).abs() < 0.02,
        "{} against {restitution}",
        v.norm() / 0.3
    );
}

#[test]
fn a_patch_pushes_only_over_itself_and_its_friction_is_mu_times_the_push() {
    let shape = SurfaceShape::Patch {
        center: vec![0.5, 0.1],
        normal: vec![0.0, 1.0],
        along: vec![1.0, 0.0],
        size: vec![0.2],
        radius: 0.0,
    };
    let wall = Wall::from_surface(&surface(shape, 0.0, 0.3), 2);
    // 1 mm into it, sliding at 0.2 m/s: N = 20 N up, friction −μ N (within the
    // regularisation, 0.2 m/s against ε = 5 mm/s).
    let f = wall.force(
        &Vector3::new(0.45, 0.099, 0.0),
        &Vector3::new(0.2, 0.0, 0.0),
    );
    assert!((f.y - 20.0).abs() < 1e-9, "{f:?}");
    assert!((f.x + 0.3 * 20.0).abs() < 0.3 * 20.0 * 1e-3, "{f:?}");
    // Beyond its end the same height feels nothing.
    let beside = Vector3::new(0.62, 0.099, 0.0);
    assert_eq!(wall.force(&beside, &Vector3::zeros()), Vector3::zeros());
}
