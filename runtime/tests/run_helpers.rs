//! Shared builders for the run tests: programs written in Rust, SI throughout.
#![allow(dead_code)]

use imp_runtime::program::*;

/// A planar arm of uniform rods (length m, mass kg), effort unlimited.
pub fn planar_robot(links: &[(f64, f64)], gravity: [f64; 3]) -> RobotSpec {
    RobotSpec::Planar {
        name: "arm".into(),
        links: links
            .iter()
            .enumerate()
            .map(|(i, &(length, mass))| PlanarLinkSpec {
                name: format!("l{}", i + 1),
                length,
                mass,
                com: None,
                inertia: None,
                friction: 0.0,
                effort: f64::INFINITY,
                range: None,
            })
            .collect(),
        gravity,
        base: [0.0; 3],
    }
}

/// The paper's two-link arm as in the examples: 0.5 m / 2 kg and 0.4 m / 1.5 kg.
pub fn two_link(gravity: [f64; 3]) -> RobotSpec {
    planar_robot(&[(0.5, 2.0), (0.4, 1.5)], gravity)
}

/// The redundant three-link arm with links 1:2:3.
pub fn three_link() -> RobotSpec {
    planar_robot(&[(0.2, 1.0), (0.4, 2.0), (0.6, 3.0)], [0.0; 3])
}

pub fn world(start_q: &[f64], duration: f64) -> World {
    World {
        start_q: start_q.to_vec(),
        start_qd: vec![0.0; start_q.len()],
        walls: vec![],
        workpiece: None,
        noise: None,
        invaders: vec![],
        model_error: ModelError::default(),
        force_sensing: false,
        duration,
        dt: 0.001,
    }
}

pub fn prim(name: &str, field: Field) -> Primitive {
    Primitive {
        name: name.into(),
        field,
        location: Location::default(),
    }
}

pub fn diag(values: &[f64]) -> Matrix {
    (0..values.len())
        .map(|i| {
            (0..values.len())
                .map(|j| if i == j { values[i] } else { 0.0 })
                .collect()
        })
        .collect()
}

/// A linear valley with isotropic stiffness k (N/m) and damping b (N·s/m).
pub fn valley(name: &str, at: &[f64], k: f64, b: f64) -> Primitive {
    let n = at.len();
    prim(
        name,
        Field::Valley {
            target: Target::Fixed(at.to_vec()),
            stiffness: diag(&vec![k; n]),
            damping: (b > 0.0).then(|| diag(&vec![b; n])),
            bound: None,
        },
    )
}

pub fn damper(name: &str, n: usize, b: f64) -> Primitive {
    prim(
        name,
        Field::Damper {
            damping: diag(&vec![b; n]),
            reference: vec![0.0; n],
        },
    )
}

pub fn sphere_hill(name: &str, center: Anchor, core: f64, radius: f64, height: f64) -> Primitive {
    prim(
        name,
        Field::Hill {
            shape: Shape::Sphere { center, core },
            radius,
            height,
        },
    )
}

pub fn phase(name: &str, primitives: Vec<Primitive>) -> Phase {
    Phase {
        name: name.into(),
        primitives,
        duration: None,
        until: None,
        location: Location::default(),
    }
}

/// A program with one phase per entry, end-point mass `mass` kg on every axis.
pub fn program(
    robot: RobotSpec,
    space: usize,
    mass: f64,
    phases: Vec<Phase>,
    world: World,
) -> Program {
    Program {
        version: VERSION,
        source: "test.imp".into(),
        task: "test".into(),
        space,
        robot,
        endpoint: Endpoint {
            mass: vec![mass; space],
            inertia: None,
        },
        phases,
        limits: Limits::default(),
        world,
        certificates: Certificates::default(),
        derivations: vec![],
    }
}

/// End-point of a planar arm of `lengths` at joint angles `q` (rad), m.
pub fn planar_tip(lengths: &[f64], q: &[f64]) -> [f64; 2] {
    let (mut x, mut y, mut angle) = (0.0, 0.0, 0.0);
    for (l, qi) in lengths.iter().zip(q) {
        angle += qi;
        x += l * angle.cos();
        y += l * angle.sin();
    }
    [x, y]
}

pub fn deg(d: f64) -> f64 {
    d.to_radians()
}
