//! Zero-mean white-noise force of strength S, and torque of strength S_r, seeded
//! (Appendix III's random process).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A purely random force with `E[F(t) F(t+τ)] = S δ(τ)` per axis (Appendix III),
/// sampled as a force held constant over each step of `dt` s with variance `S / dt`:
/// the piecewise-constant process whose integral over a step has the white
/// process's variance `S dt`. Axes are independent; the stream is ChaCha8 seeded
/// with `seed`, so the same seed gives the same forces on every machine.
///
/// With a torque strength S_r it also draws a torque on the end-point the same way,
/// `E[τ(t) τ(t+τ')] = S_r δ(τ')` per rotational axis: about z alone in the plane
/// (the end angle φ), about each world axis in space. The torque is drawn after
/// the force from the same stream, so noise without a torque draws the same forces
/// as before torques existed.
#[derive(Clone, Debug)]
pub struct WhiteNoise {
    rng: ChaCha8Rng,
    /// √(S/dt), N.
    sigma: f64,
    /// √(S_r/dt), N·m; `None` without torque noise.
    sigma_torque: Option<f64>,
    space: usize,
}

impl WhiteNoise {
    /// Noise of strength `strength` (N²·s) for steps of `dt` s on `space` axes.
    pub fn new(strength: f64, seed: u64, dt: f64, space: usize) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            sigma: (strength.max(0.0) / dt).sqrt(),
            sigma_torque: None,
            space,
        }
    }

    /// The same noise with a torque of strength `strength` (N²·m²·s) as well.
    #[must_use]
    pub fn with_torque(mut self, strength: f64, dt: f64) -> Self {
        self.sigma_torque = Some((strength.max(0.0) / dt).sqrt());
        self
    }

    /// The force for the next step, N, world frame.
    pub fn sample(&mut self) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for i in 0..self.space {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            f[i] = self.sigma * z;
        }
        f
    }

    /// The force and the torque for the next step, N and N·m, world frame; the
    /// torque is zero without torque noise (and then nothing more is drawn than by
    /// [`WhiteNoise::sample`]).
    pub fn sample_wrench(&mut self) -> (Vector3<f64>, Vector3<f64>) {
        let f = self.sample();
        let mut t = Vector3::zeros();
        if let Some(sigma) = self.sigma_torque {
            // The plane's one rotational axis is z.
            let axes = if self.space == 2 { 2..3 } else { 0..3 };
            for i in axes {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                t[i] = sigma * z;
            }
        }
        (f, t)
    }
}
