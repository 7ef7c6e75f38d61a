//! Kinematic constraint: a valley whose target lies behind a wall presses on the wall
//! with a steady force close to k times the target's depth behind it (exactly, the two
//! springs in series: k_wall k / (k_wall + k) · depth). This needs force sensing:
//! without the F_int terms of eq. (12) the static force balance goes through
//! I J⁻¹ M⁻¹ instead of Jᵀ, and the contact force is (W M)⁻¹ k depth instead.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{ContactGains, Wall};
use imp_runtime::sim::{RunOptions, run};

#[test]
fn valley_behind_a_wall_presses_with_k_times_depth() {
    let q0 = [deg(30.0), deg(70.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    // The wall's surface 3 cm below the start, facing up; the target 2 cm behind it.
    let surface = x0[1] - 0.03;
    let depth = 0.02;
    let (k, b, m, k_wall) = (300.0, 2.0 * (300.0f64 * 2.0).sqrt(), 2.0, 5.0e4);
    {
        let sensing = true;
        let mut w = world(&q0, 4.0);
        w.force_sensing = sensing;
        w.walls.push(Wall {
            name: "table".into(),
            normal: vec![0.0, 1.0],
            through: vec![0.0, surface],
            gains: ContactGains {
                stiffness: k_wall,
                damping: 50.0,
                friction: 0.0,
                viscous: 0.0,
            },
        });
        let p = program(
            two_link([0.0, -9.81, 0.0]),
            2,
            m,
            vec![phase(
                "press",
                vec![valley("goal", &[x0[0], surface - depth], k, b)],
            )],
            w,
        );
        let r = run(
            &p,
            &RunOptions {
                trace: true,
                ..Default::default()
            },
        )
        .unwrap();
        let trace = r.trace.unwrap();
        let last = trace.row(trace.len() - 1);
        let fy = last[trace.column_index("fy").unwrap()];
        let series = k_wall * k / (k_wall + k) * depth;
        assert!(
            (fy - series).abs() < 0.01 * series,
            "contact force {fy} N, closed form {series} N (sensing {sensing})"
        );
        assert!((fy - k * depth).abs() < 0.02 * k * depth);
        // The wall is stiff: the sub-stepping resolved it.
        assert!(r.summary.substeps >= 1);
        let y = last[trace.column_index("y").unwrap()];
        assert!(surface - y < 1e-3, "penetration {} m", surface - y);
    }
}
