//! What the analyses share: the workspace box they examine, vector helpers,
//! and the names of number.rs's formatters that messages use.

use imp_runtime::program::*;

pub(crate) use crate::number::{apart, number, vector};

/// The largest force of a hill around `shape`, N: the runtime's profile's peak.
pub(crate) fn hill_peak_force(shape: &Shape, height: f64, radius: f64) -> f64 {
    imp_runtime::field::hill_peak_force(shape, height, radius)
}

/// The box the analyses sample: the declared workspace, or the box around
/// the robot's reachable set, and the times since a phase began that its fields
/// are proved over.
#[derive(Clone, Debug)]
pub(crate) struct Region {
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
    /// The longest any phase with a field that reads `t` can last, s: every proof
    /// over the region holds for 0 ≤ t ≤ `time` (issue 13 §7; zero when no field
    /// reads `t`, and then the proofs are at t = 0, which no field reads).
    pub(crate) time: f64,
}

impl Region {
    /// The states the proofs range over: positions in the region, velocities
    /// `vlo ≤ v ≤ vhi` (m/s), and every time 0 ≤ t ≤ [`Region::time`].
    pub(crate) fn states(&self, vlo: &[f64], vhi: &[f64]) -> crate::prove::StateBox {
        crate::prove::during(
            crate::prove::state_box(&self.lo, &self.hi, vlo, vhi),
            self.time,
        )
    }

    pub(crate) fn corners(&self) -> Vec<Vec<f64>> {
        let n = self.lo.len();
        (0..1usize << n)
            .map(|mask| {
                (0..n)
                    .map(|i| {
                        if mask >> i & 1 == 1 {
                            self.hi[i]
                        } else {
                            self.lo[i]
                        }
                    })
                    .collect()
            })
            .collect()
    }

    pub(crate) fn diagonal(&self) -> f64 {
        distance(&self.lo, &self.hi)
    }
}

pub(crate) fn distance(a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    norm(&d)
}

/// The Euclidean norm. When the sum of squares overflows (a coordinate of 1e308 m)
/// it is computed scaled by the largest component, so a finite vector has a finite
/// norm; otherwise it is the plain `√Σx²`, to the bit.
pub(crate) fn norm(a: &[f64]) -> f64 {
    let plain = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    if plain.is_finite() {
        return plain;
    }
    let largest = a.iter().map(|x| x.abs()).fold(0.0, f64::max);
    if !largest.is_finite() || a.iter().any(|x| x.is_nan()) {
        return plain;
    }
    largest * a.iter().map(|x| (x / largest).powi(2)).sum::<f64>().sqrt()
}

/// The highest speed along a motion, m/s: the length over the time at constant speed,
/// 1.875 times that by minimum jerk, and a spline's peak as the runtime finds it
/// (`MovingPoint::peak_speed`).
pub(crate) fn motion_speed(m: &Motion) -> f64 {
    let length = match &m.path {
        Path::Line { from, to } => distance(from, to),
        Path::Polyline { points } => points.windows(2).map(|w| distance(&w[0], &w[1])).sum(),
        Path::Circle { radius, .. } => std::f64::consts::TAU * radius,
        Path::MinimumJerk { points } => {
            imp_runtime::field::MINIMUM_JERK_PEAK
                * points
                    .windows(2)
                    .map(|w| distance(&w[0], &w[1]))
                    .sum::<f64>()
        }
        Path::Spline { .. } => {
            return imp_runtime::field::MovingPoint::new(m).peak_speed();
        }
    };
    if m.time > 0.0 {
        length / m.time
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::{distance, norm};

    /// A point 1e308 m away is 1e308 m away (the sum of squares overflowed).
    #[test]
    fn huge_distances_do_not_overflow() {
        assert_eq!(distance(&[1e308, 0.3], &[0.0, 0.0]), 1e308);
        assert!((norm(&[3e307, 4e307]) / 5e307 - 1.0).abs() < 1e-15);
        assert_eq!(norm(&[3.0, 4.0]), 5.0);
        assert!(norm(&[f64::INFINITY, 1.0]).is_infinite());
    }
}
