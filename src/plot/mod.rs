//! `imp plot`: the paper's figures for a task — the isopotential maps of Fig. 3, the
//! motion of Fig. 4, the ellipses of gyration of Fig. 5 — and time plots of a run.
//!
//! Each kind is one module that first computes what it draws (plain data: SI units,
//! world frame) and then draws it on any plotters backend: SVG, or PNG when the output
//! path ends in `.png`. Drawing only goes through plotters' elements; text is laid out
//! with an embedded DejaVu Sans, so no system font is needed. The output is
//! deterministic: fixed sizes, no timestamps, the run's own fixed seeds.

mod canvas;
mod geometry;
mod gyration;
mod potential;
mod scene;
mod study;
mod timeseries;
mod trajectory;

use std::path::PathBuf;
use std::process::ExitCode;

use imp_runtime::sim::RunResult;

pub use scene::Plane;

/// Which figure to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Isopotential contours of the summed elastic potential, one panel per phase (Fig. 3).
    Potential,
    /// The arm at fixed intervals, the end-point path, invaders, hills and walls (Fig. 4).
    Trajectory,
    /// Ellipses of gyration of W = J I⁻¹ Jᵀ along the motion, and for a redundant
    /// planar arm at several configurations with the same end-point (Fig. 5).
    Gyration,
    /// Position error, interface force and components, speed (with the compiler's
    /// bound), distance to each hill (with its radius) and energy.
    Timeseries,
    /// A robustness study (FILE: `imp study --partial OUT.json`): histograms of each
    /// phase's final error, peak force, peak speed, settling time and energy rise, and
    /// the success rate over each varied parameter.
    Study,
}

/// Flags of `imp plot`.
#[derive(clap::Args)]
pub struct PlotArgs {
    /// A `.imp` task file or a `.ron` program; for `--kind study`, the partial result
    /// `imp study --partial OUT.json` wrote.
    pub file: PathBuf,
    /// The figure to draw.
    #[arg(long, value_enum)]
    pub kind: Kind,
    /// Where to write the figure: SVG, or PNG when the name ends in `.png`.
    #[arg(short, long, value_name = "OUT.svg")]
    pub output: PathBuf,
    /// The task to plot, when the file has several.
    #[arg(long)]
    pub task: Option<String>,
    /// Only this phase (potential: one panel; timeseries: errors of its valleys).
    #[arg(long)]
    pub phase: Option<String>,
    /// Time between arm snapshots, s (trajectory: 0.1 as in Fig. 4, longer for long runs
    /// so that about 16 snapshots are drawn; gyration: an eighth of the run, rounded up
    /// to 1, 2 or 5 times a power of ten).
    #[arg(long, allow_negative_numbers = true)]
    pub interval: Option<f64>,
    #[command(flatten)]
    pub simulation: crate::run::SimulationArgs,
    /// The plane drawn: x–y (default), x–z or y–z; planar arms have only x–y.
    #[arg(long, value_enum)]
    pub plane: Option<Plane>,
    /// Potential of a 3-D task: the out-of-plane coordinate of the slice, m (z for the
    /// x–y plane; default: the first valley target's).
    #[arg(long, value_name = "M")]
    pub slice_z: Option<f64>,
    /// The region drawn, m: `x0,y0,x1,y1` in the plot plane (potential, trajectory;
    /// default: framed on the task's targets, hills, paths, walls and motion).
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    pub view: Option<String>,
    /// Potential: draw the force field as arrows too.
    #[arg(long)]
    pub arrows: bool,
}

/// Why `imp plot` stopped.
#[derive(Debug)]
pub(crate) enum Failure {
    /// Bad flags or an unwritable output: exit 2.
    Usage(String),
    /// The task cannot be plotted (its robot or a run fails): exit 1.
    Task(String),
    /// A coded CLI error (an output that cannot be written).
    Cli(crate::error::CliError),
    /// Already printed (compiler diagnostics, unreadable files) with this exit code.
    Reported(ExitCode),
}

/// The file format, from the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Svg,
    Png,
}

/// Runs `imp plot`.
pub fn run(args: PlotArgs) -> ExitCode {
    use crate::error::CliError;
    match plot(&args) {
        Ok(done) => match crate::report::out(&format!("{done}\n")) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        },
        Err(Failure::Usage(message)) => crate::report::fail(&CliError::BadValue {
            message,
            help: "see `imp plot --help`".to_string(),
        }),
        Err(Failure::Task(message)) => crate::report::fail(&CliError::Plot { message }),
        Err(Failure::Cli(e)) => crate::report::fail(&e),
        Err(Failure::Reported(code)) => code,
    }
}

/// Loads the task, computes the figure and writes it; returns what was written.
fn plot(args: &PlotArgs) -> Result<String, Failure> {
    let format = output_format(args)?;
    check_numbers(args)?;
    if args.kind == Kind::Study {
        return plot_study(args, format);
    }
    let program =
        crate::run::load_program(&args.file, args.task.as_deref()).map_err(Failure::Reported)?;
    let urdf = crate::run::urdf_text(&program, &args.file).map_err(Failure::Reported)?;
    let scene = scene::Scene::new(&program, urdf.as_deref(), args.plane)?;
    let phases = chosen_phases(&program, args.phase.as_deref())?;
    let view = args.view.as_deref().map(parse_view).transpose()?;
    let (figure, note) = match args.kind {
        Kind::Potential => {
            let figure = potential::Figure::new(&scene, &phases, args.slice_z, args.arrows, view)?;
            let note = format!("{} phase panel(s)", figure.panels.len());
            (canvas::Figure::Potential(figure), note)
        }
        Kind::Trajectory => {
            let result = simulate(&program, urdf, args)?;
            let interval = args
                .interval
                .unwrap_or_else(|| trajectory::default_interval(result.summary.duration));
            let figure = trajectory::Figure::new(&scene, &result, interval, view)?;
            let note = format!(
                "{} snapshots every {}",
                figure.snapshots.len(),
                imp_compiler::number::quantity(interval, "s")
            );
            (canvas::Figure::Trajectory(figure), note)
        }
        Kind::Gyration => {
            let result = simulate(&program, urdf, args)?;
            let figure = gyration::Figure::new(&scene, &result, args.interval)?;
            let note = format!(
                "{} ellipses along the motion, {} configurations at one end-point",
                figure.along.ellipses.len(),
                figure.redundant.len()
            );
            (canvas::Figure::Gyration(figure), note)
        }
        Kind::Timeseries => {
            let result = simulate(&program, urdf, args)?;
            let figure = timeseries::Figure::new(&scene, &result, &phases)?;
            let note = format!("{} samples", figure.t.len());
            (canvas::Figure::Timeseries(figure), note)
        }
        // Drawn above from its partial result; a study reads no task.
        Kind::Study => return plot_study(args, format),
    };
    canvas::save(&figure, &args.output, format)?;
    Ok(format!("wrote `{}`: {note}", args.output.display()))
}

/// `--kind study`: the figure of a partial study result; returns what was written.
fn plot_study(args: &PlotArgs, format: Format) -> Result<String, Failure> {
    let figure = study::Figure::load(&args.file)?;
    let note = format!(
        "{} runs, {} phase row(s) of histograms, success over {} parameter(s)",
        figure.runs,
        figure.phases.len(),
        figure.success.len()
    );
    canvas::save(&canvas::Figure::Study(figure), &args.output, format)?;
    Ok(format!("wrote `{}`: {note}", args.output.display()))
}

/// SVG unless the output ends in `.png`; any other extension is a usage error.
fn output_format(args: &PlotArgs) -> Result<Format, Failure> {
    let extension = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(Failure::Usage(format!(
            "cannot tell the format of `{}`: name the output `….svg` or `….png`",
            args.output.display()
        ))),
    }
}

/// Durations and steps must be positive, the slice height finite.
fn check_numbers(args: &PlotArgs) -> Result<(), Failure> {
    let seconds = args
        .simulation
        .check()
        .and_then(|()| crate::run::check_seconds(&[("--interval", args.interval)]));
    if let Err(e) = seconds {
        return Err(Failure::Reported(crate::report::fail_with(&e, 2)));
    }
    if args.slice_z.is_some_and(|z| !z.is_finite()) {
        return Err(Failure::Usage(
            "--slice-z must be a finite number of metres".to_string(),
        ));
    }
    Ok(())
}

/// `--view x0,y0,x1,y1`: four finite numbers of metres with x0 < x1 and y0 < y1.
fn parse_view(text: &str) -> Result<geometry::Bounds, Failure> {
    let bad = || {
        Failure::Usage(format!(
            "--view `{text}` is not a region: give `x0,y0,x1,y1` in metres with x0 < x1 and y0 < y1"
        ))
    };
    let values: Vec<f64> = text
        .split(',')
        .map(|v| v.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match values[..] {
        [x0, y0, x1, y1] if values.iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1 => {
            Ok(geometry::Bounds { x0, x1, y0, y1 })
        }
        _ => Err(bad()),
    }
}

/// The indices of the phases to draw: all, or the one `--phase` names.
fn chosen_phases(
    program: &imp_runtime::program::Program,
    phase: Option<&str>,
) -> Result<Vec<usize>, Failure> {
    let Some(wanted) = phase else {
        return Ok((0..program.phases.len()).collect());
    };
    match program.phases.iter().position(|p| p.name == wanted) {
        Some(i) => Ok(vec![i]),
        None => {
            let names: Vec<&str> = program.phases.iter().map(|p| p.name.as_str()).collect();
            Err(Failure::Usage(format!(
                "task `{}` has no phase `{wanted}`; its phases are: {}",
                program.task,
                names.join(", ")
            )))
        }
    }
}

/// Runs the task with a trace of every step.
fn simulate(
    program: &imp_runtime::program::Program,
    urdf: Option<String>,
    args: &PlotArgs,
) -> Result<RunResult, Failure> {
    let options = args.simulation.options(true, urdf);
    let result = imp_runtime::sim::run(program, &options).map_err(|e| {
        let usage = matches!(e, imp_runtime::sim::RuntimeError::Options { .. });
        Failure::Reported(crate::report::fail_with(&e, if usage { 2 } else { 1 }))
    })?;
    match &result.trace {
        Some(trace) if !trace.is_empty() => Ok(result),
        _ => Err(Failure::Task(
            "the run recorded no samples; give a longer --duration".to_string(),
        )),
    }
}
