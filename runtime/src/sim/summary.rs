//! What a run reports per phase: errors, peaks, clearances, settling and the energy verdict.

use serde::Serialize;

/// The settling band: a valley has settled once the end-point stays within this
/// fraction of its initial distance from the target (the usual 2 % criterion), or
/// within [`SETTLING_FLOOR`] when that is wider.
pub const SETTLING_FRACTION: f64 = 0.02;

/// The narrowest settling band, m (an end-point that starts on its target).
pub const SETTLING_FLOOR: f64 = 1e-6;

/// A valley has settled only if its error stayed in the band for at least this long
/// before the phase ended, s: a phase too short to hold proves nothing.
pub const SETTLING_HOLD: f64 = 0.1;

/// The relative slack by which a run's peak speed may pass the compiler's
/// speed bound before the summary says it EXCEEDS it: the bound holds for the
/// continuous closed loop, and a task that saturates at it (a bounded valley
/// reaching F/λ exactly) meets it in the simulation to rounding and the
/// integrator's error. The speed-ratio tests judge by the same slack.
pub const SPEED_BOUND_SLACK: f64 = 1e-6;

/// Absolute slack of the energy verdict, J.
pub const ENERGY_FLOOR: f64 = 1e-9;

fn is_zero_count(n: &u64) -> bool {
    *n == 0
}

fn is_zero_energy(x: &f64) -> bool {
    *x == 0.0
}

/// The whole run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    pub task: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Control step, s.
    pub dt: f64,
    /// Plant sub-steps per control step.
    pub substeps: usize,
    /// Control ticks run.
    pub steps: u64,
    /// How the task ended (issue 13 §6).
    pub result: TaskResult,
    /// Per joint, the ticks in which its torque was clamped at its effort limit.
    pub saturated_ticks: Vec<u64>,
    /// Every phase of the task in the program's order, entered or not.
    pub phases: Vec<PhaseSummary>,
}

/// How a task ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskResult {
    /// A phase ended into `done`, or the last phase ended with no outcome.
    Done,
    /// A phase ended into `fail` (`imp run` exits with status 3).
    Failed,
    /// The run ended, or stopped on an error, while a phase was active.
    Unfinished,
}

/// Why a phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseEnd {
    /// Its duration elapsed.
    Duration,
    /// Its `until` condition held.
    Condition,
    /// Its timeout (`after`) elapsed.
    Timeout,
    /// The run ended while it was active.
    RunEnd,
    /// The run ended before the phase began (its fields never commanded anything).
    NotEntered,
}

/// One phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseSummary {
    pub name: String,
    /// Run time at which the phase began and ended, s.
    pub start: f64,
    pub end: f64,
    pub ended_by: PhaseEnd,
    /// Where the supervisor went when the phase ended, when that was not the
    /// next phase in order (nor, after the last phase, the end): a phase's name,
    /// `done` or `fail` (issue 13 §6); absent too when the run ended in it or
    /// never entered it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub next: Option<String>,
    /// Control steps run in the phase (zero: it ended as soon as it began).
    pub samples: u64,
    /// Per valley of the phase.
    pub valleys: Vec<ValleySummary>,
    /// Orientation valleys (issue 12), errors in rad: the angle between the real
    /// end-point's orientation and the target (absent when the phase has none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub orientation_valleys: Vec<ValleySummary>,
    /// Peak |F_int| on the end-point, N.
    pub peak_interface_force: f64,
    /// Peak end-point speed, m/s.
    pub peak_speed: f64,
    /// The compiler's speed bound for this phase, m/s, when it has one.
    pub speed_bound: Option<f64>,
    /// Whether the peak speed exceeded the bound.
    pub speed_bound_exceeded: bool,
    /// Per hill of the phase.
    pub hills: Vec<HillSummary>,
    /// Per guard of the task (none written when the task has none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub guards: Vec<GuardSummary>,
    /// Largest rise of total energy within the phase, J: max over t₁ < t₂ of E(t₂) − E(t₁).
    pub energy_rise: f64,
    /// Largest total energy in the phase, J.
    pub energy_peak: f64,
    /// What can inject energy in this phase (empty: the phase is passive).
    pub active_sources: Vec<String>,
    /// The rise the energy verdict tolerates, J: the phase's summed estimate of the
    /// plant's integration error (see the `sim` module documentation), plus the
    /// largest energy the controller's sample-and-hold exchanged with the position,
    /// rotational and (redundant arm) joint fields in any one period
    /// (`controller::hold`, which the passivity observer's allowance reads too;
    /// a loop inside the sampled-data limit takes it back in the next ones; an
    /// unstable loop's growth over many periods is not tolerated and shows as a
    /// rise), plus [`ENERGY_FLOOR`]. Built from energy differences only, so
    /// independent of where a potential's zero lies.
    pub energy_tolerance: f64,
    /// For a passive phase, whether the largest rise stayed within
    /// `energy_tolerance`; `None` when the phase has active sources.
    pub energy_never_rose: Option<bool>,
    /// Ticks with at least one saturated joint torque.
    pub saturated_ticks: u64,
    /// Ticks in which the controller was near a singular configuration and added a
    /// fraction of the arm's inertia to the closed loop (for a redundant arm also
    /// inverting W damped), the passive regularisation of `controller::singular`:
    /// there the commanded impedance is only approximated.
    pub damped_ticks: u64,
    /// Ticks in which the passivity controller of `controller::passivity` acted: near
    /// a singular configuration the sampled loop's storage had risen, or was about to,
    /// beyond what a passive sampled loop exchanges, and the tick added the variable
    /// joint damper `−β I q̇`. Absent (zero) when it never acted, as on every ordinary
    /// task.
    #[serde(skip_serializing_if = "is_zero_count")]
    pub passivity_ticks: u64,
    /// The largest energy the passivity controller set out to take out in one period,
    /// J: the storage's excess over the observer's allowance plus the last period's
    /// generation. Absent (zero) when it never acted.
    #[serde(skip_serializing_if = "is_zero_energy")]
    pub passivity_excess: f64,
    /// Per joint whose stop touched in the phase, the work the stop did on the loop
    /// through the port the controller does not sense (`sim::plant`, "the stop's
    /// unsensed work"; W0560); the verdict counts it as supplied by the stop. Absent
    /// when no stop touched.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stops: Vec<StopSummary>,
    /// Per press of the phase (issue 13 §2); absent when it has none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub contacts: Vec<ContactSummary>,
    /// The payload the phase holds, and how it changed as the phase began (issue 13
    /// §5); absent for a program without `grasp` or `release`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadSummary>,
}

/// A joint's stop in a phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StopSummary {
    /// The joint.
    pub joint: String,
    /// The work the stop did on the loop through the port the controller does not
    /// sense, J: positive where it fed the loop's storage.
    pub work: f64,
    /// Whether the stop touched in the phase (the summary keeps only those).
    #[serde(skip)]
    pub touched: bool,
}

/// What the hand holds in a phase of a program that grasps or releases.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PayloadSummary {
    /// The mass held at the end-point during the phase, kg.
    pub held: f64,
    /// The change as the phase began: `grasp` or `release` of the workpiece; absent
    /// when the payload carried over from the phase before.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub change: Option<PayloadChange>,
}

/// A grasp or a release, at the start of its phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PayloadChange {
    /// `grasp` or `release`.
    pub kind: String,
    pub workpiece: String,
    /// Run time of the change, s.
    pub t: f64,
    /// The end-point's speed just before, m/s.
    pub speed: f64,
    /// The plant's kinetic energy the change took: a grasp's inelastic capture of
    /// the workpiece at rest (½ m_h m_w / (m_h + m_w) v² for a hand of effective
    /// mass m_h), or the kinetic energy the released workpiece takes with it, J.
    pub energy_lost: f64,
}

/// The contact force of one press while in contact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactSummary {
    /// The press primitive.
    pub name: String,
    /// The force it asks for, N.
    pub setpoint: f64,
    /// Samples in which a wall touched the end-point.
    pub samples_in_contact: u64,
    /// The end-point's force on the walls along the press direction, −F_walls · n,
    /// over the samples in contact, N: its mean and its peak-to-peak range
    /// (largest minus smallest); `None` without contact.
    pub mean_force: Option<f64>,
    pub peak_to_peak: Option<f64>,
    /// The press direction n (unit, world frame), and the running sum, smallest
    /// and largest force.
    #[serde(skip)]
    pub direction: [f64; 3],
    #[serde(skip)]
    sum: f64,
    #[serde(skip)]
    low: f64,
    #[serde(skip)]
    high: f64,
}

impl ContactSummary {
    /// A press of `setpoint` N along `direction` (normalised here; the
    /// program's validation refuses a zero one), before any sample.
    pub fn new(name: &str, setpoint: f64, direction: [f64; 3]) -> Self {
        let length = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
        Self {
            name: name.to_string(),
            setpoint,
            samples_in_contact: 0,
            mean_force: None,
            peak_to_peak: None,
            direction: if length > 0.0 {
                direction.map(|x| x / length)
            } else {
                direction
            },
            sum: 0.0,
            low: f64::INFINITY,
            high: f64::NEG_INFINITY,
        }
    }

    /// Records the wall force on the end-point at one sample, N (world frame);
    /// a zero force is no contact.
    pub fn record(&mut self, walls: [f64; 3]) {
        if walls.iter().all(|f| *f == 0.0) {
            return;
        }
        let force = -(0..3).map(|i| walls[i] * self.direction[i]).sum::<f64>();
        if !force.is_finite() {
            return;
        }
        self.samples_in_contact += 1;
        self.sum += force;
        self.low = self.low.min(force);
        self.high = self.high.max(force);
        self.mean_force = Some(self.sum / self.samples_in_contact as f64);
        self.peak_to_peak = Some(self.high - self.low);
    }
}

/// One valley of a phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValleySummary {
    pub name: String,
    /// Distance from the end-point to the target at the phase's start and end, m.
    pub initial_error: f64,
    pub final_error: f64,
    /// The settling band, m: [`SETTLING_FRACTION`] of the initial error, at least
    /// [`SETTLING_FLOOR`].
    pub settling_band: f64,
    /// Time from the phase's start until the error stays within `settling_band`, s;
    /// `None` unless it then stayed there for [`SETTLING_HOLD`] before the phase ended.
    pub settling_time: Option<f64>,
}

/// One hill of a phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HillSummary {
    pub name: String,
    /// Smallest distance from the end-point to the hill's shape, m (zero inside it).
    pub min_clearance: f64,
    /// The hill's radius of influence, m.
    pub radius: f64,
}

/// One guard of the task, in a phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GuardSummary {
    pub name: String,
    /// Closest approach of the guard's sphere to the shape of any hill of the phase,
    /// m: from the sphere's surface, negative where they overlapped (infinite, written
    /// as null, in a phase without hills).
    pub min_clearance: f64,
}

/// The running accumulation for one phase (allocated before the run starts).
#[derive(Clone, Debug)]
pub(crate) struct PhaseAccumulator {
    pub summary: PhaseSummary,
    pub entered: bool,
    /// Per valley, then per orientation valley: the last time the error was outside
    /// the band.
    pub last_outside: Vec<Option<f64>>,
    pub energy_min: f64,
    /// The summed energy error estimates of the phase's steps, J.
    pub energy_error: f64,
    /// The largest energy the sample-and-hold exchanged in one period of the phase, J.
    pub hold_peak: f64,
    /// Whether the supervisor made the phase active (its fields may still have
    /// commanded nothing, when it ended at once).
    pub visited: bool,
    /// Where the phase leads when it ends by its condition, and by its duration
    /// or timeout, empty for the next phase in order: names made before the run,
    /// taken into `summary.next`.
    pub next_names: [String; 2],
}

impl PhaseAccumulator {
    pub fn new(summary: PhaseSummary) -> Self {
        let n = summary.valleys.len() + summary.orientation_valleys.len();
        Self {
            summary,
            entered: false,
            last_outside: vec![None; n],
            energy_min: f64::INFINITY,
            energy_error: 0.0,
            hold_peak: 0.0,
            visited: false,
            next_names: [String::new(), String::new()],
        }
    }

    /// Records where the phase went after ending by `end`, unless that was the
    /// next phase in order or, after the last, the end (no allocation).
    pub fn record_next(&mut self, end: PhaseEnd) {
        let slot = usize::from(end != PhaseEnd::Condition);
        let name = std::mem::take(&mut self.next_names[slot]);
        self.summary.next = (!name.is_empty()).then_some(name);
    }

    /// Records one sample at run time `t`: per-valley errors (m), then per orientation
    /// valley (rad), per-hill distances, |F_int|, speed and total energy.
    pub fn record(
        &mut self,
        t: f64,
        valley_errors: impl Iterator<Item = f64>,
        hill_distances: impl Iterator<Item = f64>,
        force: f64,
        speed: f64,
        energy: f64,
    ) {
        let s = &mut self.summary;
        for ((valley, last), error) in s
            .valleys
            .iter_mut()
            .chain(s.orientation_valleys.iter_mut())
            .zip(self.last_outside.iter_mut())
            .zip(valley_errors)
        {
            if !self.entered {
                valley.initial_error = error;
                valley.settling_band = (SETTLING_FRACTION * error).max(SETTLING_FLOOR);
            }
            valley.final_error = error;
            // A NaN error counts as outside.
            if error > valley.settling_band || error.is_nan() {
                *last = Some(t);
            }
        }
        for (hill, d) in s.hills.iter_mut().zip(hill_distances) {
            hill.min_clearance = hill.min_clearance.min(d);
        }
        s.peak_interface_force = s.peak_interface_force.max(force);
        s.peak_speed = s.peak_speed.max(speed);
        if energy.is_finite() {
            self.energy_min = self.energy_min.min(energy);
            s.energy_rise = s.energy_rise.max(energy - self.energy_min);
            s.energy_peak = s.energy_peak.max(energy);
        }
        s.samples += 1;
        self.entered = true;
    }

    /// Adds a step's unsensed stop work per joint, J (in the order of the plant's
    /// joints; the summary holds one entry per joint with a range, `joints` its index).
    pub fn record_stops(&mut self, joints: &[usize], work: &[f64]) {
        for (stop, joint) in self.summary.stops.iter_mut().zip(joints) {
            let w = work.get(*joint).copied().unwrap_or(0.0);
            if w != 0.0 && w.is_finite() {
                stop.work += w;
                stop.touched = true;
            }
        }
    }

    /// Records one sample's clearance of each guard from the nearest hill of the
    /// phase, m, in the order of the summary's `guards`. No allocation.
    pub fn record_guards(&mut self, clearances: impl Iterator<Item = f64>) {
        for (guard, clearance) in self.summary.guards.iter_mut().zip(clearances) {
            guard.min_clearance = guard.min_clearance.min(clearance);
        }
    }

    /// Closes the phase at run time `end` (in place: no allocation).
    pub fn close(&mut self, end: f64, ended_by: PhaseEnd, dt: f64) {
        let s = &mut self.summary;
        s.end = end;
        s.ended_by = ended_by;
        for (valley, last) in s
            .valleys
            .iter_mut()
            .chain(s.orientation_valleys.iter_mut())
            .zip(&self.last_outside)
        {
            // In the band from `since` (the step after the last one outside) to the end.
            let since = last.map_or(s.start, |t| t + dt);
            let held = self.entered && end - since >= SETTLING_HOLD - 1e-9 * dt;
            valley.settling_time = held.then_some(since - s.start);
        }
        if let Some(bound) = s.speed_bound {
            s.speed_bound_exceeded = s.peak_speed > bound * (1.0 + SPEED_BOUND_SLACK);
        }
        if !self.entered {
            // Nothing was measured: no peak and no rise (the clearances stay infinite,
            // which JSON writes as null).
            s.energy_peak = 0.0;
        }
        // Only the stops that touched are reported (in place: no allocation).
        s.stops.retain(|stop| stop.touched);
        s.energy_tolerance = self.energy_error + self.hold_peak + ENERGY_FLOOR;
        s.energy_never_rose = s
            .active_sources
            .is_empty()
            .then_some(s.energy_rise <= s.energy_tolerance);
    }

    /// Marks a phase the run never reached, at run time `end`.
    pub fn never_entered(&mut self, end: f64, dt: f64) {
        self.summary.start = end;
        self.close(end, PhaseEnd::NotEntered, dt);
    }
}
