//! `imp run`: compiles a task (or loads a program) and simulates it on imp's
//! own arm, then prints what happened, phase by phase.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use imp_runtime::program::Program;
use imp_runtime::sim::{PhaseEnd, Progress, RunOptions, RuntimeError, TaskResult, run_streaming};

use crate::report::MessageFormat;
use imp_compiler::number::{self, Scale};

/// Flags of `imp run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// A `.imp` task file (compiled first) or a `.ron` program from `imp compile`.
    pub file: PathBuf,
    #[command(flatten)]
    pub simulation: SimulationArgs,
    /// Write the trace (one row per step) as CSV to this file.
    #[arg(long, value_name = "OUT.csv")]
    pub trace: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The task to run, when the file has several.
    #[arg(long)]
    pub task: Option<String>,
}

/// How long, how finely and with which seed to simulate: the flags `imp run`
/// and `imp plot` share.
#[derive(clap::Args)]
pub struct SimulationArgs {
    /// Simulated time, s (default: the world's `duration`).
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Control and integration step, s (default: the world's `dt`, 1 ms).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Seed of the random force (default: the world's `noise … seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The most control steps the run may take; a longer run is refused at once
    /// (E1005) [default: 10⁸].
    #[arg(long, value_name = "N")]
    pub max_steps: Option<u64>,
}

impl SimulationArgs {
    /// E1005 for the first flag that is not a positive, finite number of seconds.
    ///
    /// # Errors
    ///
    /// [`RuntimeError::Options`] naming the flag and its value.
    pub fn check(&self) -> Result<(), RuntimeError> {
        check_seconds(&[("--duration", self.duration), ("--dt", self.dt)])
    }

    /// The run options these flags ask for.
    pub fn options(&self, trace: bool, urdf: Option<String>) -> RunOptions {
        RunOptions {
            duration: self.duration,
            dt: self.dt,
            seed: self.seed,
            trace,
            trace_every: 1,
            urdf,
            max_steps: self.max_steps,
        }
    }
}

/// E1005 for the first of `flags` whose value is not a positive, finite number
/// of seconds.
///
/// # Errors
///
/// [`RuntimeError::Options`] naming the flag and its value.
pub fn check_seconds(flags: &[(&str, Option<f64>)]) -> Result<(), RuntimeError> {
    match flags
        .iter()
        .find(|(_, v)| v.is_some_and(|v| !v.is_finite() || v <= 0.0))
    {
        Some((flag, Some(value))) => Err(RuntimeError::Options {
            message: format!(
                "`{flag} {}`: give a positive, finite number of seconds",
                as_typed(*value)
            ),
        }),
        _ => Ok(()),
    }
}

/// A flag's value as the user could have typed it, exactly (it is echoed in an
/// error, not rounded like a result): plain decimals from 0.001 to a million,
/// else an exponent, because `{}` of an `f64` never uses one and `--dt 1e-300`
/// would print 300 digits.
fn as_typed(value: f64) -> String {
    if !value.is_finite() || value == 0.0 || (1e-3..1e6).contains(&value.abs()) {
        format!("{value}")
    } else {
        format!("{value:e}")
    }
}

/// Loads the program a path names: compiles a `.imp`, reads a `.ron`.
/// Diagnostics are printed; `None` means the caller should stop with the
/// returned exit code.
pub fn load_program(path: &Path, task: Option<&str>) -> Result<Program, ExitCode> {
    let Some(source) = crate::read_source(path) else {
        return Err(ExitCode::from(2));
    };
    let name = path.display().to_string();
    if path.extension().is_some_and(|e| e == "ron") {
        return Program::from_ron(&source).map_err(|e| crate::report::fail_with(&e, 1));
    }
    let compiled = imp_compiler::compile(&source, &name, &crate::FsFiles);
    crate::print_diagnostics(&compiled.diags, &name, &source, MessageFormat::Human)?;
    if compiled.has_errors() {
        let errors = compiled.diags.iter().filter(|d| d.is_error()).count();
        crate::report::err(&format!(
            "{}\n",
            imp_compiler::report::summary_line(&name, errors, compiled.diags.len() - errors)
        ));
        return Err(ExitCode::from(1));
    }
    crate::choose_task(&name, compiled.programs, task).map_err(|e| crate::report::fail(&e))
}

/// The text of a URDF robot's file: at the path the compiler resolved, or,
/// for a program moved since, beside the program file.
pub fn urdf_text(program: &Program, program_file: &Path) -> Result<Option<String>, ExitCode> {
    let imp_runtime::program::RobotSpec::Urdf { path, .. } = &program.robot else {
        return Ok(None);
    };
    let beside = program_file
        .parent()
        .map(|d| d.join(Path::new(path).file_name().unwrap_or_default()));
    match std::fs::read_to_string(path)
        .or_else(|e| beside.as_ref().map_or(Err(e), std::fs::read_to_string))
    {
        Ok(text) => Ok(Some(text)),
        Err(e) => Err(crate::report::fail(&crate::error::CliError::read(path, &e))),
    }
}

/// The first task's program, for commands that only need the robot.
pub fn load_program_any_task(path: &Path) -> Result<Program, ExitCode> {
    let Some(source) = crate::read_source(path) else {
        return Err(ExitCode::from(2));
    };
    let name = path.display().to_string();
    let compiled = imp_compiler::compile(&source, &name, &crate::FsFiles);
    compiled
        .programs
        .into_iter()
        .next()
        .ok_or_else(|| crate::report::fail(&crate::error::CliError::NoTask { file: name.clone() }))
}

pub fn run(args: RunArgs) -> ExitCode {
    let program = match load_program(&args.file, args.task.as_deref()) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let urdf = match urdf_text(&program, &args.file) {
        Ok(u) => u,
        Err(code) => return code,
    };
    if let Err(e) = args.simulation.check() {
        return crate::report::fail_with(&e, 2);
    }
    // The trace is streamed to its file row by row, never kept in memory.
    let options = args.simulation.options(false, urdf);
    let mut trace = args
        .trace
        .as_deref()
        .map(|path| TraceFile::new(path, &program));

    // A progress bar on stderr, shown only when the run takes over a second and
    // stderr is a terminal; its first frame already has its text.
    let started = Instant::now();
    let show_bar = std::io::stderr().is_terminal();
    let mut bar: Option<indicatif::ProgressBar> = None;
    // The duration the run was asked for (`--duration`, the world's, or the
    // phases'), as the simulator resolved it: the last progress says.
    let mut asked: Option<f64> = None;
    let mut progress = |p: Progress| {
        asked = Some(p.duration);
        let elapsed = started.elapsed();
        if !show_bar || elapsed < Duration::from_secs(1) {
            return;
        }
        advance(&mut bar, &p, elapsed.as_secs_f64(), || {
            indicatif::ProgressDrawTarget::stderr()
        });
    };
    let mut rows = trace.as_mut().map(|t| move |row: &[f64]| t.row(row));
    let result = run_streaming(
        &program,
        &options,
        &mut progress,
        rows.as_mut()
            .map(|r| r as &mut imp_runtime::sim::RowSink<'_>),
    );
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let result = result.and_then(|r| match trace {
        Some(t) => t.finish().map(|()| r),
        None => Ok(r),
    });
    let result = match result {
        // Options out of range (E1005) and an unwritable trace (E1008) are the
        // command line's fault: exit 2, as for every usage and IO error.
        Err(e @ (RuntimeError::Io { .. } | RuntimeError::Options { .. })) => {
            return crate::report::fail_with(&e, 2);
        }
        Err(e) => return crate::report::fail_with(&e, 1),
        Ok(r) => r,
    };
    let text = if args.json {
        // A summary is numbers and names: it always serializes.
        let mut s = serde_json::to_string(&result.summary).unwrap_or_default();
        s.push('\n');
        s
    } else {
        human_summary(&result.summary, asked)
    };
    match crate::report::out(&text) {
        // A task that ended in `fail` (issue 13 §6) ran as it should have, and says
        // so by its status: 3, apart from errors (1) and usage (2).
        Ok(()) if result.summary.result == TaskResult::Failed => ExitCode::from(TASK_FAILED),
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// The exit status of `imp run` when the task ended in `fail`.
pub const TASK_FAILED: u8 = 3;

/// A trace being written, row by row: the file is created at the first row, so a
/// run refused before it starts leaves no file behind.
struct TraceFile {
    path: PathBuf,
    columns: Vec<String>,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl TraceFile {
    /// The trace of `program`'s columns at `path` (the simulator refuses a start
    /// state without one value per joint, so its length is the joint count).
    fn new(path: &Path, program: &Program) -> Self {
        Self {
            path: path.to_path_buf(),
            columns: imp_runtime::sim::Trace::columns_of(program),
            out: None,
        }
    }

    /// Writes one row (after creating the file and its header, the first time).
    fn row(&mut self, row: &[f64]) -> Result<(), RuntimeError> {
        let path = &self.path;
        let out = match &mut self.out {
            Some(out) => out,
            None => self.out.insert(create(path, &self.columns)?),
        };
        imp_runtime::sim::write_csv_row(out, row).map_err(|e| io_error(path, &e))
    }

    /// Flushes the file (creating it, with its header, for a run with no rows).
    fn finish(self) -> Result<(), RuntimeError> {
        use std::io::Write as _;
        let mut out = match self.out {
            Some(out) => out,
            None => create(&self.path, &self.columns)?,
        };
        out.flush().map_err(|e| io_error(&self.path, &e))
    }
}

/// Creates the trace file and writes its header.
fn create(
    path: &Path,
    columns: &[String],
) -> Result<std::io::BufWriter<std::fs::File>, RuntimeError> {
    let file = std::fs::File::create(path).map_err(|e| io_error(path, &e))?;
    let mut out = std::io::BufWriter::new(file);
    imp_runtime::sim::write_csv_header(&mut out, columns).map_err(|e| io_error(path, &e))?;
    Ok(out)
}

/// E1008 for the trace file at `path`.
fn io_error(path: &Path, e: &std::io::Error) -> RuntimeError {
    RuntimeError::Io {
        message: format!("`{}`: {}", path.display(), crate::error::reason(e)),
    }
}

/// Shows progress `p`, `wall` seconds into the run, on the bar, creating the bar on
/// the draw target `target` gives at the first call: its text and position are set
/// before it is connected, so its first frame already has them.
fn advance(
    bar: &mut Option<indicatif::ProgressBar>,
    p: &Progress,
    wall: f64,
    target: impl FnOnce() -> indicatif::ProgressDrawTarget,
) {
    let message = progress_text(p.t, p.duration, wall);
    let position = (1000.0 * p.t / p.duration.max(f64::MIN_POSITIVE)) as u64;
    let b = bar.get_or_insert_with(|| {
        let b = indicatif::ProgressBar::hidden();
        b.set_length(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(message.clone());
        b.set_position(position);
        b.set_draw_target(target());
        b
    });
    b.set_message(message);
    b.set_position(position);
}

/// The progress bar's text: simulated time, the rate against the wall clock and the
/// time left, e.g. `1.2 s of 26 s simulated, 3.4 × real time, about 7 s left`.
fn progress_text(t: f64, duration: f64, wall: f64) -> String {
    let time = Scale::for_values("s", &[t, duration]);
    let rate = if wall > 0.0 { t / wall } else { 0.0 };
    let left = if rate > 0.0 {
        format!(
            "about {} left",
            number::quantity((duration - t).max(0.0) / rate, "s")
        )
    } else {
        "time left unknown".to_string()
    };
    format!(
        "{} of {} simulated, {} × real time, {left}",
        time.quantity(t),
        time.quantity(duration),
        number::number(rate)
    )
}

/// The summary as a readable report: every phase in order with how it ended, each
/// line's quantities in one unit (see [`imp_compiler::number`]). `asked` is the
/// duration the run was asked for: the simulator runs the whole number of steps
/// nearest it (`--duration 2 --dt 0.0007` is 2857 steps, 1.9999 s), and where that
/// is not what was asked the report prints both, with enough digits to differ, and
/// says why.
fn human_summary(s: &imp_runtime::sim::RunSummary, asked: Option<f64>) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let time = Scale::for_values("s", &[s.duration, s.dt]);
    // Off by at most half a step: the rounding, not a task that ended early (and
    // not the last bit of `steps × dt`).
    let rounded = asked.filter(|a| {
        let off = (a - s.duration).abs();
        off > 1e-9 * s.dt && off <= 0.5 * s.dt * (1.0 + 1e-9)
    });
    match rounded {
        Some(asked) => {
            let (ran, asked) = number::apart(s.duration / time.factor(), asked / time.factor());
            let unit = time.unit();
            let _ = writeln!(
                out,
                "task `{}`: {ran} {unit} simulated ({} of dt = {}, the whole number nearest the {asked} {unit} asked; {} per step)",
                s.task,
                counted(s.steps, "step"),
                time.quantity(s.dt),
                counted(s.substeps as u64, "plant sub-step")
            );
        }
        None => {
            let _ = writeln!(
                out,
                "task `{}`: {} simulated at dt = {} ({}, {} per step)",
                s.task,
                time.quantity(s.duration),
                time.quantity(s.dt),
                counted(s.steps, "step"),
                counted(s.substeps as u64, "plant sub-step")
            );
        }
    }
    let count = s.phases.len();
    for (i, p) in s.phases.iter().enumerate() {
        let _ = writeln!(out);
        let heading = format!("phase {} of {count} `{}`", i + 1, p.name);
        if p.ended_by == PhaseEnd::NotEntered {
            let why = if s.result == TaskResult::Unfinished {
                "the run ended before it"
            } else {
                "the supervisor never went there"
            };
            let _ = writeln!(out, "{heading}: never entered ({why})");
            continue;
        }
        let ended = match p.ended_by {
            PhaseEnd::Duration => "its duration elapsed",
            PhaseEnd::Condition => "its condition held",
            PhaseEnd::Timeout => "its timeout elapsed",
            PhaseEnd::RunEnd | PhaseEnd::NotEntered => "the run ended",
        };
        // Where the supervisor went, when that was not simply the next phase.
        let next = match p.next.as_deref() {
            None => String::new(),
            Some(end @ ("done" | "fail")) => format!(", then {end}"),
            Some(name) => format!(", then `{name}`"),
        };
        let _ = writeln!(
            out,
            "{heading}: {} → {} ({}), ended: {ended}{next}",
            instant(p.start),
            instant(p.end),
            number::quantity(p.end - p.start, "s"),
        );
        if p.samples == 0 {
            let _ = writeln!(out, "  no step ran in this phase: nothing was measured");
            continue;
        }
        phase_lines(&mut out, p);
    }
    // How the task ended (issue 13 §6): a failure is said last, with its phase.
    if s.result == TaskResult::Failed
        && let Some(p) = s.phases.iter().find(|p| p.next.as_deref() == Some("fail"))
    {
        let _ = writeln!(
            out,
            "\nthe task failed: phase `{}` ended into `fail` (exit status {TASK_FAILED})",
            p.name
        );
    }
    out
}

/// `1 step`, `3000 steps`: a count with its noun agreeing.
fn counted(n: u64, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// An instant on the run's clock in a phase line (a phase's start and end, when a
/// valley settled, when the hand grasped or released): in seconds with the
/// run-time digits of [`number::seconds`], as the trace's `t` column writes it, so
/// that it names its control tick (`1.2345 s` at 1 ms, which four significant
/// digits would print as `1.235 s`, a tick the run never had). Durations (a
/// phase's length, how long a valley held) keep four digits.
fn instant(t: f64) -> String {
    number::seconds(t)
}

/// The energy verdict of a phase (DESIGN §4, "energy monotonicity"): for a passive
/// phase, its largest rise of total energy judged against the runtime's tolerance (its
/// estimate of the integration error and of one held period's exchange; the word follows from the two numbers, both
/// stated); for a phase with active sources, the rise and the peak, not judged. The
/// line's energies share one unit, chosen from the values it prints.
fn energy_verdict(p: &imp_runtime::sim::PhaseSummary) -> String {
    // The stops that touched did work the controller does not sense (W0560): the
    // verdict counts it as supplied, and names each stop with its work.
    let stops: String = p
        .stops
        .iter()
        .map(|s| {
            let warning = imp_runtime::sim::RunWarning::unsensed_stop(&s.joint, s.work);
            format!("; {warning}, counted as supplied (W0560)")
        })
        .collect();
    format!("{}{stops}", judged_verdict(p))
}

/// [`energy_verdict`] without its stops.
fn judged_verdict(p: &imp_runtime::sim::PhaseSummary) -> String {
    let judged = |values: &[f64]| Scale::for_values("J", values);
    match p.energy_never_rose {
        Some(within) => {
            // The two numbers the word is judged from print apart whenever they differ,
            // so a line never says "rose by 1 mJ, above the tolerance 1 mJ".
            let energy = judged(&[p.energy_rise, p.energy_tolerance]);
            let (rise, tolerance) = number::apart(
                p.energy_rise / energy.factor(),
                p.energy_tolerance / energy.factor(),
            );
            let unit = energy.unit();
            let tolerance = format!(
                "tolerance {tolerance} {unit}: integration error and one period's sample-and-hold"
            );
            if !within {
                format!(
                    "PASSIVITY VIOLATED: total energy rose by {rise} {unit} with no active source, above the {tolerance}"
                )
            } else if p.energy_rise <= 0.0 {
                format!("passive: total energy never rose ({tolerance})")
            } else {
                format!(
                    "passive: total energy rose by at most {rise} {unit}, within the {tolerance}"
                )
            }
        }
        None => {
            let energy = judged(&[p.energy_rise, p.energy_peak]);
            let rise = if p.energy_rise <= 0.0 {
                "total energy never rose".to_string()
            } else {
                format!(
                    "total energy rose by at most {}",
                    energy.quantity(p.energy_rise)
                )
            };
            format!(
                "not judged, active sources ({}): {rise} (peak {})",
                p.active_sources.join(", "),
                energy.quantity(p.energy_peak)
            )
        }
    }
}

/// The measured lines of a phase that ran at least one step.
fn phase_lines(out: &mut String, p: &imp_runtime::sim::PhaseSummary) {
    use imp_runtime::sim::SETTLING_HOLD;
    use std::fmt::Write as _;
    // Position valleys in m, then orientation valleys' angles (issue 12) in deg.
    let angles = p
        .orientation_valleys
        .iter()
        .map(|v| (v, "orientation valley", "deg"));
    for (v, what, unit) in p.valleys.iter().map(|v| (v, "valley", "m")).chain(angles) {
        let scale = if unit == "deg" {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let (initial, last, band) = (
            scale * v.initial_error,
            scale * v.final_error,
            scale * v.settling_band,
        );
        let length = Scale::for_values(unit, &[initial, last, band]);
        let band = length.quantity(band);
        let settle = match v.settling_time {
            Some(t) => {
                let held = p.end - p.start - t;
                format!(
                    "settled after {}: within the band {band} for the last {}",
                    instant(t),
                    number::quantity(held, "s")
                )
            }
            None => format!(
                "not settled: not within the band {band} for the last {}",
                number::quantity(SETTLING_HOLD, "s")
            ),
        };
        let _ = writeln!(
            out,
            "  {what} `{}`: error {} → {}; {settle}",
            v.name,
            length.quantity(initial),
            length.quantity(last),
        );
    }
    for h in &p.hills {
        let length = Scale::for_values("m", &[h.min_clearance, h.radius]);
        let inside = if h.min_clearance <= 0.0 {
            " (it entered the hill's shape)"
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "  hill `{}`: closest approach {}, radius {}{inside}",
            h.name,
            length.quantity(h.min_clearance),
            length.quantity(h.radius)
        );
    }
    for g in &p.guards {
        let closest = if g.min_clearance.is_finite() {
            let length = Scale::for_values("m", &[g.min_clearance]);
            let overlap = if g.min_clearance < 0.0 {
                " (its sphere overlapped a hill's shape)"
            } else {
                ""
            };
            format!(
                "closest approach to a hill {}{overlap}",
                length.quantity(g.min_clearance)
            )
        } else {
            "no hill in this phase".to_string()
        };
        let _ = writeln!(out, "  guard `{}`: {closest}", g.name);
    }
    for c in &p.contacts {
        let line = match (c.mean_force, c.peak_to_peak) {
            (Some(mean), Some(range)) => {
                let force = Scale::for_values("N", &[mean, range, c.setpoint]);
                format!(
                    "contact force {} mean, {} peak to peak, in contact for {} samples (setpoint {})",
                    force.quantity(mean),
                    force.quantity(range),
                    c.samples_in_contact,
                    force.quantity(c.setpoint)
                )
            }
            _ => format!(
                "never in contact (setpoint {})",
                number::quantity(c.setpoint, "N")
            ),
        };
        let _ = writeln!(out, "  press `{}`: {line}", c.name);
    }
    // What the hand holds, and how that changed as the phase began (issue 13 §5).
    if let Some(payload) = &p.payload {
        let held = number::quantity(payload.held, "kg");
        let line = match &payload.change {
            Some(c) if c.kind == "grasp" => format!(
                "grasped `{}` at {} moving at {}: holds {held}; the capture took {} of kinetic energy",
                c.workpiece,
                instant(c.t),
                number::quantity(c.speed, "m/s"),
                number::quantity(c.energy_lost, "J")
            ),
            Some(c) => format!(
                "released `{}` at {} moving at {}: holds {held}; it took {} of kinetic energy with it",
                c.workpiece,
                instant(c.t),
                number::quantity(c.speed, "m/s"),
                number::quantity(c.energy_lost, "J")
            ),
            None => format!("holds {held}"),
        };
        let _ = writeln!(out, "  payload: {line}");
    }
    let _ = writeln!(
        out,
        "  peak interface force: {}",
        number::quantity(p.peak_interface_force, "N")
    );
    let speeds = Scale::for_values("m/s", &[p.peak_speed, p.speed_bound.unwrap_or(0.0)]);
    let bound = match p.speed_bound {
        Some(b) if p.speed_bound_exceeded => {
            format!(" — EXCEEDS the compiler's bound of {}", speeds.quantity(b))
        }
        Some(b) => format!(" (compiler's bound {})", speeds.quantity(b)),
        None => String::new(),
    };
    let _ = writeln!(
        out,
        "  peak speed: {}{bound}",
        speeds.quantity(p.peak_speed)
    );
    let _ = writeln!(out, "  energy: {}", energy_verdict(p));
    if p.saturated_ticks > 0 {
        let _ = writeln!(out, "  torque saturated in {} steps", p.saturated_ticks);
    }
    if p.damped_ticks > 0 {
        let _ = writeln!(
            out,
            "  near a singular configuration in {} steps (arm inertia added)",
            p.damped_ticks
        );
    }
    if p.passivity_ticks > 0 {
        // The time-domain passivity controller (runtime `controller::passivity`).
        let _ = writeln!(
            out,
            "  passivity controller acted in {} steps (joint damping set to remove up to {} a period)",
            p.passivity_ticks,
            number::quantity(p.passivity_excess, "J")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::sim::PhaseSummary;

    /// Runs `task` (a source text) with its world's duration and returns the report.
    fn report(source: &str) -> (imp_runtime::sim::RunSummary, String) {
        let compiled = imp_compiler::compile(source, "t.imp", &crate::FsFiles);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        let program = compiled.programs.into_iter().next().expect("one task");
        let options = SimulationArgs {
            duration: None,
            dt: None,
            seed: None,
            max_steps: None,
        }
        .options(false, None);
        let result = imp_runtime::sim::run(&program, &options).expect("the run");
        let text = human_summary(&result.summary, Some(result.summary.duration));
        (result.summary, text)
    }

    const ARM: &str = "robot arm = planar {\n    link upper length 0.5 m, mass 2 kg\n    link fore length 0.4 m, mass 1.5 kg\n}\nendpoint {\n    mass 2 kg\n}\n";

    #[test]
    fn counts_agree_and_instants_name_their_tick() {
        assert_eq!(counted(1, "plant sub-step"), "1 plant sub-step");
        assert_eq!(counted(4, "plant sub-step"), "4 plant sub-steps");
        assert_eq!(counted(0, "step"), "0 steps");
        // Four significant digits would print 1.235 s, a tick a 1 ms run never had.
        assert_eq!(instant(1.2345), "1.2345 s");
        assert_eq!(instant(123.4567), "123.4567 s");
        assert_eq!(instant(0.0), "0 s");
        let (_, text) = report(&format!(
            "{ARM}task t {{\n    valley v at (0.5 m, 0.3 m) stiffness 100 N/m damping 20 N*s/m\n}}\nworld {{\n    start q (40 deg, 60 deg)\n    duration 0.0123 s\n}}\n"
        ));
        let first = text.lines().next().expect("a header");
        assert!(
            first.ends_with("(12 steps, 1 plant sub-step per step)"),
            "{first}"
        );
        assert!(text.contains(": 0 s → 0.012 s (12 ms), ended"), "{text}");
    }

    #[test]
    fn a_refused_flag_is_echoed_as_typed_in_few_digits() {
        let message = |flag: &str, value: f64| match check_seconds(&[(flag, Some(value))]) {
            Err(RuntimeError::Options { message }) => message,
            other => panic!("{value}: {other:?}"),
        };
        assert_eq!(
            message("--dt", -1e-300),
            "`--dt -1e-300`: give a positive, finite number of seconds"
        );
        assert_eq!(
            message("--duration", -1e300),
            "`--duration -1e300`: give a positive, finite number of seconds"
        );
        assert!(message("--dt", -0.001).starts_with("`--dt -0.001`"));
        assert!(message("--dt", f64::NAN).starts_with("`--dt NaN`"));
        assert!(check_seconds(&[("--dt", Some(1e-300))]).is_ok());
    }

    #[test]
    fn the_progress_text_has_time_rate_and_time_left() {
        assert_eq!(
            progress_text(1.2, 26.0, 0.5),
            "1.2 s of 26 s simulated, 2.4 × real time, about 10.33 s left"
        );
        assert_eq!(
            progress_text(0.0, 26.0, 1.0),
            "0 s of 26 s simulated, 0 × real time, time left unknown"
        );
    }

    /// A terminal that keeps what is written to it.
    #[derive(Debug, Default, Clone)]
    struct Screen(std::sync::Arc<std::sync::Mutex<String>>);

    impl Screen {
        fn text(&self) -> String {
            self.0.lock().map(|s| s.clone()).unwrap_or_default()
        }
        fn write(&self, s: &str) -> std::io::Result<()> {
            if let Ok(mut text) = self.0.lock() {
                text.push_str(s);
            }
            Ok(())
        }
    }

    impl indicatif::TermLike for Screen {
        fn width(&self) -> u16 {
            160
        }
        fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> std::io::Result<()> {
            self.write(s)?;
            self.write("\n")
        }
        fn write_str(&self, s: &str) -> std::io::Result<()> {
            self.write(s)
        }
        fn clear_line(&self) -> std::io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn the_progress_bar_shows_its_text_from_its_first_frame() {
        // Issue 15: the bar's first frame had no time text (its message was set
        // after it was first drawn).
        let screen = Screen::default();
        let mut bar = None;
        let progress = Progress {
            t: 1.2,
            duration: 26.0,
            phase: 0,
        };
        advance(&mut bar, &progress, 0.5, || {
            indicatif::ProgressDrawTarget::term_like(Box::new(screen.clone()))
        });
        // The first frame drawn: the bar, its percentage (1.2 s of 26 s is 4.6 %),
        // then the text.
        let screen = screen.text();
        let first = screen.split('%').take(2).collect::<Vec<_>>();
        assert_eq!(first.len(), 2, "{screen:?}");
        assert!(first[0].ends_with("  5"), "{screen:?}");
        assert!(
            first[1].starts_with(" 1.2 s of 26 s simulated, 2.4 × real time, about 10.33 s left"),
            "{screen:?}"
        );
    }

    #[test]
    fn every_phase_is_listed_with_how_it_ended_even_one_never_entered() {
        let source = format!(
            "{ARM}task t {{\n    damper air 30 N*s/m\n    phase blink for 1 ns {{\n        valley far at (0.2 m, 0.6 m) stiffness 300 N/m\n    }}\n    phase go for 0.3 s {{\n        valley near at (0.55 m, 0.45 m) stiffness 300 N/m\n    }}\n    phase later for 1 s {{\n        valley rest at (0.5 m, 0.4 m) stiffness 300 N/m\n    }}\n}}\nworld {{\n    start q (6.14 deg, 76.26 deg)\n    duration 0.5 s\n}}\n"
        );
        let (summary, text) = report(&source);
        let names: Vec<(&str, PhaseEnd)> = summary
            .phases
            .iter()
            .map(|p| (p.name.as_str(), p.ended_by))
            .collect();
        assert_eq!(
            names,
            [
                ("blink", PhaseEnd::Duration),
                ("go", PhaseEnd::Duration),
                ("later", PhaseEnd::RunEnd),
            ]
        );
        // A phase of 1 ns runs no step: it must not claim to have settled with zero error
        // when the end-point was half a metre away.
        assert_eq!(summary.phases[0].samples, 0);
        assert!(
            text.contains("phase 1 of 3 `blink`: 0 s → 0 s (0 s), ended: its duration elapsed\n  no step ran in this phase: nothing was measured\n"),
            "{text}"
        );
        assert!(!text.contains("settled after"), "{text}");
        assert!(
            text.contains("phase 3 of 3 `later`: 0.3 s → 0.5 s (0.2 s), ended: the run ended"),
            "{text}"
        );
        let (summary, text) = report(&source.replace("duration 0.5 s", "duration 0.2 s"));
        assert_eq!(summary.phases[2].ended_by, PhaseEnd::NotEntered);
        assert!(
            text.contains("phase 3 of 3 `later`: never entered (the run ended before it)"),
            "{text}"
        );
    }

    #[test]
    fn settling_needs_the_error_held_in_its_band() {
        let source = format!(
            "{ARM}task t {{\n    damper air 30 N*s/m\n    phase go for 2 s {{\n        valley near at (0.55 m, 0.40 m) stiffness 300 N/m\n    }}\n}}\nworld {{\n    start q (6.14 deg, 76.26 deg)\n}}\n"
        );
        let (summary, text) = report(&source);
        let valley = &summary.phases[0].valleys[0];
        let settled = valley
            .settling_time
            .expect("a damped valley settles in 2 s");
        assert!(valley.final_error <= valley.settling_band, "{valley:?}");
        assert!(
            2.0 - settled >= imp_runtime::sim::SETTLING_HOLD,
            "{valley:?}"
        );
        assert!(text.contains("settled after"), "{text}");
        // The same motion cut short of the hold is not settled, whatever its error.
        let short = source.replace("for 2 s", &format!("for {} s", settled + 0.05));
        let (summary, text) = report(&short);
        assert_eq!(summary.phases[0].valleys[0].settling_time, None);
        assert!(text.contains("not settled: not within the band"), "{text}");
    }

    #[test]
    fn the_energy_verdict_states_its_tolerance_and_agrees_with_it() {
        let source = format!(
            "{ARM}task t {{\n    damper air 30 N*s/m\n    valley near at (0.55 m, 0.40 m) stiffness 300 N/m\n}}\nworld {{\n    start q (6.14 deg, 76.26 deg)\n    duration 1 s\n}}\n"
        );
        let (summary, text) = report(&source);
        let phase = &summary.phases[0];
        assert_eq!(
            phase.energy_never_rose,
            Some(phase.energy_rise <= phase.energy_tolerance)
        );
        let line = text
            .lines()
            .find(|l| l.starts_with("  energy: "))
            .expect("an energy line");
        assert!(line.contains("tolerance "), "{line}");
        if phase.energy_rise > 0.0 {
            assert!(!line.contains("never rose"), "{line}");
        }
    }

    /// A phase summary with the given energies, J, and active sources.
    fn phase(rise: f64, tolerance: f64, peak: f64, sources: &[&str]) -> PhaseSummary {
        PhaseSummary {
            name: "p".to_string(),
            start: 0.0,
            end: 1.0,
            ended_by: PhaseEnd::Duration,
            next: None,
            samples: 1000,
            valleys: Vec::new(),
            orientation_valleys: Vec::new(),
            peak_interface_force: 0.0,
            peak_speed: 0.0,
            speed_bound: None,
            speed_bound_exceeded: false,
            hills: Vec::new(),
            guards: Vec::new(),
            energy_rise: rise,
            energy_peak: peak,
            active_sources: sources.iter().map(|s| s.to_string()).collect(),
            energy_tolerance: tolerance,
            energy_never_rose: sources.is_empty().then_some(rise <= tolerance),
            saturated_ticks: 0,
            damped_ticks: 0,
            passivity_ticks: 0,
            passivity_excess: 0.0,
            stops: Vec::new(),
            contacts: Vec::new(),
            payload: None,
        }
    }

    /// The passivity controller's line appears exactly when it acted.
    #[test]
    fn the_passivity_controller_is_reported_when_it_acted_and_only_then() {
        let mut p = phase(0.0, 1e-3, 1.0, &[]);
        let mut out = String::new();
        phase_lines(&mut out, &p);
        assert!(!out.contains("passivity controller"), "{out}");
        p.passivity_ticks = 3;
        p.passivity_excess = 0.25;
        let mut out = String::new();
        phase_lines(&mut out, &p);
        assert!(
            out.contains(
                "passivity controller acted in 3 steps (joint damping set to remove up to 0.25 J a period)"
            ),
            "{out}"
        );
    }

    #[test]
    fn the_energy_word_follows_from_the_rise_and_the_tolerance_it_states() {
        // Each case: rise, tolerance, peak (J), active sources, and the line.
        let cases: &[(f64, f64, f64, &[&str], &str)] = &[
            (
                0.0,
                2e-4,
                1.4,
                &[],
                "passive: total energy never rose (tolerance 200 µJ: integration error and one period's sample-and-hold)",
            ),
            // The peak is not printed, so it does not choose the unit (it made this
            // line say `883.7e-9 mJ` … `0.03919 mJ`).
            (
                8.837e-13,
                3.919e-5,
                1.4,
                &[],
                "passive: total energy rose by at most 883.7e-9 µJ, within the tolerance 39.19 µJ: integration error and one period's sample-and-hold",
            ),
            (
                0.02429,
                0.001,
                1.4,
                &[],
                "PASSIVITY VIOLATED: total energy rose by 24.29 mJ with no active source, above the tolerance 1 mJ: integration error and one period's sample-and-hold",
            ),
            // At the tolerance is within it; just above it is not, and the two numbers
            // print apart.
            (
                0.001,
                0.001,
                1.4,
                &[],
                "passive: total energy rose by at most 1 mJ, within the tolerance 1 mJ: integration error and one period's sample-and-hold",
            ),
            (
                0.001_000_2,
                0.001,
                1.4,
                &[],
                "PASSIVITY VIOLATED: total energy rose by 1.0002 mJ with no active source, above the tolerance 1 mJ: integration error and one period's sample-and-hold",
            ),
            (
                0.0,
                1e-9,
                0.8131,
                &["workpiece weight"],
                "not judged, active sources (workpiece weight): total energy never rose (peak 0.8131 J)",
            ),
            (
                0.004741,
                1e-9,
                0.198,
                &["workpiece weight"],
                "not judged, active sources (workpiece weight): total energy rose by at most 0.004741 J (peak 0.198 J)",
            ),
        ];
        for &(rise, tolerance, peak, sources, line) in cases {
            assert_eq!(energy_verdict(&phase(rise, tolerance, peak, sources)), line);
        }
    }

    #[test]
    fn every_line_speaks_one_unit() {
        let source = format!(
            "{ARM}task t {{\n    damper air 30 N*s/m\n    valley near at (0.55 m, 0.40 m) stiffness 300 N/m\n    hill rock at (0.5 m, 0.3 m) radius 0.1 m height 0.2 J\n}}\nworld {{\n    start q (6.14 deg, 76.26 deg)\n    duration 1 s\n}}\n"
        );
        let (_, text) = report(&source);
        for line in text.lines() {
            for family in [&["m", "mm", "µm"][..], &["J", "mJ", "µJ", "nJ", "kJ"][..]] {
                let units: Vec<&str> = line
                    .split([' ', ',', ';', '(', ')'])
                    .filter(|w| family.contains(w))
                    .collect();
                assert!(units.windows(2).all(|w| w[0] == w[1]), "{line}");
            }
            assert!(!line.contains("-0 "), "{line}");
        }
    }
}
