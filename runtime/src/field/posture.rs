//! The posture valley: a joint-space spring and damper, τ = K (q₀ − q) − D q̇.

/// Per joint: `τᵢ = Kᵢ (q₀ᵢ − qᵢ) − Dᵢ q̇ᵢ`, N·m (or N), with potential
/// `½ Σ Kᵢ (qᵢ − q₀ᵢ)²`, J. For redundant arms the controller applies it in the
/// null space of the end-point task.
#[derive(Clone, Debug, PartialEq)]
pub struct Posture {
    /// q₀, rad or m.
    pub q: Vec<f64>,
    /// N·m/rad or N/m.
    pub stiffness: Vec<f64>,
    /// N·m·s/rad or N·s/m.
    pub damping: Vec<f64>,
}

impl Posture {
    /// Adds the posture torque at (`q`, `qd`) into `torque`.
    pub fn add_torque(&self, q: &[f64], qd: &[f64], torque: &mut [f64]) {
        for (i, t) in torque.iter_mut().enumerate() {
            let k = self.stiffness.get(i).copied().unwrap_or(0.0);
            let d = self.damping.get(i).copied().unwrap_or(0.0);
            let q0 = self.q.get(i).copied().unwrap_or(q[i]);
            *t += k * (q0 - q[i]) - d * qd[i];
        }
    }

    /// The potential at `q`, J.
    pub fn potential(&self, q: &[f64]) -> f64 {
        q.iter()
            .enumerate()
            .map(|(i, qi)| {
                let k = self.stiffness.get(i).copied().unwrap_or(0.0);
                let q0 = self.q.get(i).copied().unwrap_or(*qi);
                0.5 * k * (qi - q0) * (qi - q0)
            })
            .sum()
    }
}
