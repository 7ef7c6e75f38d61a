//! Generated tasks shared by the compiler's benchmarks (`compile.rs`,
//! `frontend.rs`, `instructions.rs`), so that times and instruction counts measure
//! the same files.

// Each benchmark uses some of these generators, not all.
#![allow(dead_code)]

/// The number of primitive kinds `primitive` cycles through.
const KINDS: usize = 17;

/// Line `i` of the generated task: every primitive kind of the language in
/// turn — valleys (linear with a force bound, per-axis, tolerance-derived,
/// following a path), hills of every shape (point, sphere, segment, box,
/// half-space, following the invader), linear and nonlinear dampers, a user
/// potential, a user force field, a bias force, a posture valley and a joint
/// barrier — with positions that vary along the lines.
fn primitive(i: usize) -> String {
    let a = (i % 40) as f64 * 0.005;
    match i % KINDS {
        0 => format!(
            "    valley v{i} at ({:.3} m, 0.3 m) stiffness 200 N/m bound 2 N\n",
            0.4 + a
        ),
        1 => format!(
            "    valley a{i} at ({:.3} m, 0.32 m) stiffness (150 N/m, 250 N/m)\n",
            0.4 + a
        ),
        2 => format!(
            "    valley t{i} at ({:.3} m, 0.35 m) tolerance (force 5 N, position 2 mm)\n",
            0.4 + a
        ),
        3 => format!(
            "    valley l{i} path line((0.3 m, 0.2 m), ({:.3} m, 0.3 m)) over 2 s stiffness 100 N/m\n",
            0.5 + a
        ),
        4 => format!(
            "    hill h{i} at (0.2 m, {:.3} m) radius 30 mm height 0.1 J\n",
            0.05 + a
        ),
        5 => format!(
            "    hill o{i} sphere at (0.25 m, {:.3} m) core 5 mm radius 30 mm height 0.1 J\n",
            0.6 + a
        ),
        6 => format!(
            "    hill s{i} segment from (0.7 m, {:.3} m) to (0.75 m, {:.3} m) radius 20 mm height 0.1 J\n",
            a,
            a + 0.02
        ),
        7 => format!(
            "    hill b{i} box at (0.15 m, {:.3} m) size (0.02 m, 0.02 m) radius 10 mm height 0.1 J\n",
            0.5 + a
        ),
        8 => format!(
            "    hill f{i} halfspace normal (0, 1) through (0 m, {:.3} m) radius 10 mm height 0.1 J\n",
            -0.1 - a
        ),
        9 => format!("    hill i{i} sphere follows ball core 5 mm radius 20 mm height 0.1 J\n"),
        10 => format!("    damper d{i} 2 N*s/m\n"),
        11 => format!("    damper n{i} force -(0.5 N*s^2/m^2) * norm(v) * v\n"),
        12 => format!(
            "    spring p{i} potential 0.5 * 10 N/m * ((x - {:.3} m)^2 + (y - 0.3 m)^2)\n",
            0.4 + a
        ),
        13 => format!(
            "    field g{i} force -(5 N/m) * (p - ({:.3} m, 0.3 m))\n",
            0.4 + a
        ),
        14 => format!("    force c{i} (0 N, {:.3} N)\n", 0.001 * (i % 7) as f64),
        15 => format!(
            "    posture r{i} q (30 deg, {} deg, 50 deg) stiffness 0.01 N*m/rad damping 0.01 N*m*s/rad\n",
            30 + i % 20
        ),
        _ => format!("    barrier j{i} joint 3 margin 5 deg height 0.01 J\n"),
    }
}

/// A task of `primitives` lines on the redundant 1:2:3 planar arm, with a
/// workspace box and an invader for the hills that follow it. The world's
/// control period is 1 µs: the phase sums every line's stiffness and damping,
/// and the sampled-data criterion `k·dt/2 < b < 2·m/dt` (E0570, E0571) at the
/// default 1 ms would refuse the sum of a thousand lines (about 6 kN*s/m
/// against 4 kN*s/m); at 1 µs it holds up to 100 k lines.
pub fn every_kind(primitives: usize) -> String {
    let mut source = String::from(
        "robot arm = planar {\n\
         \x20   link l1 length 0.2 m, mass 1 kg\n\
         \x20   link l2 length 0.4 m, mass 2 kg\n\
         \x20   link l3 length 0.6 m, mass 3 kg, range (-150 deg, 150 deg)\n\
         }\n\
         \n\
         endpoint {\n\
         \x20   mass 2 kg\n\
         }\n\
         \n\
         task many {\n\
         \x20   workspace from (0.1 m, 0.0 m) to (0.8 m, 0.6 m)\n",
    );
    for i in 0..primitives {
        source.push_str(&primitive(i));
    }
    source.push_str(
        "}\n\
         \n\
         world {\n\
         \x20   dt 0.001 ms\n\
         \x20   invader ball path circle((0.4 m, 0.3 m), 0.1 m) period 4 s radius 30 mm\n\
         }\n",
    );
    source
}

/// A clean file: a two-link planar arm, an end-point and one task with
/// `primitives` lines cycling through a valley, a sphere hill and a damper.
pub fn front_end(primitives: usize) -> String {
    let mut source = String::from(
        "// Generated for the front-end benchmark.\n\
         robot arm = planar {\n\
         \x20   link upper length 0.5 m, mass 2 kg\n\
         \x20   link fore length 0.4 m, mass 1.5 kg\n\
         \x20   gravity (0, -9.81) m/s^2\n\
         }\n\
         \n\
         endpoint { mass 2 kg }\n\
         \n\
         let home = (0.5 m, 0.3 m)\n\
         \n\
         task many {\n",
    );
    for i in 0..primitives {
        let line = match i % 3 {
            0 => format!(
                "    valley v{i} at home + ({} mm, 0 m) stiffness 200 N/m damping 20 N*s/m\n",
                i % 50
            ),
            1 => format!(
                "    hill h{i} sphere at (0.4 m, {} cm) core 5 mm radius 80 mm height 0.5 J\n",
                i % 50
            ),
            _ => format!("    damper d{i} 4 N*s/m\n"),
        };
        source.push_str(&line);
    }
    source.push_str("}\n");
    source
}
