//! `Controller`: a program's controller for a plant outside imp, in-process. It
//! is the runtime's `Session`, the one `imp serve` runs, without the wire format.

use imp_runtime::session::{Event, Session};
use imp_runtime::sim::PhaseEnd;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::Vector;
use crate::errors::{StateError, coded, run_error};
use crate::program::program_of;

/// A program's controller (eq. 12, its fields and its phases) driving a plant
/// imp did not write. Call `tick` once per control period with the measured
/// state; apply the returned torque until the next tick.
///
/// The semantics are `imp serve`'s (docs/protocol.md): phases are timed with the
/// client's `t` from the first tick; after the last phase ends its fields stay
/// commanded; a refused state (`StateError`, with its code) changes nothing and
/// the last good torque (`Controller.tau`) stays valid.
#[pyclass(module = "imp_robot")]
pub struct Controller {
    session: Session,
}

fn ended_by(by: PhaseEnd) -> &'static str {
    match by {
        PhaseEnd::Duration => "duration",
        PhaseEnd::Condition => "condition",
        PhaseEnd::Timeout => "timeout",
        PhaseEnd::RunEnd => "run_end",
        PhaseEnd::NotEntered => "not_entered",
    }
}

#[pymethods]
impl Controller {
    /// A controller for `program` (a `Program`, or a task file's text or path),
    /// timing its phases with the control step `dt` s (the world's `dt` when
    /// `None`). Raises `RunError` (E10xx) when the program cannot be controlled.
    #[new]
    #[pyo3(signature = (program, dt=None))]
    fn new(py: Python<'_>, program: &Bound<'_, PyAny>, dt: Option<f64>) -> PyResult<Self> {
        let program = program_of(py, program)?;
        let session = Session::new(&program.inner, program.urdf.as_deref(), dt)
            .map_err(|e| run_error(py, &e))?;
        Ok(Self { session })
    }

    /// One control tick at the plant's time `t` s with joint positions `q` (rad
    /// or m), velocities `qd` (rad/s or m/s), in the order of `joint_names`, and
    /// optionally the measured interface force `f_int` on the end-point (N, world
    /// frame, one value per task coordinate) and, for a task with orientation and
    /// force sensing, the measured interface torque `tau_int` (N·m, world axes, one
    /// value per rotational coordinate: `rotational`). Returns the joint torques
    /// (N·m or N) as a float64 numpy array.
    ///
    /// Raises `StateError` (code E1102 wrong length, E1103 not finite, E1104
    /// time ran backwards, E1105 model failure, E1040 a `tau_int` nothing reads)
    /// when the state is refused.
    #[pyo3(signature = (t, q, qd, f_int=None, tau_int=None))]
    fn tick<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: Vector<'py>,
        qd: Vector<'py>,
        f_int: Option<Vector<'py>>,
        tau_int: Option<Vector<'py>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (mut sq, mut sqd, mut sf, mut st) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let f = f_int.as_ref().map(|f| f.slice(&mut sf));
        let torque = tau_int.as_ref().map(|v| v.slice(&mut st));
        let output = self
            .session
            .tick_with_interface_torque(t, q.slice(&mut sq), qd.slice(&mut sqd), f, torque)
            .map_err(|e| coded::<StateError>(py, &e))?;
        Ok(PyArray1::from_slice(py, output.tau()))
    }

    /// Benchmark support (`python/benches/tick.py`, BENCHMARKS.md): ticks the
    /// states `q[i]`, `qd[i]` (one row per tick) at the times `t[i]` s in a loop in
    /// Rust, with no Python between the ticks, and returns the wall time the loop
    /// took, ns. Comparing it with as many `tick` calls from Python on the same
    /// states gives the cost of the Python boundary. Raises `StateError` as `tick`
    /// does, and `ValueError` for arrays of unequal lengths.
    fn _tick_loop(
        &mut self,
        py: Python<'_>,
        t: PyReadonlyArray1<'_, f64>,
        q: PyReadonlyArray2<'_, f64>,
        qd: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<u64> {
        let (t, q, qd) = (t.as_array(), q.as_array(), qd.as_array());
        if q.nrows() != t.len() || qd.nrows() != t.len() {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "give one row of `q` and of `qd` per time in `t`",
            ));
        }
        // Rows copied out before the clock starts: the loop times the ticks alone.
        let rows = |m: &numpy::ndarray::ArrayView2<'_, f64>| -> Vec<Vec<f64>> {
            m.rows().into_iter().map(|r| r.to_vec()).collect()
        };
        let (q, qd) = (rows(&q), rows(&qd));
        let started = std::time::Instant::now();
        for (i, &time) in t.iter().enumerate() {
            self.session
                .tick(time, &q[i], &qd[i], None)
                .map_err(|e| coded::<StateError>(py, &e))?;
        }
        Ok(u64::try_from(started.elapsed().as_nanos()).unwrap_or(u64::MAX))
    }

    /// The torque of the last successful tick (zero before the first), N·m or N.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.session.output().tau())
    }

    /// The name of the active phase.
    #[getter]
    fn phase(&self) -> String {
        self.session.phase_names()[self.session.phase()].clone()
    }

    /// The index of the active phase.
    #[getter]
    fn phase_index(&self) -> usize {
        self.session.phase()
    }

    /// What happened at the last successful tick: a list of at most one dict,
    /// `{"kind": "phase_change", "from": name, "to": name, "by": "duration" |
    /// "condition", "t": s}` or `{"kind": "done", "phase": name, "by": …, "t": s}`.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let names = self.session.phase_names();
        let list = PyList::empty(py);
        for event in self.session.output().events() {
            let dict = PyDict::new(py);
            match *event {
                Event::PhaseChange { from, to, by, t } => {
                    dict.set_item("kind", "phase_change")?;
                    dict.set_item("from", &names[from])?;
                    dict.set_item("to", &names[to])?;
                    dict.set_item("by", ended_by(by))?;
                    dict.set_item("t", t)?;
                }
                Event::Done {
                    phase,
                    by,
                    t,
                    failed,
                } => {
                    dict.set_item("kind", "done")?;
                    dict.set_item("phase", &names[phase])?;
                    dict.set_item("by", ended_by(by))?;
                    dict.set_item("t", t)?;
                    dict.set_item("result", if failed { "failed" } else { "done" })?;
                }
            }
            list.append(dict)?;
        }
        Ok(list)
    }

    /// Whether a joint torque was clamped at its effort limit at the last tick.
    #[getter]
    fn saturated(&self) -> bool {
        self.session.output().saturated()
    }

    /// Whether the last phase has ended (its fields stay commanded).
    #[getter]
    fn done(&self) -> bool {
        self.session.is_done()
    }

    /// End-point position on the controller's model at the last tick, m, world frame.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.session.output().x())
    }

    /// End-point velocity on the controller's model at the last tick, m/s.
    #[getter]
    fn v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.session.output().v())
    }

    /// The commanded end-point force (sum of the phase's fields) at the last tick, N.
    #[getter]
    fn f<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.session.output().f())
    }

    /// The commanded end-point torque (sum of the phase's rotational fields) at the
    /// last tick, N·m, world axes: `rotational` values (about z for a planar task).
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.session.output().torque())
    }

    /// The end-point's orientation on the controller's model at the last tick, a
    /// unit quaternion `[w, x, y, z]` with w ≥ 0, world ← tip frame.
    #[getter]
    fn orientation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.session.output().orientation())
    }

    /// Each orientation valley's angle error at the last tick, rad: a dict from the
    /// valley's name (`v.orientation` for a valley that also holds a position) to θ.
    #[getter]
    fn orientation_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let output = self.session.output();
        let dict = PyDict::new(py);
        for (name, angle) in self
            .session
            .orientation_valleys(output.phase())
            .zip(output.angle_errors())
        {
            dict.set_item(name, angle)?;
        }
        Ok(dict)
    }

    /// The task's rotational coordinates: 0 (no orientation commanded), 1 (a planar
    /// arm's end angle) or 3; the length of `torque` and of `tau_int`.
    #[getter]
    fn rotational(&self) -> usize {
        self.session.rotational()
    }

    /// Joint names in chain order (the order of `q`, `qd` and the torque).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.session.joint_names().to_vec()
    }

    /// The phase names, in order.
    #[getter]
    fn phases(&self) -> Vec<String> {
        self.session.phase_names().to_vec()
    }

    /// The control step phases are timed with, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.session.dt()
    }

    /// Task-space coordinates, 2 or 3.
    #[getter]
    fn space(&self) -> usize {
        self.session.space()
    }

    /// Whether `f_int` enters eq. (12) (the program declares force sensing).
    #[getter]
    fn force_sensing(&self) -> bool {
        self.session.force_sensing()
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(task={:?}, phase={:?}, dt={})",
            self.session.task(),
            self.phase(),
            self.session.dt()
        )
    }
}
