//! Drawing: the embedded font, the output backends (SVG or PNG), and the pieces every
//! figure of the plane shares — the chart with equal scales, shaded regions, the arm,
//! markers and labels. Colours are fixed here so that figures agree with each other.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::{ReverseCoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::geometry::{self, Bounds, Point};
use super::scene::{Plane, Region};
use super::{Failure, Format, gyration, potential, study, timeseries, trajectory};

/// The family every text is set in; it is registered with the embedded font.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans (see `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT_DATA: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The arm's links. Used for nothing else, so an SVG's arm snapshots can be counted
/// by their stroke colour.
pub const ARM: RGBColor = RGBColor(31, 58, 147);
/// Leader lines of names set in [`ARM`]'s colour.
pub const ARM_LEADER: RGBColor = RGBColor(96, 116, 176);
/// The end-point path.
pub const PATH: RGBColor = RGBColor(200, 30, 45);
/// Hills: shading and outlines.
pub const HILL: RGBColor = RGBColor(214, 96, 24);
/// Walls.
pub const WALL: RGBColor = RGBColor(70, 70, 70);
/// Invaders.
pub const INVADER: RGBColor = RGBColor(120, 40, 160);
/// Valley targets.
pub const TARGET: RGBColor = RGBColor(0, 110, 60);
/// Ellipses of gyration.
pub const ELLIPSE: RGBColor = RGBColor(0, 130, 150);

/// Chart margins and label areas, px; figures size their views from these.
pub const MARGIN: u32 = 10;
pub const X_LABELS: u32 = 42;
pub const Y_LABELS: u32 = 58;
pub const CAPTION: u32 = 16;

/// A failed drawing operation.
#[derive(Debug)]
pub struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// A chart whose coordinates are metres (or seconds) on both axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure of any kind, computed and ready to draw.
pub enum Figure {
    Potential(potential::Figure),
    Trajectory(trajectory::Figure),
    Gyration(gyration::Figure),
    Timeseries(timeseries::Figure),
    Study(study::Figure),
}

impl Figure {
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Potential(f) => f.size(),
            Figure::Trajectory(f) => f.size(),
            Figure::Gyration(f) => f.size(),
            Figure::Timeseries(f) => f.size(),
            Figure::Study(f) => f.size(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        root.fill(&WHITE)?;
        match self {
            Figure::Potential(f) => f.draw(root),
            Figure::Trajectory(f) => f.draw(root),
            Figure::Gyration(f) => f.draw(root),
            Figure::Timeseries(f) => f.draw(root),
            Figure::Study(f) => f.draw(root),
        }
    }
}

/// Registers the embedded font once for the whole process.
fn register_font() -> Result<(), Failure> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_DATA).is_ok());
    if ok {
        Ok(())
    } else {
        Err(Failure::Usage(
            "the embedded font cannot be read".to_string(),
        ))
    }
}

/// Draws `figure` and writes it to `path` as SVG or PNG.
pub fn save(figure: &Figure, path: &Path, format: Format) -> Result<(), Failure> {
    register_font()?;
    let size = figure.size();
    let failed = |e: DrawError| Failure::Usage(format!("cannot draw the figure: {}", e.0));
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                figure.draw(&root).map_err(failed)?;
                root.present().map_err(|e| failed(e.into()))?;
            }
            std::fs::write(path, text)
                .map_err(|e| Failure::Cli(crate::error::CliError::write(path.display(), &e)))
        }
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            figure.draw(&root).map_err(failed)?;
            root.present().map_err(|e| {
                Failure::Cli(crate::error::CliError::Write {
                    path: path.display().to_string(),
                    reason: png_reason(&e),
                })
            })
        }
    }
}

/// Why the PNG encoder failed, in the operating system's words (its own
/// `Display` is a debug dump).
fn png_reason(
    error: &plotters::drawing::DrawingAreaErrorKind<plotters_bitmap::BitMapBackendError>,
) -> String {
    use plotters::drawing::DrawingAreaErrorKind;
    use plotters_backend::DrawingErrorKind;
    use plotters_bitmap::BitMapBackendError;
    match error {
        DrawingAreaErrorKind::BackendError(DrawingErrorKind::DrawingError(e)) => match e {
            BitMapBackendError::IOError(io) => crate::error::reason(io),
            BitMapBackendError::ImageError(image) => crate::error::reason(image),
            BitMapBackendError::InvalidBuffer => "the image buffer is invalid".to_string(),
        },
        other => other.to_string(),
    }
}

/// A text style of the embedded font.
pub fn text(size: u32, colour: &RGBColor) -> TextStyle<'static> {
    let mut style = TextStyle::from((FONT, size).into_font());
    style.color = colour.to_backend_color();
    style
}

/// One row of a legend strip below a chart, px.
pub const LEGEND_ROW: u32 = 18;

/// The plotting area (px) of a chart built by [`plane_chart`] on a panel of `size` px
/// with a legend strip of `legend_rows` rows below it.
pub fn plot_area(size: (u32, u32), legend_rows: u32) -> (f64, f64) {
    let w = size.0.saturating_sub(2 * MARGIN + Y_LABELS).max(10);
    let h = size
        .1
        .saturating_sub(2 * MARGIN + X_LABELS + CAPTION + 10 + legend_rows * LEGEND_ROW)
        .max(10);
    (f64::from(w), f64::from(h))
}

/// A chart of the plot plane over `view` (which should already have the panel's
/// aspect, see [`plot_area`]), axes labelled with units, with room for a legend of
/// `legend_rows` rows below it (see [`legend`]).
pub fn plane_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    view: &Bounds,
    plane: Plane,
    legend_rows: u32,
) -> Result<Chart<'a, DB>, DrawError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, text(CAPTION, &BLACK))
        .margin(MARGIN)
        .margin_bottom(MARGIN + legend_rows * LEGEND_ROW)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(view.x0..view.x1, view.y0..view.y1)?;
    let (across, up, _) = plane.names();
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{across} (m)"))
        .y_desc(format!("{up} (m)"))
        .x_labels(7)
        .y_labels(7)
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .label_style(text(12, &BLACK))
        .axis_desc_style(text(13, &BLACK))
        .draw()?;
    Ok(chart)
}

/// A tick label in the one number style (four significant digits, never `-0`).
pub fn tick(value: &f64) -> String {
    // Plotters' steps leave rounding dust where zero should be (-27.76e-18).
    let value = if value.abs() < 1e-12 { 0.0 } else { *value };
    imp_compiler::number::number(value)
}

/// A filled polygon clipped to the view.
pub fn fill<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    outline: &[Point],
    view: &Bounds,
    style: ShapeStyle,
) -> Result<(), DrawError> {
    let clipped = geometry::clip_polygon(outline, view);
    if clipped.len() >= 3 {
        chart.draw_series(std::iter::once(Polygon::new(clipped, style)))?;
    }
    Ok(())
}

/// A polyline clipped to the view.
pub fn stroke<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    line: &[Point],
    view: &Bounds,
    style: ShapeStyle,
) -> Result<(), DrawError> {
    // Plotters' bitmap backend draws a wide line's zero-length segment, and a turn
    // that doubles back, as a spike off the chart: points on the pixel of the one
    // before are dropped, and the line is broken where it turns back.
    let pixel = |p: &Point| {
        let (x, y) = chart.backend_coord(p);
        (f64::from(x), f64::from(y))
    };
    let mut pieces: Vec<Vec<Point>> = Vec::new();
    for piece in geometry::clip_polyline(line, view) {
        let mut kept: Vec<Point> = Vec::with_capacity(piece.len());
        for p in piece {
            let here = pixel(&p);
            let Some(last) = kept.last().map(pixel) else {
                kept.push(p);
                continue;
            };
            if last == here {
                continue;
            }
            if let Some(before) = kept.len().checked_sub(2).map(|i| pixel(&kept[i])) {
                let (a, b) = (
                    (last.0 - before.0, last.1 - before.1),
                    (here.0 - last.0, here.1 - last.1),
                );
                let cos = (a.0 * b.0 + a.1 * b.1) / (a.0.hypot(a.1) * b.0.hypot(b.1));
                if cos < -0.5 {
                    let joint = kept[kept.len() - 1];
                    pieces.push(std::mem::replace(&mut kept, vec![joint]));
                }
            }
            kept.push(p);
        }
        pieces.push(kept);
    }
    pieces.retain(|p| p.len() > 1);
    chart.draw_series(pieces.into_iter().map(|p| PathElement::new(p, style)))?;
    Ok(())
}

/// The size text is set in by [`Labels`], px (before plotters' 1/1.24 scaling).
pub const LABEL_SIZE: u32 = 13;

/// The width and height of a line of text of `size`, px, as the SVG draws it: an
/// estimate from the character count that errs wide (DejaVu Sans averages about 0.55
/// of the font size per character).
pub fn text_box(text: &str, size: u32) -> (f64, f64) {
    let font = f64::from(size) / 1.24;
    (0.62 * font * text.chars().count() as f64, 1.2 * font)
}

/// A pixel box: left, top, right, bottom.
type PixelBox = (f64, f64, f64, f64);
/// A point in pixels.
type Pixel = (f64, f64);
/// A drawn line's segment in pixels, with the cost of a label crossing it.
type Segment = (Pixel, Pixel, f64);

fn overlaps(a: &PixelBox, b: &PixelBox) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Whether the segment from `p` to `q` passes through the box (Liang–Barsky).
fn crosses(p: (f64, f64), q: (f64, f64), b: &PixelBox) -> bool {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (step, room) in [
        (-dx, p.0 - b.0),
        (dx, b.2 - p.0),
        (-dy, p.1 - b.1),
        (dy, b.3 - p.1),
    ] {
        if step == 0.0 {
            if room < 0.0 {
                return false;
            }
        } else {
            let t = room / step;
            if step < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// The names of a chart, placed together by [`place`]: no name leaves the plotting
/// area, overlaps another name or covers a marked point, no name lies over a drawn
/// line (contour lines, arms, paths, outlines, leaders) and no leader crosses a name.
/// A name set away from its point gets a thin leader line to it.
#[derive(Default)]
pub struct Labels {
    pending: Vec<(String, Point, RGBColor)>,
    /// Points to keep clear (markers), m.
    marks: Vec<Point>,
    /// Drawn lines to keep labels off, m, each with the cost of crossing one segment.
    data: Vec<(Vec<Point>, f64)>,
}

impl Labels {
    /// A name for the point `at` (m), if it is inside the view.
    pub fn add(&mut self, name: &str, at: Point, view: &Bounds, colour: &RGBColor) {
        if view.contains(at) {
            self.pending.push((name.to_string(), at, *colour));
            self.marks.push(at);
        }
    }

    /// A drawn polyline (m) that labels must keep off; `weight` is what crossing one
    /// of its segments costs: 1 or more for a data line (never crossed), less for a
    /// light mark (an arrow, crossed only to break a tie, see [`place`]).
    pub fn avoid(&mut self, line: &[Point], weight: f64) {
        if line.len() > 1 {
            self.data.push((line.to_vec(), weight));
        }
    }

    /// Places and draws every name.
    pub fn draw<DB: DrawingBackend>(mut self, chart: &mut Chart<'_, DB>) -> Result<(), DrawError> {
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let area = (
            f64::from(xs.start),
            f64::from(ys.start),
            f64::from(xs.end),
            f64::from(ys.end),
        );
        let pixel = |p: Point| {
            let (x, y) = chart.backend_coord(&p);
            (f64::from(x), f64::from(y))
        };
        let marks: Vec<PixelBox> = self
            .marks
            .iter()
            .map(|&m| {
                let (x, y) = pixel(m);
                (x - 5.0, y - 5.0, x + 5.0, y + 5.0)
            })
            .collect();
        let segments: Vec<Segment> = self
            .data
            .iter()
            .flat_map(|(line, weight)| {
                line.windows(2)
                    .map(move |w| (pixel(w[0]), pixel(w[1]), *weight))
            })
            .filter(|(p, q, _)| {
                p.0.is_finite() && p.1.is_finite() && q.0.is_finite() && q.1.is_finite()
            })
            .collect();
        let pending = std::mem::take(&mut self.pending);
        let names: Vec<(Pixel, (f64, f64))> = pending
            .iter()
            .map(|(name, at, _)| (pixel(*at), text_box(name, LABEL_SIZE)))
            .collect();
        let placements = place(&names, &marks, &segments, area);
        let spec = chart.as_coord_spec().clone();
        let at = |p: (f64, f64)| spec.reverse_translate((p.0.round() as i32, p.1.round() as i32));
        for ((_, _, colour), placement) in pending.iter().zip(&placements) {
            let Some(Placement {
                leader: Some((from, to)),
                ..
            }) = placement
            else {
                continue;
            };
            // The arm's colour marks arms alone (tests count them by it).
            let shade = if *colour == ARM { ARM_LEADER } else { *colour };
            if let (Some(from), Some(to)) = (at(*from), at(*to)) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![from, to],
                    shade.mix(0.7).stroke_width(1),
                )))?;
            }
        }
        for ((name, _, colour), placement) in pending.into_iter().zip(placements) {
            let Some(Placement { name_box: b, .. }) = placement else {
                continue;
            };
            // Each name sits on a backing that sets it off from what lies under it
            // (a wall's grey name on a dark level of a map was hard to read): light
            // under dark text, dark under white text.
            let backing = if colour == WHITE {
                BLACK.mix(0.4)
            } else {
                WHITE.mix(0.75)
            };
            let corners = (
                spec.reverse_translate((b.0.round() as i32 - 1, b.1.round() as i32)),
                spec.reverse_translate((b.2.round() as i32 + 1, b.3.round() as i32)),
            );
            if let (Some(from), Some(to)) = corners {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [from, to],
                    backing.filled(),
                )))?;
            }
            let corner = spec.reverse_translate((b.0.round() as i32, b.1.round() as i32));
            if let Some(corner) = corner {
                chart.draw_series(std::iter::once(Text::new(
                    name,
                    corner,
                    text(LABEL_SIZE, &colour).pos(Pos::new(HPos::Left, VPos::Top)),
                )))?;
            }
        }
        Ok(())
    }
}

/// Where a name goes: its box, px, and the leader from its point to it, if any.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Placement {
    name_box: PixelBox,
    leader: Option<(Pixel, Pixel)>,
}

/// Places names (each its point and its text's width and height, px), in order, in
/// the plotting `area` (px), among the `marks` (boxes of points to keep clear) and
/// the drawn `segments`.
///
/// The rule: a place is *clear* when its box lies inside the area, overlaps no name
/// already placed and no mark, crosses (within a pixel) no drawn segment of weight 1
/// or more — data lines, and the leaders of names already placed — and when its own
/// leader crosses no name already placed. A name goes to the clear place that
/// crosses the fewest light marks (weight under 1, such as arrows), nearest its point
/// on a tie (a tenth of a crossing per 7 px). Places are tried first on [`RINGS`]
/// rings of sixteen around the point, then, when none of those is clear, on a grid
/// over the whole area with a leader back to the point. A name that has no clear
/// place anywhere is left out: it is never drawn over a line or another name.
fn place(
    names: &[(Pixel, (f64, f64))],
    marks: &[PixelBox],
    segments: &[Segment],
    area: PixelBox,
) -> Vec<Option<Placement>> {
    let mut segments = segments.to_vec();
    let mut taken: Vec<PixelBox> = Vec::new();
    let mut out = Vec::with_capacity(names.len());
    for &((x, y), (w, h)) in names {
        // The cost of a candidate box at distance `d` from the point: `None` when
        // the place is not clear, else the light marks it crosses and its distance.
        let judge = |b: &PixelBox, d: f64, near: &[&Segment]| -> Option<(f64, Placement)> {
            let inside = b.0 >= area.0 && b.1 >= area.1 && b.2 <= area.2 && b.3 <= area.3;
            if !inside
                || taken.iter().any(|t| overlaps(t, b))
                || marks.iter().any(|m| overlaps(m, b))
            {
                return None;
            }
            let leader = leader(x, y, b, d);
            if let Some((start, end)) = leader
                && taken.iter().any(|t| crosses(start, end, t))
            {
                return None;
            }
            let grown = (b.0 - 1.0, b.1 - 1.0, b.2 + 1.0, b.3 + 1.0);
            let mut soft = 0.0;
            for (p, q, weight) in near {
                if crosses(*p, *q, &grown) {
                    if *weight >= 1.0 {
                        return None;
                    }
                    soft += weight;
                }
            }
            let placement = Placement {
                name_box: *b,
                leader,
            };
            Some((soft + 0.1 * d / 7.0, placement))
        };
        let mut best: Option<(f64, Placement)> = None;
        let consider = |best: &mut Option<(f64, Placement)>,
                        candidate: Option<(f64, Placement)>| {
            if let Some((c, p)) = candidate
                && best.is_none_or(|(b, _)| c < b)
            {
                *best = Some((c, p));
            }
        };
        // Rings of candidate corners about the point, nearest first; only the
        // segments that can reach a candidate are looked at.
        let reach = RING_STEP * f64::from(RINGS) + w + h;
        let near: Vec<&Segment> = segments
            .iter()
            .filter(|(p, q, _)| {
                p.0.min(q.0) <= x + reach
                    && p.0.max(q.0) >= x - reach
                    && p.1.min(q.1) <= y + reach
                    && p.1.max(q.1) >= y - reach
            })
            .collect();
        for ring in 1..=RINGS {
            let d = RING_STEP * f64::from(ring);
            // Sixteen directions; the box's corner or edge nearest the point sits
            // at distance d from it.
            for k in 0..16 {
                let angle = std::f64::consts::TAU * f64::from(k) / 16.0;
                let (cx, cy) = (d * angle.cos(), -d * angle.sin());
                let dx = if cx > 0.5 {
                    cx
                } else if cx < -0.5 {
                    cx - w
                } else {
                    -w / 2.0
                };
                let dy = if cy > 0.5 {
                    cy
                } else if cy < -0.5 {
                    cy - h
                } else {
                    -h / 2.0
                };
                let candidate = (x + dx, y + dy, x + dx + w, y + dy + h);
                consider(&mut best, judge(&candidate, d, &near));
            }
        }
        // No clear place near the point: anywhere in the area, with a leader.
        if best.is_none() {
            let all: Vec<&Segment> = segments.iter().collect();
            let mut top = area.1;
            while top + h <= area.3 {
                let mut left = area.0;
                while left + w <= area.2 {
                    let candidate = (left, top, left + w, top + h);
                    let gap = (x - x.clamp(left, left + w)).hypot(y - y.clamp(top, top + h));
                    consider(
                        &mut best,
                        judge(&candidate, gap.max(RING_STEP * f64::from(RINGS)), &all),
                    );
                    left += GRID_STEP;
                }
                top += GRID_STEP;
            }
        }
        if let Some((_, placement)) = best {
            taken.push(placement.name_box);
            if let Some((start, end)) = placement.leader {
                // Later names keep off this leader as off any data line.
                segments.push((start, end, 1.0));
            }
        }
        out.push(best.map(|(_, p)| p));
    }
    out
}

/// The leader from a point (px) to its name's box set `d` px away: `None` when the
/// name sits close enough to need none.
fn leader(x: f64, y: f64, b: &PixelBox, d: f64) -> Option<((f64, f64), (f64, f64))> {
    if d <= 14.0 {
        return None;
    }
    let near = (x.clamp(b.0, b.2), y.clamp(b.1, b.3));
    let (dx, dy) = (near.0 - x, near.1 - y);
    let length = dx.hypot(dy);
    if length <= 10.0 {
        return None;
    }
    let (ux, uy) = (dx / length, dy / length);
    Some((
        (x + 6.0 * ux, y + 6.0 * uy),
        (near.0 - 3.0 * ux, near.1 - 3.0 * uy),
    ))
}

/// Rings of candidate places a label is tried at, [`RING_STEP`] px apart.
const RINGS: u32 = 40;
const RING_STEP: f64 = 4.0;
/// The spacing of the places tried over the whole area when no ring has a clear one, px.
const GRID_STEP: f64 = 6.0;

/// A hill or wall: its reach shaded lightly, its body strongly, its edge stroked and,
/// when `labelled`, its name at its centre with a cross.
pub fn region<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    region: &Region,
    view: &Bounds,
    colour: &RGBColor,
    labels: Option<&mut Labels>,
) -> Result<(), DrawError> {
    // The reach's outline, closed: the segment back to the first point is drawn too
    // (a rounded box's right side), so labels must keep off it as well.
    let mut outline = region.reach.clone();
    if let Some(first) = region.reach.first() {
        outline.push(*first);
        fill(chart, &region.reach, view, colour.mix(0.14).filled())?;
        stroke(chart, &outline, view, colour.mix(0.6).stroke_width(1))?;
    }
    if !region.body.is_empty() {
        // A wall's solid side is large: shade it lightly so the arm shows through.
        let strength = if *colour == WALL { 0.18 } else { 0.45 };
        fill(chart, &region.body, view, colour.mix(strength).filled())?;
    }
    if region.edge.len() > 1 {
        stroke(chart, &region.edge, view, colour.stroke_width(3))?;
    }
    if let Some(labels) = labels {
        labels.avoid(&outline, 1.0);
        labels.avoid(&region.edge, 3.0);
        if let Some(c) = region.center {
            mark(chart, c, view, colour)?;
            labels.add(&region.name, c, view, colour);
        }
    }
    Ok(())
}

/// A cross at a point inside the view.
pub fn mark<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    at: Point,
    view: &Bounds,
    colour: &RGBColor,
) -> Result<(), DrawError> {
    if view.contains(at) {
        chart.draw_series(std::iter::once(Cross::new(at, 5, colour.stroke_width(2))))?;
    }
    Ok(())
}

/// The arm: links as one polyline in [`ARM`] (pieces, where the view cuts it), joints
/// as small circles, the end-point as a dot; `opacity` fades older snapshots. Only
/// what lies inside `view` is drawn: a view framed on the task may cut the arm.
pub fn arm<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    points: &[Point],
    view: &Bounds,
    opacity: f64,
) -> Result<(), DrawError> {
    stroke(chart, points, view, ARM.mix(opacity).stroke_width(3))?;
    let joints: Vec<Point> = points[..points.len().saturating_sub(1)]
        .iter()
        .copied()
        .filter(|p| view.contains(*p))
        .collect();
    chart.draw_series(
        joints
            .iter()
            .map(|p| Circle::new(*p, 3, WHITE.mix(opacity).filled())),
    )?;
    chart.draw_series(
        joints
            .iter()
            .map(|p| Circle::new(*p, 3, BLACK.mix(opacity).stroke_width(1))),
    )?;
    if let Some(tip) = points.last().filter(|p| view.contains(**p)) {
        chart.draw_series(std::iter::once(Circle::new(
            *tip,
            3,
            PATH.mix(opacity).filled(),
        )))?;
    }
    Ok(())
}

/// The base of the arm: a filled triangle, when it is inside the view.
pub fn base<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    at: Point,
    view: &Bounds,
) -> Result<(), DrawError> {
    if !view.contains(at) {
        return Ok(());
    }
    chart.draw_series(std::iter::once(TriangleMarker::new(
        at,
        7,
        BLACK.mix(0.8).filled(),
    )))?;
    Ok(())
}

/// The reach boundary: dashed circles (outer, and inner when non-zero).
pub fn reach<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    reach: Option<(Point, f64, f64)>,
    view: &Bounds,
    style: ShapeStyle,
) -> Result<(), DrawError> {
    let Some((center, outer, inner)) = reach else {
        return Ok(());
    };
    for r in [outer, inner] {
        if r > 0.0 {
            let circle = geometry::circle(center, r, 240);
            // Every other short arc: a dashed circle without a dashed style.
            for piece in circle.chunks(4).step_by(2) {
                stroke(chart, piece, view, style)?;
            }
        }
    }
    Ok(())
}

/// A legend of plain lines of text in the strip below a chart that
/// [`plane_chart`] left free (`legend_rows` rows): in columns when they fit, so it
/// never covers the data.
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[(String, RGBColor)],
    legend_rows: u32,
) -> Result<(), DrawError> {
    if lines.is_empty() || legend_rows == 0 {
        return Ok(());
    }
    let (width, height) = area.dim_in_pixel();
    let left = MARGIN + Y_LABELS;
    let room = f64::from(width.saturating_sub(left + MARGIN));
    let widest = lines
        .iter()
        .map(|(line, _)| text_box(line, 12).0 + 24.0)
        .fold(0.0, f64::max);
    let needed_columns = (lines.len() as u32).div_ceil(legend_rows).max(1);
    let columns = ((room / widest).floor() as u32).clamp(1, needed_columns);
    let column_width = room / f64::from(columns);
    let top = height.saturating_sub(MARGIN + legend_rows * LEGEND_ROW) + 4;
    for (i, (line, colour)) in lines.iter().enumerate() {
        let (row, column) = (i as u32 / columns, i as u32 % columns);
        if row >= legend_rows {
            break;
        }
        let x = f64::from(left) + column_width * f64::from(column);
        let y = (top + row * LEGEND_ROW) as i32;
        area.draw(&Text::new(
            line.clone(),
            (x.round() as i32, y),
            text(12, colour).pos(Pos::new(HPos::Left, VPos::Top)),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a segment passes through the inside of a box (shrunk by half a pixel),
    /// sampled every half pixel: a check independent of [`crosses`].
    fn touches(p: Pixel, q: Pixel, b: &PixelBox) -> bool {
        let steps = ((q.0 - p.0).hypot(q.1 - p.1) * 2.0).ceil().max(1.0) as usize;
        (0..=steps).any(|i| {
            let t = i as f64 / steps as f64;
            let (x, y) = (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
            x > b.0 + 0.5 && x < b.2 - 0.5 && y > b.1 + 0.5 && y < b.3 - 0.5
        })
    }

    /// Every rule of [`place`], checked on its result.
    fn assert_clear(
        names: &[(Pixel, (f64, f64))],
        marks: &[PixelBox],
        segments: &[Segment],
        area: PixelBox,
        placed: &[Option<Placement>],
    ) {
        let boxes: Vec<PixelBox> = placed.iter().flatten().map(|p| p.name_box).collect();
        let leaders: Vec<(Pixel, Pixel)> =
            placed.iter().flatten().filter_map(|p| p.leader).collect();
        for (i, (placement, (_, (w, h)))) in placed.iter().zip(names).enumerate() {
            let Some(placement) = placement else { continue };
            let b = placement.name_box;
            assert!((b.2 - b.0 - w).abs() < 1e-9 && (b.3 - b.1 - h).abs() < 1e-9);
            assert!(b.0 >= area.0 && b.1 >= area.1 && b.2 <= area.2 && b.3 <= area.3);
            for m in marks {
                assert!(!overlaps(m, &b), "name {i} covers a mark");
            }
            for (j, other) in boxes.iter().enumerate() {
                assert!(
                    *other == b || !overlaps(other, &b),
                    "names {i} and {j} overlap"
                );
            }
            for (p, q, weight) in segments {
                assert!(
                    *weight < 1.0 || !touches(*p, *q, &b),
                    "name {i} lies over a line"
                );
            }
            for (p, q) in &leaders {
                assert!(!touches(*p, *q, &b), "name {i} lies over a leader");
            }
        }
    }

    /// A small linear congruential generator: scenes that differ but never change.
    struct Scenes(u64);

    impl Scenes {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn no_name_lies_over_a_line_or_a_name_and_no_leader_crosses_a_name() {
        let area = (0.0, 0.0, 400.0, 300.0);
        let mut rng = Scenes(22);
        let mut placed_any = 0;
        for _ in 0..60 {
            // A crowd of lines (long and short) and of names close together, as the
            // peg-in-hole map has: five boxes within a few tens of pixels.
            let segments: Vec<Segment> = (0..40)
                .map(|_| {
                    let p = (400.0 * rng.next(), 300.0 * rng.next());
                    let length = 10.0 + 150.0 * rng.next();
                    let angle = std::f64::consts::TAU * rng.next();
                    let q = (p.0 + length * angle.cos(), p.1 + length * angle.sin());
                    (p, q, if rng.next() < 0.2 { 0.05 } else { 1.0 })
                })
                .collect();
            let centre = (100.0 + 200.0 * rng.next(), 80.0 + 140.0 * rng.next());
            let names: Vec<(Pixel, (f64, f64))> = (0..6)
                .map(|_| {
                    let at = (
                        centre.0 + 60.0 * (rng.next() - 0.5),
                        centre.1 + 40.0 * (rng.next() - 0.5),
                    );
                    (
                        at,
                        text_box(&"n".repeat(3 + (8.0 * rng.next()) as usize), LABEL_SIZE),
                    )
                })
                .collect();
            let marks: Vec<PixelBox> = names
                .iter()
                .map(|((x, y), _)| (x - 5.0, y - 5.0, x + 5.0, y + 5.0))
                .collect();
            let placed = place(&names, &marks, &segments, area);
            assert_clear(&names, &marks, &segments, area, &placed);
            placed_any += placed.iter().flatten().count();
        }
        // Not a rule that holds by leaving everything out.
        assert!(placed_any > 300, "only {placed_any} of 360 names placed");
    }

    #[test]
    fn a_name_caged_by_lines_goes_further_with_a_leader_or_is_left_out() {
        // A point inside a square cage of side 400 px: no ring (at most 160 px out)
        // has a clear place, the grid outside the cage does.
        let area = (0.0, 0.0, 800.0, 600.0);
        let cage = |half: f64| -> Vec<Segment> {
            let (cx, cy) = (300.0, 300.0);
            let corners = [
                (cx - half, cy - half),
                (cx + half, cy - half),
                (cx + half, cy + half),
                (cx - half, cy + half),
            ];
            let mut segments: Vec<Segment> = (0..4)
                .map(|i| (corners[i], corners[(i + 1) % 4], 1.0))
                .collect();
            // Bars every 8 px across the inside: no 12 px tall name fits between.
            let mut y = cy - half + 8.0;
            while y < cy + half {
                segments.push(((cx - half, y), (cx + half, y), 1.0));
                y += 8.0;
            }
            segments
        };
        let names = [((300.0, 300.0), text_box("caged", LABEL_SIZE))];
        let segments = cage(200.0);
        let placed = place(&names, &[], &segments, area);
        assert_clear(&names, &[], &segments, area, &placed);
        let placement = placed[0].expect("a place outside the cage");
        let b = placement.name_box;
        assert!(b.0 >= 500.0 || b.2 <= 100.0 || b.3 <= 100.0, "{b:?}");
        assert!(placement.leader.is_some());
        // A cage that fills the area leaves no clear place: the name is left out.
        let segments = cage(400.0);
        let placed = place(&names, &[], &segments, (0.0, 0.0, 700.0, 700.0));
        assert_eq!(placed, vec![None]);
    }
}
