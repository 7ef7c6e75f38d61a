//! Joint ranges bound reachability on every arm (issue 10 §5): a target is
//! refused (E0507) when no configuration with every joint inside its range
//! puts the end-point within [`RANGE_TOLERANCE`] of it. The proof is a branch
//! and bound over the box of joint ranges with a Lipschitz bound of the
//! forward kinematics, so it holds between any samples; the joint whose range
//! rules the target out is named. The two-link planar arm has its closed form
//! in `reach.rs`; this file serves the others (planar chains of three links
//! or more, the spherical arm, URDF chains).

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::f64::consts::{PI, TAU};

use imp_grammar::ast::Span;
use imp_runtime::program::RobotSpec;
use imp_runtime::robot::{JointKind, Workspace, forward_kinematics, jacobian};
use imp_runtime::world::{Arm, Scaling, build_arm};
use nalgebra::{DMatrix, DVector};

use super::Sink;
use super::common::vector;
use crate::diag::Diag;
use crate::number::number;
use crate::task::RobotInfo;

/// A target counts as reached when a configuration inside the joint ranges
/// puts the end-point this close to it, as a fraction of the arm's outer
/// reach (0.9 mm on a 0.9 m arm).
pub(crate) const RANGE_TOLERANCE: f64 = 1e-3;

/// Joint boxes one proof may examine. A target the search cannot settle
/// within them is not refused.
const BOXES: usize = 20_000;

/// Steps of the local search that looks for a configuration first.
const LOCAL_STEPS: usize = 60;

/// What the search found for one target.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Reach {
    /// A configuration inside the ranges that puts the end-point within the
    /// tolerance of the target.
    Inside(Vec<f64>),
    /// Proved: every configuration inside the ranges leaves the end-point
    /// farther than the tolerance from the target.
    Outside,
    /// Neither within the budget.
    Unsettled,
}

/// The arm, its joint ranges and what the branch and bound needs of them.
pub(crate) struct Ranges {
    arm: Arm,
    ws: Workspace,
    /// Task-space coordinates compared (2 or 3).
    space: usize,
    /// Per joint: its range, or for an unlimited revolute joint a whole turn.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Per joint: whether its declared range limits it.
    limited: Vec<bool>,
    /// Per joint: a bound of |∂X/∂qᵢ| over every configuration of the box, m
    /// per rad (1 for a prismatic joint).
    lever: Vec<f64>,
    names: Vec<String>,
    /// m.
    tolerance: f64,
    /// Rounding slack of the forward kinematics, m.
    slack: f64,
    /// Results by target point (its bits), so a target many primitives
    /// share is settled once.
    settled: HashMap<Vec<u64>, Reach>,
}

impl Ranges {
    /// The ranges of `info`'s arm, or `None` when no joint's range limits it
    /// (the reach check then says everything) or a prismatic joint has no
    /// finite range (the lever bound needs one).
    pub(crate) fn new(info: &RobotInfo, space: usize) -> Option<Ranges> {
        let nominal = Scaling {
            mass: 0.0,
            length: 0.0,
            friction: 0.0,
        };
        let arm = build_arm(&info.spec, nominal, 0.0, info.urdf.as_deref()).ok()?;
        let joints = arm.chain.joints();
        let n = joints.len();
        if arm.limits.len() != n || n == 0 {
            return None;
        }
        let mut lo = Vec::with_capacity(n);
        let mut hi = Vec::with_capacity(n);
        let mut limited = Vec::with_capacity(n);
        for (joint, &(a, b)) in joints.iter().zip(&arm.limits) {
            let (a, b) = (a.min(b), a.max(b));
            let finite = a.is_finite() && b.is_finite();
            match joint.kind {
                JointKind::Revolute if finite && b - a < TAU => {
                    lo.push(a);
                    hi.push(b);
                    limited.push(true);
                }
                JointKind::Revolute => {
                    lo.push(-PI);
                    hi.push(PI);
                    limited.push(false);
                }
                JointKind::Prismatic if finite => {
                    lo.push(a);
                    hi.push(b);
                    limited.push(true);
                }
                JointKind::Prismatic => return None,
            }
        }
        if !limited.iter().any(|l| *l) {
            return None;
        }
        // A revolute joint turns what follows it about an axis through its
        // origin: |∂X/∂qᵢ| = |ωᵢ × (X − oᵢ)| ≤ |X − oᵢ|, at most the lengths
        // of the placements after it, the travels of the prismatic joints
        // after it and the tip's offset. A prismatic joint moves the tip
        // along its unit axis.
        let tip = arm.chain.tip().translation.vector.norm();
        let mut lever = vec![0.0; n];
        let mut after = tip;
        for i in (0..n).rev() {
            lever[i] = match joints[i].kind {
                JointKind::Prismatic => 1.0,
                JointKind::Revolute => after,
            };
            after += joints[i].placement.translation.vector.norm();
            if joints[i].kind == JointKind::Prismatic {
                after += lo[i].abs().max(hi[i].abs());
            }
        }
        if !lever.iter().all(|l| l.is_finite()) {
            return None;
        }
        let names = match &info.spec {
            RobotSpec::Planar { links, .. } => links
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    if l.name.is_empty() {
                        format!("{}", i + 1)
                    } else {
                        l.name.clone()
                    }
                })
                .collect(),
            _ => joints.iter().map(|j| j.name.clone()).collect(),
        };
        let outer = info.reach.1.max(after);
        let ws = Workspace::new(&arm.chain);
        Some(Ranges {
            arm,
            ws,
            space,
            lo,
            hi,
            limited,
            lever,
            names,
            tolerance: RANGE_TOLERANCE * outer,
            slack: 1e-9 * (outer + 1.0),
            settled: HashMap::new(),
        })
    }

    /// The end-point at `q`, world frame, in task coordinates.
    fn end_point(&mut self, q: &[f64]) -> Option<Vec<f64>> {
        let tip = forward_kinematics(&self.arm.chain, &mut self.ws, q).ok()?;
        let x = self.arm.base + tip.translation.vector;
        Some(x.as_slice()[..self.space].to_vec())
    }

    /// The distance from the end-point at `q` to `p`, m (+∞ where the
    /// kinematics cannot be evaluated).
    fn gap(&mut self, q: &[f64], p: &[f64]) -> f64 {
        self.end_point(q).map_or(f64::INFINITY, |x| {
            x.iter()
                .zip(p)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
    }

    /// Damped least squares from `q`, each step clamped into the box: a
    /// configuration within the tolerance of `p`, if it finds one.
    fn local(&mut self, p: &[f64], lo: &[f64], hi: &[f64], mut q: Vec<f64>) -> Option<Vec<f64>> {
        let n = q.len();
        let damping = (0.01 * self.tolerance / RANGE_TOLERANCE).powi(2);
        for _ in 0..LOCAL_STEPS {
            let x = self.end_point(&q)?;
            let e = DVector::from_iterator(self.space, p.iter().zip(&x).map(|(a, b)| a - b));
            if e.norm() <= self.tolerance {
                return Some(q);
            }
            let j = jacobian(&self.arm.chain, &mut self.ws, &q).ok()?;
            let j = DMatrix::from_fn(self.space, n, |r, c| j[(r, c)]);
            let jjt = &j * j.transpose() + DMatrix::identity(self.space, self.space) * damping;
            let step = j.transpose() * jjt.lu().solve(&e)?;
            for (k, qk) in q.iter_mut().enumerate() {
                *qk = (*qk + step[k]).clamp(lo[k], hi[k]);
            }
        }
        None
    }

    /// Whether some configuration in the box `lo..hi` puts the end-point
    /// within the tolerance of `p`: a local search from a few starts, then a
    /// branch and bound that splits the joint of the largest lever times
    /// width and drops a box when the end-point at its centre is farther
    /// from `p` than the tolerance plus Σ leverᵢ · widthᵢ / 2, the most the
    /// end-point can move within the box.
    fn search(&mut self, p: &[f64], lo: &[f64], hi: &[f64]) -> Reach {
        let n = lo.len();
        let centre: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
        // Starts: the centre and a few fixed points spread over the box.
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut starts = vec![centre];
        for _ in 0..4 {
            let q: Vec<f64> = (0..n)
                .map(|k| {
                    seed = seed
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                    lo[k] + u * (hi[k] - lo[k])
                })
                .collect();
            starts.push(q);
        }
        for q in starts {
            if let Some(q) = self.local(p, lo, hi, q) {
                return Reach::Inside(q);
            }
        }
        let radius = |lo: &[f64], hi: &[f64], lever: &[f64]| -> f64 {
            (0..lo.len())
                .map(|k| lever[k] * (hi[k] - lo[k]))
                .sum::<f64>()
                * 0.5
        };
        let lever = self.lever.clone();
        let mut heap = BinaryHeap::new();
        let mid: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * (a + b)).collect();
        let d = self.gap(&mid, p);
        if d <= self.tolerance {
            return Reach::Inside(mid);
        }
        heap.push(Node {
            lower: d - radius(lo, hi, &lever) - self.slack,
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        });
        let mut boxes = 1;
        while let Some(node) = heap.pop() {
            // The smallest lower bound left is above the tolerance: so is
            // every configuration of every box.
            if node.lower > self.tolerance {
                return Reach::Outside;
            }
            if boxes >= BOXES {
                return Reach::Unsettled;
            }
            let k = (0..n)
                .max_by(|a, b| {
                    (lever[*a] * (node.hi[*a] - node.lo[*a]))
                        .total_cmp(&(lever[*b] * (node.hi[*b] - node.lo[*b])))
                })
                .unwrap_or(0);
            let cut = 0.5 * (node.lo[k] + node.hi[k]);
            for (a, b) in [(node.lo[k], cut), (cut, node.hi[k])] {
                let mut child_lo = node.lo.clone();
                let mut child_hi = node.hi.clone();
                child_lo[k] = a;
                child_hi[k] = b;
                let mid: Vec<f64> = child_lo
                    .iter()
                    .zip(&child_hi)
                    .map(|(a, b)| 0.5 * (a + b))
                    .collect();
                boxes += 1;
                let d = self.gap(&mid, p);
                if d <= self.tolerance {
                    return Reach::Inside(mid);
                }
                let lower = d - radius(&child_lo, &child_hi, &lever) - self.slack;
                // A box whose centre cannot be evaluated keeps no bound.
                let lower = if lower.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    lower
                };
                heap.push(Node {
                    lower,
                    lo: child_lo,
                    hi: child_hi,
                });
            }
        }
        Reach::Outside
    }

    /// Whether `p` is reachable with every joint inside its range (cached by
    /// point).
    pub(crate) fn reach(&mut self, p: &[f64]) -> Reach {
        let key: Vec<u64> = p.iter().map(|x| x.to_bits()).collect();
        if let Some(r) = self.settled.get(&key) {
            return r.clone();
        }
        let (lo, hi) = (self.lo.clone(), self.hi.clone());
        let r = self.search(p, &lo, &hi);
        self.settled.insert(key, r.clone());
        r
    }

    /// E0507 for a target outside what the ranges let the arm reach: the
    /// first joint whose range alone rules it out (the target is reached
    /// when that joint may turn a whole turn), with the angle it would need;
    /// else every limited joint.
    pub(crate) fn check(&mut self, lw: &mut Sink, name: &str, p: &[f64], span: Span) {
        if self.reach(p) != Reach::Outside {
            return;
        }
        let degrees = |q: f64| format!("{}°", number(q.to_degrees()));
        for j in 0..self.lo.len() {
            if !self.limited[j] || self.arm.chain.joints()[j].kind != JointKind::Revolute {
                continue;
            }
            let (lo, mut hi) = (self.lo.clone(), self.hi.clone());
            hi[j] = lo[j] + TAU;
            if let Reach::Inside(q) = self.search(p, &lo, &hi) {
                // The angle in (−π, π].
                let needed = q[j] - TAU * ((q[j] + PI) / TAU).ceil() + TAU;
                lw.diags.push(Diag::JointRange {
                    name: name.to_string(),
                    point: vector(p, "m"),
                    joint: self.names[j].clone(),
                    needed: degrees(needed),
                    range: format!("({}, {})", degrees(self.lo[j]), degrees(self.hi[j])),
                    span,
                });
                return;
            }
        }
        let joints: Vec<String> = (0..self.lo.len())
            .filter(|j| self.limited[*j])
            .map(|j| format!("`{}`", self.names[j]))
            .collect();
        lw.diags.push(Diag::JointRanges {
            name: name.to_string(),
            point: vector(p, "m"),
            joints: joints.join(", "),
            tolerance: crate::number::quantity(self.tolerance, "m"),
            span,
        });
    }
}

/// A box of joint values with a lower bound of the end-point's distance to
/// the target over it; the heap pops the smallest bound first.
struct Node {
    lower: f64,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl PartialEq for Node {
    fn eq(&self, other: &Self) -> bool {
        self.lower.total_cmp(&other.lower) == Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Node {
    fn cmp(&self, other: &Self) -> Ordering {
        other.lower.total_cmp(&self.lower)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::program::PlanarLinkSpec;

    fn link(name: &str, length: f64, range: Option<(f64, f64)>) -> PlanarLinkSpec {
        PlanarLinkSpec {
            name: name.to_string(),
            length,
            mass: 1.0,
            com: None,
            inertia: None,
            friction: 0.0,
            effort: f64::INFINITY,
            range,
        }
    }

    /// The end-point of a planar chain in closed form: Σ lᵢ (cos φᵢ, sin φᵢ)
    /// with φᵢ = q₁ + … + qᵢ.
    fn closed_form(lengths: &[f64], q: &[f64]) -> (f64, f64) {
        let (mut x, mut y, mut phi) = (0.0, 0.0, 0.0);
        for (l, qi) in lengths.iter().zip(q) {
            phi += qi;
            x += l * phi.cos();
            y += l * phi.sin();
        }
        (x, y)
    }

    /// Every verdict against a dense grid of configurations inside the
    /// ranges: a configuration the search returns is inside the ranges and
    /// reaches the target (closed form), and no grid configuration comes
    /// within the tolerance of a target it proves outside.
    #[test]
    fn verdicts_agree_with_a_dense_grid_of_configurations() {
        let d = |deg: f64| deg.to_radians();
        let lengths = [0.5, 0.4, 0.3];
        let links = vec![
            link("upper", 0.5, Some((d(-90.0), d(90.0)))),
            link("fore", 0.4, Some((d(-20.0), d(60.0)))),
            link("hand", 0.3, Some((d(-30.0), d(30.0)))),
        ];
        let info = RobotInfo {
            spec: RobotSpec::Planar {
                name: "arm".to_string(),
                links: links.clone(),
                gravity: [0.0; 3],
                base: [0.0; 3],
            },
            prismatic: vec![false; 3],
            ranges: links.iter().map(|l| l.range).collect(),
            center: vec![0.0, 0.0],
            reach: (0.0, 1.2),
            urdf: None,
        };
        let mut ranges = Ranges::new(&info, 2).expect("limited joints");
        let tolerance = RANGE_TOLERANCE * 1.2;
        // The grid's nearest configuration to each target.
        let steps = 60;
        let mut grid = Vec::new();
        for i in 0..=steps {
            for j in 0..=steps {
                for k in 0..=steps {
                    let f =
                        |n: usize, (lo, hi): (f64, f64)| lo + (hi - lo) * n as f64 / steps as f64;
                    let q = [
                        f(i, (d(-90.0), d(90.0))),
                        f(j, (d(-20.0), d(60.0))),
                        f(k, (d(-30.0), d(30.0))),
                    ];
                    grid.push(closed_form(&lengths, &q));
                }
            }
        }
        let (mut inside, mut outside) = (0, 0);
        for a in 0..24 {
            for r in [0.3, 0.6, 0.9, 1.0, 1.15, 1.19] {
                let angle = d(-180.0 + 15.0 * f64::from(a));
                let p = [r * angle.cos(), r * angle.sin()];
                let nearest = grid
                    .iter()
                    .map(|(x, y)| ((x - p[0]).powi(2) + (y - p[1]).powi(2)).sqrt())
                    .fold(f64::INFINITY, f64::min);
                match ranges.reach(&p) {
                    Reach::Inside(q) => {
                        inside += 1;
                        for (qk, l) in q.iter().zip(&links) {
                            let (lo, hi) = l.range.unwrap();
                            assert!(*qk >= lo && *qk <= hi, "{p:?}: {q:?}");
                        }
                        let (x, y) = closed_form(&lengths, &q);
                        let gap = ((x - p[0]).powi(2) + (y - p[1]).powi(2)).sqrt();
                        assert!(gap <= tolerance, "{p:?}: {gap}");
                    }
                    Reach::Outside => {
                        outside += 1;
                        assert!(nearest > tolerance, "{p:?} proved outside, grid {nearest}");
                    }
                    Reach::Unsettled => panic!("{p:?} unsettled (grid {nearest})"),
                }
                // The grid's spacing moves the end-point at most this far.
                let spacing = 0.5 * (1.2 * d(180.0) + 0.7 * d(80.0) + 0.3 * d(60.0)) / steps as f64;
                if nearest > tolerance + spacing {
                    assert_eq!(ranges.reach(&p), Reach::Outside, "{p:?}: grid {nearest}");
                }
            }
        }
        assert!(
            inside > 20 && outside > 20,
            "{inside} inside, {outside} outside"
        );
    }
}
