//! `imp run`: compiles a task (or loads a program) and simulates it on imp's
//! own arm, then prints what happened, phase by phase.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use imp_runtime::program::Program;
use imp_runtime::sim::{Progress, RunOptions, RuntimeError, run_with_progress};

use crate::report::MessageFormat;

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
            message: format!("`{flag} {value}`: give a positive, finite number of seconds"),
        }),
        _ => Ok(()),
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
            crate::summary(&name, errors, compiled.diags.len() - errors)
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
    let options = args.simulation.options(args.trace.is_some(), urdf);

    // A progress bar on stderr, shown only when the run takes over a second
    // and stderr is a terminal.
    let started = Instant::now();
    let show_bar = std::io::stderr().is_terminal();
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut progress = |p: Progress| {
        if !show_bar || started.elapsed() < Duration::from_secs(1) {
            return;
        }
        let b = bar.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% simulated {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        b.set_position((1000.0 * p.t / p.duration.max(f64::MIN_POSITIVE)) as u64);
        b.set_message(format!("{:.2} s of {:.2} s", p.t, p.duration));
    };
    let result = run_with_progress(&program, &options, &mut progress);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let result = match result {
        Ok(r) => r,
        Err(e) => return crate::report::fail_with(&e, 1),
    };
    if let (Some(path), Some(trace)) = (&args.trace, &result.trace) {
        let written =
            std::fs::File::create(path).and_then(|f| trace.write_csv(std::io::BufWriter::new(f)));
        if let Err(e) = written {
            let error = RuntimeError::Io {
                message: format!("`{}`: {}", path.display(), crate::error::reason(&e)),
            };
            return crate::report::fail_with(&error, 2);
        }
    }
    let text = if args.json {
        // A summary is numbers and names: it always serializes.
        let mut s = serde_json::to_string(&result.summary).unwrap_or_default();
        s.push('\n');
        s
    } else {
        human_summary(&program, &result.summary)
    };
    match crate::report::out(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn mm(x: f64) -> String {
    if x.abs() < 0.1 {
        format!("{:.3} mm", x * 1e3)
    } else {
        format!("{x:.4} m")
    }
}

/// The summary as a readable report.
fn human_summary(program: &Program, s: &imp_runtime::sim::RunSummary) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "task `{}`: {:.3} s simulated at dt = {} ms ({} steps, {} plant sub-steps per step)",
        s.task,
        s.duration,
        s.dt * 1e3,
        s.steps,
        s.substeps
    );
    for p in &s.phases {
        let ended = match p.ended_by {
            imp_runtime::sim::PhaseEnd::Duration => "its duration elapsed",
            imp_runtime::sim::PhaseEnd::Condition => "its condition held",
            imp_runtime::sim::PhaseEnd::RunEnd => "the run ended",
        };
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "phase `{}`  {:.3} s → {:.3} s  (ended: {ended})",
            p.name, p.start, p.end
        );
        for v in &p.valleys {
            let settle = v.settling_time.map_or_else(
                || "not settled".to_string(),
                |t| format!("settled in {t:.3} s"),
            );
            let _ = writeln!(
                out,
                "  valley `{}`: error {} → {}, {settle}",
                v.name,
                mm(v.initial_error),
                mm(v.final_error)
            );
        }
        for h in &p.hills {
            let _ = writeln!(
                out,
                "  hill `{}`: closest approach {} (radius {})",
                h.name,
                mm(h.min_clearance),
                mm(h.radius)
            );
        }
        let _ = writeln!(
            out,
            "  peak interface force: {:.4} N",
            p.peak_interface_force
        );
        let bound = match p.speed_bound {
            Some(b) if p.speed_bound_exceeded => format!(" — EXCEEDS the bound of {b:.4} m/s"),
            Some(b) => format!(" (compiler's bound {b:.4} m/s)"),
            None => String::new(),
        };
        let _ = writeln!(out, "  peak speed: {:.4} m/s{bound}", p.peak_speed);
        let verdict = match p.energy_never_rose {
            Some(true) => format!(
                "passive: total energy never rose (largest rise {:.3e} J)",
                p.energy_rise
            ),
            Some(false) => format!(
                "PASSIVITY VIOLATED: total energy rose by {:.3e} J with no active source",
                p.energy_rise
            ),
            None => format!(
                "active sources ({}): energy rose by up to {:.3e} J",
                p.active_sources.join(", "),
                p.energy_rise
            ),
        };
        let _ = writeln!(out, "  energy: {verdict}");
        if p.saturated_ticks > 0 {
            let _ = writeln!(out, "  torque saturated in {} steps", p.saturated_ticks);
        }
        if p.damped_ticks > 0 {
            let _ = writeln!(
                out,
                "  near a singular configuration in {} steps (damped inversion)",
                p.damped_ticks
            );
        }
    }
    let _ = program;
    out
}
