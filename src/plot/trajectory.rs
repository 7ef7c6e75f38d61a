//! `imp plot --kind trajectory`: the motion of a run as in the paper's Fig. 4 — the arm
//! drawn at fixed intervals (100 ms by default) with, for a three-dimensional arm, its
//! tool frame's axes, the end-point path, the invaders at the same instants, hills shaded
//! and walls drawn, in a view framed on the task's features and the end-point's motion
//! (`--view` overrides it).

use imp_runtime::sim::RunResult;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Failure;
use super::canvas::{self, DrawError};
use super::geometry::{self, Bounds, Point};
use super::scene::{Plane, Region, Scene};

/// The figure, px.
const SIZE: (u32, u32) = (820, 796);
/// Rows of the legend below the chart.
const LEGEND_ROWS: u32 = 2;
/// At most this many snapshots (an SVG of thousands of arms helps nobody).
pub const MAX_SNAPSHOTS: usize = 600;

/// About this many snapshots by default: enough to see the motion, few enough that
/// the arms do not merge into a blot.
pub const READABLE_SNAPSHOTS: f64 = 16.0;

/// The default time between snapshots for a run of `duration` s: Fig. 4's 0.1 s, or
/// for longer runs the smallest of 0.2, 0.5, 1, 2, 5, … s that gives at most
/// [`READABLE_SNAPSHOTS`] intervals.
pub fn default_interval(duration: f64) -> f64 {
    let wanted = duration / READABLE_SNAPSHOTS;
    if !wanted.is_finite() || wanted <= 0.1 {
        return 0.1;
    }
    round_step(wanted)
}

/// The smallest of …, 0.1, 0.2, 0.5, 1, 2, 5, 10, … that is at least `wanted` (a
/// positive, finite time, s), so that a figure says "every 1 s", not "every 0.9393 s";
/// any other `wanted` is returned as it is.
pub fn round_step(wanted: f64) -> f64 {
    if !wanted.is_finite() || wanted <= 0.0 {
        return wanted;
    }
    let decade = 10f64.powf(wanted.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * decade)
        .find(|&step| step >= wanted * (1.0 - 1e-12))
        .unwrap_or(10.0 * decade)
}

/// The arm and the invaders at one instant.
pub struct Snapshot {
    /// Run time, s.
    pub t: f64,
    /// The arm's points in the plane: base, joints, end-point.
    pub arm: Vec<Point>,
    /// Each invader: centre and radius, m.
    pub invaders: Vec<(Point, f64)>,
    /// Each guard of the task: centre and radius, m.
    pub guards: Vec<(Point, f64)>,
    /// A three-dimensional arm's tool frame (issue 12 §5): the segments from the
    /// end-point along its x, y and z axes, [`TOOL_AXIS`] of the reach long, in the
    /// plane (an axis along the depth shrinks to a dot); empty for a planar arm.
    pub tool_axes: Vec<(Point, Point)>,
}

/// The length of a tool-frame axis, as a fraction of the arm's reach.
pub const TOOL_AXIS: f64 = 0.08;

/// The colours of the tool frame's x, y and z axes (none is the path's red).
pub const TOOL_COLOURS: [RGBColor; 3] = [
    RGBColor(230, 120, 0),
    RGBColor(30, 150, 60),
    RGBColor(40, 90, 210),
];

/// The whole figure.
pub struct Figure {
    pub task: String,
    pub interval: f64,
    pub snapshots: Vec<Snapshot>,
    /// The end-point path, every recorded step (thinned to at most 2000 points).
    pub path: Vec<Point>,
    pub hills: Vec<Region>,
    pub walls: Vec<Region>,
    pub valleys: Vec<(String, Point)>,
    pub invader_names: Vec<String>,
    pub view: Bounds,
    plane: Plane,
    /// The axis a three-dimensional task is seen along (its shapes are projected
    /// onto the plane, their depth not shown); `None` for a planar task.
    depth: Option<&'static str>,
}

/// The run's times and joint values, row by row.
pub struct Samples {
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    /// The end-point, world frame, m.
    pub x: Vec<nalgebra::Vector3<f64>>,
}

impl Samples {
    /// Reads the trace's `t`, `q1…qn` and `x, y[, z]` columns.
    pub fn of(scene: &Scene, result: &RunResult) -> Result<Samples, Failure> {
        let trace = result
            .trace
            .as_ref()
            .ok_or_else(|| Failure::Task("the run kept no trace".to_string()))?;
        let column = |name: &str| -> Result<Vec<f64>, Failure> {
            trace
                .column(name)
                .map(|c| c.collect())
                .ok_or_else(|| Failure::Task(format!("the trace has no column `{name}`")))
        };
        let t = column("t")?;
        let n = scene.arm.chain.n_joints();
        let joints = (1..=n)
            .map(|i| column(&format!("q{i}")))
            .collect::<Result<Vec<_>, _>>()?;
        let axes = ["x", "y", "z"];
        let coordinates = axes[..scene.program.space]
            .iter()
            .map(|a| column(a))
            .collect::<Result<Vec<_>, _>>()?;
        let q = (0..t.len())
            .map(|row| joints.iter().map(|c| c[row]).collect())
            .collect();
        let x = (0..t.len())
            .map(|row| {
                nalgebra::Vector3::from_fn(|i, _| coordinates.get(i).map_or(0.0, |c| c[row]))
            })
            .collect();
        Ok(Samples { t, q, x })
    }

    /// The row nearest run time `t`.
    pub fn row_at(&self, t: f64) -> usize {
        let after = self.t.partition_point(|&s| s < t);
        if after == 0 {
            0
        } else if after >= self.t.len() {
            self.t.len() - 1
        } else if (self.t[after] - t) < (t - self.t[after - 1]) {
            after
        } else {
            after - 1
        }
    }

    /// Instants every `interval` s from the first sample to the last; `Err` with
    /// their number when there would be more than [`MAX_SNAPSHOTS`], counted before
    /// any is made (`--interval 1e-9` must not build billions).
    pub fn instants(&self, interval: f64) -> Result<Vec<f64>, f64> {
        let (first, last) = (self.t[0], self.t[self.t.len() - 1]);
        let count = ((last - first) / interval + 1e-9).floor() + 1.0;
        if count.is_nan() || count > MAX_SNAPSHOTS as f64 {
            return Err(count);
        }
        Ok((0..count as usize)
            .map(|k| first + k as f64 * interval)
            .collect())
    }
}

impl Figure {
    /// The figure of a run, snapshots every `interval` s, over `view` when given.
    pub fn new(
        scene: &Scene,
        result: &RunResult,
        interval: f64,
        view: Option<Bounds>,
    ) -> Result<Self, Failure> {
        let samples = Samples::of(scene, result)?;
        let instants = samples.instants(interval).map_err(|count| {
            Failure::Usage(format!(
                "--interval {} gives {} snapshots; at most {MAX_SNAPSHOTS} can be drawn",
                imp_compiler::number::quantity(interval, "s"),
                imp_compiler::number::number(count)
            ))
        })?;
        let axis_length = TOOL_AXIS * scene.reach().outer.max(0.1);
        let snapshots: Vec<Snapshot> = instants
            .iter()
            .map(|&t| {
                let row = samples.row_at(t);
                let q = samples.q[row].clone();
                let arm = scene
                    .skeleton(&q)
                    .iter()
                    .map(|p| scene.project(p))
                    .collect();
                let invaders = scene
                    .invaders_at(samples.t[row])
                    .iter()
                    .zip(&scene.invaders)
                    .map(|(p, (_, _, r))| (scene.project(p), *r))
                    .collect();
                let mut ws = imp_runtime::robot::Workspace::new(&scene.arm.chain);
                let guards = scene
                    .program
                    .guards
                    .iter()
                    .filter_map(|g| {
                        let offset = nalgebra::Vector3::from(g.offset);
                        imp_runtime::robot::body_point(
                            &scene.arm.chain,
                            &mut ws,
                            &q,
                            g.body,
                            &offset,
                        )
                        .ok()
                        .map(|p| (scene.project(&(scene.arm.base + p)), g.radius))
                    })
                    .collect();
                // The tool frame of a 3-D arm: its axes from the end-point.
                let tool_axes = if scene.program.space == 3 {
                    imp_runtime::robot::forward_kinematics(&scene.arm.chain, &mut ws, &q)
                        .map(|pose| {
                            let tip = scene.arm.base + pose.translation.vector;
                            let turn = pose.rotation.to_rotation_matrix();
                            (0..3)
                                .map(|k| {
                                    let end = tip + turn.matrix().column(k) * axis_length;
                                    (scene.project(&tip), scene.project(&end))
                                })
                                .collect()
                        })
                        .unwrap_or_default()
                } else {
                    Vec::new()
                };
                Snapshot {
                    t: samples.t[row],
                    arm,
                    invaders,
                    guards,
                    tool_axes,
                }
            })
            .collect();
        let stride = samples.x.len().div_ceil(2000).max(1);
        let mut path: Vec<Point> = samples
            .x
            .iter()
            .step_by(stride)
            .map(|p| scene.project(p))
            .collect();
        if let Some(last) = samples.x.last() {
            path.push(scene.project(last));
        }
        let all: Vec<usize> = (0..scene.program.phases.len()).collect();
        let valleys = valley_targets(scene, &all);

        // The view is framed on what the task is about: the end-point's path, the
        // targets, the invaders' motion, and the hills, paths and walls of every
        // phase (so none is cut at the edge). The arm is not framed: its links
        // reach back to a base that may be far from the features, and a view that
        // held it would shrink a 10 mm hole to a few pixels; the view cuts it.
        let mut points: Vec<Point> = path.clone();
        for s in &snapshots {
            for &((x, y), r) in &s.invaders {
                points.extend([(x - r, y - r), (x + r, y + r)]);
            }
        }
        points.extend(valleys.iter().map(|(_, p)| *p));
        if let Some(features) = scene.feature_view(&all) {
            points.extend(features.corners());
        }
        let (width, height) = canvas::plot_area(SIZE, LEGEND_ROWS);
        // A short motion still gets a fifth of the arm's reach across.
        let minimum = 0.2 * scene.reach().outer.max(0.1);
        let framed = match view {
            Some(view) => view,
            None => Bounds::around(points)
                .ok_or_else(|| {
                    Failure::Task("nothing to draw: the run has no finite positions".into())
                })?
                .padded(0.08, minimum),
        };
        let view = framed.with_aspect(width, height);
        let hills = scene.hill_regions(&all, &[], &view, None, false);
        Ok(Self {
            task: scene.program.task.clone(),
            interval,
            snapshots,
            path,
            hills,
            walls: scene.wall_regions(&view, None),
            valleys,
            invader_names: scene.invaders.iter().map(|(n, _, _)| n.clone()).collect(),
            view,
            plane: scene.plane,
            depth: (scene.program.space == 3).then(|| scene.plane.names().2),
        })
    }

    pub fn size(&self) -> (u32, u32) {
        SIZE
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (across, up, _) = self.plane.names();
        let caption = format!(
            "task `{}`: the arm every {} ({across}–{up} plane)",
            self.task,
            imp_compiler::number::quantity(self.interval, "s")
        );
        let view = &self.view;
        let mut chart = canvas::plane_chart(root, &caption, view, self.plane, LEGEND_ROWS)?;
        let mut labels = canvas::Labels::default();
        for hill in &self.hills {
            canvas::region(&mut chart, hill, view, &canvas::HILL, Some(&mut labels))?;
        }
        for wall in &self.walls {
            canvas::region(&mut chart, wall, view, &canvas::WALL, Some(&mut labels))?;
        }
        draw_invaders(
            &mut chart,
            &self.snapshots,
            &self.invader_names,
            view,
            &mut labels,
        )?;
        for (name, target) in &self.valleys {
            canvas::mark(&mut chart, *target, view, &canvas::TARGET)?;
            labels.add(name, *target, view, &canvas::TARGET);
        }
        draw_snapshots(&mut chart, &self.snapshots, view, &mut labels)?;
        canvas::stroke(&mut chart, &self.path, view, canvas::PATH.stroke_width(2))?;
        if let Some(first) = self.snapshots.first().and_then(|s| s.arm.first()) {
            canvas::base(&mut chart, *first, view)?;
        }
        let mut notes = vec![
            (
                format!(
                    "arm: {} snapshots, faint = early, dark = late",
                    self.snapshots.len()
                ),
                canvas::ARM,
            ),
            ("end-point path".to_string(), canvas::PATH),
        ];
        if !self.hills.is_empty() {
            let seen = self
                .depth
                .map_or(String::new(), |axis| format!(", seen along {axis}"));
            notes.push((format!("hills: shaded to their radius{seen}"), canvas::HILL));
        }
        if !self.invader_names.is_empty() {
            notes.push(("invaders at the same instants".to_string(), canvas::INVADER));
        }
        if self.snapshots.iter().any(|s| !s.tool_axes.is_empty()) {
            notes.push((
                "tool frame x, y, z: orange, green, blue".to_string(),
                TOOL_COLOURS[2],
            ));
        }
        labels.avoid(&self.path, 5.0);
        labels.draw(&mut chart)?;
        canvas::legend(root, &notes, LEGEND_ROWS)?;
        Ok(())
    }
}

/// Every valley's target at t = 0 in the given phases, once each by name.
pub fn valley_targets(scene: &Scene, phases: &[usize]) -> Vec<(String, Point)> {
    let mut out: Vec<(String, Point)> = Vec::new();
    for &k in phases {
        for (name, valley) in scene.fields[k].valleys() {
            if !out.iter().any(|(n, _)| n == name) {
                out.push((name.to_string(), scene.project(&valley.target_at(0.0).0)));
            }
        }
    }
    out
}

/// The arm at each snapshot, early ones faint, with the first and last times written.
pub fn draw_snapshots<DB: DrawingBackend>(
    chart: &mut canvas::Chart<'_, DB>,
    snapshots: &[Snapshot],
    view: &Bounds,
    labels: &mut canvas::Labels,
) -> Result<(), DrawError> {
    let n = snapshots.len();
    for (i, snapshot) in snapshots.iter().enumerate() {
        let opacity = if n > 1 {
            0.2 + 0.8 * i as f64 / (n - 1) as f64
        } else {
            1.0
        };
        canvas::arm(chart, &snapshot.arm, view, opacity)?;
        labels.avoid(&snapshot.arm, 5.0);
        for (&(from, to), colour) in snapshot.tool_axes.iter().zip(TOOL_COLOURS) {
            let segment = [from, to];
            canvas::stroke(chart, &segment, view, colour.mix(opacity).stroke_width(2))?;
            labels.avoid(&segment, 3.0);
        }
        // The guards' spheres, outlined in the arm's colour (a point guard as a dot).
        for &(center, radius) in &snapshot.guards {
            let outline = geometry::circle(center, radius.max(0.004), 32);
            canvas::stroke(
                chart,
                &outline,
                view,
                canvas::ARM.mix(opacity).stroke_width(1),
            )?;
        }
    }
    for snapshot in [snapshots.first(), snapshots.last()].into_iter().flatten() {
        if let Some(tip) = snapshot.arm.last() {
            let time = format!("t = {}", imp_compiler::number::quantity(snapshot.t, "s"));
            labels.add(&time, *tip, view, &canvas::ARM);
        }
        if n == 1 {
            break;
        }
    }
    Ok(())
}

/// The invaders at each snapshot, outlined, named at the first.
fn draw_invaders<DB: DrawingBackend>(
    chart: &mut canvas::Chart<'_, DB>,
    snapshots: &[Snapshot],
    names: &[String],
    view: &Bounds,
    labels: &mut canvas::Labels,
) -> Result<(), DrawError> {
    for snapshot in snapshots {
        for &(center, radius) in &snapshot.invaders {
            let radius = radius.max(0.004);
            let outline = geometry::circle(center, radius, 32);
            canvas::fill(chart, &outline, view, canvas::INVADER.mix(0.08).filled())?;
            canvas::stroke(
                chart,
                &outline,
                view,
                canvas::INVADER.mix(0.7).stroke_width(1),
            )?;
            labels.avoid(&outline, 1.0);
        }
    }
    if let Some(first) = snapshots.first() {
        for ((center, _), name) in first.invaders.iter().zip(names) {
            labels.add(name, *center, view, &canvas::INVADER);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_runs_get_longer_intervals_and_a_readable_count() {
        assert_eq!(default_interval(0.5), 0.1);
        assert_eq!(default_interval(1.6), 0.1);
        assert_eq!(default_interval(3.0), 0.2);
        assert_eq!(default_interval(26.0), 2.0);
        assert_eq!(default_interval(8.0), 0.5);
        for duration in [0.01, 0.7, 2.0, 5.5, 26.0, 99.0, 1000.0, 12345.0] {
            let interval = default_interval(duration);
            let snapshots = (duration / interval).floor() + 1.0;
            assert!(
                snapshots <= READABLE_SNAPSHOTS + 1.0,
                "{duration}: {snapshots}"
            );
            assert!(
                interval == 0.1 || snapshots > READABLE_SNAPSHOTS / 2.5,
                "{duration}: {snapshots}"
            );
        }
        assert_eq!(default_interval(f64::NAN), 0.1);
    }

    #[test]
    fn steps_round_up_to_one_two_or_five() {
        assert_eq!(round_step(0.9393), 1.0);
        assert_eq!(round_step(0.5968), 1.0);
        assert_eq!(round_step(0.5), 0.5);
        assert_eq!(round_step(3.75), 5.0);
        assert_eq!(round_step(0.03), 0.05);
        assert_eq!(round_step(11.0), 20.0);
        for wanted in [1e-7, 0.013, 0.77, 4.2, 61.0, 1e9] {
            let step = round_step(wanted);
            assert!(step >= wanted && step < 2.5 * wanted, "{wanted}: {step}");
        }
        assert!(round_step(f64::NAN).is_nan());
        assert_eq!(round_step(0.0), 0.0);
    }
}
