//! `imp plot --kind gyration`: ellipses of gyration of the end-point mobility
//! W = J I⁻¹ Jᵀ (the paper's Fig. 5 and Appendix I).
//!
//! The ellipse at a configuration is the set of end-point momenta p with pᵀ W p = 1
//! (one isokinetic contour): its semi-axes lie along the eigenvectors of W with
//! lengths 1/√λ, the square roots of the apparent masses, so the long axis points
//! where the end-point is heaviest. For a 3-D task the figure shows the section of the
//! ellipsoid by the plot plane (the 2 × 2 block of W). All ellipses of a figure share
//! one scale, given in the legend.
//!
//! Panel (a) draws them along the run; for a redundant planar arm, panels (b)–(d)
//! draw three configurations that put the end-point at the same place (the run's final
//! end-point), found by fixing the first joint angle at three values and solving the
//! last two joints in closed form (Fig. 5 b–d).

use imp_runtime::program::RobotSpec;
use imp_runtime::robot::{Workspace, mobility};
use imp_runtime::sim::RunResult;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Failure;
use super::canvas::{self, DrawError};
use super::geometry::{self, Bounds, Point};
use super::scene::{Plane, Scene};
use super::trajectory::Samples;

/// Panel (a), px.
const MAIN: (u32, u32) = (700, 694);
/// Each of panels (b)–(d), px.
const SIDE: (u32, u32) = (440, 694);
/// Rows of the legend below each chart.
const LEGEND_ROWS: u32 = 3;
/// The largest semi-axis drawn, as a fraction of the larger side of the view.
const LARGEST: f64 = 0.06;
/// Configurations at one end-point for a redundant arm.
const CONFIGURATIONS: usize = 3;

/// One ellipse of gyration.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipse {
    /// The end-point, m.
    pub center: Point,
    /// Unit eigenvector of the larger eigenvalue λ₁ of the 2 × 2 block of W.
    pub axis: Point,
    /// Apparent masses 1/λ₁ and 1/λ₂, kg (λ₂ ≤ λ₁; `f64::INFINITY` where W is singular).
    pub masses: (f64, f64),
}

/// One panel: arms, ellipses and (panel a) the end-point path.
pub struct Panel {
    pub title: String,
    pub arms: Vec<Vec<Point>>,
    pub ellipses: Vec<Ellipse>,
    pub path: Vec<Point>,
    pub view: Bounds,
}

/// The whole figure.
pub struct Figure {
    pub along: Panel,
    pub redundant: Vec<Panel>,
    /// Semi-axis length per √kg of apparent mass, m/√kg.
    pub scale: f64,
    /// The largest semi-axis drawn, m (singular directions are cut to it).
    pub cap: f64,
    task: String,
    plane: Plane,
}

impl Figure {
    /// Ellipses every `interval` s of the run (default: a round step that gives at
    /// most nine along it) and, for a redundant planar arm, the self-motion panels.
    pub fn new(scene: &Scene, result: &RunResult, interval: Option<f64>) -> Result<Self, Failure> {
        let samples = Samples::of(scene, result)?;
        let span = result.summary.duration;
        let interval = interval.unwrap_or_else(|| {
            if span > 0.0 {
                super::trajectory::round_step(span / 8.0)
            } else {
                1.0
            }
        });
        let instants = samples.instants(interval).map_err(|count| {
            Failure::Usage(format!(
                "--interval {} gives {} ellipses; at most {} can be drawn",
                imp_compiler::number::quantity(interval, "s"),
                imp_compiler::number::number(count),
                super::trajectory::MAX_SNAPSHOTS
            ))
        })?;
        let mut ws = Workspace::new(&scene.arm.chain);
        let mut arms = Vec::new();
        let mut ellipses = Vec::new();
        for &t in &instants {
            let q = &samples.q[samples.row_at(t)];
            arms.push(scene.skeleton(q).iter().map(|p| scene.project(p)).collect());
            ellipses.push(ellipse(scene, &mut ws, q)?);
        }
        let path: Vec<Point> = samples.x.iter().map(|p| scene.project(p)).collect();
        let along = Panel {
            title: format!(
                "(a) along the motion, every {}",
                imp_compiler::number::quantity(interval, "s")
            ),
            arms,
            ellipses,
            path,
            view: Bounds {
                x0: 0.0,
                x1: 1.0,
                y0: 0.0,
                y1: 1.0,
            },
        };
        let last = samples.q.last().cloned().unwrap_or_default();
        let redundant = self_motion(scene, &mut ws, &last)?;

        // One scale for every panel: the largest finite semi-axis of panel (a) is a
        // fixed fraction of its view.
        let arm_view = |panel: &Panel| {
            Bounds::around(
                panel
                    .arms
                    .iter()
                    .flatten()
                    .copied()
                    .chain(panel.path.iter().copied()),
            )
            .unwrap_or(Bounds {
                x0: -1.0,
                x1: 1.0,
                y0: -1.0,
                y1: 1.0,
            })
        };
        let sqrt_mass = |e: &Ellipse| e.masses.1.sqrt();
        let heaviest = along
            .ellipses
            .iter()
            .chain(redundant.iter().flat_map(|p| &p.ellipses))
            .map(sqrt_mass)
            .filter(|m| m.is_finite())
            .fold(0.0, f64::max);
        let base_view = arm_view(&along).padded(0.05, 0.2);
        let cap = LARGEST * base_view.width().max(base_view.height());
        let scale = if heaviest > 0.0 { cap / heaviest } else { cap };
        let mut along = along;
        along.view = panel_view(&along, scale, cap, MAIN);
        // Panels (b)–(d) share one view so the configurations compare directly.
        let shared = {
            let mut points = Vec::new();
            for p in &redundant {
                points.extend(p.arms.iter().flatten().copied());
                for e in &p.ellipses {
                    points.extend(outline(e, scale, cap));
                }
            }
            Bounds::around(points).map(|b| {
                let (w, h) = canvas::plot_area(SIDE, LEGEND_ROWS);
                b.padded(0.06, 0.2).with_aspect(w, h)
            })
        };
        let redundant = redundant
            .into_iter()
            .map(|mut p| {
                if let Some(view) = shared {
                    p.view = view;
                }
                p
            })
            .collect();
        Ok(Self {
            along,
            redundant,
            scale,
            cap,
            task: scene.program.task.clone(),
            plane: scene.plane,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (MAIN.0 + SIDE.0 * self.redundant.len() as u32, MAIN.1)
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (main, rest) = root.split_horizontally(MAIN.0);
        let mut chart = canvas::plane_chart(
            &main,
            &format!("task `{}`: {}", self.task, self.along.title),
            &self.along.view,
            self.plane,
            LEGEND_ROWS,
        )?;
        draw_panel(&mut chart, &self.along, self.scale, self.cap)?;
        // The scale, in words: what a semi-axis of a tenth of the view's side means.
        let length = round_length(0.1 * self.along.view.width());
        let mass = (length / self.scale).powi(2);
        canvas::legend(
            &main,
            &[
                (
                    "ellipse of gyration of W = J I⁻¹ Jᵀ: semi-axes ∝ 1/√λ".to_string(),
                    canvas::ELLIPSE,
                ),
                (
                    format!(
                        "semi-axis {} ≙ apparent mass {}",
                        imp_compiler::number::quantity(length, "m"),
                        imp_compiler::number::quantity(mass, "kg")
                    ),
                    canvas::ELLIPSE,
                ),
                (
                    "long axis: the heavy direction".to_string(),
                    canvas::ELLIPSE,
                ),
            ],
            LEGEND_ROWS,
        )?;
        if !self.redundant.is_empty() {
            let areas = rest.split_evenly((1, self.redundant.len()));
            for (panel, area) in self.redundant.iter().zip(&areas) {
                let mut chart =
                    canvas::plane_chart(area, &panel.title, &panel.view, self.plane, LEGEND_ROWS)?;
                draw_panel(&mut chart, panel, self.scale, self.cap)?;
                if let Some(e) = panel.ellipses.first() {
                    let text = format!(
                        "apparent mass {} to {}",
                        mass_text(e.masses.0),
                        mass_text(e.masses.1)
                    );
                    canvas::legend(area, &[(text, canvas::ELLIPSE)], LEGEND_ROWS)?;
                }
            }
        }
        Ok(())
    }
}

/// A length of 1, 2 or 5 times a power of ten near `x`, m.
fn round_length(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 0.1;
    }
    let power = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .min_by(|a, b| (a - x).abs().total_cmp(&(b - x).abs()))
        .unwrap_or(power)
}

fn mass_text(m: f64) -> String {
    if m.is_finite() {
        imp_compiler::number::quantity(m, "kg")
    } else {
        "∞ (singular)".to_string()
    }
}

/// The ellipse of gyration at `q`, in the plot plane.
fn ellipse(scene: &Scene, ws: &mut Workspace, q: &[f64]) -> Result<Ellipse, Failure> {
    let w = *mobility(&scene.arm.chain, ws, q)
        .map_err(|e| Failure::Task(format!("cannot compute the mobility W: {e}")))?;
    let (a, b, _) = scene.plane.axes();
    let ((large, small), axis) = geometry::symmetric_eigen(w[(a, a)], w[(a, b)], w[(b, b)]);
    let tip = scene.skeleton(q).last().copied().unwrap_or_default();
    let mass = |l: f64| {
        if l > 1e-9 * large.max(1e-300) {
            1.0 / l
        } else {
            f64::INFINITY
        }
    };
    Ok(Ellipse {
        center: scene.project(&tip),
        axis,
        masses: (mass(large), mass(small)),
    })
}

/// The ellipse's outline at `scale` m/√kg, semi-axes cut to `cap` m.
fn outline(e: &Ellipse, scale: f64, cap: f64) -> Vec<Point> {
    let semi = |m: f64| (scale * m.sqrt()).min(cap);
    geometry::ellipse(e.center, e.axis, semi(e.masses.0), semi(e.masses.1), 72)
}

/// A view around a panel's arms, path and ellipses with the panel's aspect.
fn panel_view(panel: &Panel, scale: f64, cap: f64, size: (u32, u32)) -> Bounds {
    let mut points: Vec<Point> = panel.arms.iter().flatten().copied().collect();
    points.extend(&panel.path);
    for e in &panel.ellipses {
        points.extend(outline(e, scale, cap));
    }
    let (w, h) = canvas::plot_area(size, LEGEND_ROWS);
    Bounds::around(points)
        .unwrap_or(Bounds {
            x0: -1.0,
            x1: 1.0,
            y0: -1.0,
            y1: 1.0,
        })
        .padded(0.05, 0.2)
        .with_aspect(w, h)
}

fn draw_panel<DB: DrawingBackend>(
    chart: &mut canvas::Chart<'_, DB>,
    panel: &Panel,
    scale: f64,
    cap: f64,
) -> Result<(), DrawError> {
    let view = &panel.view;
    if panel.path.len() > 1 {
        canvas::stroke(
            chart,
            &panel.path,
            view,
            canvas::PATH.mix(0.6).stroke_width(1),
        )?;
    }
    let n = panel.arms.len();
    for (i, arm) in panel.arms.iter().enumerate() {
        let opacity = if n > 1 {
            0.25 + 0.6 * i as f64 / (n - 1) as f64
        } else {
            1.0
        };
        canvas::arm(chart, arm, view, opacity)?;
    }
    if let Some(first) = panel.arms.first().and_then(|a| a.first()) {
        canvas::base(chart, *first, view)?;
    }
    for e in &panel.ellipses {
        let mut line = outline(e, scale, cap);
        canvas::fill(chart, &line, view, canvas::ELLIPSE.mix(0.12).filled())?;
        line.push(line[0]);
        canvas::stroke(chart, &line, view, canvas::ELLIPSE.stroke_width(2))?;
    }
    Ok(())
}

/// For a planar arm of three or more links: configurations with the end-point where
/// the run ended, one panel each. Joints 2 … n−2 keep their final values, the first
/// takes three values across the range where the last two can close the loop, and the
/// last two are solved in closed form with the final configuration's elbow sense.
fn self_motion(scene: &Scene, ws: &mut Workspace, last: &[f64]) -> Result<Vec<Panel>, Failure> {
    let RobotSpec::Planar { links, .. } = &scene.program.robot else {
        return Ok(Vec::new());
    };
    let n = links.len();
    if n < 3 || last.len() != n {
        return Ok(Vec::new());
    }
    let lengths: Vec<f64> = links.iter().map(|l| l.length).collect();
    let base = scene.project(&scene.arm.base);
    let goal = scene
        .skeleton(last)
        .last()
        .map(|p| scene.project(p))
        .unwrap_or(base);
    let elbow = if last[n - 1] < 0.0 { -1.0 } else { 1.0 };
    let within = |i: usize, q: f64| {
        let (lo, hi) = scene.arm.limits[i];
        q >= lo && q <= hi
    };
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };

    // Every first-joint angle on a fine grid for which the loop closes.
    let mut solutions: Vec<Vec<f64>> = Vec::new();
    let steps = 720;
    for s in 0..steps {
        let q0 = -std::f64::consts::PI + std::f64::consts::TAU * s as f64 / steps as f64;
        let mut q = last.to_vec();
        q[0] = q0;
        let (mut x, mut y, mut heading) = (base.0, base.1, 0.0);
        for i in 0..n - 2 {
            heading += q[i];
            x += lengths[i] * heading.cos();
            y += lengths[i] * heading.sin();
        }
        let (a, b) = (lengths[n - 2], lengths[n - 1]);
        let (dx, dy) = (goal.0 - x, goal.1 - y);
        let r = dx.hypot(dy);
        if r > a + b || r < (a - b).abs() || a * b == 0.0 {
            continue;
        }
        let cos_last = ((r * r - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
        let q_last = elbow * cos_last.acos();
        let angle = dy.atan2(dx) - (b * q_last.sin()).atan2(a + b * q_last.cos());
        q[n - 2] = wrap(angle - heading);
        q[n - 1] = q_last;
        if (0..n).all(|i| within(i, q[i])) {
            solutions.push(q);
        }
    }
    if solutions.len() < CONFIGURATIONS {
        return Ok(Vec::new());
    }
    let letters = ["b", "c", "d", "e", "f"];
    let mut panels = Vec::new();
    for (k, letter) in letters.iter().enumerate().take(CONFIGURATIONS) {
        let index = (2 * k + 1) * solutions.len() / (2 * CONFIGURATIONS);
        let q = &solutions[index];
        let arm: Vec<Point> = scene.skeleton(q).iter().map(|p| scene.project(p)).collect();
        // The closed form must land on the goal; a miss would be a bug, not a figure.
        let tip = arm.last().copied().unwrap_or(base);
        if (tip.0 - goal.0).hypot(tip.1 - goal.1) > 1e-6 {
            return Err(Failure::Task(
                "the self-motion solution misses the end-point".to_string(),
            ));
        }
        let degrees: Vec<String> = q
            .iter()
            // Whole degrees, never `-0°`.
            .map(|v| format!("{}°", imp_compiler::number::number(v.to_degrees().round())))
            .collect();
        panels.push(Panel {
            title: format!("({letter}) q = ({})", degrees.join(", ")),
            arms: vec![arm],
            ellipses: vec![ellipse(scene, ws, q)?],
            path: Vec::new(),
            view: Bounds {
                x0: 0.0,
                x1: 1.0,
                y0: 0.0,
                y1: 1.0,
            },
        });
    }
    Ok(panels)
}
