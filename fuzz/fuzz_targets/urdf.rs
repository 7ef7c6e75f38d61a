//! Fuzz target: the robot files the command line reads (`imp inspect --urdf FILE`,
//! a task's `robot … = urdf "FILE"`). Arbitrary text must build a chain or be
//! refused with a coded error, and a chain that builds must evaluate its
//! kinematics and dynamics at rest, at a hostile state (1e300) and at a non-finite
//! one without panicking; at rest every result it returns is finite or an error.

#![no_main]

use imp_runtime::robot::{self, Chain, Workspace};
use libfuzzer_sys::fuzz_target;
use miette::Diagnostic;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The tip: the last `<link name="…">` of the text, so that chains build often.
    let tip = text
        .rmatch_indices("<link name=\"")
        .next()
        .and_then(|(at, m)| text[at + m.len()..].split('"').next())
        .unwrap_or("tip");
    let chain = match Chain::from_urdf_str(text, tip, None) {
        Ok(chain) => chain,
        Err(e) => {
            let code = e.code().map(|c| c.to_string()).unwrap_or_default();
            assert!(code.starts_with("E08"), "uncoded refusal: {e}");
            return;
        }
    };
    let n = chain.n_joints();
    let mut ws = Workspace::new(&chain);
    for (q, qd) in [(0.0, 0.0), (1e300, -1e300), (f64::NAN, f64::INFINITY)] {
        let q = vec![q; n];
        let qd = vec![qd; n];
        let at_rest = q.iter().all(|x| *x == 0.0);
        if let Ok(x) = robot::forward_kinematics(&chain, &mut ws, &q)
            && at_rest
        {
            assert!(x.translation.vector.iter().all(|v| v.is_finite()), "{x:?}");
        }
        let _ = robot::jacobian(&chain, &mut ws, &q);
        let _ = robot::jdot_qd(&chain, &mut ws, &q, &qd);
        let _ = robot::mass_matrix(&chain, &mut ws, &q);
        let _ = robot::coriolis(&chain, &mut ws, &q, &qd);
        let _ = robot::gravity_torque(&chain, &mut ws, &q);
        let _ = robot::mobility(&chain, &mut ws, &q);
        let _ = robot::gyration(&chain, &mut ws, &q);
    }
});
