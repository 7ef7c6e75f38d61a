//! Zero-mean white-noise force of strength S, seeded (Appendix III's random process).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A purely random force with `E[F(t) F(t+τ)] = S δ(τ)` per axis (Appendix III),
/// sampled as a force held constant over each step of `dt` s with variance `S / dt`:
/// the piecewise-constant process whose integral over a step has the white
/// process's variance `S dt`. Axes are independent; the stream is ChaCha8 seeded
/// with `seed`, so the same seed gives the same forces on every machine.
#[derive(Clone, Debug)]
pub struct WhiteNoise {
    rng: ChaCha8Rng,
    /// √(S/dt), N.
    sigma: f64,
    space: usize,
}

impl WhiteNoise {
    /// Noise of strength `strength` (N²·s) for steps of `dt` s on `space` axes.
    pub fn new(strength: f64, seed: u64, dt: f64, space: usize) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            sigma: (strength.max(0.0) / dt).sqrt(),
            space,
        }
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
}
