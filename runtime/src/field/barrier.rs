//! Joint-limit hills: a bounded repulsion from each listed joint's limits.

/// For each listed joint, `U = h (1 − s²)²` with `s = δ / margin`, δ the distance
/// (rad or m) to the nearer limit (clamped at zero past the limit), zero for
/// `s ≥ 1`. The torque is `−∂U/∂q`, pointing away from the nearer limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Barrier {
    /// Per listed joint: (0-based index, lower limit, upper limit), rad or m.
    pub joints: Vec<(usize, f64, f64)>,
    /// rad or m.
    pub margin: f64,
    /// h, J.
    pub height: f64,
}

impl Barrier {
    /// δ and ∂δ/∂q for joint value `q` between `lower` and `upper`.
    fn distance(q: f64, lower: f64, upper: f64) -> (f64, f64) {
        let below = q - lower;
        let above = upper - q;
        if below <= above {
            (below.max(0.0), if below > 0.0 { 1.0 } else { 0.0 })
        } else {
            (above.max(0.0), if above > 0.0 { -1.0 } else { 0.0 })
        }
    }

    /// Adds the barrier torque at `q` into `torque` (N·m or N) and returns the
    /// potential (J), each joint's distance computed once.
    pub fn add_torque_and_potential(&self, q: &[f64], torque: &mut [f64]) -> f64 {
        let mut total = 0.0;
        for &(j, lower, upper) in &self.joints {
            let (Some(qj), Some(tj)) = (q.get(j), torque.get_mut(j)) else {
                continue;
            };
            let (delta, slope) = Self::distance(*qj, lower, upper);
            let s = delta / self.margin;
            if s < 1.0 {
                let w = 1.0 - s * s;
                *tj += slope * 4.0 * self.height * s * w / self.margin;
                total += self.height * w * w;
            }
        }
        total
    }

    /// Adds the barrier torque at `q` into `torque`, N·m or N.
    pub fn add_torque(&self, q: &[f64], torque: &mut [f64]) {
        for &(j, lower, upper) in &self.joints {
            let (Some(qj), Some(tj)) = (q.get(j), torque.get_mut(j)) else {
                continue;
            };
            let (delta, slope) = Self::distance(*qj, lower, upper);
            let s = delta / self.margin;
            if s < 1.0 {
                *tj += slope * 4.0 * self.height * s * (1.0 - s * s) / self.margin;
            }
        }
    }

    /// The potential at `q`, J.
    pub fn potential(&self, q: &[f64]) -> f64 {
        let mut total = 0.0;
        for &(j, lower, upper) in &self.joints {
            let Some(qj) = q.get(j) else { continue };
            let (delta, _) = Self::distance(*qj, lower, upper);
            let s = delta / self.margin;
            if s < 1.0 {
                let w = 1.0 - s * s;
                total += self.height * w * w;
            }
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn torque_is_minus_the_derivative_of_the_potential() {
        let b = Barrier {
            joints: vec![(0, -1.0, 1.0)],
            margin: 0.2,
            height: 0.3,
        };
        for q in [-0.95, -0.85, 0.0, 0.83, 0.97] {
            let mut t = [0.0];
            b.add_torque(&[q], &mut t);
            let h = 1e-7;
            let g = (b.potential(&[q + h]) - b.potential(&[q - h])) / (2.0 * h);
            assert!((t[0] + g).abs() < 1e-6, "q = {q}");
        }
    }
}
