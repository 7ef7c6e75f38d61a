//! `imp plot --kind timeseries`: a run against time, in stacked panels on one time
//! axis — each valley's position error, the interface force, the speed with the
//! compiler's bound for each phase drawn as a line, and the total energy. Phases are
//! shaded and named.

use imp_runtime::sim::RunResult;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::Failure;
use super::canvas::{self, DrawError};
use super::scene::Scene;

/// The figure, px.
const SIZE: (u32, u32) = (900, 940);
/// At most this many points per curve.
const POINTS: usize = 1500;
/// Curve colours (no red: red is the compiler's bound).
const CURVES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// One curve: a name and (t, value) points.
pub type Curve = (String, Vec<(f64, f64)>);

/// The whole figure.
pub struct Figure {
    task: String,
    /// Every sample time, s.
    pub t: Vec<f64>,
    /// Position error |x − x₀(t)| per valley and phase, m.
    pub errors: Vec<Curve>,
    /// |F_int|, N.
    pub force: Vec<(f64, f64)>,
    /// |v|, m/s.
    pub speed: Vec<(f64, f64)>,
    /// Total energy, J.
    pub energy: Vec<(f64, f64)>,
    /// Each phase entered: name, start s, end s, the compiler's speed bound m/s.
    pub phases: Vec<(String, f64, f64, Option<f64>)>,
    /// The task's declared speed limit, m/s.
    pub limit: Option<f64>,
}

impl Figure {
    /// The curves of the run; position errors only for the valleys of `chosen` phases.
    pub fn new(scene: &Scene, result: &RunResult, chosen: &[usize]) -> Result<Self, Failure> {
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
        let axes = &["x", "y", "z"][..scene.program.space];
        let t = column("t")?;
        let get = |prefix: &str| -> Result<Vec<Vec<f64>>, Failure> {
            axes.iter()
                .map(|a| column(&format!("{prefix}{a}")))
                .collect()
        };
        let (x, v, f) = (get("")?, get("v")?, get("f")?);
        let energy = column("energy")?;
        let norm =
            |c: &[Vec<f64>], row: usize| c.iter().map(|a| a[row] * a[row]).sum::<f64>().sqrt();
        let stride = t.len().div_ceil(POINTS).max(1);
        let rows: Vec<usize> = (0..t.len()).step_by(stride).collect();
        let series = |value: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            rows.iter().map(|&r| (t[r], value(r))).collect()
        };

        let phases: Vec<(String, f64, f64, Option<f64>)> = result
            .summary
            .phases
            .iter()
            .filter(|p| p.end > p.start)
            .map(|p| (p.name.clone(), p.start, p.end, p.speed_bound))
            .collect();
        let mut errors = Vec::new();
        for &k in chosen {
            let Some(summary) = result.summary.phases.get(k) else {
                continue;
            };
            if summary.end <= summary.start {
                continue;
            }
            for (name, valley) in scene.fields[k].valleys() {
                let points: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|&&r| t[r] >= summary.start && t[r] <= summary.end)
                    .map(|&r| {
                        let target = valley.target_at(t[r] - summary.start).0;
                        let error = (0..axes.len())
                            .map(|i| (x[i][r] - target[i]).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        (t[r], error)
                    })
                    .collect();
                if points.is_empty() {
                    continue;
                }
                let label = if result.summary.phases.len() > 1 {
                    format!("{name} ({})", summary.name)
                } else {
                    name.to_string()
                };
                errors.push((label, points));
            }
        }
        Ok(Self {
            task: scene.program.task.clone(),
            force: series(&|r| norm(&f, r)),
            speed: series(&|r| norm(&v, r)),
            energy: series(&|r| energy[r]),
            t,
            errors,
            phases,
            limit: scene.program.limits.speed,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        SIZE
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (title, body) = root.split_vertically(34);
        title.draw(&Text::new(
            format!("task `{}`: the run against time", self.task),
            (canvas::MARGIN as i32 + 50, 10),
            canvas::text(17, &BLACK),
        ))?;
        let panels = body.split_evenly((4, 1));
        let t_end = self.t.last().copied().unwrap_or(1.0).max(1e-6);
        let t_start = self.t.first().copied().unwrap_or(0.0).min(t_end);

        // Position error, in mm when it stays under 10 cm.
        let largest = self
            .errors
            .iter()
            .flat_map(|(_, p)| p.iter().map(|(_, e)| *e))
            .fold(0.0, f64::max);
        let (factor, unit) = if largest < 0.1 {
            (1e3, "mm")
        } else {
            (1.0, "m")
        };
        let errors: Vec<Curve> = self
            .errors
            .iter()
            .map(|(n, p)| (n.clone(), p.iter().map(|&(t, e)| (t, e * factor)).collect()))
            .collect();
        let no_valley = errors.is_empty();
        panel(
            &panels[0],
            &format!("position error ({unit})"),
            (t_start, t_end),
            &errors,
            &[],
            &self.phases,
            true,
        )?;
        if no_valley {
            panels[0].draw(&Text::new(
                "no valley in the phases shown",
                (120, 40),
                canvas::text(13, &BLACK),
            ))?;
        }
        panel(
            &panels[1],
            "interface force |F_int| (N)",
            (t_start, t_end),
            &[("|F_int|".to_string(), self.force.clone())],
            &[],
            &self.phases,
            false,
        )?;
        let mut bounds: Vec<(String, f64, f64, f64)> = self
            .phases
            .iter()
            .filter_map(|(name, start, end, bound)| {
                bound.map(|b| (format!("compiler's bound ({name})"), *start, *end, b))
            })
            .collect();
        if let Some(limit) = self.limit {
            bounds.push(("declared limit".to_string(), t_start, t_end, limit));
        }
        panel(
            &panels[2],
            "speed |v| (m/s)",
            (t_start, t_end),
            &[("|v|".to_string(), self.speed.clone())],
            &bounds,
            &self.phases,
            false,
        )?;
        panel(
            &panels[3],
            "total energy (J)",
            (t_start, t_end),
            &[("energy".to_string(), self.energy.clone())],
            &[],
            &self.phases,
            false,
        )?;
        Ok(())
    }
}

/// One stacked panel: the curves, horizontal bound lines over their time spans, the
/// phases shaded (and named when `names`), the time axis in s.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    quantity: &str,
    (t0, t1): (f64, f64),
    curves: &[Curve],
    bounds: &[(String, f64, f64, f64)],
    phases: &[(String, f64, f64, Option<f64>)],
    names: bool,
) -> Result<(), DrawError> {
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let data_high = curves
        .iter()
        .flat_map(|(_, p)| p.iter().map(|(_, v)| finite(*v)))
        .fold(0.0, f64::max);
    // The range comes from the data; a bound joins it only when it is near (within
    // twice the data's peak), else it is named in the legend as off the scale, so a
    // 129 m/s bound does not flatten a 2 m/s curve.
    let on_scale = |b: f64| b.is_finite() && b <= 2.0 * data_high.max(1e-12);
    let high = bounds
        .iter()
        .map(|b| b.3)
        .filter(|&b| on_scale(b))
        .fold(data_high, f64::max);
    let low = curves
        .iter()
        .flat_map(|(_, p)| p.iter().map(|(_, v)| finite(*v)))
        .fold(0.0, f64::min);
    // A curve that stays at zero still gets a readable axis.
    let span = if high - low > 1e-12 { high - low } else { 1.0 };
    let (y0, y1) = (low - 0.02 * span, high + 0.12 * span);
    let mut chart = ChartBuilder::on(area)
        .margin(canvas::MARGIN)
        .x_label_area_size(34)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12))
        .x_desc("t (s)")
        .y_desc(quantity)
        .x_label_formatter(&canvas::tick)
        .y_label_formatter(&canvas::tick)
        .label_style(canvas::text(12, &BLACK))
        .axis_desc_style(canvas::text(13, &BLACK))
        .draw()?;
    for (i, (name, start, end, _)) in phases.iter().enumerate() {
        let shade = if i % 2 == 0 {
            RGBColor(120, 140, 200).mix(0.10)
        } else {
            RGBColor(200, 160, 90).mix(0.12)
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(*start, y0), (*end, y1)],
            shade.filled(),
        )))?;
        if names {
            chart.draw_series(std::iter::once(Text::new(
                format!("phase `{name}`"),
                (*start + 0.01 * (t1 - t0), y1 - 0.02 * (y1 - y0)),
                canvas::text(12, &BLACK),
            )))?;
        }
    }
    for (i, (name, points)) in curves.iter().enumerate() {
        let style = CURVES[i % CURVES.len()].stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), style))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
    }
    for (name, start, end, value) in bounds {
        let colour = if name.starts_with("declared") {
            canvas::WALL
        } else {
            canvas::PATH
        };
        let style = colour.stroke_width(2);
        let text = format!("{name}: {}", crate::number::quantity(*value, "m/s"));
        if on_scale(*value) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(*start, *value), (*end, *value)],
                    style,
                )))?
                .label(text)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        } else {
            // Off the scale: named in the legend with an upward arrow, no line.
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?
                .label(format!("{text} (off the scale ↑)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x + 9, y + 5), (x + 9, y - 5)], style)
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(canvas::text(12, &BLACK))
        .draw()?;
    Ok(())
}
