//! Robustness studies: a program run many times under perturbations drawn from
//! ranges (model error, start offsets, noise seeds, invader timing), in parallel,
//! with what each phase did summarised over the runs.
//!
//! The paper claims an impedance controller stays stable under substantial error
//! in its model; a study asks it of a given task. Run `i` of a study with seed `s`
//! draws its parameters from ChaCha8 seeded with `s` on stream `i`, so a run's
//! parameters and outcome depend on `(s, i)` alone: the result is the same on any
//! number of threads, and the shards `K/N` (runs `i ≡ K − 1 mod N`) of a study
//! merge into exactly the unsharded result ([`merge`]).
//!
//! A phase of a run **succeeds** when it did what it is for: a phase with an
//! `until` condition ended by its condition; a phase with only a duration ran it
//! out; a phase with neither (it lasts until the run ends) has every valley
//! settled, within [`SETTLING_FRACTION`](crate::sim::SETTLING_FRACTION) of its
//! initial error. A phase never reached, or a run that failed (it diverged), fails.

mod error;
mod parameter;

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, Ordering};

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use error::StudyError;
pub use parameter::{Parameter, Variation};

use crate::program::Program;
use crate::sim::{PhaseEnd, RunOptions, RunSummary, Simulation};

/// The most runs one study may ask for.
pub const MAX_RUNS: u64 = 1_000_000;

/// The `format` of a partial study's JSON document, and its version.
pub const FORMAT: &str = "imp-study";
pub const VERSION: u32 = 1;

/// What a study does: how many runs, the seed they are drawn with, what is
/// varied, and the run options every run shares.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySpec {
    pub runs: u64,
    pub seed: u64,
    pub variations: Vec<Variation>,
    /// Simulated time per run, s (the world's `duration` when `None`).
    pub duration: Option<f64>,
    /// Control step, s (the world's `dt` when `None`).
    pub dt: Option<f64>,
}

impl StudySpec {
    /// Checks the spec against `program`.
    ///
    /// # Errors
    ///
    /// E1304 for a number of runs out of range, E1310 for a parameter varied
    /// twice, E1309 for one the program has nothing to vary for.
    pub fn validate(&self, program: &Program) -> Result<(), StudyError> {
        if self.runs == 0 || self.runs > MAX_RUNS {
            return Err(StudyError::Runs {
                runs: self.runs,
                max: MAX_RUNS,
            });
        }
        let mut seen = BTreeSet::new();
        for v in &self.variations {
            if !seen.insert(v.parameter.to_string()) {
                return Err(StudyError::Repeated {
                    parameter: v.parameter.to_string(),
                });
            }
            parameter::applies(v, program)?;
        }
        Ok(())
    }

    fn options(&self, urdf: Option<&str>) -> RunOptions {
        RunOptions {
            duration: self.duration,
            dt: self.dt,
            seed: None,
            trace: false,
            trace_every: 1,
            urdf: urdf.map(str::to_string),
            max_steps: None,
        }
    }
}

/// A slice of a study: shard `index` of `count` (1-based) runs the runs `i` with
/// `i mod count = index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole study.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// `K/N` with 1 ≤ K ≤ N.
    ///
    /// # Errors
    ///
    /// [`StudyError::Shard`] (E1305).
    pub fn parse(text: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::Shard {
            text: text.to_string(),
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        Self::new(index, count).ok_or_else(bad)
    }

    /// Shard `index` of `count`, when 1 ≤ index ≤ count.
    pub fn new(index: u64, count: u64) -> Option<Self> {
        (1..=count)
            .contains(&index)
            .then_some(Self { index, count })
    }

    /// Whether run `run` belongs to this shard.
    pub fn contains(&self, run: u64) -> bool {
        run % self.count == self.index - 1
    }
}

/// What one run did in one phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseOutcome {
    /// Whether the run reached the phase.
    pub reached: bool,
    /// Whether the phase did what it is for (see the module's documentation).
    pub success: bool,
    /// `duration`, `condition` or `run_end`; `None` when not reached.
    pub ended_by: Option<String>,
    /// Largest distance of the end-point from a valley's target at the phase's
    /// end, m (`None` without valleys).
    pub final_error: Option<f64>,
    /// Peak |F_int|, N.
    pub peak_force: f64,
    /// Peak end-point speed, m/s.
    pub peak_speed: f64,
    /// The slowest valley's settling time, s (`None` when one never settled or
    /// the phase has no valley).
    pub settling_time: Option<f64>,
    /// Largest rise of total energy in the phase, J.
    pub energy_rise: f64,
}

/// Why a run of a study failed as a whole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFailure {
    /// The runtime's diagnostic code, e.g. `E1006` for a diverged run.
    pub code: String,
    pub message: String,
}

/// One run of a study: its index, the values drawn (one list per variation, in
/// the spec's order: one value, or one per joint for `start q`), and what each
/// phase of the program did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub run: u64,
    pub draws: Vec<Vec<f64>>,
    pub phases: Vec<PhaseOutcome>,
    pub failure: Option<RunFailure>,
}

impl RunRecord {
    fn failed_phases(&self) -> usize {
        self.phases.iter().filter(|p| !p.success).count()
    }

    fn worst_error(&self) -> f64 {
        self.phases
            .iter()
            .filter_map(|p| p.final_error)
            .fold(0.0, f64::max)
    }
}

/// How a phase's success is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SuccessRule {
    /// It ended by its `until` condition.
    Condition,
    /// It ran its duration out.
    Duration,
    /// Every valley settled.
    Settled,
}

impl SuccessRule {
    fn of(phase: &crate::program::Phase) -> Self {
        if phase.until.is_some() {
            Self::Condition
        } else if phase.duration.is_some() {
            Self::Duration
        } else {
            Self::Settled
        }
    }

    /// The rule in words.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Condition => "ended by its condition",
            Self::Duration => "ran its duration",
            Self::Settled => "every valley settled",
        }
    }
}

/// A phase of the studied program: its name and how success is judged.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhaseInfo {
    pub name: String,
    pub rule: SuccessRule,
}

/// The runs of (a shard of) a study: what `imp study --shard K/N --json` writes
/// and [`merge`] combines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    pub task: String,
    /// A digest of the program's RON text: shards of one study have the same.
    pub program: String,
    pub phases: Vec<PhaseInfo>,
    pub spec: StudySpec,
    pub shard: Shard,
    /// The shard's runs, in increasing index.
    pub records: Vec<RunRecord>,
}

/// The values run `run` draws for each variation of `spec` (ChaCha8 seeded with
/// the study's seed, on stream `run`).
pub fn draws(program: &Program, spec: &StudySpec, run: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(run);
    spec.variations
        .iter()
        .map(|v| {
            (0..parameter::width(v, program))
                .map(|_| match v.parameter {
                    Parameter::NoiseSeed => {
                        // Bounds are whole and at most 2⁵³: the span fits a u64.
                        let span = (v.high - v.low) as u64 + 1;
                        v.low + (rng.next_u64() % span) as f64
                    }
                    _ => v.low + (v.high - v.low) * rng.random::<f64>(),
                })
                .collect()
        })
        .collect()
}

/// The program run `run` of `spec` simulates: `program` with that run's draws
/// applied and the study's duration and step written into its world, so that
/// `imp run` on it gives the run's numbers (the worst case's reproduction).
pub fn variant(program: &Program, spec: &StudySpec, run: u64) -> Program {
    with_draws(program, spec, &draws(program, spec, run))
}

fn with_draws(program: &Program, spec: &StudySpec, draws: &[Vec<f64>]) -> Program {
    let mut changed = program.clone();
    for (v, values) in spec.variations.iter().zip(draws) {
        parameter::apply(v, values, &mut changed);
    }
    if let Some(duration) = spec.duration {
        changed.world.duration = duration;
    }
    if let Some(dt) = spec.dt {
        changed.world.dt = dt;
    }
    changed
}

/// What each phase of `program` did in a run that ended with `summary`.
fn outcomes(program: &Program, summary: Option<&RunSummary>) -> Vec<PhaseOutcome> {
    program
        .phases
        .iter()
        .enumerate()
        .map(|(i, phase)| {
            let reached = summary
                .and_then(|s| s.phases.get(i))
                .filter(|p| p.ended_by != PhaseEnd::NotEntered);
            let Some(p) = reached else {
                return PhaseOutcome {
                    reached: false,
                    success: false,
                    ended_by: None,
                    final_error: None,
                    peak_force: 0.0,
                    peak_speed: 0.0,
                    settling_time: None,
                    energy_rise: 0.0,
                };
            };
            let settled = p.valleys.iter().all(|v| v.settling_time.is_some());
            let success = match SuccessRule::of(phase) {
                SuccessRule::Condition => p.ended_by == PhaseEnd::Condition,
                SuccessRule::Duration => p.ended_by == PhaseEnd::Duration,
                SuccessRule::Settled => settled,
            };
            let settling_time = if settled && !p.valleys.is_empty() {
                p.valleys
                    .iter()
                    .filter_map(|v| v.settling_time)
                    .reduce(f64::max)
            } else {
                None
            };
            PhaseOutcome {
                reached: true,
                success,
                ended_by: Some(
                    match p.ended_by {
                        PhaseEnd::Duration => "duration",
                        PhaseEnd::Condition => "condition",
                        PhaseEnd::Timeout => "timeout",
                        PhaseEnd::RunEnd | PhaseEnd::NotEntered => "run_end",
                    }
                    .to_string(),
                ),
                final_error: p.valleys.iter().map(|v| v.final_error).reduce(f64::max),
                peak_force: p.peak_interface_force,
                peak_speed: p.peak_speed,
                settling_time,
                energy_rise: p.energy_rise,
            }
        })
        .collect()
}

/// Runs run `run` of `spec` and records it.
fn one_run(program: &Program, spec: &StudySpec, options: &RunOptions, run: u64) -> RunRecord {
    let draws = draws(program, spec, run);
    let changed = with_draws(program, spec, &draws);
    match crate::sim::run(&changed, options) {
        Ok(result) => RunRecord {
            run,
            draws,
            phases: outcomes(program, Some(&result.summary)),
            failure: None,
        },
        Err(error) => RunRecord {
            run,
            draws,
            phases: outcomes(program, None),
            failure: Some(RunFailure {
                code: miette::Diagnostic::code(&error)
                    .map(|c| c.to_string())
                    .unwrap_or_default(),
                message: error.to_string(),
            }),
        },
    }
}

/// FNV-1a of the program's RON text, as 16 hex digits.
fn digest(program: &Program) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in program.to_ron().bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{hash:016x}")
}

/// Runs shard `shard` of the study `spec` of `program` (`urdf`: the text of a
/// URDF robot) on `threads` threads (all cores when `None`), calling `progress`
/// with the number of runs done after each run.
///
/// # Errors
///
/// [`StudyError`] when the spec does not fit the program, or the unperturbed
/// program cannot be set up (E10xx); a run that fails is recorded, not an error.
pub fn run_study(
    program: &Program,
    spec: &StudySpec,
    shard: Shard,
    urdf: Option<&str>,
    threads: Option<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Partial, StudyError> {
    spec.validate(program)?;
    let options = spec.options(urdf);
    // Every run shares the program's set-up: a program that cannot run at all is
    // refused once, with its own code.
    Simulation::new(program, &options)?;
    let runs: Vec<u64> = (0..spec.runs).filter(|&i| shard.contains(i)).collect();
    let done = AtomicU64::new(0);
    let work = || {
        runs.par_iter()
            .map(|&i| {
                let record = one_run(program, spec, &options, i);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                record
            })
            .collect::<Vec<_>>()
    };
    let records = match threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_or_else(|_| work(), |pool| pool.install(work)),
        None => work(),
    };
    Ok(Partial {
        format: FORMAT.to_string(),
        version: VERSION,
        task: program.task.clone(),
        program: digest(program),
        phases: program
            .phases
            .iter()
            .map(|p| PhaseInfo {
                name: p.name.clone(),
                rule: SuccessRule::of(p),
            })
            .collect(),
        spec: spec.clone(),
        shard,
        records,
    })
}

/// Quantiles of one quantity over the runs that have it (nearest rank).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// How many runs had a value.
    pub count: u64,
    pub min: f64,
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

impl Quantiles {
    fn of(mut values: Vec<f64>) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let rank = |p: f64| values[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        Some(Self {
            count: n as u64,
            min: values[0],
            p05: rank(0.05),
            p50: rank(0.5),
            p95: rank(0.95),
            max: values[n - 1],
        })
    }
}

/// One phase over all runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseReport {
    pub name: String,
    pub rule: SuccessRule,
    /// Runs that reached the phase, and that succeeded in it.
    pub reached: u64,
    pub succeeded: u64,
    /// `succeeded / runs`.
    pub success_rate: f64,
    /// How the phase ended: by duration, by condition, by the run's end.
    pub ended_by_duration: u64,
    pub ended_by_condition: u64,
    pub ended_by_run_end: u64,
    /// m; N; m/s; s (runs in which every valley settled); J.
    pub final_error: Option<Quantiles>,
    pub peak_force: Option<Quantiles>,
    pub peak_speed: Option<Quantiles>,
    pub settling_time: Option<Quantiles>,
    pub energy_rise: Option<Quantiles>,
}

/// The worst run: most phases failed, then the largest final error, then the
/// lowest index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorstCase {
    pub run: u64,
    /// Each varied parameter by name with the values the run drew.
    pub parameters: Vec<(String, Vec<f64>)>,
    pub failed_phases: u64,
    pub failure: Option<RunFailure>,
    pub phases: Vec<PhaseOutcome>,
}

/// A whole study, summarised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyReport {
    pub task: String,
    pub spec: StudySpec,
    /// Runs that failed as a whole (diverged), by code.
    pub failed_runs: u64,
    pub phases: Vec<PhaseReport>,
    pub worst: WorstCase,
}

/// Merges the shards of one study into its report; the merged report equals the
/// unsharded study's.
///
/// # Errors
///
/// E1306 for partials of different studies, E1307 when shards are missing or
/// repeated (or nothing is given).
pub fn merge(partials: &[Partial]) -> Result<StudyReport, StudyError> {
    let Some(first) = partials.first() else {
        return Err(StudyError::Shards {
            what: "no partial result was given".to_string(),
        });
    };
    for p in partials {
        let differs = if p.task != first.task {
            Some("the task")
        } else if p.program != first.program {
            Some("the program")
        } else if p.spec != first.spec {
            Some("the study (runs, seed, variations or run options)")
        } else if p.phases != first.phases {
            Some("the phases")
        } else if p.shard.count != first.shard.count {
            Some("the number of shards")
        } else {
            None
        };
        if let Some(what) = differs {
            return Err(StudyError::DifferentStudies {
                what: what.to_string(),
            });
        }
    }
    let count = first.shard.count;
    let mut seen = BTreeSet::new();
    for p in partials {
        if !seen.insert(p.shard.index) {
            return Err(StudyError::Shards {
                what: format!("shard {}/{count} is given twice", p.shard.index),
            });
        }
    }
    if let Some(missing) = (1..=count).find(|k| !seen.contains(k)) {
        return Err(StudyError::Shards {
            what: format!("shard {missing}/{count} is missing"),
        });
    }
    let mut records: Vec<&RunRecord> = partials.iter().flat_map(|p| &p.records).collect();
    records.sort_by_key(|r| r.run);
    let whole = records.len() as u64 == first.spec.runs
        && records
            .iter()
            .enumerate()
            .all(|(i, r)| r.run == i as u64 && r.phases.len() == first.phases.len());
    if !whole {
        return Err(StudyError::Shards {
            what: "the runs of the shards are not the study's runs 0…N−1".to_string(),
        });
    }
    Ok(report(first, &records))
}

impl Partial {
    /// The partial result as one line of JSON (numbers round-trip exactly).
    pub fn to_json(&self) -> String {
        // A partial holds only strings, finite numbers and lists: it always serialises.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Reads what [`Partial::to_json`] wrote; `name` is shown in errors.
    ///
    /// # Errors
    ///
    /// [`StudyError::Partial`] (E1308) for text that is not a partial study of
    /// this format and version.
    pub fn from_json(name: &str, text: &str) -> Result<Self, StudyError> {
        let bad = |message: String| StudyError::Partial {
            name: name.to_string(),
            message,
        };
        let partial: Self = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        if partial.format != FORMAT || partial.version != VERSION {
            return Err(bad(format!(
                "format `{}` version {}, expected `{FORMAT}` version {VERSION}",
                partial.format, partial.version
            )));
        }
        if Shard::new(partial.shard.index, partial.shard.count).is_none() {
            return Err(bad(format!(
                "shard {}/{} does not exist",
                partial.shard.index, partial.shard.count
            )));
        }
        Ok(partial)
    }

    /// The report of a whole study (shard 1/1), or of this shard's runs alone.
    pub fn report(&self) -> StudyReport {
        let records: Vec<&RunRecord> = self.records.iter().collect();
        report(self, &records)
    }
}

fn report(head: &Partial, records: &[&RunRecord]) -> StudyReport {
    let runs = records.len().max(1) as f64;
    let phases = head
        .phases
        .iter()
        .enumerate()
        .map(|(i, info)| {
            let outcomes: Vec<&PhaseOutcome> = records.iter().map(|r| &r.phases[i]).collect();
            let reached: Vec<&&PhaseOutcome> = outcomes.iter().filter(|o| o.reached).collect();
            let count = |by: &str| {
                reached
                    .iter()
                    .filter(|o| o.ended_by.as_deref() == Some(by))
                    .count() as u64
            };
            let succeeded = outcomes.iter().filter(|o| o.success).count() as u64;
            let of = |f: &dyn Fn(&PhaseOutcome) -> Option<f64>| {
                Quantiles::of(reached.iter().filter_map(|o| f(o)).collect())
            };
            PhaseReport {
                name: info.name.clone(),
                rule: info.rule,
                reached: reached.len() as u64,
                succeeded,
                success_rate: succeeded as f64 / runs,
                ended_by_duration: count("duration"),
                ended_by_condition: count("condition"),
                ended_by_run_end: count("run_end"),
                final_error: of(&|o| o.final_error),
                peak_force: of(&|o| Some(o.peak_force)),
                peak_speed: of(&|o| Some(o.peak_speed)),
                settling_time: of(&|o| o.settling_time),
                energy_rise: of(&|o| Some(o.energy_rise)),
            }
        })
        .collect();
    let worst = records.iter().copied().max_by(|a, b| {
        a.failed_phases()
            .cmp(&b.failed_phases())
            .then(a.worst_error().total_cmp(&b.worst_error()))
            .then(b.run.cmp(&a.run))
    });
    let worst = worst.map_or_else(
        || WorstCase {
            run: 0,
            parameters: Vec::new(),
            failed_phases: 0,
            failure: None,
            phases: Vec::new(),
        },
        |w| WorstCase {
            run: w.run,
            parameters: head
                .spec
                .variations
                .iter()
                .zip(&w.draws)
                .map(|(v, d)| (v.parameter.to_string(), d.clone()))
                .collect(),
            failed_phases: w.failed_phases() as u64,
            failure: w.failure.clone(),
            phases: w.phases.clone(),
        },
    );
    StudyReport {
        task: head.task.clone(),
        spec: head.spec.clone(),
        failed_runs: records.iter().filter(|r| r.failure.is_some()).count() as u64,
        phases,
        worst,
    }
}
