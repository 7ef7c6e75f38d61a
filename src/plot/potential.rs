//! `imp plot --kind potential`: isopotential contour maps of the summed elastic
//! potential of each phase (the paper's Fig. 3), at rest (v = 0) and at t = 0.
//!
//! The potential is sampled on a grid over the view; the `contour` crate's marching
//! squares give the level sets. Filled levels are painted from the lowest up, each as
//! the region above its level with the holes cut out (joined to the outline by a
//! zero-width slit, so a plain polygon fill leaves them empty); contour lines are drawn
//! over them. Valley targets and hill centres are marked and named; the arm's reach
//! and the walls are drawn; `--arrows` adds the force field −∇U.

use imp_runtime::field::FieldState;
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Failure;
use super::canvas::{self, DrawError};
use super::geometry::{Bounds, Point};
use super::scene::{Plane, Region, Scene};

/// Filled levels per panel.
const LEVELS: usize = 12;
/// Grid cells along the longer side of the view.
const CELLS: usize = 140;
/// Arrows along the longer side of the view.
const ARROWS: usize = 16;
/// One panel's map, px.
const MAP: (u32, u32) = (620, 580);
/// The colour bar beside each map, px.
const BAR: u32 = 110;

/// One phase's map.
pub struct Panel {
    pub phase: String,
    pub view: Bounds,
    /// The levels, J: `levels[0]` is the minimum, `levels[LEVELS]` the maximum.
    pub levels: Vec<f64>,
    /// For each level above the lowest: the region above it, as fillable outlines.
    pub fills: Vec<Vec<Vec<Point>>>,
    /// For each inner level: its contour lines.
    pub lines: Vec<Vec<Vec<Point>>>,
    /// Valley targets at t = 0 and, for moving targets, their paths.
    pub valleys: Vec<(String, Point, Vec<Point>)>,
    pub hills: Vec<Region>,
    pub walls: Vec<Region>,
    pub reach: Option<(Point, f64, f64)>,
    pub base: Point,
    /// Force arrows (tail, head), m.
    pub arrows: Vec<(Point, Point)>,
    /// The slice's out-of-plane coordinate (3-D tasks), m.
    pub slice: Option<f64>,
    /// Set when the phase has no elastic field to draw.
    pub flat: bool,
}

/// The whole figure: one panel per phase.
pub struct Figure {
    pub panels: Vec<Panel>,
    plane: Plane,
}

impl Figure {
    /// Samples and contours the potential of each of `phases`.
    pub fn new(
        scene: &Scene,
        phases: &[usize],
        slice_z: Option<f64>,
        arrows: bool,
        view: Option<Bounds>,
    ) -> Result<Self, Failure> {
        let (width, height) = canvas::plot_area(MAP);
        // `--view`, else the task's features, else the arm's workspace.
        let view = view
            .or_else(|| scene.feature_view(phases))
            .unwrap_or_else(|| scene.workspace_view())
            .with_aspect(width, height);
        let invaders = scene.invaders_at(0.0);
        let panels = phases
            .iter()
            .map(|&k| panel(scene, k, view, slice_z, arrows, &invaders))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            panels,
            plane: scene.plane,
        })
    }

    /// Columns and rows of the panel grid: as square as the panels allow, so many
    /// phases make a block, not a strip.
    pub fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let columns = (n as f64).sqrt().ceil() as usize;
        (columns, n.div_ceil(columns))
    }

    pub fn size(&self) -> (u32, u32) {
        let (columns, rows) = self.grid();
        ((MAP.0 + BAR) * columns as u32, MAP.1 * rows as u32)
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (columns, rows) = self.grid();
        let areas = root.split_evenly((rows, columns));
        for (panel, area) in self.panels.iter().zip(&areas) {
            let (map, bar) = area.split_horizontally(MAP.0);
            draw_map(panel, &map, self.plane)?;
            draw_bar(panel, &bar)?;
        }
        Ok(())
    }
}

/// Samples the potential of phase `k` over `view` and extracts its levels.
fn panel(
    scene: &Scene,
    k: usize,
    view: Bounds,
    slice_z: Option<f64>,
    arrows: bool,
    invaders: &[Vector3<f64>],
) -> Result<Panel, Failure> {
    let fields = &scene.fields[k];
    let phase = &scene.program.phases[k];
    let (_, _, out) = scene.plane.axes();
    // A 3-D task is cut at the first valley's target (or the reach centre).
    let slice = (scene.program.space == 3).then(|| {
        slice_z.unwrap_or_else(|| {
            fields
                .valleys()
                .next()
                .map_or(scene.reach().center[out], |(_, v)| v.target_at(0.0).0[out])
        })
    });
    let at = |p: Point| scene.unproject(p, slice.unwrap_or(0.0));
    let state = |x: Vector3<f64>| FieldState {
        phase_time: 0.0,
        x,
        v: Vector3::zeros(),
        invaders,
    };

    // Sample at cell centres: the contour crate puts value (i, j) at (i + ½, j + ½).
    let long = view.width().max(view.height());
    let step = long / CELLS as f64;
    let nx = ((view.width() / step).round() as usize).max(2);
    let ny = ((view.height() / step).round() as usize).max(2);
    let (sx, sy) = (view.width() / nx as f64, view.height() / ny as f64);
    let mut values = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let p = (
                view.x0 + (i as f64 + 0.5) * sx,
                view.y0 + (j as f64 + 0.5) * sy,
            );
            values.push(fields.task_potential(&state(at(p))));
        }
    }
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let flat = finite.is_empty() || hi - lo <= 1e-12 * hi.abs().max(1e-9);
    let (lo, hi) = if flat {
        let v = if lo.is_finite() { lo } else { 0.0 };
        (v, v + 1.0)
    } else {
        (lo, hi)
    };
    // Points the fields cannot evaluate count as the top level.
    for v in &mut values {
        if !v.is_finite() {
            *v = hi;
        }
    }
    // Levels spaced as squares: a quadratic valley's contours come out evenly spaced,
    // as in Fig. 3a, and the low ground near targets gets the most lines.
    let levels: Vec<f64> = (0..=LEVELS)
        .map(|i| lo + (hi - lo) * (i as f64 / LEVELS as f64).powi(2))
        .collect();

    let builder = contour::ContourBuilder::new(nx, ny, true)
        .x_origin(view.x0)
        .y_origin(view.y0)
        .x_step(sx)
        .y_step(sy);
    let inner = &levels[1..LEVELS];
    let (fills, lines) = if flat {
        (Vec::new(), Vec::new())
    } else {
        let regions = builder
            .contours(&values, inner)
            .map_err(|e| Failure::Task(format!("cannot contour the potential: {e:?}")))?;
        let fills = regions
            .iter()
            .map(|c| {
                c.geometry()
                    .0
                    .iter()
                    .map(|polygon| {
                        let ring = |r: &[contour::Pt]| r.iter().map(|c| (c.x, c.y)).collect();
                        slit_outline(
                            ring(&polygon.exterior().0),
                            polygon.interiors().iter().map(|h| ring(&h.0)).collect(),
                        )
                    })
                    .collect()
            })
            .collect();
        let isolines = builder
            .lines(&values, inner)
            .map_err(|e| Failure::Task(format!("cannot contour the potential: {e:?}")))?;
        let lines = isolines
            .iter()
            .map(|l| {
                l.geometry()
                    .0
                    .iter()
                    .map(|ls| ls.0.iter().map(|c| (c.x, c.y)).collect())
                    .collect()
            })
            .collect();
        (fills, lines)
    };

    let duration = phase.duration.unwrap_or(scene.program.world.duration);
    let valleys = fields
        .valleys()
        .map(|(name, v)| {
            let path = if v.is_moving() {
                (0..=120)
                    .map(|i| scene.project(&v.target_at(duration * i as f64 / 120.0).0))
                    .collect()
            } else {
                Vec::new()
            };
            (name.to_string(), scene.project(&v.target_at(0.0).0), path)
        })
        .collect();
    let arrows = if arrows {
        force_arrows(scene, fields, &view, &at, invaders)
    } else {
        Vec::new()
    };
    Ok(Panel {
        phase: phase.name.clone(),
        view,
        levels,
        fills,
        lines,
        valleys,
        hills: scene.hill_regions(&[k], invaders, &view, slice, true),
        walls: scene.wall_regions(&view, slice),
        reach: scene.reach_in_plane(slice),
        base: scene.project(&scene.arm.base),
        arrows,
        slice,
        flat,
    })
}

/// A polygon with holes as one outline: the exterior, then each hole entered and left
/// along a zero-width slit from the exterior's first point. The holes wind the other
/// way, so a non-zero (or even-odd) fill leaves them empty.
fn slit_outline(exterior: Vec<Point>, holes: Vec<Vec<Point>>) -> Vec<Point> {
    let Some(&start) = exterior.first() else {
        return exterior;
    };
    let mut outline = exterior;
    for hole in holes {
        if let Some(&first) = hole.first() {
            outline.extend(hole);
            outline.push(first);
            outline.push(start);
        }
    }
    outline
}

/// The force −∇U at rest over a coarse grid, scaled by √|F| so that weak and strong
/// regions both show: the longest arrow is 0.8 of a grid cell.
fn force_arrows(
    scene: &Scene,
    fields: &imp_runtime::field::FieldSet,
    view: &Bounds,
    at: &dyn Fn(Point) -> Vector3<f64>,
    invaders: &[Vector3<f64>],
) -> Vec<(Point, Point)> {
    let (a, b, _) = scene.plane.axes();
    let cell = view.width().max(view.height()) / ARROWS as f64;
    let nx = (view.width() / cell).round().max(1.0) as usize;
    let ny = (view.height() / cell).round().max(1.0) as usize;
    let mut samples = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let p = (
                view.x0 + (i as f64 + 0.5) * view.width() / nx as f64,
                view.y0 + (j as f64 + 0.5) * view.height() / ny as f64,
            );
            let force = fields.task_force(&FieldState {
                phase_time: 0.0,
                x: at(p),
                v: Vector3::zeros(),
                invaders,
            });
            samples.push((p, (force[a], force[b])));
        }
    }
    let largest = samples
        .iter()
        .map(|(_, f)| f.0.hypot(f.1))
        .filter(|m| m.is_finite())
        .fold(0.0, f64::max);
    if largest <= 0.0 {
        return Vec::new();
    }
    samples
        .into_iter()
        .filter_map(|(p, f)| {
            let magnitude = f.0.hypot(f.1);
            if !magnitude.is_finite() || magnitude < 1e-6 * largest {
                return None;
            }
            let length = 0.8 * cell * (magnitude / largest).sqrt();
            let (ux, uy) = (f.0 / magnitude, f.1 / magnitude);
            Some((p, (p.0 + length * ux, p.1 + length * uy)))
        })
        .collect()
}

fn draw_map<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
    plane: Plane,
) -> Result<(), DrawError> {
    let (across, up, out) = plane.names();
    let slice = panel.slice.map_or(String::new(), |w| {
        format!(", {out} = {}", imp_compiler::number::quantity(w, "m"))
    });
    let caption = format!(
        "phase `{}`: U({across}, {up}) at v = 0, t = 0{slice}",
        panel.phase
    );
    let view = &panel.view;
    let mut chart = canvas::plane_chart(area, &caption, view, plane)?;

    // Filled levels from the lowest up, then the contour lines.
    let colour = |i: usize| ViridisRGB::get_color((i as f64 + 0.5) / LEVELS as f64);
    canvas::fill(&mut chart, &view.corners(), view, colour(0).filled())?;
    for (i, outlines) in panel.fills.iter().enumerate() {
        let style = colour(i + 1).filled();
        for outline in outlines {
            canvas::fill(&mut chart, outline, view, style)?;
        }
    }
    for lines in &panel.lines {
        for line in lines {
            canvas::stroke(&mut chart, line, view, BLACK.mix(0.55).stroke_width(1))?;
        }
    }

    let mut labels = canvas::Labels::default();
    for wall in &panel.walls {
        canvas::region(&mut chart, wall, view, &canvas::WALL, Some(&mut labels))?;
    }
    canvas::reach(
        &mut chart,
        panel.reach,
        view,
        WHITE.mix(0.8).stroke_width(2),
    )?;
    if view.contains(panel.base) {
        canvas::base(&mut chart, panel.base)?;
    }
    for (tail, head) in &panel.arrows {
        arrow(&mut chart, *tail, *head, view)?;
    }
    for (name, target, path) in &panel.valleys {
        if path.len() > 1 {
            canvas::stroke(&mut chart, path, view, WHITE.mix(0.9).stroke_width(2))?;
        }
        canvas::mark(&mut chart, *target, view, &WHITE)?;
        labels.add(name, *target, view, &WHITE);
    }
    for hill in &panel.hills {
        if let Some(c) = hill.center {
            canvas::mark(&mut chart, c, view, &BLACK)?;
            labels.add(&hill.name, c, view, &BLACK);
        }
    }
    let mut notes = Vec::new();
    if panel.flat {
        notes.push(("no elastic field in this phase".to_string(), WHITE));
    }
    if let Some((_, outer, _)) = panel.reach {
        notes.push((
            format!(
                "dashed: the arm's reach ({})",
                imp_compiler::number::quantity(outer, "m")
            ),
            WHITE,
        ));
    }
    canvas::notes(&mut chart, view, &notes, &mut labels)?;
    labels.draw(&mut chart)?;
    Ok(())
}

/// An arrow from `tail` to `head` with a two-stroke head.
fn arrow<DB: DrawingBackend>(
    chart: &mut canvas::Chart<'_, DB>,
    tail: Point,
    head: Point,
    view: &Bounds,
) -> Result<(), DrawError> {
    let style = WHITE.mix(0.85).stroke_width(1);
    let (dx, dy) = (head.0 - tail.0, head.1 - tail.1);
    let length = dx.hypot(dy);
    canvas::stroke(chart, &[tail, head], view, style)?;
    let barb = 0.35 * length;
    for side in [-1.0f64, 1.0] {
        let angle = dy.atan2(dx) + std::f64::consts::PI - side * 0.45;
        let end = (head.0 + barb * angle.cos(), head.1 + barb * angle.sin());
        canvas::stroke(chart, &[head, end], view, style)?;
    }
    Ok(())
}

/// The colour bar: one swatch of equal height per level, with the level values, J
/// (the levels are not evenly spaced, so the bar is drawn by level, not by value).
fn draw_bar<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawError> {
    let top = canvas::MARGIN + canvas::CAPTION + 14;
    let mut chart = ChartBuilder::on(area)
        .margin_top(top)
        .margin_bottom(canvas::MARGIN + canvas::X_LABELS)
        .margin_left(6)
        .margin_right(4)
        .build_cartesian_2d(0.0..1.0, 0.0..LEVELS as f64)?;
    let colour = |i: usize| ViridisRGB::get_color((i as f64 + 0.5) / LEVELS as f64);
    chart.draw_series((0..LEVELS).map(|i| {
        Rectangle::new(
            [(0.0, i as f64), (0.22, i as f64 + 1.0)],
            colour(i).filled(),
        )
    }))?;
    let style = canvas::text(11, &BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    // One unit for the whole bar, three significant digits (levels are close).
    let scale = imp_compiler::number::Scale::for_values("J", &panel.levels);
    let unit = if panel.flat { "none" } else { scale.unit() };
    chart.draw_series(panel.levels.iter().enumerate().map(|(i, &level)| {
        let value = if panel.flat {
            String::new()
        } else {
            format!("{} {}", scale.number_with(level, 3), scale.unit())
        };
        Text::new(value, (0.28, i as f64), style.clone())
    }))?;
    area.draw(&Text::new(
        format!("U ({unit})"),
        (6, (top - 16) as i32),
        canvas::text(12, &BLACK),
    ))?;
    Ok(())
}
