//! `imp study`: a task run many times under perturbations, in parallel, with a
//! report per phase and the worst case; `imp study merge` combines shards.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use imp_runtime::study::{
    Partial, PhaseOutcome, Quantiles, Shard, StudyError, StudyReport, StudySpec, Variation, merge,
    run_study, variant,
};

/// Flags of `imp study`.
#[derive(clap::Args)]
#[command(
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = "Parameters: `model error mass`, `model error length`, `model error friction` \
                  (ratios: -30%..30%), `start q` (an offset per joint: -2deg..2deg, rad or m), \
                  `noise seed` (whole numbers: 0..1000), `invader NAME time` (a ratio of the \
                  invader's time over its motion). Run i draws from the study seed and i alone, \
                  so the result is the same on any number of threads, and `--shard K/N` \
                  slices merge into exactly the whole study."
)]
pub struct StudyArgs {
    #[command(subcommand)]
    command: Option<StudyCommand>,
    /// A `.imp` task file (compiled first) or a `.ron` program from `imp compile`.
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// A parameter and the range it is drawn from, uniformly, e.g.
    /// `--vary "model error mass" -30%..30%`; repeat for several.
    #[arg(
        long,
        num_args = 2,
        value_names = ["NAME", "RANGE"],
        allow_hyphen_values = true
    )]
    vary: Vec<String>,
    /// A file of variations, one `NAME RANGE` a line (`#` starts a comment).
    #[arg(long, value_name = "FILE")]
    vary_file: Option<PathBuf>,
    /// Number of runs.
    #[arg(long, default_value_t = 100)]
    runs: u64,
    /// The study's seed: run i draws its parameters from it and i alone.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Simulated time per run, s (default: the world's `duration`).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Control and integration step, s (default: the world's `dt`).
    #[arg(long, allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only slice K of N (runs i with i mod N = K − 1); write it with `--partial`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Write the runs (of the shard) as a partial result for `imp study merge`.
    #[arg(long, value_name = "OUT.json")]
    partial: Option<PathBuf>,
    /// Write the worst case's program, to rerun with `imp run OUT.ron`.
    #[arg(long, value_name = "OUT.ron")]
    worst_program: Option<PathBuf>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
    /// The task to study, when the file has several.
    #[arg(long)]
    task: Option<String>,
}

#[derive(clap::Subcommand)]
enum StudyCommand {
    /// Merge the partial results of every shard of a study into its report.
    Merge {
        /// The files `imp study --shard K/N --partial OUT.json` wrote.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print the report as one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Prints a study error and returns exit code 2 (a usage error).
fn refuse(error: StudyError) -> ExitCode {
    let code = if matches!(error, StudyError::Run(_)) {
        1
    } else {
        2
    };
    crate::report::fail_with(&error, code)
}

/// Reports a failed write of `path` (E1204).
fn write_failed(path: &Path, error: &std::io::Error) -> ExitCode {
    crate::report::fail(&crate::error::CliError::write(path.display(), error))
}

/// Runs `imp study`.
pub fn run(args: StudyArgs) -> ExitCode {
    if let Some(StudyCommand::Merge { files, json }) = &args.command {
        return merge_files(files, *json);
    }
    // clap requires FILE unless `merge` was given.
    let Some(file) = &args.file else {
        return ExitCode::from(2);
    };
    if let Err(e) = crate::run::check_seconds(&[("--duration", args.duration), ("--dt", args.dt)]) {
        return crate::report::fail_with(&e, 2);
    }
    let program = match crate::run::load_program(file, args.task.as_deref()) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let urdf = match crate::run::urdf_text(&program, file) {
        Ok(u) => u,
        Err(code) => return code,
    };
    let mut variations = Vec::new();
    if let Some(path) = &args.vary_file {
        match read_vary_file(path) {
            Ok(v) => variations.extend(v),
            Err(code) => return code,
        }
    }
    // `--vary` takes exactly two values: the list is NAME, RANGE pairs.
    for pair in args.vary.chunks(2) {
        match Variation::parse(&pair[0], pair.get(1).map(String::as_str)) {
            Ok(v) => variations.push(v),
            Err(e) => return refuse(e),
        }
    }
    let shard = match args.shard.as_deref().map(Shard::parse).transpose() {
        Ok(s) => s.unwrap_or(Shard::WHOLE),
        Err(e) => return refuse(e),
    };
    let spec = StudySpec {
        runs: args.runs,
        seed: args.seed,
        variations,
        duration: args.duration,
        dt: args.dt,
    };
    if let Err(e) = spec.validate(&program) {
        return refuse(e);
    }

    // A progress bar on stderr when it is a terminal and the study takes over a second.
    let total = (0..spec.runs).filter(|&i| shard.contains(i)).count() as u64;
    let started = Instant::now();
    let show_bar = std::io::stderr().is_terminal();
    let bar: Mutex<Option<indicatif::ProgressBar>> = Mutex::new(None);
    let progress = |done: u64| {
        if !show_bar || started.elapsed() < Duration::from_secs(1) {
            return;
        }
        let Ok(mut bar) = bar.lock() else { return };
        let b = bar.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {eta} left")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        b.set_position(done);
    };
    let result = run_study(
        &program,
        &spec,
        shard,
        urdf.as_deref(),
        args.threads,
        &progress,
    );
    if let Ok(Some(b)) = bar.into_inner() {
        b.finish_and_clear();
    }
    let partial = match result {
        Ok(p) => p,
        Err(e) => return refuse(e),
    };
    let elapsed = started.elapsed();
    if let Some(path) = &args.partial
        && let Err(e) = std::fs::write(path, partial.to_json() + "\n")
    {
        return write_failed(path, &e);
    }
    let report = partial.report();
    if let Some(path) = &args.worst_program {
        let worst = variant(&program, &spec, report.worst.run);
        if let Err(e) = std::fs::write(path, worst.to_ron()) {
            return write_failed(path, &e);
        }
    }
    if args.json {
        return print_json(&report);
    }
    let simulated: f64 = total as f64 * spec.duration.unwrap_or(program.world.duration);
    if let Err(code) = crate::report::out(&human(&report, shard, &args, file)) {
        return code;
    }
    crate::report::err(&format!(
        "{total} runs in {} ({} simulated s per wall s)\n",
        imp_compiler::number::quantity(elapsed.as_secs_f64(), "s"),
        imp_compiler::number::number(simulated / elapsed.as_secs_f64().max(1e-9))
    ));
    ExitCode::SUCCESS
}

/// Reads a file of `NAME RANGE` lines.
fn read_vary_file(path: &Path) -> Result<Vec<Variation>, ExitCode> {
    let Some(text) = crate::read_source(path) else {
        return Err(ExitCode::from(2));
    };
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (name, range) = line.rsplit_once(char::is_whitespace).unwrap_or((line, ""));
        match Variation::parse(name, Some(range.trim()).filter(|r| !r.is_empty())) {
            Ok(v) => out.push(v),
            Err(e) => {
                crate::report::err(&format!("{}:{}:\n", path.display(), n + 1));
                return Err(refuse(e));
            }
        }
    }
    Ok(out)
}

fn merge_files(files: &[PathBuf], json: bool) -> ExitCode {
    let mut partials = Vec::new();
    for path in files {
        let Some(text) = crate::read_source(path) else {
            return ExitCode::from(2);
        };
        match Partial::from_json(&path.display().to_string(), &text) {
            Ok(p) => partials.push(p),
            Err(e) => return refuse(e),
        }
    }
    let report = match merge(&partials) {
        Ok(r) => r,
        Err(e) => return refuse(e),
    };
    if json {
        return print_json(&report);
    }
    match crate::report::out(&render(&report, Shard::WHOLE, None)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn print_json(report: &StudyReport) -> ExitCode {
    // A report is names and finite numbers: it always serializes.
    let text = serde_json::to_string(report).unwrap_or_default() + "\n";
    match crate::report::out(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// The command that reruns the worst case, from the flags given.
fn reproduce(args: &StudyArgs, file: &Path) -> String {
    let mut command = format!("imp study {}", file.display());
    if let Some(task) = &args.task {
        command += &format!(" --task {task}");
    }
    if let Some(path) = &args.vary_file {
        command += &format!(" --vary-file {}", path.display());
    }
    for pair in args.vary.chunks_exact(2) {
        command += &format!(" --vary \"{}\" {}", pair[0], pair[1]);
    }
    command += &format!(" --runs {} --seed {}", args.runs, args.seed);
    if let Some(d) = args.duration {
        command += &format!(" --duration {d}");
    }
    if let Some(dt) = args.dt {
        command += &format!(" --dt {dt}");
    }
    command + " --worst-program worst.ron && imp run worst.ron"
}

fn human(report: &StudyReport, shard: Shard, args: &StudyArgs, file: &Path) -> String {
    render(report, shard, Some(reproduce(args, file)))
}

/// The report as text.
fn render(report: &StudyReport, shard: Shard, reproduce: Option<String>) -> String {
    use imp_compiler::number::number;
    use std::fmt::Write as _;
    let mut out = String::new();
    let spec = &report.spec;
    let varied: Vec<String> = spec
        .variations
        .iter()
        .map(|v| format!("{} {}", v.parameter, v.range_text()))
        .collect();
    let runs = (0..spec.runs).filter(|&i| shard.contains(i)).count() as u64;
    let _ = writeln!(
        out,
        "study of task `{}`: {runs} runs{}, seed {}, varying {}",
        report.task,
        if shard == Shard::WHOLE {
            String::new()
        } else {
            format!(" (shard {}/{} of {})", shard.index, shard.count, spec.runs)
        },
        spec.seed,
        if varied.is_empty() {
            "nothing".to_string()
        } else {
            varied.join(", ")
        }
    );
    if report.failed_runs > 0 {
        let _ = writeln!(
            out,
            "{} runs failed as a whole (see the worst case)",
            report.failed_runs
        );
    }
    for p in &report.phases {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "phase `{}`: {} of {runs} succeeded ({} %; success: {}); reached by {}, ended by duration {}, condition {}, run end {}",
            p.name,
            p.succeeded,
            imp_compiler::number::number(100.0 * p.success_rate),
            p.rule.describe(),
            p.reached,
            p.ended_by_duration,
            p.ended_by_condition,
            p.ended_by_run_end
        );
        let _ = writeln!(
            out,
            "  {:<22} {:>11} {:>11} {:>11} {:>11} {:>11}",
            "", "min", "p5", "median", "p95", "max"
        );
        let rows: [(&str, &Option<Quantiles>, f64); 5] = [
            ("final error (mm)", &p.final_error, 1e3),
            ("peak force (N)", &p.peak_force, 1.0),
            ("peak speed (m/s)", &p.peak_speed, 1.0),
            ("settling time (s)", &p.settling_time, 1.0),
            ("energy rise (J)", &p.energy_rise, 1.0),
        ];
        for (label, q, scale) in rows {
            match q {
                Some(q) => {
                    let _ = writeln!(
                        out,
                        "  {label:<22} {:>11} {:>11} {:>11} {:>11} {:>11}",
                        number(q.min * scale),
                        number(q.p05 * scale),
                        number(q.p50 * scale),
                        number(q.p95 * scale),
                        number(q.max * scale)
                    );
                }
                None => {
                    let _ = writeln!(out, "  {label:<22} {:>11}", "—");
                }
            }
        }
    }
    let w = &report.worst;
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "worst case: run {} ({} phase{} failed)",
        w.run,
        w.failed_phases,
        if w.failed_phases == 1 { "" } else { "s" }
    );
    for (name, values) in &w.parameters {
        let shown: Vec<String> = values.iter().map(|v| format!("{v}")).collect();
        let _ = writeln!(out, "  {name} = {}", shown.join(", "));
    }
    if let Some(f) = &w.failure {
        let _ = writeln!(out, "  the run failed: [{}] {}", f.code, f.message);
    }
    for (info, o) in report.phases.iter().zip(&w.phases) {
        let _ = writeln!(out, "  phase `{}`: {}", info.name, outcome(o));
    }
    if let Some(command) = reproduce {
        let _ = writeln!(out, "  rerun: {command}");
    }
    out
}

fn outcome(o: &PhaseOutcome) -> String {
    use imp_compiler::number::number;
    if !o.reached {
        return "not reached".to_string();
    }
    let mut parts = vec![if o.success { "succeeded" } else { "FAILED" }.to_string()];
    if let Some(e) = o.final_error {
        parts.push(format!("final error {} mm", number(e * 1e3)));
    }
    parts.push(match o.settling_time {
        Some(t) => format!("settled in {} s", number(t)),
        None => "not settled".to_string(),
    });
    parts.push(format!("peak force {} N", number(o.peak_force)));
    parts.push(format!("peak speed {} m/s", number(o.peak_speed)));
    parts.push(format!("energy rise {} J", number(o.energy_rise)));
    parts.join(", ")
}
