//! The trace of a run: one row per sample, written as CSV with a header.

use std::io::{self, Write};

/// Samples of a run, row-major, with named columns.
///
/// Columns, in order (SI, world frame): `t`; end-point position `x, y[, z]` (m);
/// velocity `vx, vy[, vz]` (m/s); interface force on the end-point
/// `fx, fy[, fz]` (N); commanded field force `field_x, field_y[, field_z]` (N);
/// `energy` (J, kinetic `½ vᵀ M v` plus the potentials of the active fields and of
/// wall contacts); joint positions `q1…qn`, velocities `qd1…qdn` and torques
/// `tau1…taun` (rad, rad/s, N·m; m, m/s, N for prismatic joints).
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    columns: Vec<String>,
    data: Vec<f64>,
}

impl Trace {
    /// An empty trace for `space` coordinates and `n` joints, with room for `rows` rows.
    pub fn new(space: usize, n: usize, rows: usize) -> Self {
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
        let width = columns.len();
        Self {
            columns,
            data: Vec::with_capacity(rows.saturating_mul(width)),
        }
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
    pub(crate) fn push(&mut self, row: impl Iterator<Item = f64>) {
        self.data.extend(row);
    }

    /// Writes the header and every row as CSV. Numbers are written in Rust's
    /// shortest round-trip form, so the text is as deterministic as the run.
    ///
    /// # Errors
    ///
    /// Any error of `out`.
    pub fn write_csv(&self, mut out: impl Write) -> io::Result<()> {
        writeln!(out, "{}", self.columns.join(","))?;
        for i in 0..self.len() {
            let row = self.row(i);
            for (j, value) in row.iter().enumerate() {
                if j > 0 {
                    out.write_all(b",")?;
                }
                write!(out, "{value}")?;
            }
            out.write_all(b"\n")?;
        }
        out.flush()
    }
}
