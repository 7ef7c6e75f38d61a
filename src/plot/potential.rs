//! `imp plot --kind potential`: isopotential contour maps of the summed elastic
//! potential of each phase (the paper's Fig. 3), at rest (v = 0) and at t = 0.
//!
//! The potential is sampled on a grid over the view; the `contour` crate's marching
//! squares give the level sets. Filled levels are painted from the lowest up, each as
//! the region above its level with the holes cut out (joined to the outline by a
//! zero-width slit, so a plain polygon fill leaves them empty); contour lines are drawn
//! over them. Valley targets and hill centres are marked and named; each hill's
//! reach and body are outlined (level sets of the runtime's own distance, so every
//! shape is cut as the controller sees it); the arm's reach and the walls are drawn;
//! `--arrows` adds the force field −∇U.
//!
//! A 3-D task is cut at the goal's height; a bounded hill that slice misses gets a
//! panel of its own at its height, and every hill a panel does not cut is named in
//! its legend, so no obstacle is hidden.

use imp_runtime::field::{FieldState, Hill, HillShape};
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Failure;
use super::canvas::{self, DrawError};
use super::geometry::{self, Bounds, Point};
use super::scene::{Plane, Region, Scene};

/// Filled levels per panel.
const LEVELS: usize = 12;
/// Grid cells along the longer side of the view.
const CELLS: usize = 140;
/// Arrows along the longer side of the view.
const ARROWS: usize = 16;
/// One panel's map, px.
const MAP: (u32, u32) = (620, 634);
/// Rows of the legend below each map: the reach, a flat phase, hills off the slice.
const LEGEND_ROWS: u32 = 3;
/// The colour bar beside each map, px.
const BAR: u32 = 110;

/// Polylines of the plot plane, m.
type Lines = Vec<Vec<Point>>;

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
    /// The hills this panel's slice was added for (they miss the goal's slice).
    pub through: Vec<String>,
    /// Each hill's outlines in the slice: where its field ends (d = radius) and its
    /// body (d = 0), m.
    pub sections: Vec<(Lines, Lines)>,
    /// The hills the slice does not cut, with where they are along the axis out of
    /// the page (for the legend).
    pub missed: Vec<String>,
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
        let (width, height) = canvas::plot_area(MAP, LEGEND_ROWS);
        // `--view`, else the task's features, else the arm's workspace.
        let view = view
            .or_else(|| scene.feature_view(phases))
            .unwrap_or_else(|| scene.workspace_view())
            .with_aspect(width, height);
        let invaders = scene.invaders_at(0.0);
        let mut panels = Vec::new();
        for &k in phases {
            for (slice, through) in slices(scene, k, slice_z, &invaders) {
                panels.push(panel(scene, k, view, slice, through, arrows, &invaders)?);
            }
        }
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

/// Where along the axis out of the page a hill's field reaches, m: `None` for a
/// half-space (unbounded).
fn out_extent(scene: &Scene, hill: &Hill, invaders: &[Vector3<f64>]) -> Option<(f64, f64)> {
    let (_, _, out) = scene.plane.axes();
    let r = hill.radius;
    match &hill.shape {
        HillShape::Sphere {
            center,
            invader,
            core,
        } => {
            let c = invader
                .and_then(|i| invaders.get(i).copied())
                .unwrap_or(*center);
            Some((c[out] - core - r, c[out] + core + r))
        }
        HillShape::Segment { from, to } => {
            Some((from[out].min(to[out]) - r, from[out].max(to[out]) + r))
        }
        HillShape::Box { center, half_size } => Some((
            center[out] - half_size[out] - r,
            center[out] + half_size[out] + r,
        )),
        HillShape::HalfSpace { .. } => None,
    }
}

/// The slices phase `k` is drawn at, each with the hills it was added for: for a
/// planar task none (one map); with `--slice-z`, that one; else the goal's height
/// (the first valley's target at t = 0, or the reach centre), then one more at the
/// middle of each bounded hill that no slice so far cuts, shared by the hills it cuts.
fn slices(
    scene: &Scene,
    k: usize,
    slice_z: Option<f64>,
    invaders: &[Vector3<f64>],
) -> Vec<(Option<f64>, Vec<String>)> {
    if scene.program.space != 3 {
        return vec![(None, Vec::new())];
    }
    if let Some(z) = slice_z {
        return vec![(Some(z), Vec::new())];
    }
    let fields = &scene.fields[k];
    let (_, _, out) = scene.plane.axes();
    let goal = fields
        .valleys()
        .next()
        .map_or(scene.reach().center[out], |(_, v)| v.target_at(0.0).0[out]);
    let mut chosen: Vec<(Option<f64>, Vec<String>)> = vec![(Some(goal), Vec::new())];
    let cuts = |z: f64, (lo, hi): (f64, f64)| lo < z && z < hi;
    for (name, hill) in fields.hills() {
        let Some(extent) = out_extent(scene, hill, invaders) else {
            continue;
        };
        let cut = chosen
            .iter()
            .any(|(z, _)| z.is_some_and(|z| cuts(z, extent)));
        if !cut {
            let middle = (extent.0 + extent.1) / 2.0;
            chosen.push((Some(middle), vec![name.to_string()]));
        }
    }
    // A later slice may cut hills an earlier extra slice was made for: name them all.
    for (slice, names) in chosen.iter_mut().skip(1) {
        let Some(z) = *slice else { continue };
        *names = fields
            .hills()
            .filter(|(_, h)| out_extent(scene, h, invaders).is_some_and(|e| cuts(z, e)))
            .filter(|(_, h)| out_extent(scene, h, invaders).is_some_and(|e| !cuts(goal, e)))
            .map(|(n, _)| n.to_string())
            .collect();
    }
    chosen
}

/// Isolines with the pieces that run along the grid's frame removed: marching
/// squares close a level set at the edge of the samples, which is no contour of
/// the field (a hill whose distance exceeds its radius everywhere came out as a
/// frame around the map).
fn off_frame(lines: Vec<Vec<Point>>, view: &Bounds, cell: (f64, f64)) -> Vec<Vec<Point>> {
    let (mx, my) = (0.51 * cell.0, 0.51 * cell.1);
    let inside = |p: &Point| {
        p.0 > view.x0 + mx && p.0 < view.x1 - mx && p.1 > view.y0 + my && p.1 < view.y1 - my
    };
    let mut out = Vec::new();
    for line in lines {
        let mut run: Vec<Point> = Vec::new();
        for p in line {
            if inside(&p) {
                run.push(p);
            } else if run.len() > 1 {
                out.push(std::mem::take(&mut run));
            } else {
                run.clear();
            }
        }
        if run.len() > 1 {
            out.push(run);
        }
    }
    out
}

/// The outlines of `hill` in the slice over the grid: the level set d = radius of
/// its distance, and d = 0 (its body) for shapes with an inside ([`Hill::has_inside`]).
fn section(
    hill: &Hill,
    builder: &contour::ContourBuilder,
    points: &[Vector3<f64>],
    invaders: &[Vector3<f64>],
    frame: (&Bounds, (f64, f64)),
) -> (Vec<Vec<Point>>, Vec<Vec<Point>>) {
    let distance: Vec<f64> = points
        .iter()
        .map(|&x| {
            let state = FieldState {
                phase_time: 0.0,
                x,
                v: Vector3::zeros(),
                invaders,
            };
            hill.distance(&state).0
        })
        .collect();
    let lines = |level: f64| -> Vec<Vec<Point>> {
        let lines = builder
            .lines(&distance, &[level])
            .map(|ls| {
                ls.iter()
                    .flat_map(|l| {
                        l.geometry()
                            .0
                            .iter()
                            .map(|ls| ls.0.iter().map(|c| (c.x, c.y)).collect())
                            .collect::<Vec<Vec<Point>>>()
                    })
                    .collect()
            })
            .unwrap_or_default();
        off_frame(lines, frame.0, frame.1)
    };
    // A body is outlined for a shape with an inside, by the runtime's own rule (the
    // one that picks the hill's profile).
    let body = if hill.has_inside() {
        lines(1e-9 * hill.radius)
    } else {
        Vec::new()
    };
    (lines(hill.radius), body)
}

/// What the note under a map says of the arm's reach (its centre and its outer and
/// inner radii, m): the dashed circle when one crosses `view`, else where the whole
/// view lies, so that the note never names a line the map does not show.
fn reach_note((center, outer, inner): (Point, f64, f64), view: &Bounds) -> String {
    let (cx, cy) = center;
    let near = f64::hypot(
        (view.x0 - cx).max(cx - view.x1).max(0.0),
        (view.y0 - cy).max(cy - view.y1).max(0.0),
    );
    let far = f64::hypot(
        (cx - view.x0).abs().max((cx - view.x1).abs()),
        (cy - view.y0).abs().max((cy - view.y1).abs()),
    );
    let crosses = |r: f64| r > 0.0 && near <= r && r <= far;
    let outer_text = imp_compiler::number::quantity(outer, "m");
    if crosses(outer) || crosses(inner) {
        format!("dashed: the arm's reach ({outer_text})")
    } else if near > outer {
        format!("all of this view is beyond the arm's reach ({outer_text})")
    } else if far < inner {
        format!(
            "all of this view is inside the arm's inner limit ({})",
            imp_compiler::number::quantity(inner, "m")
        )
    } else {
        format!("all of this view is within the arm's reach ({outer_text})")
    }
}

/// Samples the potential of phase `k` over `view` at `slice` and extracts its levels.
fn panel(
    scene: &Scene,
    k: usize,
    view: Bounds,
    slice: Option<f64>,
    through: Vec<String>,
    arrows: bool,
    invaders: &[Vector3<f64>],
) -> Result<Panel, Failure> {
    let fields = &scene.fields[k];
    let phase = &scene.program.phases[k];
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
    let mut points = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let p = (
                view.x0 + (i as f64 + 0.5) * sx,
                view.y0 + (j as f64 + 0.5) * sy,
            );
            points.push(at(p));
        }
    }
    let mut values: Vec<f64> = points
        .iter()
        .map(|&x| fields.task_potential(&state(x)))
        .collect();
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
                let lines = l
                    .geometry()
                    .0
                    .iter()
                    .map(|ls| ls.0.iter().map(|c| (c.x, c.y)).collect())
                    .collect();
                off_frame(lines, &view, (sx, sy))
            })
            .collect();
        (fills, lines)
    };

    // Each hill cut by the slice, outlined; the others named in the legend.
    let middle = at(((view.x0 + view.x1) / 2.0, (view.y0 + view.y1) / 2.0));
    let mut sections = Vec::new();
    let mut cut_names: Vec<String> = Vec::new();
    let mut missed = Vec::new();
    for (name, hill) in fields.hills() {
        let (reach, body) = section(hill, &builder, &points, invaders, (&view, (sx, sy)));
        let inside = hill.distance(&state(middle)).0 < hill.radius;
        if reach.is_empty() && body.is_empty() && !inside {
            if slice.is_some() {
                let axis = scene.plane.names().2;
                missed.push(match out_extent(scene, hill, invaders) {
                    Some((lo, hi)) => {
                        let scale = imp_compiler::number::Scale::for_values("m", &[lo, hi]);
                        format!(
                            "`{name}` ({axis} {} to {} {})",
                            scale.number(lo),
                            scale.number(hi),
                            scale.unit()
                        )
                    }
                    None => format!("`{name}`"),
                });
            }
            continue;
        }
        cut_names.push(name.to_string());
        sections.push((reach, body));
    }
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
        hills: scene
            .hill_regions(&[k], invaders, &view, slice, true)
            .into_iter()
            .filter(|h| cut_names.contains(&h.name))
            .collect(),
        walls: scene.wall_regions(&view, slice),
        reach: scene.reach_in_plane(slice),
        base: scene.project(&scene.arm.base),
        arrows,
        slice,
        through,
        sections,
        missed,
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
    let mut chart = canvas::plane_chart(area, &caption, view, plane, LEGEND_ROWS)?;
    let mut labels = canvas::Labels::default();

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
            labels.avoid(line, 1.0);
        }
    }
    // Each hill's section: where its field ends, thin; its body, strong.
    for (reach, body) in &panel.sections {
        for line in reach {
            canvas::stroke(&mut chart, line, view, canvas::HILL.stroke_width(1))?;
            labels.avoid(line, 1.0);
        }
        for line in body {
            canvas::stroke(&mut chart, line, view, canvas::HILL.stroke_width(3))?;
            labels.avoid(line, 3.0);
        }
    }
    for wall in &panel.walls {
        canvas::region(&mut chart, wall, view, &canvas::WALL, Some(&mut labels))?;
    }
    canvas::reach(
        &mut chart,
        panel.reach,
        view,
        WHITE.mix(0.8).stroke_width(2),
    )?;
    if let Some((center, outer, inner)) = panel.reach {
        for r in [outer, inner] {
            if r > 0.0 {
                labels.avoid(&geometry::circle(center, r, 240), 1.0);
            }
        }
    }
    canvas::base(&mut chart, panel.base, view)?;
    for (tail, head) in &panel.arrows {
        arrow(&mut chart, *tail, *head, view)?;
        labels.avoid(&[*tail, *head], 0.05);
    }
    for (name, target, path) in &panel.valleys {
        if path.len() > 1 {
            canvas::stroke(&mut chart, path, view, WHITE.mix(0.9).stroke_width(2))?;
            labels.avoid(path, 3.0);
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
        notes.push(("no elastic field in this phase".to_string(), BLACK));
    }
    if let Some(reach) = panel.reach {
        notes.push((reach_note(reach, view), BLACK));
    }
    if !panel.through.is_empty() {
        let names: Vec<String> = panel.through.iter().map(|n| format!("`{n}`")).collect();
        notes.push((
            format!(
                "a slice through {}, which the goal's slice misses",
                names.join(", ")
            ),
            BLACK,
        ));
    }
    if !panel.missed.is_empty() {
        notes.push((
            format!("not cut by this slice: {}", panel.missed.join(", ")),
            BLACK,
        ));
    }
    labels.draw(&mut chart)?;
    canvas::legend(area, &notes, LEGEND_ROWS)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reach_note_names_the_dashed_circle_only_when_it_crosses_the_view() {
        let view = Bounds {
            x0: 0.4,
            x1: 0.8,
            y0: 0.3,
            y1: 0.6,
        };
        // The view's corners are 0.5 m (nearest, (0.4, 0.3)) to 1 m ((0.8, 0.6)) from
        // the base at the origin.
        let note = |outer: f64, inner: f64| reach_note(((0.0, 0.0), outer, inner), &view);
        assert_eq!(note(0.9, 0.0), "dashed: the arm's reach (0.9 m)");
        assert_eq!(note(1.2, 0.7), "dashed: the arm's reach (1.2 m)");
        assert_eq!(
            note(1.2, 0.0),
            "all of this view is within the arm's reach (1.2 m)"
        );
        assert_eq!(
            note(1.2, 0.2),
            "all of this view is within the arm's reach (1.2 m)"
        );
        assert_eq!(
            note(0.45, 0.0),
            "all of this view is beyond the arm's reach (0.45 m)"
        );
        assert_eq!(
            note(2.0, 1.5),
            "all of this view is inside the arm's inner limit (1.5 m)"
        );
    }
}
