//! `imp plot --kind timeseries`: a run against time, in stacked panels on one time
//! axis — each valley's position error (in the directions its stiffness constrains:
//! a press's normal, a valley's axes that are not free), each orientation valley's
//! angle from its target (tasks with orientation), the interface force with its
//! components, the speed with the compiler's bound for each phase, the distance to
//! each hill with its radius (and each guard's clearance from the nearest hill), and
//! the total energy. Phases are shaded in every panel and named in a strip above
//! them; legends sit beside the panels, outside the data.

use imp_runtime::field::{FieldState, GuardPoint, Hill};
use imp_runtime::sim::RunResult;
use nalgebra::{Matrix3, Vector3};
use plotters::coord::ReverseCoordTranslate;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Failure;
use super::canvas::{self, DrawError};
use super::scene::Scene;
use imp_compiler::number::Scale;

/// The figure's width, px, and each panel's height.
const WIDTH: u32 = 1200;
const PANEL: u32 = 210;
/// The title, and the strip of phase names under it, px.
const TITLE: u32 = 34;
const STRIP: u32 = 50;
/// The legend column right of the panels, px.
const LEGEND: u32 = 330;
/// The y-label area left of each panel, px.
const Y_AREA: u32 = 70;
/// At most this many points per curve.
const POINTS: usize = 1500;
/// Curve colours (no red: red is the compiler's bound), enough that the seven valleys
/// of a seven-phase task are told apart.
const CURVES: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
];

/// One curve: a name and (t, value) points.
pub type Curve = (String, Vec<(f64, f64)>);

/// A horizontal reference line: its name, the time span it covers (s), its value in
/// its panel's unit, and its colour (red for the compiler's bounds, grey for declared
/// limits and surfaces). A reference that belongs to one curve, such as a hill's
/// radius to the distance from that hill, is dashed in the curve's colour, so that
/// several radii close together are told apart.
pub struct Reference {
    pub name: String,
    pub start: f64,
    pub end: f64,
    pub value: f64,
    pub colour: RGBColor,
    pub dashed: bool,
}

impl Reference {
    fn new(name: String, (start, end): (f64, f64), value: f64, colour: RGBColor) -> Self {
        Self {
            name,
            start,
            end,
            value,
            colour,
            dashed: false,
        }
    }

    /// The reference of the `index`th curve of its panel: dashed, in its colour.
    fn of_curve(name: String, span: (f64, f64), value: f64, index: usize) -> Self {
        Self {
            dashed: true,
            ..Self::new(name, span, value, CURVES[index % CURVES.len()])
        }
    }
}

/// One stacked panel: what it shows, in what unit, with which curves and horizontal
/// reference lines (values in the panel's unit). Panels are drawn in the order of
/// [`Figure::panels`]; a new kind of panel is one more entry there.
pub struct Panel {
    /// The axis title with its unit, e.g. `speed |v| (m/s)`.
    pub quantity: String,
    pub curves: Vec<Curve>,
    pub references: Vec<Reference>,
    /// Said in the legend when the panel has no curve, e.g. "no valley in the phases shown".
    pub empty: Option<String>,
}

/// The whole figure.
pub struct Figure {
    task: String,
    /// Every sample time, s.
    pub t: Vec<f64>,
    /// The panels, top to bottom: position error per valley and phase (in the
    /// directions the valley constrains, see [`Constrained`]), orientation
    /// error per orientation valley and phase (tasks with orientation), interface
    /// force and its components, speed with the compiler's bound for each phase and
    /// the declared limit, distance to each hill with its radius (when there are
    /// hills), total energy.
    pub panels: Vec<Panel>,
    /// Each phase entered: name, start s, end s, the compiler's speed bound m/s.
    pub phases: Vec<(String, f64, f64, Option<f64>)>,
}

/// The scale of a panel's values in SI `unit` (its curves' values and `extra` ones,
/// such as reference lines), from the CLI's one number style: `mm` for errors under
/// 10 cm, `mJ` for small energies (see [`imp_compiler::number::Scale`]).
fn panel_scale(unit: &str, curves: &[Curve], extra: &[f64]) -> Scale {
    let values: Vec<f64> = curves
        .iter()
        .flat_map(|(_, p)| p.iter().map(|(_, e)| *e))
        .chain(extra.iter().copied())
        .collect();
    Scale::for_values(unit, &values)
}

/// A panel of `curves` in SI `unit`, with `references` (in SI too), all written in
/// the panel's scale; `quantity` names it, e.g. `speed |v|`.
fn scaled_panel(
    quantity: &str,
    unit: &str,
    curves: Vec<Curve>,
    references: Vec<Reference>,
    empty: Option<String>,
) -> Panel {
    let values: Vec<f64> = references.iter().map(|r| r.value).collect();
    let scale = panel_scale(unit, &curves, &values);
    let factor = 1.0 / scale.factor();
    Panel {
        quantity: format!("{quantity} ({})", scale.unit()),
        curves: scaled(curves, factor),
        references: references
            .into_iter()
            .map(|r| Reference {
                value: r.value * factor,
                ..r
            })
            .collect(),
        empty,
    }
}

/// The end-point's orientation (world ← end-point) at every row of a trace with
/// orientation columns: the planar end angle `phi` as a turn about z, else the unit
/// quaternion `ow, ox, oy, oz`.
fn orientations(
    column: &dyn Fn(&str) -> Result<Vec<f64>, Failure>,
    space: usize,
) -> Result<Vec<nalgebra::UnitQuaternion<f64>>, Failure> {
    if space == 2 {
        let z = nalgebra::Vector3::z_axis();
        Ok(column("phi")?
            .into_iter()
            .map(|phi| nalgebra::UnitQuaternion::from_axis_angle(&z, phi))
            .collect())
    } else {
        let [w, x, y, z] = ["ow", "ox", "oy", "oz"].map(column);
        let (w, x, y, z) = (w?, x?, y?, z?);
        Ok((0..w.len())
            .map(|r| {
                nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    w[r], x[r], y[r], z[r],
                ))
            })
            .collect())
    }
}

/// The directions a valley's stiffness K constrains (its range; the rest are free):
/// the position error is plotted in these alone, `|P e|` with P the orthogonal
/// projector onto them. A press (K = k n nᵀ) constrains its normal only: the motion
/// across it is the other primitives' (issue 13 §2), so its full distance to the
/// target, which grows as they drag the end-point along, is not its error.
struct Constrained {
    /// P, onto the range of K, world axes.
    projector: Matrix3<f64>,
    /// How the legend says which directions these are: `along (nx, ny)` for one,
    /// `across (fx, fy, fz)` for all but one free direction, `None` when every axis
    /// of the task's space is constrained.
    said: Option<String>,
    /// How many directions are constrained.
    rank: usize,
}

impl Constrained {
    /// The constrained directions of `stiffness` (N/m, world axes) among the first
    /// `space` axes: the eigenvectors whose eigenvalue exceeds 1e-9 of the largest.
    /// `None` when K constrains nothing.
    fn of(stiffness: &Matrix3<f64>, space: usize) -> Option<Self> {
        let mut k = Matrix3::zeros();
        k.view_mut((0, 0), (space, space))
            .copy_from(&stiffness.view((0, 0), (space, space)));
        let eigen = nalgebra::SymmetricEigen::new(k);
        let largest = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
        if largest <= 0.0 {
            return None;
        }
        // The task's axes, split by their eigenvalue (the unused axes of a planar
        // task have zero rows and columns, so their eigenvectors are the z axis).
        let mut stiff = Vec::new();
        let mut free = Vec::new();
        for (i, value) in eigen.eigenvalues.iter().enumerate() {
            let direction: Vector3<f64> = eigen.eigenvectors.column(i).into_owned();
            if direction.rows(space, 3 - space).norm() > 0.5 {
                continue;
            }
            if *value > 1e-9 * largest {
                stiff.push(direction);
            } else {
                free.push(direction);
            }
        }
        let projector = stiff.iter().map(|u| u * u.transpose()).sum();
        let said = match (stiff.as_slice(), free.as_slice()) {
            (_, []) => None,
            ([along], _) => Some(format!("along {}", direction(along, space))),
            (_, [across]) => Some(format!("across {}", direction(across, space))),
            _ => None,
        };
        Some(Self {
            projector,
            said,
            rank: stiff.len(),
        })
    }
}

/// A unit direction as the legend writes it, `(0, 1)`: the task's axes, its sign
/// chosen so that its first component that is not zero is positive (a direction's
/// line, not its sense).
fn direction(u: &Vector3<f64>, space: usize) -> String {
    let first = u
        .iter()
        .take(space)
        .copied()
        .find(|c| c.abs() > 1e-9)
        .unwrap_or(0.0);
    let sign = if first < 0.0 { -1.0 } else { 1.0 };
    let components: Vec<f64> = (0..space).map(|i| sign * u[i]).collect();
    written(&components)
}

/// Components as the legend writes them, each in the one number style to three
/// digits, with no `-0` and no digits that are only rounding noise.
fn written(components: &[f64]) -> String {
    let parts: Vec<String> = components
        .iter()
        .map(|&c| {
            let c = if c.abs() < 1e-9 { 0.0 } else { c };
            imp_compiler::number::number_with(c, 3)
        })
        .collect();
    format!("({})", parts.join(", "))
}

/// Curves with every value multiplied by `factor`.
fn scaled(curves: Vec<Curve>, factor: f64) -> Vec<Curve> {
    curves
        .into_iter()
        .map(|(n, p)| (n, p.into_iter().map(|(t, e)| (t, e * factor)).collect()))
        .collect()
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
        let position = |r: usize| nalgebra::Vector3::from_fn(|i, _| x.get(i).map_or(0.0, |c| c[r]));

        let phases: Vec<(String, f64, f64, Option<f64>)> = result
            .summary
            .phases
            .iter()
            .filter(|p| p.end > p.start)
            .map(|p| (p.name.clone(), p.start, p.end, p.speed_bound))
            .collect();
        let entered = |k: usize| {
            result
                .summary
                .phases
                .get(k)
                .filter(|p| p.end > p.start && k < scene.fields.len())
        };
        let times = &t;
        let in_phase = |start: f64, end: f64| {
            rows.iter()
                .copied()
                .filter(move |&r| times[r] >= start && times[r] <= end)
        };
        let several = result.summary.phases.len() > 1;
        // A curve's label: its primitive, and its phase when the task has several.
        let label = |name: &str, phase: &str| {
            if several {
                format!("{name} ({phase})")
            } else {
                name.to_string()
            }
        };
        let mut errors = Vec::new();
        for &k in chosen {
            let Some(summary) = entered(k) else {
                continue;
            };
            for (name, valley) in scene.fields[k].valleys() {
                // Only the directions the valley's stiffness constrains: a press's
                // normal, a valley's axes that are not free (issue 13 §1–§2).
                let Some(constrained) = Constrained::of(&valley.stiffness, scene.program.space)
                else {
                    continue;
                };
                let points: Vec<(f64, f64)> = in_phase(summary.start, summary.end)
                    .map(|r| {
                        let target = valley.target_at(t[r] - summary.start).0;
                        (
                            t[r],
                            (constrained.projector * (position(r) - target)).norm(),
                        )
                    })
                    .collect();
                if points.is_empty() {
                    continue;
                }
                // A press's one direction is written as its normal, as the source has it.
                let press = scene.program.presses.iter().find(|p| p.primitive == *name);
                let said = match press {
                    Some(press) if constrained.rank == 1 => {
                        Some(format!("along {}", written(&press.direction)))
                    }
                    _ => constrained.said,
                };
                let name = match said {
                    Some(said) => format!("{name} {said}"),
                    None => name.to_string(),
                };
                errors.push((label(&name, &summary.name), points));
            }
        }

        // The angle between the end-point's orientation and each orientation valley's
        // target of the moment (issue 12; `OrientationValley::angle_at`, the summary's
        // angular error), deg, for the valleys of the chosen phases.
        let mut angles = Vec::new();
        if scene.program.has_orientation() {
            let orientation = orientations(&column, scene.program.space)?;
            for &k in chosen {
                let Some(summary) = entered(k) else {
                    continue;
                };
                for (name, valley) in scene.fields[k].orientation_valleys() {
                    let points: Vec<(f64, f64)> = in_phase(summary.start, summary.end)
                        .map(|r| {
                            let angle = valley.angle_at(&orientation[r], t[r] - summary.start);
                            (t[r], angle.to_degrees())
                        })
                        .collect();
                    if points.is_empty() {
                        continue;
                    }
                    angles.push((label(name, &summary.name), points));
                }
            }
        }

        // Distances to every hill of every phase, one curve per hill name; each
        // hill's radius over the phases it is in, dashed in its curve's colour.
        let mut distances: Vec<Curve> = Vec::new();
        let mut radii: Vec<Reference> = Vec::new();
        for k in 0..result.summary.phases.len() {
            let Some(summary) = entered(k) else {
                continue;
            };
            for (name, hill) in scene.fields[k].hills() {
                let points = in_phase(summary.start, summary.end).map(|r| {
                    let invaders = scene.invaders_at(t[r]);
                    let state = FieldState {
                        phase_time: t[r] - summary.start,
                        x: position(r),
                        v: nalgebra::Vector3::zeros(),
                        invaders: &invaders,
                    };
                    (t[r], hill.distance(&state).0)
                });
                let index = match distances.iter().position(|(n, _)| n == name) {
                    Some(index) => {
                        distances[index].1.extend(points);
                        index
                    }
                    None => {
                        distances.push((name.to_string(), points.collect()));
                        distances.len() - 1
                    }
                };
                radii.push(Reference::of_curve(
                    format!("radius of `{name}`"),
                    (summary.start, summary.end),
                    hill.radius,
                    index,
                ));
            }
        }

        // Each guard's clearance from the nearest hill of every phase with hills, as
        // the run's summary measures it (`GuardPoint::clearance`: from the guard
        // sphere's surface, so the hills' radii above are where their push begins).
        if !scene.program.guards.is_empty() {
            let samples = super::trajectory::Samples::of(scene, result)?;
            let chain = &scene.arm.chain;
            let mut ws = imp_runtime::robot::Workspace::new(chain);
            for program_guard in &scene.program.guards {
                let guard = GuardPoint::new(program_guard);
                let mut points = Vec::new();
                for k in 0..result.summary.phases.len() {
                    let Some(summary) = entered(k) else {
                        continue;
                    };
                    let hills: Vec<&Hill> = scene.fields[k].hills().map(|(_, h)| h).collect();
                    if hills.is_empty() {
                        continue;
                    }
                    for r in in_phase(summary.start, summary.end) {
                        let Some(q) = samples.q.get(r) else {
                            continue;
                        };
                        let Ok(centre) = imp_runtime::robot::body_point(
                            chain,
                            &mut ws,
                            q,
                            guard.body,
                            &guard.offset,
                        ) else {
                            continue;
                        };
                        let invaders = scene.invaders_at(t[r]);
                        let state = FieldState {
                            phase_time: t[r] - summary.start,
                            x: scene.arm.base + centre,
                            v: nalgebra::Vector3::zeros(),
                            invaders: &invaders,
                        };
                        let clearance = hills
                            .iter()
                            .map(|h| guard.clearance(h, &state))
                            .fold(f64::INFINITY, f64::min);
                        points.push((t[r], clearance));
                    }
                }
                if !points.is_empty() {
                    distances.push((format!("guard `{}`", guard.name), points));
                }
            }
        }

        let mut force = vec![("|F_int|".to_string(), series(&|r| norm(&f, r)))];
        for (i, axis) in axes.iter().enumerate() {
            force.push((format!("F_{axis}"), series(&|r| f[i][r])));
        }
        let (t_start, t_end) = (
            t.first().copied().unwrap_or(0.0),
            t.last().copied().unwrap_or(0.0),
        );

        // Every panel in the scale its own values call for, from the one number style.
        let mut panels = vec![
            scaled_panel(
                "position error",
                "m",
                errors,
                Vec::new(),
                Some("no valley in the phases shown".to_string()),
            ),
            scaled_panel("interface force", "N", force, Vec::new(), None),
        ];
        if !angles.is_empty() {
            panels.insert(
                1,
                scaled_panel("orientation error", "deg", angles, Vec::new(), None),
            );
        }
        let mut bounds: Vec<Reference> = phases
            .iter()
            .filter_map(|(name, start, end, bound)| {
                bound.map(|b| {
                    Reference::new(
                        format!("compiler's bound ({name})"),
                        (*start, *end),
                        b,
                        canvas::PATH,
                    )
                })
            })
            .collect();
        if let Some(limit) = scene.program.limits.speed {
            bounds.push(Reference::new(
                "declared limit".to_string(),
                (t_start, t_end),
                limit,
                canvas::WALL,
            ));
        }
        // The speed's scale follows the curve alone: a far bound is named off scale,
        // and must not turn the axis into km/s.
        let speed = vec![("|v|".to_string(), series(&|r| norm(&v, r)))];
        let scale = panel_scale("m/s", &speed, &[]);
        let factor = 1.0 / scale.factor();
        panels.push(Panel {
            quantity: format!("speed |v| ({})", scale.unit()),
            curves: scaled(speed, factor),
            references: bounds
                .into_iter()
                .map(|r| Reference {
                    value: r.value * factor,
                    ..r
                })
                .collect(),
            empty: None,
        });
        if !distances.is_empty() {
            radii.push(Reference::new(
                "hill surface (core)".to_string(),
                (t_start, t_end),
                0.0,
                canvas::WALL,
            ));
            panels.push(scaled_panel(
                "distance to hills",
                "m",
                distances,
                radii,
                None,
            ));
        }
        panels.push(scaled_panel(
            "total energy",
            "J",
            vec![("energy".to_string(), series(&|r| energy[r]))],
            Vec::new(),
            None,
        ));
        Ok(Self {
            task: scene.program.task.clone(),
            t,
            panels,
            phases,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        let panels = u32::try_from(self.panels.len().max(1)).unwrap_or(u32::MAX);
        (WIDTH, TITLE + STRIP + PANEL.saturating_mul(panels))
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (title, body) = root.split_vertically(TITLE);
        title.draw(&Text::new(
            format!("task `{}`: the run against time", self.task),
            (canvas::MARGIN as i32 + 50, 10),
            canvas::text(17, &BLACK),
        ))?;
        let (strip, body) = body.split_vertically(STRIP);
        let areas = body.split_evenly((self.panels.len().max(1), 1));
        let t_end = self.t.last().copied().unwrap_or(1.0).max(1e-6);
        let t_start = self.t.first().copied().unwrap_or(0.0).min(t_end);
        let span = (t_start, t_end);
        phase_strip(&strip, span, &self.phases)?;
        for (panel, area) in self.panels.iter().zip(&areas) {
            draw_panel(area, panel, span, &self.phases)?;
        }
        Ok(())
    }
}

/// The time chart of an area, with the layout every panel shares (so the phase strip
/// lines up with the panels).
fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    (t0, t1): (f64, f64),
    (y0, y1): (f64, f64),
    x_labels: u32,
) -> Result<canvas::Chart<'a, DB>, DrawError> {
    Ok(ChartBuilder::on(area)
        .margin(canvas::MARGIN)
        .margin_right(canvas::MARGIN + LEGEND)
        .x_label_area_size(x_labels)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(t0..t1, y0..y1)?)
}

/// The phases' names above the panels, each at its phase's start, on the first of
/// three rows where it overlaps no other name; one that fits nowhere is written by its
/// number, or left out.
fn phase_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    span: (f64, f64),
    phases: &[(String, f64, f64, Option<f64>)],
) -> Result<(), DrawError> {
    let mut chart = time_chart(area, span, (0.0, 1.0), 0)?;
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let right = f64::from(xs.end);
    let row_height = 14.0;
    let mut rows: Vec<f64> = vec![f64::NEG_INFINITY; 3];
    let spec = chart.as_coord_spec().clone();
    let mut placed = Vec::new();
    for (i, (name, start, _, _)) in phases.iter().enumerate() {
        let (x, _) = chart.backend_coord(&(*start, 0.0));
        let x = f64::from(x) + 2.0;
        let candidates = [
            format!("phase `{name}`"),
            format!("`{name}`"),
            format!("{}", i + 1),
        ];
        let choice = candidates.iter().find_map(|text| {
            let (w, _) = canvas::text_box(text, 12);
            rows.iter()
                .position(|&end| x > end + 6.0 && x + w <= right)
                .map(|row| (text.clone(), row, w))
        });
        if let Some((text, row, w)) = choice {
            rows[row] = x + w;
            let y = f64::from(ys.start) + row as f64 * row_height;
            placed.push((text, x, y));
        }
    }
    for (text, x, y) in placed {
        if let Some(at) = spec.reverse_translate((x.round() as i32, y.round() as i32)) {
            chart.draw_series(std::iter::once(Text::new(
                text,
                at,
                canvas::text(12, &BLACK).pos(Pos::new(HPos::Left, VPos::Top)),
            )))?;
        }
    }
    // Tick marks at each phase's start, down to the first panel.
    for (_, start, _, _) in phases {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(*start, 0.0), (*start, 1.0)],
            BLACK.mix(0.3).stroke_width(1),
        )))?;
    }
    Ok(())
}

/// One stacked panel: the curves, horizontal reference lines over their time spans,
/// the phases shaded, the time axis in s, and the legend beside it.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (t0, t1): (f64, f64),
    phases: &[(String, f64, f64, Option<f64>)],
) -> Result<(), DrawError> {
    let (quantity, curves, references) = (&panel.quantity, &panel.curves, &panel.references);
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let values = || {
        curves
            .iter()
            .flat_map(|(_, p)| p.iter().map(|(_, v)| finite(*v)))
    };
    let data_high = values().fold(0.0, f64::max);
    let data_low = values().fold(0.0, f64::min);
    // The range comes from the data; a reference joins it only when it is near (within
    // twice the data's spread), else it is named in the legend as off the scale, so a
    // 129 m/s bound does not flatten a 2 m/s curve.
    let spread = (data_high - data_low).max(1e-12);
    let on_scale = |b: f64| b.is_finite() && b <= data_high + spread && b >= data_low - spread;
    let high = references
        .iter()
        .map(|b| b.value)
        .filter(|&b| on_scale(b))
        .fold(data_high, f64::max);
    let low = references
        .iter()
        .map(|b| b.value)
        .filter(|&b| on_scale(b))
        .fold(data_low, f64::min);
    // A curve that stays at zero still gets a readable axis.
    let span = if high - low > 1e-12 { high - low } else { 1.0 };
    let (y0, y1) = (low - 0.04 * span, high + 0.06 * span);
    let mut chart = time_chart(area, (t0, t1), (y0, y1), 34)?;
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
    for (i, (_, start, end, _)) in phases.iter().enumerate() {
        let shade = if i % 2 == 0 {
            RGBColor(120, 140, 200).mix(0.10)
        } else {
            RGBColor(200, 160, 90).mix(0.12)
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [(*start, y0), (*end, y1)],
            shade.filled(),
        )))?;
    }
    // The legend: each entry's text, style and mark.
    let mut legend: Vec<(String, ShapeStyle, Mark)> = Vec::new();
    for (i, (name, points)) in curves.iter().enumerate() {
        let style = CURVES[i % CURVES.len()].stroke_width(2);
        let clipped = points.iter().map(|&(t, v)| (t, v.clamp(y0, y1)));
        chart.draw_series(LineSeries::new(clipped, style))?;
        legend.push((name.clone(), style, Mark::Line));
    }
    if curves.is_empty()
        && let Some(note) = &panel.empty
    {
        legend.push((note.clone(), BLACK.stroke_width(1), Mark::None));
    }
    // The panel's unit is the one in its axis title, e.g. `speed |v| (m/s)`.
    let unit = quantity
        .rsplit_once('(')
        .and_then(|(_, u)| u.strip_suffix(')'))
        .unwrap_or("");
    for (i, reference) in references.iter().enumerate() {
        let style = reference.colour.stroke_width(2);
        let value = format!("{} {unit}", imp_compiler::number::number(reference.value));
        // The same reference over several phases is named once.
        let first = !references[..i].iter().any(|r| r.name == reference.name);
        let line = if reference.dashed {
            Mark::Dashed
        } else {
            Mark::Line
        };
        if on_scale(reference.value) {
            let ends = [
                (reference.start, reference.value),
                (reference.end, reference.value),
            ];
            if reference.dashed {
                chart.draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                    ends, 8, 5, style,
                )))?;
            } else {
                chart.draw_series(std::iter::once(PathElement::new(ends.to_vec(), style)))?;
            }
            if first {
                legend.push((format!("{}: {value}", reference.name), style, line));
            }
        } else if first {
            legend.push((
                format!("{}: {value}, off scale", reference.name),
                style,
                Mark::Tick,
            ));
        }
    }
    // The legend, beside the plotting area: a short line (or a tick for what is off
    // the scale) and the name; what does not fit in the panel's height is counted.
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let (origin_x, origin_y) = area.get_base_pixel();
    let left = xs.end - origin_x + 12;
    let top = ys.start - origin_y;
    let rows = ((ys.end - ys.start) / 16).max(1) as usize;
    let shown = if legend.len() > rows {
        rows - 1
    } else {
        legend.len()
    };
    for (i, (name, style, mark)) in legend.iter().take(shown).enumerate() {
        let y = top + 8 + 16 * i as i32;
        match mark {
            Mark::Line => area.draw(&PathElement::new(vec![(left, y), (left + 18, y)], *style))?,
            Mark::Dashed => {
                for x in [left, left + 12] {
                    area.draw(&PathElement::new(vec![(x, y), (x + 6, y)], *style))?;
                }
            }
            Mark::Tick => {
                area.draw(&PathElement::new(
                    vec![(left + 9, y - 5), (left + 9, y + 5)],
                    *style,
                ))?;
            }
            Mark::None => {}
        }
        area.draw(&Text::new(
            name.clone(),
            (left + 24, y),
            canvas::text(12, &BLACK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    if shown < legend.len() {
        area.draw(&Text::new(
            format!("and {} more", legend.len() - shown),
            (left + 24, top + 8 + 16 * shown as i32),
            canvas::text(12, &BLACK).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// How a legend entry is marked: a short line for a drawn curve or reference, two
/// dashes for a dashed reference, a tick for a reference off the scale, nothing for a
/// note.
#[derive(Clone, Copy)]
enum Mark {
    Line,
    Dashed,
    Tick,
    None,
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::sim::RunOptions;

    /// The wiping example's figure, run to its end with a trace.
    fn wiping() -> (imp_runtime::program::Program, RunResult) {
        let source = include_str!("../../examples/wiping.imp");
        let compiled = imp_compiler::compile(source, "wiping.imp", &crate::FsFiles);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        let program = compiled.programs.into_iter().next().expect("one task");
        let options = RunOptions {
            duration: None,
            dt: None,
            seed: None,
            trace: true,
            trace_every: 1,
            urdf: None,
            max_steps: None,
        };
        let result = imp_runtime::sim::run(&program, &options).expect("the run");
        (program, result)
    }

    #[test]
    fn a_press_error_is_along_its_normal_and_stays_at_its_depth_while_sliding() {
        let (program, result) = wiping();
        let scene = Scene::new(&program, None, None).expect("scene");
        let phases: Vec<usize> = (0..program.phases.len()).collect();
        let figure = Figure::new(&scene, &result, &phases).expect("figure");
        let panel = &figure.panels[0];
        assert_eq!(panel.quantity, "position error (mm)");
        let names: Vec<&str> = panel.curves.iter().map(|(n, _)| n.as_str()).collect();
        // The press constrains the table's normal, the drag valleys the table's
        // direction (they are free along the normal).
        for wanted in [
            "down along (0, -1) (touch)",
            "down along (0, -1) (drag)",
            "hold along (1, 0) (touch)",
            "slide along (1, 0) (drag)",
        ] {
            assert!(names.contains(&wanted), "{wanted}: {names:?}");
        }
        // The example's numbers: the press asks for F = 10 N at k = 2 kN/m, so its
        // target lies F/k = 5 mm below the table; the table is a spring of
        // k_w = 100 kN/m. In series, the end-point sinks p = k d / (k + k_w) into the
        // table and stays e = d − p = d k_w / (k + k_w) = 4.902 mm from the target
        // along the normal, whatever the drag does along the table.
        let (force, k, k_wall) = (10.0, 2000.0, 100e3);
        let depth = force / k;
        let expected = depth * k_wall / (k + k_wall);
        // Issue 13 §8 holds the contact force to ±0.5 N after the first 0.5 s of
        // contact, which is ±0.5 N / k = 0.25 mm of the press's error.
        let band = 0.5 / k;
        let (_, drag) = panel
            .curves
            .iter()
            .find(|(n, _)| n == "down along (0, -1) (drag)")
            .expect("the drag curve");
        let (start, end) = (drag[0].0, drag[drag.len() - 1].0);
        assert!(end - start > 1.9, "the drag lasts its 2 s: {start} … {end}");
        for (t, e_mm) in drag {
            let e = e_mm / 1000.0;
            assert!(
                (e - expected).abs() < band,
                "t = {t} s: the press's error {e} m, not {expected} ± {band} m"
            );
        }
        // The full distance to the press's target grows with the drag (0.2 m along
        // the table over the phase): the plotted error is not that distance.
        let x_end = result
            .trace
            .as_ref()
            .expect("trace")
            .column("x")
            .expect("x")
            .last()
            .expect("x");
        assert!(x_end - 0.4 > 0.15, "the end-point slid to x = {x_end} m");
    }

    #[test]
    fn constrained_directions_are_the_range_of_the_stiffness() {
        // Full rank: the whole error, nothing said.
        let full = Constrained::of(&Matrix3::from_diagonal(&Vector3::new(300.0, 500.0, 0.0)), 2)
            .expect("constrained");
        assert_eq!(full.said, None);
        assert!(
            (full.projector - Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0))).norm() < 1e-12
        );
        // A press along (0.6, -0.8): K = k n nᵀ.
        let n = Vector3::new(0.6, -0.8, 0.0);
        let press = Constrained::of(&(2000.0 * n * n.transpose()), 2).expect("constrained");
        assert_eq!(press.said.as_deref(), Some("along (0.6, -0.8)"));
        let e = Vector3::new(0.3, 0.1, 0.0);
        assert!(((press.projector * e).norm() - n.dot(&e).abs()).abs() < 1e-12);
        // Three axes, one free: across the free one.
        let free_z = Constrained::of(&Matrix3::from_diagonal(&Vector3::new(400.0, 400.0, 0.0)), 3)
            .expect("constrained");
        assert_eq!(free_z.said.as_deref(), Some("across (0, 0, 1)"));
        // Nothing constrained: no curve.
        assert!(Constrained::of(&Matrix3::zeros(), 3).is_none());
    }
}
