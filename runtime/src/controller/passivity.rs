//! Passive at the control period: a time-domain passivity observer and controller
//! (Hannaford and Ryu, "Time-domain passivity control of haptic interfaces", IEEE
//! Trans. Robotics and Automation 18(1), 2002) on the closed loop of eq. (12), near
//! singular configurations.
//!
//! **What it treats.** The closed loops (R) and (R') of [`super::singular`] are
//! passive in continuous time with the storage
//! `E = ½ vᵀ M v + (the kinetic energy the loop keeps in joint motion) + U(x) + U_j(q)`.
//! The controller, however, is sampled: it holds its torque over each period `dt`.
//! Where the configuration changes fast within one period (a fast passage through or
//! near a singular configuration, joints turning at 10 rad/s and more), the held
//! torque no longer realises (R), and the sample-and-hold does work that the
//! continuous law would not: before this treatment, rises of E of up to 100 times the
//! verdict's estimate at 1 ms, vanishing as dt → 0 (`run_singular.rs`). Three
//! measures act at the period itself:
//!
//! 1. at the source, (R) and (R') pay for the regulariser's growth over the whole held
//!    period (`singular::held_epsilon_rate`): ε̇ is at least `(ε(q + dt q̇) − ε(q))/dt`;
//! 2. near a singular configuration the controller predicts, on its model, what the
//!    period it is about to hold will generate ([`super::prediction`]);
//! 3. what the hold adds or is predicted to add, this observer measures and this
//!    controller removes, in the same tick.
//!
//! **The observer.** At each tick `k` of a passive phase (no active source: the
//! simulator says which) the controller evaluates the storage `E_k` on its model,
//! less the work supplied through the port (the sensed interface force,
//! `vᵀ F_int`, and for a redundant arm the priority work, both by the trapezoid rule),
//! and keeps its smallest value so far, `E_min`. A passive sampled loop's `E_k` may
//! exceed `E_min` only by what the sample-and-hold exchanges and takes back: the held
//! fields' exchange in one period ([`super::hold`]: `−½ ΔF · Δx`, a redundant arm's
//! joint fields' `−½ Δτ · Δq`, the rotational fields' `−½ Δτ_r · Δθ`; the one
//! computation the verdict's tolerance reads too), the largest of which the verdict
//! tolerates, plus the simulator's integration error, which the allowance holds as
//! well (walls and joint stops act in the plant, not through the held command). That
//! allowance `A_k` — the largest one-period exchange so far, the error allowance the
//! simulator hands over ([`PassivityObserver::allow`]), and [`OBSERVER_FLOOR`] — is
//! the observer's threshold: the excess is `X_k = E_k − E_min − A_k`. It also needs
//! what the coming period, the one the tick's output is held over, will generate,
//! `G_k`: Hannaford and Ryu's observer likewise counts the energy of the interval the
//! output is about to be held over. Where the controller formed the prediction of
//! [`super::prediction`] (near a singular configuration, position and pose task),
//! `G_k` is that prediction: the held command's own generation over the coming
//! period, on the model, before it happens. Elsewhere `G_k` is what the last period
//! generated, `E_k − E_k−1 + R_k−1` (the storage's change plus what the damper held
//! over that period was to remove, `R_k−1`), taken to repeat.
//!
//! **The controller.** When `R_k = X_k + G_k > 0` the tick adds the variable damper
//! `τ_pc = −β I(q) q̇` (inertia-weighted joint damping, the form of the safe
//! command) and holds it over the next period. Its power on the closed loop is
//! `q̇ᵀ B (−β q̇) = −2 β T`, with `T` the loop's kinetic storage (`B` the loop's
//! inertia of (R)/(R'), `½ q̇ᵀ B q̇ = T`): it only dissipates, and from the
//! end-point's and the joints' motion alike, which a damper on the end-point alone
//! would not (near a singular configuration the energy sits in joint motion the
//! end-point does not see). Held over a period it scales the velocity by about
//! `1 − β dt`, so it removes `(1 − (1 − β dt)²) T`; the controller chooses
//! `β dt = 1 − √(1 − min(1, R_k / T))`, at most `β = 1/dt` (the velocity brought to
//! rest in one period, well inside the held damper's stability limit `β dt < 2`).
//!
//! **Where.** The controller acts on `R_k = X_k + G_k` only in ticks that take the
//! regularised loop (or follow one): near a singular configuration. Elsewhere, where
//! eq. (12) runs as written, it acts on the predicted generation alone:
//! `R_k = min(G_k, X_k + G_k)`, the part of what the coming period is predicted to
//! generate that would carry the storage beyond its allowance, and only when `G_k`
//! exceeds [`OBSERVER_FLOOR`]. The held command of eq. (12) as written generates too
//! where the joints are fast: within twice the regularisation's threshold
//! (`ρ ≤ r < 2ρ`, [`super::singular`]) on a fast approach or departure (0.32 J over
//! seven periods at 30 rad/s, and the periods just after the regularisation lets go),
//! and farther away as well: the redundant 3-link arm leaving its folded
//! configuration with its joints at 4–7 rad/s generated up to 6 mJ a period at
//! `r ≥ 2ρ` with ε = μ² = 0, 57 mJ against a 3.8 mJ tolerance over 30 periods
//! (`run_singular.rs`, `the_whole_grid_of_every_arm_is_passive`). So for the position
//! task the generation is predicted at every observed tick; the pose task predicts
//! within 2ρ only ([`super::pose`]). An excess the held command is not predicted to
//! generate is not acted on there: away from the regularised loop a rise the observer
//! sees is the integration error, the port's quadrature (a stiff wall giving energy
//! back through the sensed force) or the allowance lagging the phase's final
//! tolerance, not energy to take out (acting on it, as an earlier version did, damped
//! `tests/run/pick_and_place_timeout.imp`'s `back_off` for one tick on 0.39 µJ). A
//! slow task's held command generates far less than its allowance (the hold's own
//! share, which the compiler's sampled-data limits E0570 and E0571 keep from
//! accumulating and the verdict tolerates), so nothing is acted on: on every task of
//! the examples and `tests/run/` eq. (12) is unchanged; where it does act, the run's
//! summary says so (`passivity_ticks`, `passivity_excess`, and a line of `imp run`).
//! Phases with an active source (a moving target or invader, a bias force, noise, model error, a
//! workpiece's weight) are not observed: their energy may rightly rise, and the
//! verdict does not judge them either. `imp serve` observes exactly the phases `imp run`
//! observes, by the same rule ([`active_sources`]: the fields' and the world's the
//! program describes) and the same controller path (`Session` begins each phase's
//! observation at its `dt`); the integration error of the client's plant, which the
//! session cannot compute, the client may declare with each state (`energy_error`,
//! docs/protocol.md), and the allowance is then the simulator's; where the controller
//! acts, the reply says so (`passivity_damping`).
//!
//! **Why an observer and not an energy tank.** A tank would route every field's
//! power through a stored budget and change the commanded impedance whenever the
//! budget runs low, on ordinary tasks too; the observer measures the one quantity the
//! verdict judges and acts only where it exceeds what a passive sampled loop
//! exchanges, and only near a singular configuration.
//!
//! **What it cannot do.** Without the prediction it acts after the
//! fact and takes the coming period to generate what the last one did: where the
//! generation grows several-fold from one period to the next (the redundant 3-link
//! arm's regularisation switching on at 30 rad/s: +0.035, +0.21, +0.42 J in three
//! periods against a tolerance of 0.13 J), it lags, and a rise, once recorded, stays
//! in the verdict; with it the 3-link sweep stays within every run's tolerance
//! (`run_singular.rs`). The prediction is on the model: a model error, or a world
//! the controller does not sense, is outside it. It
//! knows the environment only through the sensed interface force: with force sensing
//! off, energy a wall or a joint stop gives back appears to it as a rise of E, and it
//! may damp a rebound near a singular configuration (passive, but not the commanded
//! impedance; the summary reports it).
//!
//! The observer allocates nothing.

/// The active sources among a phase's fields, by name: the task and rotational
/// fields that supply energy (a moving target or invader, a bias force or torque).
/// The fields' half of [`active_sources`], the one rule for what is observed.
pub fn active_fields(fields: &crate::field::FieldSet) -> impl Iterator<Item = &str> {
    let task = fields
        .task
        .iter()
        .filter(|(_, f)| f.is_active())
        .map(|(name, _)| name.as_str());
    let rotation = fields
        .rotation
        .iter()
        .filter(|(_, f)| f.is_active())
        .map(|(name, _)| name.as_str());
    task.chain(rotation)
}

/// The active sources of a phase, by name: its fields' ([`active_fields`] of `fields`,
/// the phase's fields as built) and those of the world `program` describes, which
/// only its `world` block names: a white-noise force or torque (`noise`), a model
/// error (`model error`), and the workpiece's weight while the phase holds it
/// (`payload`, kg) under gravity (`workpiece weight`). A phase with none is passive:
/// the verdict judges it and the observer watches it. The one rule for `imp run`
/// (the simulator's phase summaries, `PhaseSummary::active_sources`) and `imp serve`
/// (`Session`, which serves the program's world as the task's author described it).
pub fn active_sources(
    program: &crate::program::Program,
    fields: &crate::field::FieldSet,
    payload: f64,
) -> Vec<String> {
    let mut sources: Vec<String> = active_fields(fields).map(str::to_string).collect();
    let world = &program.world;
    // A white-noise force or torque (the torque may come alone, issue 12).
    if world
        .noise
        .as_ref()
        .is_some_and(|n| n.strength > 0.0 || n.torque.is_some_and(|t| t > 0.0))
    {
        sources.push("noise".to_string());
    }
    let e = &world.model_error;
    if e.mass != 0.0 || e.length != 0.0 || e.friction != 0.0 {
        sources.push("model error".to_string());
    }
    let gravity = match &program.robot {
        crate::program::RobotSpec::Planar { gravity, .. }
        | crate::program::RobotSpec::Spherical { gravity, .. }
        | crate::program::RobotSpec::Urdf { gravity, .. } => *gravity,
    };
    if payload > 0.0 && gravity != [0.0; 3] {
        sources.push("workpiece weight".to_string());
    }
    sources
}

/// The smallest excess the controller acts on, J: the verdict's own floor.
pub const OBSERVER_FLOOR: f64 = crate::sim::ENERGY_FLOOR;

/// The observer's state over one phase, and what it commanded last.
#[derive(Clone, Debug, Default)]
pub struct PassivityObserver {
    /// Whether the current phase is observed (passive, the simulator says).
    enabled: bool,
    /// The control period, s.
    dt: f64,
    /// Ticks observed in the phase.
    ticks: u64,
    /// The smallest observed storage of the phase, J.
    storage_min: f64,
    /// The work supplied through the port since the phase began, J, and the port's
    /// power at the last tick, W.
    port_work: f64,
    last_port_power: f64,
    /// The largest one-period hold exchange of the phase, J.
    hold_peak: f64,
    /// The integration error allowance the simulator hands over, J.
    allowance: f64,
    /// The last tick's observed storage (J) and the energy its damper was to remove
    /// over the period since (J), for the generation of the last period.
    last_storage: f64,
    planned: f64,
    /// The generation the last tick predicted for the period since, J (NaN when it
    /// predicted none).
    last_predicted: f64,
    /// Whether the last tick was regularised.
    was_regularised: bool,
    /// What the last tick set out to remove, R_k (J, zero when not acting), and its
    /// damping β (1/s).
    excess: f64,
    damping: f64,
}

/// What the observer sees at one tick (controller model values).
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    /// The generation of the coming held period predicted on the model
    /// ([`super::prediction`]), J, where the controller formed it (every observed tick
    /// of the position task; near a singular configuration for the pose task); `None`
    /// elsewhere.
    pub predicted: Option<f64>,
    /// The closed loop's storage E_k, J.
    pub storage: f64,
    /// Its kinetic part T_k, J.
    pub kinetic: f64,
    /// The power supplied through the port (sensed interface force, priority power), W.
    pub port_power: f64,
    /// What the last period's held command exchanged with the fields, J
    /// ([`super::hold`]: the one computation the verdict's tolerance reads too).
    pub hold_exchange: f64,
    /// Whether the tick took the regularised loop of [`super::singular`] (ε > 0 or
    /// a damping shift μ² > 0): near a singular configuration.
    pub regularised: bool,
}

impl PassivityObserver {
    /// An observer, not yet observing.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a phase: observed when `passive`, at the control period `dt` (s).
    pub fn begin_phase(&mut self, passive: bool, dt: f64) {
        self.enabled = passive && dt.is_finite() && dt > 0.0;
        self.dt = dt;
        self.ticks = 0;
        self.storage_min = f64::INFINITY;
        self.port_work = 0.0;
        self.last_port_power = 0.0;
        self.hold_peak = 0.0;
        self.allowance = 0.0;
        self.last_storage = f64::NAN;
        self.planned = 0.0;
        self.last_predicted = f64::NAN;
        self.was_regularised = false;
        self.excess = 0.0;
        self.damping = 0.0;
    }

    /// The error allowance of the energy's measurement so far in the phase, J (the
    /// simulator's summed integration error estimate).
    pub fn allow(&mut self, allowance: f64) {
        if allowance.is_finite() && allowance >= 0.0 {
            self.allowance = allowance;
        }
    }

    /// Whether the current phase is observed.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// Whether the last observed tick was regularised.
    pub fn was_regularised(&self) -> bool {
        self.was_regularised
    }

    /// What the last tick set out to remove, `R_k = X_k + G_k`, J (zero when the
    /// controller did not act).
    pub fn excess(&self) -> f64 {
        self.excess
    }

    /// The damping β the last tick commanded, 1/s (zero when it did not act).
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Observes tick `k` and returns the damping β (1/s) of `τ_pc = −β I q̇` to hold
    /// over the next period: zero unless the storage exceeds its smallest value of
    /// the phase by more than the allowance. A non-finite observation is not acted
    /// on (the torque check refuses it).
    pub fn observe(&mut self, seen: &Observation) -> f64 {
        self.excess = 0.0;
        self.damping = 0.0;
        if !self.enabled {
            return 0.0;
        }
        let finite = seen.storage.is_finite() && seen.kinetic.is_finite();
        if self.ticks > 0 {
            // The port's work over the last period (trapezoid) and the hold's exchange.
            self.port_work += 0.5 * (self.last_port_power + seen.port_power) * self.dt;
            if seen.hold_exchange.is_finite() {
                self.hold_peak = self.hold_peak.max(seen.hold_exchange);
            }
        }
        self.last_port_power = seen.port_power;
        self.ticks += 1;
        let storage = seen.storage - self.port_work;
        let last_predicted =
            std::mem::replace(&mut self.last_predicted, seen.predicted.unwrap_or(f64::NAN));
        if !finite || !storage.is_finite() {
            self.last_predicted = f64::NAN;
            return 0.0;
        }
        self.storage_min = self.storage_min.min(storage);
        // What the sampled loop generated over the last period: the storage's change
        // plus what the damper held over it was to remove. Without a prediction, the
        // coming period, held at nearly the same state, is taken to generate as much
        // again. With one for the last period, the change less its prediction is what
        // the held command did not generate: the fields' hold exchange and the
        // dissipation, taken to repeat while the prediction gives the rest.
        let changed = storage - self.last_storage + self.planned;
        let generated = if changed.is_finite() {
            changed.max(0.0)
        } else {
            0.0
        };
        let not_generated = changed - last_predicted;
        self.last_storage = storage;
        self.planned = 0.0;
        // Only near a singular configuration (this tick or the last one regularised):
        // elsewhere the held loop exchanges no more than the hold's share, which the
        // compiler's sampled-data limits (E0570, E0571) keep from accumulating.
        let near_singular = seen.regularised || self.was_regularised;
        self.was_regularised = seen.regularised;
        let allowed = self.hold_peak + self.allowance + OBSERVER_FLOOR;
        let excess = storage - self.storage_min - allowed;
        let remove = match (near_singular, seen.predicted) {
            // Regularised (this tick or the last): the excess and the coming period's
            // generation, predicted where the controller formed it, else taken to be
            // the last period's.
            (true, predicted) => excess + predicted.map_or(generated, |g| g.max(0.0)),
            // Eq. (12) as written: only what the held period
            // is predicted to generate itself, where the storage it is predicted to
            // reach (the excess, the generation, and the rest of the last period's
            // change) lies beyond the allowance.
            (false, Some(g)) if g > OBSERVER_FLOOR && not_generated.is_finite() => {
                g.min(excess + g + not_generated)
            }
            _ => 0.0,
        };
        if remove <= 0.0 || seen.kinetic <= 0.0 {
            return 0.0;
        }
        // β dt = 1 − √(1 − min(1, R/T)): one held period removes R of T.
        let fraction = (remove / seen.kinetic).min(1.0);
        let beta_dt = 1.0 - (1.0 - fraction).sqrt();
        self.planned = fraction * seen.kinetic;
        self.excess = remove;
        self.damping = beta_dt / self.dt;
        self.damping
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(storage: f64, kinetic: f64) -> Observation {
        Observation {
            predicted: None,
            storage,
            kinetic,
            port_power: 0.0,
            hold_exchange: 0.0,
            regularised: true,
        }
    }

    /// A storage that only falls is never acted on; a rise beyond the allowance is,
    /// with the damping that removes the excess and the last period's generation in
    /// one held period; away from a singular configuration, and in a phase that is
    /// not observed, nothing is acted on.
    #[test]
    fn it_acts_only_on_a_rise_beyond_the_allowance_near_a_singular_configuration() {
        let dt = 1e-3;
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        for e in [10.0, 9.0, 8.5, 8.5] {
            assert_eq!(o.observe(&seen(e, 1.0)), 0.0);
        }
        o.allow(0.1);
        // 50 mJ in one period, inside the 0.1 J allowance: (8.55 − 8.5 − 0.1) + 0.05 < 0.
        assert_eq!(o.observe(&seen(8.55, 1.0)), 0.0, "within the allowance");
        // 0.35 J more: the excess 0.3 J plus the period's 0.35 J are to go.
        let beta = o.observe(&seen(8.9, 1.0));
        let remove = (8.9 - 8.5 - 0.1 - OBSERVER_FLOOR) + 0.35;
        assert!((o.excess() - remove).abs() < 1e-12, "{}", o.excess());
        // (1 − β dt)² T = T − R.
        let kept = (1.0 - beta * dt).powi(2);
        assert!((kept - (1.0 - remove)).abs() < 1e-12, "{beta}");
        // More than the kinetic energy: at most β = 1/dt.
        assert_eq!(o.observe(&seen(20.0, 1.0)), 1.0 / dt);

        // The same rise where the loop is eq. (12) as written (not regularised, this
        // tick or the last one) and nothing was predicted is not acted on.
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        let plain = |e| Observation {
            regularised: false,
            ..seen(e, 1.0)
        };
        for e in [8.5, 8.9, 20.0] {
            assert_eq!(o.observe(&plain(e)), 0.0);
        }
        o.begin_phase(false, dt);
        assert_eq!(o.observe(&seen(5.0, 1.0)), 0.0);
        assert_eq!(o.observe(&seen(50.0, 1.0)), 0.0);
    }

    /// With the coming period's generation predicted, the controller acts on it in
    /// the same tick, before the storage has risen: regularised, it removes the
    /// predicted generation on top of the excess (not the last period's, which it
    /// would otherwise take); where eq. (12) runs as written, only the part of the
    /// predicted generation that would carry the storage beyond its allowance, the
    /// rest of the last period's change (hold exchange, dissipation) taken to repeat,
    /// and nothing on an excess the held command is not predicted to generate, nor on
    /// the first prediction of a phase (no last period to take the rest from).
    #[test]
    fn a_predicted_generation_is_damped_in_the_same_tick() {
        let dt = 1e-3;
        let predicted = |e, g, regularised| Observation {
            predicted: Some(g),
            regularised,
            ..seen(e, 10.0)
        };
        // Regularised: storage at its minimum, 0.2 J predicted for the coming period.
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        o.allow(0.05);
        assert_eq!(o.observe(&predicted(5.0, 0.0, true)), 0.0);
        assert!(o.observe(&predicted(5.0, 0.2, true)) > 0.0);
        let expected = (0.0 - 0.05 - OBSERVER_FLOOR) + 0.2;
        assert!((o.excess() - expected).abs() < 1e-12, "{}", o.excess());

        // As written, 0.05 J allowed.
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        o.allow(0.05);
        // The phase's first prediction is not acted on, however large.
        assert_eq!(o.observe(&predicted(5.0, 1.0, false)), 0.0);
        // The last period rose by the 1 J predicted (nothing else changed): 1 J above
        // the minimum, beyond the allowance, so the 10 mJ predicted now are damped.
        assert!(o.observe(&predicted(6.0, 0.01, false)) > 0.0);
        let expected: f64 = 0.01;
        assert!((o.excess() - expected).abs() < 1e-12, "{}", o.excess());

        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        o.allow(0.05);
        assert_eq!(o.observe(&predicted(5.0, 0.0, false)), 0.0);
        // Steady storage, 10 mJ predicted: within the allowance.
        assert_eq!(o.observe(&predicted(5.0, 0.01, false)), 0.0);
        // It rose by the 10 mJ predicted; 60 mJ more would reach 70 mJ above the
        // minimum, 20 mJ beyond the allowance: those are damped.
        assert!(o.observe(&predicted(5.01, 0.06, false)) > 0.0);
        let expected = 0.01 + 0.06 - 0.05 - OBSERVER_FLOOR;
        assert!((o.excess() - expected).abs() < 1e-12, "{}", o.excess());

        // A storage falling by 0.1 J a period (the dampers' work) takes up a predicted
        // 60 mJ.
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        o.allow(0.05);
        assert_eq!(o.observe(&predicted(5.0, 0.0, false)), 0.0);
        assert_eq!(o.observe(&predicted(4.9, 0.06, false)), 0.0);
        // An excess of 1 J with nothing predicted (a wall giving energy back through
        // the port's quadrature, say) is not acted on as written.
        assert_eq!(o.observe(&predicted(5.9, -0.01, false)), 0.0);
        assert_eq!(o.observe(&predicted(5.9, 0.5 * OBSERVER_FLOOR, false)), 0.0);
    }

    /// The work supplied through the port is not a rise: a storage that grows by
    /// exactly the port's work (trapezoid rule) is not acted on.
    #[test]
    fn work_through_the_port_is_not_a_rise() {
        let dt = 1e-3;
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        let mut e = 1.0;
        for k in 0..100 {
            let power = 2.0 + (k as f64 * 0.1).sin();
            let mut s = seen(e, 1.0);
            s.port_power = power;
            assert_eq!(o.observe(&s), 0.0, "tick {k}");
            let next = 2.0 + ((k + 1) as f64 * 0.1).sin();
            e += 0.5 * (power + next) * dt;
        }
    }

    /// The largest hold exchange of the phase ([`super::super::hold`]) joins the
    /// allowance: the storage may creep above its minimum by the largest one, and
    /// only a rise beyond it is acted on. (Without it the allowance is the 1 nJ floor
    /// and the first creep is acted on.)
    #[test]
    fn the_largest_hold_exchange_is_allowed() {
        let dt = 1e-3;
        let mut o = PassivityObserver::new();
        o.begin_phase(true, dt);
        let mut s = seen(1.0, 0.5);
        o.observe(&s);
        // 5 mJ exchanged in this period.
        s.hold_exchange = 5e-3;
        s.storage = 1.001;
        assert_eq!(o.observe(&s), 0.0);
        s.hold_exchange = 0.0;
        // Creeping up 0.8 mJ a period, to 3.4 mJ above the minimum: within the 5 mJ.
        for e in [1.0018, 1.0026, 1.0034] {
            s.storage = e;
            assert_eq!(o.observe(&s), 0.0, "{e}");
        }
        s.storage = 1.0062;
        assert!(o.observe(&s) > 0.0);
    }
}
