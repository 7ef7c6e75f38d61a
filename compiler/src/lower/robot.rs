//! Lowering the robot: the checked robot node becomes the runtime's
//! `RobotSpec` and what the analyses need to know about its reach. A URDF is
//! read here, through the `Files` trait, and its chain's errors (E0801,
//! E0802) are reported at the path.

use imp_runtime::program::{PlanarLinkSpec, RobotSpec};

use super::{Files, Lowerer, RobotInfo};
use crate::diag::Diag;
use crate::tree::{Each, LinkNode, RobotKind, RobotNode};

/// Three joints of a spherical arm: one value for all, or one each.
fn per_joint(v: &Option<Each>, default: f64) -> [f64; 3] {
    let mut out = [default; 3];
    if let Some(v) = v {
        for (o, x) in out.iter_mut().zip(v.expand(3)) {
            *o = x;
        }
    }
    out
}

/// A vector written in world axes, padded to three.
fn world_vector(v: &Option<Vec<f64>>, default: [f64; 3]) -> [f64; 3] {
    let mut out = default;
    if let Some(v) = v {
        for (o, x) in out.iter_mut().zip(v) {
            *o = *x;
        }
    }
    out
}

impl Lowerer<'_> {
    pub(super) fn robot(&mut self, robot: &RobotNode, files: &dyn Files) -> Option<RobotInfo> {
        let RobotNode {
            name,
            span: _,
            kind,
        } = robot;
        let name = name.clone();
        match kind {
            RobotKind::Planar {
                links,
                gravity,
                base,
            } => {
                let links: Vec<PlanarLinkSpec> = links
                    .iter()
                    .map(|l| {
                        let LinkNode {
                            name,
                            length,
                            mass,
                            com,
                            inertia,
                            friction,
                            effort,
                            range,
                        } = l;
                        PlanarLinkSpec {
                            name: name.clone(),
                            length: *length,
                            mass: *mass,
                            com: *com,
                            inertia: *inertia,
                            // No friction written: a frictionless joint.
                            friction: friction.unwrap_or(0.0),
                            // No effort written: an unlimited actuator.
                            effort: effort.unwrap_or(f64::INFINITY),
                            range: *range,
                        }
                    })
                    .collect();
                // No gravity written: none; no base: the origin.
                let gravity = world_vector(gravity, [0.0; 3]);
                let base = world_vector(base, [0.0; 3]);
                let total: f64 = links.iter().map(|l| l.length).sum();
                let longest = links.iter().map(|l| l.length).fold(0.0, f64::max);
                // The longest link less the others, not `2 · longest − total`, which
                // overflows to infinity for a link of 1e308 m.
                let inner = (longest - (total - longest)).max(0.0);
                Some(RobotInfo {
                    prismatic: vec![false; links.len()],
                    ranges: links.iter().map(|l| l.range).collect(),
                    center: base[..2].to_vec(),
                    reach: (inner, total),
                    urdf: None,
                    spec: RobotSpec::Planar {
                        name,
                        links,
                        gravity,
                        base,
                    },
                })
            }
            RobotKind::Spherical {
                height,
                travel,
                column_mass,
                column_inertia,
                boom_mass,
                boom_length,
                boom_inertia,
                friction,
                effort,
                gravity,
                base,
            } => {
                // No height written: the shoulder is at the base.
                let height = height.unwrap_or(0.0);
                let base = world_vector(base, [0.0; 3]);
                Some(RobotInfo {
                    prismatic: vec![false, false, true],
                    ranges: vec![None, None, Some(*travel)],
                    center: vec![base[0], base[1], base[2] + height],
                    reach: *travel,
                    urdf: None,
                    spec: RobotSpec::Spherical {
                        name,
                        height,
                        travel: *travel,
                        column_mass: *column_mass,
                        column_inertia: *column_inertia,
                        boom_mass: *boom_mass,
                        boom_length: *boom_length,
                        boom_inertia: *boom_inertia,
                        friction: per_joint(friction, 0.0),
                        effort: per_joint(effort, f64::INFINITY),
                        gravity: world_vector(gravity, [0.0; 3]),
                        base,
                    },
                })
            }
            RobotKind::Urdf {
                path,
                path_span,
                tip,
                base,
                gravity,
            } => self.urdf(name, path, *path_span, tip, base, gravity, files),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn urdf(
        &mut self,
        name: String,
        path: &str,
        span: imp_grammar::ast::Span,
        tip: &str,
        base: &Option<String>,
        gravity: &Option<Vec<f64>>,
        files: &dyn Files,
    ) -> Option<RobotInfo> {
        // No gravity written: the URDF convention, z up.
        let gravity = world_vector(gravity, [0.0, 0.0, -9.81]);
        let resolved = resolve_path(self.file, path);
        let text = match files.read(&resolved) {
            Ok(t) => t,
            Err(reason) => {
                self.diags.push(Diag::RobotFile {
                    path: resolved,
                    reason,
                    span,
                });
                return None;
            }
        };
        let chain = match imp_runtime::robot::Chain::from_urdf_str(&text, tip, base.as_deref()) {
            Ok(c) => c,
            Err(e) => {
                self.diags.push(Diag::RobotModel {
                    path: resolved,
                    reason: e.to_string(),
                    span,
                });
                return None;
            }
        };
        // A joint that moves nothing leaves I(q) singular at every state: the controller
        // and the plant would refuse the arm at its first tick.
        let still = chain.joints_moving_nothing();
        if !still.is_empty() {
            let quoted: Vec<String> = still.iter().map(|name| format!("`{name}`")).collect();
            self.diags.push(Diag::RobotModel {
                path: resolved,
                reason: if let [one] = still.as_slice() {
                    format!(
                        "joint `{one}` moves no mass or inertia, so the joint-space inertia cannot be inverted; end the chain at a tip above it, or give the links it moves a mass and an inertia"
                    )
                } else {
                    format!(
                        "joints {} move no mass or inertia, so the joint-space inertia cannot be inverted; end the chain at a tip above them, or give the links they move a mass and an inertia",
                        quoted.join(", ")
                    )
                },
                span,
            });
            return None;
        }
        let joints = chain.joints();
        // A URDF task has three coordinates: a chain of fewer joints
        // cannot place the end-point in all of them.
        if joints.len() < 3 {
            self.diags.push(Diag::RobotModel {
                path: resolved,
                reason: format!(
                    "the chain from the base to `{tip}` has {} movable joint{}, but a task in 3-D space needs at least 3",
                    joints.len(),
                    if joints.len() == 1 { "" } else { "s" }
                ),
                span,
            });
            return None;
        }
        let reach: f64 = joints
            .iter()
            .skip(1)
            .map(|j| j.placement.translation.vector.norm())
            .sum::<f64>()
            + chain.tip().translation.vector.norm();
        let center = joints.first().map_or(vec![0.0; 3], |j| {
            j.placement.translation.vector.iter().copied().collect()
        });
        Some(RobotInfo {
            prismatic: joints
                .iter()
                .map(|j| j.kind == imp_runtime::robot::JointKind::Prismatic)
                .collect(),
            ranges: joints
                .iter()
                .map(|j| {
                    (j.limits.lower.is_finite() && j.limits.upper.is_finite())
                        .then_some((j.limits.lower, j.limits.upper))
                })
                .collect(),
            center,
            reach: (0.0, reach),
            urdf: Some(text),
            spec: RobotSpec::Urdf {
                name,
                path: resolved,
                tip: tip.to_string(),
                base: base.clone(),
                gravity,
            },
        })
    }
}

/// A path named in a file, relative to the file's directory.
fn resolve_path(file: &str, path: &str) -> String {
    let p = std::path::Path::new(path);
    if p.is_absolute() {
        return path.to_string();
    }
    match std::path::Path::new(file).parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(p).to_string_lossy().into_owned(),
        _ => path.to_string(),
    }
}

#[cfg(test)]
mod tests {
    /// The inner limit of a planar arm with one link of 1e308 m is 1e308 m, not
    /// infinity (`2 · longest` overflowed; the hostile suite found it). Such an arm's
    /// inertia bound (its mass times its reach squared) overflows too, which the one
    /// validator refuses first (E0512, `Program::violations`): whichever refuses it,
    /// no diagnostic prints an infinite number.
    #[test]
    fn the_inner_reach_of_a_huge_link_is_finite() {
        let source = "robot scara = planar {\n    link upper length 1e308 m, mass 2.0 kg\n    link fore length 0.4 m, mass 1.5 kg\n}\nendpoint {\n    mass 2 kg\n}\ntask t {\n    valley hold at (0.5 m, 0.3 m) stiffness 200 N/m\n    damper air 40 N*s/m\n}\nworld {\n    start q (0 deg, 90 deg)\n}\n";
        let compiled = crate::compile(source, "huge.imp", &crate::NoFiles);
        let refusals: Vec<String> = compiled
            .diags
            .iter()
            .filter(|d| {
                miette::Diagnostic::code(*d)
                    .is_some_and(|c| ["E0507", "E0512"].contains(&c.to_string().as_str()))
            })
            .map(|d| d.to_string())
            .collect();
        assert!(!refusals.is_empty(), "{:?}", compiled.diags);
        for message in &refusals {
            let words: Vec<&str> = message
                .split(|c: char| !c.is_ascii_alphanumeric())
                .filter(|w| ["inf", "infinity", "nan"].contains(&w.to_ascii_lowercase().as_str()))
                .collect();
            assert!(words.is_empty(), "{message}");
        }
    }
}
