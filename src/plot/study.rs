//! `imp plot --kind study`: a robustness study drawn from its runs (the partial result
//! `imp study --partial OUT.json` writes) — one row per phase with the histograms of
//! final error, peak force, peak speed, settling time and energy rise over the runs, the
//! study's 5 %, median and 95 % quantiles marked on each, and below them the success
//! rate of every phase over each varied parameter, in bins of the parameter's range.
//!
//! The quantiles are the study report's own (`Partial::report`, nearest rank), so the
//! figure and `imp study` never disagree; the histograms count the same values.

use std::path::Path;

use imp_runtime::study::{Parameter, Partial, PhaseOutcome, Quantiles, StudyReport};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::Failure;
use super::canvas::{self, DrawError};
use imp_compiler::number::Scale;

/// Bars of each histogram.
pub const BINS: usize = 20;
/// Bins of each varied parameter's range for the success rate.
pub const PARAMETER_BINS: usize = 10;
/// A panel's size, px, and how many panels a row holds.
const PANEL_WIDTH: u32 = 320;
const PANEL_HEIGHT: u32 = 230;
const COLUMNS: usize = 5;
/// The figure's title, and the line naming each row, px.
const TITLE: u32 = 40;
const ROW_TITLE: u32 = 26;
/// The histograms' bars: used for nothing else, so an SVG's bars can be counted.
pub const BAR: RGBColor = RGBColor(31, 119, 180);
/// Success curves, one colour per phase (none is [`BAR`] or the quantiles' red).
const PHASES: [RGBColor; 6] = [
    canvas::TARGET,
    canvas::ARM,
    canvas::INVADER,
    canvas::HILL,
    canvas::ELLIPSE,
    canvas::WALL,
];

/// The quantities histogrammed, with their SI unit and how a run gives them.
type Quantity = (&'static str, &'static str, fn(&PhaseOutcome) -> Option<f64>);
const QUANTITIES: [Quantity; 5] = [
    ("final error", "m", |o| o.final_error),
    ("peak force", "N", |o| Some(o.peak_force)),
    ("peak speed", "m/s", |o| Some(o.peak_speed)),
    ("settling time", "s", |o| o.settling_time),
    ("energy rise", "J", |o| Some(o.energy_rise)),
];

/// One quantity of one phase over the runs that reached it.
pub struct Histogram {
    pub quantity: &'static str,
    /// The SI unit of the values.
    pub unit: &'static str,
    /// The range the bars cover, SI.
    pub low: f64,
    pub high: f64,
    /// Runs per bar, [`BINS`] bars of equal width from `low` to `high`.
    pub counts: Vec<u64>,
    /// The study report's quantiles of the same values.
    pub quantiles: Option<Quantiles>,
    /// Runs that reached the phase and have no value (a valley that never settled).
    pub without: u64,
}

/// One phase: its name, how it fared, and a histogram per quantity.
pub struct PhaseRow {
    pub name: String,
    pub succeeded: u64,
    pub reached: u64,
    pub rule: &'static str,
    pub histograms: Vec<Histogram>,
}

/// A bin of a varied parameter's range: its bounds (SI), its runs, and how many of
/// them succeeded in each phase.
pub struct Bin {
    pub low: f64,
    pub high: f64,
    pub runs: u64,
    pub succeeded: Vec<u64>,
}

/// The success rate of each phase over one varied parameter (one joint's offset for
/// `start q`).
pub struct SuccessPanel {
    /// The parameter as the axis names it, e.g. `model error mass (%)`.
    pub axis: String,
    /// Axis values are SI times this (100 for ratios drawn in %).
    pub factor: f64,
    pub bins: Vec<Bin>,
}

/// The whole figure.
pub struct Figure {
    pub task: String,
    pub runs: u64,
    /// `shard K/N of M runs`, when the file holds one shard only.
    pub shard: Option<String>,
    pub phases: Vec<PhaseRow>,
    pub success: Vec<SuccessPanel>,
}

impl Figure {
    /// Reads a partial study result (E1308 when it is not one) and computes the figure.
    pub fn load(path: &Path) -> Result<Self, Failure> {
        let Some(text) = crate::read_source(path) else {
            return Err(Failure::Reported(std::process::ExitCode::from(2)));
        };
        let partial = Partial::from_json(&path.display().to_string(), &text)
            .map_err(|e| Failure::Reported(crate::report::fail_with(&e, 2)))?;
        Self::new(&partial)
    }

    /// The histograms and success rates of `partial`'s runs.
    pub fn new(partial: &Partial) -> Result<Self, Failure> {
        let n_phases = partial.phases.len();
        if partial.records.is_empty() || n_phases == 0 {
            return Err(Failure::Task(
                "the study has no runs or its task no phases: there is nothing to draw".to_string(),
            ));
        }
        if partial.records.iter().any(|r| r.phases.len() != n_phases) {
            return Err(Failure::Task(
                "a run of the study does not have one outcome per phase".to_string(),
            ));
        }
        let report: StudyReport = partial.report();
        let phases = partial
            .phases
            .iter()
            .enumerate()
            .map(|(i, info)| {
                let reached: Vec<&PhaseOutcome> = partial
                    .records
                    .iter()
                    .map(|r| &r.phases[i])
                    .filter(|o| o.reached)
                    .collect();
                let summary = &report.phases[i];
                let quantiles = [
                    &summary.final_error,
                    &summary.peak_force,
                    &summary.peak_speed,
                    &summary.settling_time,
                    &summary.energy_rise,
                ];
                let histograms = QUANTITIES
                    .iter()
                    .zip(quantiles)
                    .map(|(&(quantity, unit, value), q)| {
                        let values: Vec<f64> = reached
                            .iter()
                            .filter_map(|o| value(o))
                            .filter(|v| v.is_finite())
                            .collect();
                        histogram(quantity, unit, &values, reached.len(), q.clone())
                    })
                    .collect();
                PhaseRow {
                    name: info.name.clone(),
                    succeeded: summary.succeeded,
                    reached: summary.reached,
                    rule: info.rule.describe(),
                    histograms,
                }
            })
            .collect();

        // One panel per varied value: a variation of `start q` draws one per joint.
        let mut success = Vec::new();
        for (k, variation) in partial.spec.variations.iter().enumerate() {
            let width = partial
                .records
                .iter()
                .map(|r| r.draws.get(k).map_or(0, Vec::len))
                .min()
                .unwrap_or(0);
            let (factor, unit) = if variation.parameter.is_ratio() {
                (100.0, "%")
            } else if variation.parameter == Parameter::StartQ {
                (1.0, "rad or m")
            } else {
                (1.0, "")
            };
            for j in 0..width {
                let name = if width > 1 || variation.parameter == Parameter::StartQ {
                    format!("{} joint {}", variation.parameter, j + 1)
                } else {
                    variation.parameter.to_string()
                };
                let axis = if unit.is_empty() {
                    name
                } else {
                    format!("{name} ({unit})")
                };
                let drawn: Vec<(f64, Vec<bool>)> = partial
                    .records
                    .iter()
                    .map(|r| (r.draws[k][j], r.phases.iter().map(|p| p.success).collect()))
                    .collect();
                success.push(SuccessPanel {
                    axis,
                    factor,
                    bins: bins(variation.low, variation.high, &drawn, n_phases),
                });
            }
        }
        let whole = partial.shard.count == 1;
        Ok(Self {
            task: partial.task.clone(),
            runs: partial.records.len() as u64,
            shard: (!whole).then(|| {
                format!(
                    "shard {}/{} of {} runs",
                    partial.shard.index, partial.shard.count, partial.spec.runs
                )
            }),
            phases,
            success,
        })
    }

    /// Rows: one per phase, then the success panels, [`COLUMNS`] a row.
    fn rows(&self) -> (usize, usize) {
        (self.phases.len(), self.success.len().div_ceil(COLUMNS))
    }

    pub fn size(&self) -> (u32, u32) {
        let (phase_rows, success_rows) = self.rows();
        let rows = (phase_rows + success_rows) as u32;
        (
            PANEL_WIDTH * COLUMNS as u32,
            TITLE + rows * (ROW_TITLE + PANEL_HEIGHT),
        )
    }

    pub fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        let (title, mut body) = root.split_vertically(TITLE);
        let whose = self
            .shard
            .as_ref()
            .map_or_else(|| format!("{} runs", self.runs), |s| s.clone());
        title.draw(&Text::new(
            format!("task `{}`: robustness study, {whose}", self.task),
            (canvas::MARGIN as i32 + 50, 12),
            canvas::text(17, &BLACK),
        ))?;
        for phase in &self.phases {
            let (row, rest) = body.split_vertically(ROW_TITLE + PANEL_HEIGHT);
            body = rest;
            let (head, panels) = row.split_vertically(ROW_TITLE);
            let rate = 100.0 * phase.succeeded as f64 / self.runs.max(1) as f64;
            head.draw(&Text::new(
                format!(
                    "phase `{}`: {} of {} runs succeeded ({} %; success: {}), reached by {}",
                    phase.name,
                    phase.succeeded,
                    self.runs,
                    imp_compiler::number::number(rate),
                    phase.rule,
                    phase.reached
                ),
                (canvas::MARGIN as i32 + 6, 6),
                canvas::text(14, &BLACK),
            ))?;
            let cells = panels.split_evenly((1, COLUMNS));
            for (histogram, cell) in phase.histograms.iter().zip(&cells) {
                draw_histogram(cell, histogram)?;
            }
        }
        if !self.success.is_empty() {
            let names: Vec<&str> = self.phases.iter().map(|p| p.name.as_str()).collect();
            for (r, chunk) in self.success.chunks(COLUMNS).enumerate() {
                let (row, rest) = body.split_vertically(ROW_TITLE + PANEL_HEIGHT);
                body = rest;
                let (head, panels) = row.split_vertically(ROW_TITLE);
                if r == 0 {
                    head.draw(&Text::new(
                        "success rate over each varied parameter".to_string(),
                        (canvas::MARGIN as i32 + 6, 6),
                        canvas::text(14, &BLACK),
                    ))?;
                }
                let cells = panels.split_evenly((1, COLUMNS));
                for (panel, cell) in chunk.iter().zip(&cells) {
                    draw_success(cell, panel, &names)?;
                }
            }
        }
        Ok(())
    }
}

/// [`BINS`] bars over the values' range; a range of one value gets a small width
/// about it.
fn histogram(
    quantity: &'static str,
    unit: &'static str,
    values: &[f64],
    reached: usize,
    quantiles: Option<Quantiles>,
) -> Histogram {
    let low = values.iter().copied().fold(f64::INFINITY, f64::min);
    let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (low, high) = if values.is_empty() {
        (0.0, 1.0)
    } else if high - low > 1e-9 * low.abs().max(high.abs()) {
        (low, high)
    } else {
        let pad = (0.05 * low.abs()).max(1e-12);
        (low - pad, high + pad)
    };
    let mut counts = vec![0_u64; BINS];
    for &v in values {
        counts[bin_of(v, low, high, BINS)] += 1;
    }
    Histogram {
        quantity,
        unit,
        low,
        high,
        counts,
        quantiles,
        without: (reached - values.len()) as u64,
    }
}

/// The bin of `value` among `n` equal bins from `low` to `high` (the last includes
/// `high`).
fn bin_of(value: f64, low: f64, high: f64, n: usize) -> usize {
    let at = ((value - low) / (high - low) * n as f64).floor();
    if at.is_finite() {
        (at.max(0.0) as usize).min(n - 1)
    } else {
        0
    }
}

/// The runs `drawn` (a value and each phase's success) in [`PARAMETER_BINS`] bins
/// of the range `low..high`, or one bin when the range is a single value.
fn bins(low: f64, high: f64, drawn: &[(f64, Vec<bool>)], phases: usize) -> Vec<Bin> {
    let n = if high > low { PARAMETER_BINS } else { 1 };
    let width = (high - low) / n as f64;
    let mut bins: Vec<Bin> = (0..n)
        .map(|i| Bin {
            low: low + width * i as f64,
            high: if i + 1 == n {
                high
            } else {
                low + width * (i + 1) as f64
            },
            runs: 0,
            succeeded: vec![0; phases],
        })
        .collect();
    for (value, success) in drawn {
        let bin = &mut bins[if n == 1 {
            0
        } else {
            bin_of(*value, low, high, n)
        }];
        bin.runs += 1;
        for (count, ok) in bin.succeeded.iter_mut().zip(success) {
            *count += u64::from(*ok);
        }
    }
    bins
}

/// A tick label of an SI value in `scale`, with plotters' rounding dust about zero
/// (relative to the axis span) shown as 0.
fn scaled_tick(scale: &Scale, value: f64, span: f64) -> String {
    let value = if value.abs() < 1e-9 * span {
        0.0
    } else {
        value
    };
    scale.number(value)
}

fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Histogram,
) -> Result<(), DrawError> {
    let scale = Scale::for_values(h.unit, &[h.low, h.high]);
    let tallest = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let caption = match &h.quantiles {
        Some(q) => format!("{}: median {}", h.quantity, scale.quantity(q.p50)),
        None => h.quantity.to_string(),
    };
    let span = h.high - h.low;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, canvas::text(14, &BLACK))
        .margin(canvas::MARGIN)
        .x_label_area_size(36)
        .y_label_area_size(44)
        // A margin of 3 % each side keeps quantile lines at the extremes off the axes.
        .build_cartesian_2d(
            h.low - 0.03 * span..h.high + 0.03 * span,
            0.0..tallest * 1.12,
        )?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12))
        .x_desc(format!("{} ({})", h.quantity, scale.unit()))
        .y_desc("runs")
        .x_labels(5)
        .y_labels(5)
        .x_label_formatter(&|v| scaled_tick(&scale, *v, span))
        .y_label_formatter(&canvas::tick)
        .label_style(canvas::text(11, &BLACK))
        .axis_desc_style(canvas::text(12, &BLACK))
        .draw()?;
    if h.quantiles.is_none() {
        let why = if h.quantity == "settling time" {
            "no run settled in this phase"
        } else {
            "no valley in this phase"
        };
        chart.draw_series(std::iter::once(Text::new(
            why,
            (h.low + 0.05 * span, tallest * 0.6),
            canvas::text(12, &BLACK),
        )))?;
        return Ok(());
    }
    let width = span / BINS as f64;
    chart.draw_series(h.counts.iter().enumerate().filter(|(_, c)| **c > 0).map(
        |(i, &count)| {
            let x0 = h.low + width * i as f64;
            Rectangle::new([(x0, 0.0), (x0 + width, count as f64)], BAR.filled())
        },
    ))?;
    // The report's quantiles: 5 % and 95 % thin, the median thick.
    if let Some(q) = &h.quantiles {
        for (value, stroke) in [(q.p05, 1), (q.p50, 2), (q.p95, 1)] {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(value, 0.0), (value, tallest * 1.12)],
                canvas::PATH.stroke_width(stroke),
            )))?;
        }
    }
    if h.without > 0 {
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let (ox, oy) = area.get_base_pixel();
        area.draw(&Text::new(
            format!("{} runs without a value", h.without),
            (xs.end - ox - 4, ys.start - oy + 4),
            canvas::text(11, &BLACK).pos(Pos::new(HPos::Right, VPos::Top)),
        ))?;
    }
    Ok(())
}

fn draw_success<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &SuccessPanel,
    names: &[&str],
) -> Result<(), DrawError> {
    let (first, last) = match (panel.bins.first(), panel.bins.last()) {
        (Some(f), Some(l)) => (f.low * panel.factor, l.high * panel.factor),
        _ => return Ok(()),
    };
    let (x0, x1) = if last > first {
        (first, last)
    } else {
        (first - 0.5, first + 0.5)
    };
    let mut chart = ChartBuilder::on(area)
        .caption("success rate", canvas::text(14, &BLACK))
        .margin(canvas::MARGIN)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(x0..x1, 0.0..108.0)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12))
        .x_desc(panel.axis.clone())
        .y_desc("succeeded (%)")
        .x_labels(5)
        .y_labels(6)
        .x_label_formatter(&canvas::tick)
        .y_label_formatter(&canvas::tick)
        .label_style(canvas::text(11, &BLACK))
        .axis_desc_style(canvas::text(12, &BLACK))
        .draw()?;
    for (p, name) in names.iter().enumerate() {
        let colour = PHASES[p % PHASES.len()];
        let points: Vec<(f64, f64)> = panel
            .bins
            .iter()
            .filter(|b| b.runs > 0)
            .map(|b| {
                let centre = if last > first {
                    0.5 * (b.low + b.high) * panel.factor
                } else {
                    first
                };
                (centre, 100.0 * b.succeeded[p] as f64 / b.runs as f64)
            })
            .collect();
        chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))?;
        chart.draw_series(points.iter().map(|&at| Circle::new(at, 3, colour.filled())))?;
        // Several phases: each curve's phase named in its colour, bottom left.
        if names.len() > 1 {
            let (xs, ys) = chart.plotting_area().get_pixel_range();
            let (ox, oy) = area.get_base_pixel();
            let shown = names.len().min(6);
            if p < shown {
                area.draw(&Text::new(
                    format!("`{name}`"),
                    (
                        xs.start - ox + 6,
                        ys.end - oy - 6 - 14 * (shown - 1 - p) as i32,
                    ),
                    canvas::text(11, &colour).pos(Pos::new(HPos::Left, VPos::Bottom)),
                ))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::study::{
        FORMAT, PhaseInfo, RunRecord, Shard, StudySpec, SuccessRule, VERSION, Variation,
    };

    fn outcome(success: bool, final_error: f64, settling: Option<f64>) -> PhaseOutcome {
        PhaseOutcome {
            reached: true,
            success,
            ended_by: Some("run_end".to_string()),
            final_error: Some(final_error),
            peak_force: 2.0 * final_error,
            peak_speed: 1.0,
            settling_time: settling,
            energy_rise: 0.0,
        }
    }

    /// Ten runs of a mass error from -30 % to 30 %: the run with draw d has final
    /// error (d + 1) mm and fails when d > 0.2; only even runs settle.
    fn partial() -> Partial {
        let records = (0..10)
            .map(|i| {
                let d = -0.3 + 0.06 * i as f64 + 0.01;
                RunRecord {
                    run: i,
                    draws: vec![vec![d]],
                    phases: vec![outcome(
                        d <= 0.2,
                        (d + 1.0) * 1e-3,
                        (i % 2 == 0).then_some(0.5),
                    )],
                    failure: None,
                }
            })
            .collect();
        Partial {
            format: FORMAT.to_string(),
            version: VERSION,
            task: "regulate".to_string(),
            program: "0".to_string(),
            phases: vec![PhaseInfo {
                name: "regulate".to_string(),
                rule: SuccessRule::Settled,
            }],
            spec: StudySpec {
                runs: 10,
                seed: 0,
                variations: vec![
                    Variation::parse("model error mass", Some("-30%..30%")).expect("a range"),
                ],
                duration: None,
                dt: None,
            },
            shard: Shard::WHOLE,
            records,
        }
    }

    #[test]
    fn histograms_count_every_value_once_and_carry_the_reports_quantiles() {
        let partial = partial();
        let figure = Figure::new(&partial).expect("a figure");
        let row = &figure.phases[0];
        assert_eq!(row.histograms.len(), 5);
        let error = &row.histograms[0];
        assert_eq!(error.counts.iter().sum::<u64>(), 10);
        // Equal steps of 0.06 mm over a 0.54 mm range in 20 bins: the first and the
        // last bar hold one run each.
        assert_eq!(error.counts[0], 1);
        assert_eq!(error.counts[BINS - 1], 1);
        assert!((error.low - 0.71e-3).abs() < 1e-12 && (error.high - 1.25e-3).abs() < 1e-12);
        assert_eq!(error.quantiles, partial.report().phases[0].final_error);
        // Settling time: the five even runs have a value, the odd five have none.
        let settling = &row.histograms[3];
        assert_eq!(settling.counts.iter().sum::<u64>(), 5);
        assert_eq!(settling.without, 5);
        // A quantity with one value for every run still gets a bar.
        let energy = &row.histograms[4];
        assert_eq!(energy.counts.iter().sum::<u64>(), 10);
        assert!(energy.low < 0.0 && energy.high > 0.0);
        assert_eq!(row.succeeded, 9);
    }

    #[test]
    fn success_is_binned_over_the_varied_range() {
        let figure = Figure::new(&partial()).expect("a figure");
        assert_eq!(figure.success.len(), 1);
        let panel = &figure.success[0];
        assert_eq!(panel.axis, "model error mass (%)");
        assert_eq!(panel.bins.len(), PARAMETER_BINS);
        // Bins of 6 % from -30 %: run i (drawn at -29 % + 6 i %) falls in bin i, and
        // only the last (drawn at +25 %) failed.
        for (i, bin) in panel.bins.iter().enumerate() {
            assert_eq!(bin.runs, 1, "bin {i}");
            assert_eq!(bin.succeeded[0], u64::from(i < 9), "bin {i}");
        }
        assert!((panel.bins[0].low + 0.3).abs() < 1e-12);
        assert!((panel.bins[9].high - 0.3).abs() < 1e-12);
    }

    #[test]
    fn an_empty_study_is_refused() {
        let mut partial = partial();
        partial.records.clear();
        assert!(matches!(Figure::new(&partial), Err(Failure::Task(_))));
    }
}
