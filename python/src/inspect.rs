//! `inspect`: kinematics and dynamics of a robot at a joint state, with the keys
//! and values of `imp inspect --json` (as numpy arrays): the runtime's
//! `inspect::Inspection`, which the command line prints.

use imp_runtime::inspect::inspect as inspect_at;
use imp_runtime::robot::Chain;
use imp_runtime::world::{Scaling, build_arm};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{RobotError, coded};
use crate::program::program_of;

/// Kinematics and dynamics of a robot at joint positions `q` (rad or m) and
/// velocities `qd` (default zero), as `imp inspect --json` reports them.
///
/// The robot is a task's (`urdf_or_program` a `Program` or a task file's text
/// or path; the end-point includes the arm's base) or a URDF file's (a path
/// ending in `.urdf`, with the `tip` link and optionally the fixed `base` link).
/// `gravity` (m/s², world frame) replaces the robot's.
///
/// Returns a dict: `joints` (names), `position` (3, m), `jacobian` (3 × n),
/// `jdot_qd` (3, m/s²), `orientation` (`quaternion` `[w, x, y, z]` with w ≥ 0 and
/// `matrix`, world ← tip), `jacobian_angular` (3 × n, rad/s per joint unit/s),
/// `jdot_qd_angular` (3, rad/s²), `mass_matrix` (n × n), `coriolis` (n), `gravity` (n, the
/// torque holding the arm against gravity), `mobility` (3 × 3, W = J I⁻¹ Jᵀ,
/// 1/kg) and `gyration` (`eigenvalues` ascending, `axes[i]` the unit
/// eigenvector of `eigenvalues[i]`). Raises `RobotError` (E08xx), and `ValueError`
/// when a result is not finite (the model overflowed at this state).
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
    let inspection =
        inspect_at(&chain, &offset, &q, &qd).map_err(|e| coded::<RobotError>(py, &e))?;
    if let Some(what) = inspection.first_non_finite() {
        return Err(PyValueError::new_err(format!(
            "{what} is not finite at this joint state: the model's arithmetic overflowed"
        )));
    }

    let matrix = |rows: &[Vec<f64>]| {
        PyArray2::from_vec2(py, rows).map_err(|e| PyValueError::new_err(e.to_string()))
    };
    let fixed = |rows: &[[f64; 3]; 3]| matrix(&rows.map(|r| r.to_vec()));
    let vector = |values: &[f64]| PyArray1::from_slice(py, values);
    let dict = PyDict::new(py);
    dict.set_item("joints", &inspection.joints)?;
    dict.set_item("position", vector(&inspection.position))?;
    dict.set_item("jacobian", matrix(&inspection.jacobian)?)?;
    dict.set_item("jdot_qd", vector(&inspection.jdot_qd))?;
    let orientation = PyDict::new(py);
    orientation.set_item("quaternion", vector(&inspection.orientation.quaternion))?;
    orientation.set_item("matrix", fixed(&inspection.orientation.matrix)?)?;
    dict.set_item("orientation", orientation)?;
    dict.set_item("jacobian_angular", matrix(&inspection.jacobian_angular)?)?;
    dict.set_item("jdot_qd_angular", vector(&inspection.jdot_qd_angular))?;
    dict.set_item("mass_matrix", matrix(&inspection.mass_matrix)?)?;
    dict.set_item("coriolis", vector(&inspection.coriolis))?;
    dict.set_item("gravity", vector(&inspection.gravity))?;
    dict.set_item("mobility", fixed(&inspection.mobility)?)?;
    let gyr = PyDict::new(py);
    gyr.set_item("eigenvalues", vector(&inspection.gyration.eigenvalues))?;
    gyr.set_item("axes", fixed(&inspection.gyration.axes)?)?;
    dict.set_item("gyration", gyr)?;
    Ok(dict)
}
