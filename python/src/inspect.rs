//! `inspect`: kinematics and dynamics of a robot at a joint state, with the keys
//! and values of `imp inspect --json` (as numpy arrays).

use imp_runtime::robot::{
    self, Chain, Workspace, coriolis, gravity_torque, gyration, jacobian, jdot_qd, mass_matrix,
    mobility,
};
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{RobotError, coded};
use crate::program::program_of;

/// `x` with a negative zero turned positive, as `imp inspect` reports it.
fn positive_zero(x: f64) -> f64 {
    x + 0.0
}

/// Kinematics and dynamics of a robot at joint positions `q` (rad or m) and
/// velocities `qd` (default zero), as `imp inspect --json` reports them.
///
/// The robot is a task's (`urdf_or_program` a `Program` or a task file's text
/// or path; the end-point includes the arm's base) or a URDF file's (a path
/// ending in `.urdf`, with the `tip` link and optionally the fixed `base` link).
/// `gravity` (m/s², world frame) replaces the robot's.
///
/// Returns a dict: `joints` (names), `position` (3, m), `jacobian` (3 × n),
/// `jdot_qd` (3, m/s²), `mass_matrix` (n × n), `coriolis` (n), `gravity` (n, the
/// torque holding the arm against gravity), `mobility` (3 × 3, W = J I⁻¹ Jᵀ,
/// 1/kg) and `gyration` (`eigenvalues` ascending, `axes[i]` the unit
/// eigenvector of `eigenvalues[i]`). Raises `RobotError` (E08xx).
#[pyfunction]
#[pyo3(signature = (urdf_or_program, q, qd=None, tip=None, base=None, gravity=None))]
pub fn inspect<'py>(
    py: Python<'py>,
    urdf_or_program: &Bound<'py, PyAny>,
    q: Vec<f64>,
    qd: Option<Vec<f64>>,
    tip: Option<&str>,
    base: Option<&str>,
    gravity: Option<[f64; 3]>,
) -> PyResult<Bound<'py, PyDict>> {
    let urdf_path: Option<std::path::PathBuf> = urdf_or_program
        .extract::<std::path::PathBuf>()
        .ok()
        .filter(|p| p.extension().is_some_and(|e| e == "urdf"));
    let (chain, offset) = match urdf_path {
        Some(path) => {
            let tip = tip.ok_or_else(|| {
                PyValueError::new_err(
                    "a URDF robot needs `tip=`, the link whose origin is the end point",
                )
            })?;
            let text = std::fs::read_to_string(&path).map_err(|e| {
                PyOSError::new_err(format!("cannot read `{}`: {e}", path.display()))
            })?;
            let chain =
                Chain::from_urdf_str(&text, tip, base).map_err(|e| coded::<RobotError>(py, &e))?;
            (chain, Vector3::zeros())
        }
        None => {
            let program = program_of(py, urdf_or_program)?;
            let arm = build_arm(
                &program.inner.robot,
                Scaling::default(),
                0.0,
                program.urdf.as_deref(),
            )
            .map_err(|e| coded::<RobotError>(py, &e))?;
            (arm.chain, arm.base)
        }
    };
    let gravity = gravity.map_or(*chain.gravity(), |[x, y, z]| Vector3::new(x, y, z));
    let chain = chain
        .with_gravity(gravity)
        .map_err(|e| coded::<RobotError>(py, &e))?;
    let n = chain.n_joints();
    let qd = qd.unwrap_or_else(|| vec![0.0; n]);
    let robot_error = |e: imp_runtime::robot::RobotError| coded::<RobotError>(py, &e);

    let mut ws = Workspace::new(&chain);
    let tip_position = robot::forward_kinematics(&chain, &mut ws, &q)
        .map_err(robot_error)?
        .translation
        .vector
        + offset;
    let j = jacobian(&chain, &mut ws, &q)
        .map_err(robot_error)?
        .fixed_rows::<3>(0)
        .into_owned();
    let a = jdot_qd(&chain, &mut ws, &q, &qd)
        .map_err(robot_error)?
        .fixed_rows::<3>(0)
        .into_owned();
    let m = mass_matrix(&chain, &mut ws, &q)
        .map_err(robot_error)?
        .clone();
    let c = coriolis(&chain, &mut ws, &q, &qd)
        .map_err(robot_error)?
        .clone();
    let s = gravity_torque(&chain, &mut ws, &q)
        .map_err(robot_error)?
        .clone();
    let w = *mobility(&chain, &mut ws, &q).map_err(robot_error)?;
    let g = *gyration(&chain, &mut ws, &q).map_err(robot_error)?;

    let matrix = |rows: usize, cols: usize, at: &dyn Fn(usize, usize) -> f64| {
        let rows: Vec<Vec<f64>> = (0..rows)
            .map(|r| (0..cols).map(|c| positive_zero(at(r, c))).collect())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    };
    let vector = |values: &mut dyn Iterator<Item = f64>| {
        PyArray1::from_vec(py, values.map(positive_zero).collect())
    };
    let dict = PyDict::new(py);
    dict.set_item(
        "joints",
        chain.joint_names().map(str::to_string).collect::<Vec<_>>(),
    )?;
    dict.set_item("position", vector(&mut tip_position.iter().copied()))?;
    dict.set_item("jacobian", matrix(3, n, &|r, c| j[(r, c)])?)?;
    dict.set_item("jdot_qd", vector(&mut a.iter().copied()))?;
    dict.set_item("mass_matrix", matrix(n, n, &|r, c| m[(r, c)])?)?;
    dict.set_item("coriolis", vector(&mut c.iter().copied()))?;
    dict.set_item("gravity", vector(&mut s.iter().copied()))?;
    dict.set_item("mobility", matrix(3, 3, &|r, c| w[(r, c)])?)?;
    let gyr = PyDict::new(py);
    gyr.set_item("eigenvalues", vector(&mut g.eigenvalues.iter().copied()))?;
    gyr.set_item("axes", matrix(3, 3, &|k, r| g.axes[(r, k)])?)?;
    dict.set_item("gyration", gyr)?;
    Ok(dict)
}
