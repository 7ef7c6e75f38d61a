//! The trace of a run: one row per sample, written as CSV with a header.

use std::io::{self, Write};

/// The most rows a trace kept in memory holds; a longer run keeps every k-th step
/// so that it fits (about 40 MB for a 2-joint arm). A trace streamed to a file with
/// `sim::run_streaming` has every row and needs no memory for them.
pub const MAX_TRACE_ROWS: usize = 1 << 18;

/// Rows reserved up front, so that the steps of a short run do not allocate; a
/// longer trace grows as it is filled.
const RESERVED_ROWS: usize = 1 << 16;

/// Samples of a run, row-major, with named columns.
///
/// Columns, in order (SI, world frame): `t`; end-point position `x, y[, z]` (m);
/// velocity `vx, vy[, vz]` (m/s); interface force on the end-point
/// `fx, fy[, fz]` (N); commanded field force `field_x, field_y[, field_z]` (N);
/// `energy` (J, kinetic `½ vᵀ M v` plus the potentials of the active fields and of
/// wall contacts); joint positions `q1…qn`, velocities `qd1…qdn` and torques
/// `tau1…taun` (rad, rad/s, N·m; m, m/s, N for prismatic joints). A program with
/// orientation (issue 12) adds, last, the end-point's orientation on the real arm —
/// the end angle `phi` (rad) for a planar arm, else the unit quaternion
/// `ow, ox, oy, oz` (world ← end-point, w ≥ 0) — its angular velocity `wz`, or
/// `wx, wy, wz` (rad/s), the commanded field torque `field_tz`, or
/// `field_tx, field_ty, field_tz`, and the interface torque on the end-point `tz`, or
/// `tx, ty, tz` (N·m, world axes: the world's noise torque, the one torque the
/// environment exerts; with force sensing on it is what the controller reads, as
/// `fx, fy[, fz]` is the force). A program that grasps or
/// releases a workpiece adds, last, `payload`: the mass the end-point holds (kg).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl Trace {
    /// An empty trace for `space` coordinates and `n` joints, with room for `rows`
    /// rows (at most 65 536 are reserved; the trace grows past them).
    pub fn new(space: usize, n: usize, rows: usize) -> Self {
        Self::with_columns(Self::columns_for(space, n), rows)
    }

    /// An empty trace with these columns and room for `rows` rows (see [`Trace::new`]).
    pub fn with_columns(columns: Vec<String>, rows: usize) -> Self {
        let width = columns.len();
        Self {
            columns,
            data: Vec::with_capacity(rows.min(RESERVED_ROWS).saturating_mul(width)),
        }
    }

    /// The column names of a trace for `space` coordinates and `n` joints.
    pub fn columns_for(space: usize, n: usize) -> Vec<String> {
        let axes = ["x", "y", "z"];
        let mut columns = vec!["t".to_string()];
        columns.extend(axes[..space].iter().map(|a| a.to_string()));
        columns.extend(axes[..space].iter().map(|a| format!("v{a}")));
        columns.extend(axes[..space].iter().map(|a| format!("f{a}")));
        columns.extend(axes[..space].iter().map(|a| format!("field_{a}")));
        columns.push("energy".to_string());
        columns.extend((1..=n).map(|i| format!("q{i}")));
        columns.extend((1..=n).map(|i| format!("qd{i}")));
        columns.extend((1..=n).map(|i| format!("tau{i}")));
        columns
    }

    /// The column names of the trace of `program`: [`Trace::columns_for`], and the
    /// orientation columns when the program has orientation fields.
    pub fn columns_of(program: &crate::program::Program) -> Vec<String> {
        let mut columns = Self::columns_for(program.space, program.world.start_q.len());
        if program.has_orientation() {
            let names: &[&str] = if program.space == 2 {
                &["phi", "wz", "field_tz", "tz"]
            } else {
                &[
                    "ow", "ox", "oy", "oz", "wx", "wy", "wz", "field_tx", "field_ty", "field_tz",
                    "tx", "ty", "tz",
                ]
            };
            columns.extend(names.iter().map(|c| c.to_string()));
        }
        if program.has_payload_changes() {
            // The mass held at the end-point, kg (issue 13 §5).
            columns.push("payload".to_string());
        }
        columns
    }

    /// The column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / self.width()
    }

    /// Whether no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.data[i * w..(i + 1) * w]
    }

    /// The index of the column called `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Every value of column `name`, in row order.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let index = self.column_index(name)?;
        Some(self.data.iter().skip(index).step_by(self.width()).copied())
    }

    /// All values, row-major.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Appends one row; `row` must have [`Trace::width`] values. Does not allocate
    /// while the capacity given to [`Trace::new`] lasts.
    pub(crate) fn push(&mut self, row: &[f64]) {
        self.data.extend_from_slice(row);
    }

    /// Writes the header and every row as CSV. Numbers are written in Rust's
    /// shortest round-trip form, so the text is as deterministic as the run.
    ///
    /// # Errors
    ///
    /// Any error of `out`.
    pub fn write_csv(&self, mut out: impl Write) -> io::Result<()> {
        write_csv_header(&mut out, &self.columns)?;
        for i in 0..self.len() {
            write_csv_row(&mut out, self.row(i))?;
        }
        out.flush()
    }
}

/// Writes the CSV header line of `columns`.
///
/// # Errors
///
/// Any error of `out`.
pub fn write_csv_header(out: &mut impl Write, columns: &[String]) -> io::Result<()> {
    writeln!(out, "{}", columns.join(","))
}

/// Writes one CSV row, numbers in Rust's shortest round-trip form.
///
/// # Errors
///
/// Any error of `out`.
pub fn write_csv_row(out: &mut impl Write, row: &[f64]) -> io::Result<()> {
    for (j, value) in row.iter().enumerate() {
        if j > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{value}")?;
    }
    out.write_all(b"\n")
}
