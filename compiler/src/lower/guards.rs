//! Lowering guards: each `guard NAME link …` becomes a program `Guard`, a sphere fixed in
//! one body of the chain the runtime builds (issue 12 §4). The link is found on that
//! chain, the runtime's own (`build_arm`, or `Chain::from_urdf_str_with_links` for a
//! URDF), so the compiler keeps no second description of the arm: a built-in arm's link
//! `k` is the body joint `k` moves, and `along a` is the point a of the way from its
//! joint to the next joint (or to the tip); a URDF link is the chain body it is welded
//! to, and `offset` is in the link's own frame. Links that cannot carry a guard are
//! E0813–E0818.

use imp_runtime::program::{Guard, RobotSpec};
use imp_runtime::robot::{Chain, LinkFrame};
use nalgebra::{Point3, Vector3};

use super::{Lowerer, RobotInfo};
use crate::diag::{Diag, did_you_mean, plural};
use crate::tree::{GuardNode, LinkRef};

/// The arm the guards are placed on: its chain and, for a URDF, its links.
struct GuardArm {
    chain: Chain,
    /// `None` for a built-in arm; a planar arm's link names are in `planar_names`.
    urdf_links: Option<Vec<LinkFrame>>,
    planar_names: Vec<String>,
}

impl GuardArm {
    fn new(info: &RobotInfo) -> Option<Self> {
        match &info.spec {
            RobotSpec::Urdf { tip, base, .. } => {
                let text = info.urdf.as_deref()?;
                let (chain, links) =
                    Chain::from_urdf_str_with_links(text, tip, base.as_deref()).ok()?;
                Some(Self {
                    chain,
                    urdf_links: Some(links),
                    planar_names: Vec::new(),
                })
            }
            spec => {
                let nominal = imp_runtime::world::Scaling::default();
                let arm = imp_runtime::world::build_arm(spec, nominal, 0.0, None).ok()?;
                let planar_names = match spec {
                    RobotSpec::Planar { links, .. } => {
                        links.iter().map(|l| l.name.clone()).collect()
                    }
                    _ => Vec::new(),
                };
                Some(Self {
                    chain: arm.chain,
                    urdf_links: None,
                    planar_names,
                })
            }
        }
    }

    /// From body `body`'s joint to the next joint (or the tip), m, in its frame.
    fn link_end(&self, body: usize) -> Vector3<f64> {
        match self.chain.joints().get(body + 1) {
            Some(next) => next.placement.translation.vector,
            None => self.chain.tip().translation.vector,
        }
    }
}

impl Lowerer<'_> {
    /// The task's guards, in the order written; those that cannot be placed are
    /// reported and left out.
    pub(super) fn guards(&mut self, nodes: &[GuardNode], info: &RobotInfo) -> Vec<Guard> {
        if nodes.is_empty() {
            return Vec::new();
        }
        // The robot lowered (its errors are reported), so its chain builds.
        let Some(arm) = GuardArm::new(info) else {
            return Vec::new();
        };
        nodes.iter().filter_map(|g| self.guard(g, &arm)).collect()
    }

    fn guard(&mut self, node: &GuardNode, arm: &GuardArm) -> Option<Guard> {
        let GuardNode {
            name,
            span,
            link: (link, link_span),
            along,
            offset,
            radius,
        } = node;
        self.items.insert(format!("guard.{name}"), *span);
        // In the task's space: a planar arm's offset is in the plane of its links.
        let offset = offset.as_ref().map_or(Vector3::zeros(), |(v, _)| {
            Vector3::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0))
        });
        let (body, centre, written) = match (&arm.urdf_links, link) {
            (Some(links), LinkRef::Name(wanted)) => {
                let Some(frame) = links.iter().find(|l| &l.name == wanted) else {
                    let names: Vec<&str> = links
                        .iter()
                        .filter(|l| l.body.is_some())
                        .map(|l| l.name.as_str())
                        .collect();
                    self.diags.push(Diag::UnknownGuardLink {
                        link: wanted.clone(),
                        help: did_you_mean(wanted, names.iter().copied(), || {
                            format!("the links that move are {}", quoted(&names))
                        }),
                        span: *link_span,
                    });
                    return None;
                };
                let Some(body) = frame.body else {
                    self.diags.push(Diag::GuardOnFixedLink {
                        link: wanted.clone(),
                        span: *link_span,
                    });
                    return None;
                };
                if let Some((_, along_span)) = along {
                    self.diags.push(Diag::GuardAlongUrdf {
                        link: wanted.clone(),
                        span: *along_span,
                    });
                    return None;
                }
                let centre = frame.pose * Point3::from(offset);
                (body, centre.coords, wanted.clone())
            }
            (Some(_), LinkRef::Index(index)) => {
                self.diags.push(Diag::GuardLinkKind {
                    what: format!("a URDF arm's links are named, not numbered: link {index}"),
                    help: "write the link's name from the file, `link \"panda_link4\"`".to_string(),
                    span: *link_span,
                    label: "a number".to_string(),
                });
                return None;
            }
            (None, link) => {
                let count = arm.chain.n_joints();
                let index = match link {
                    LinkRef::Index(index) => *index,
                    LinkRef::Name(wanted) => {
                        match arm.planar_names.iter().position(|n| n == wanted) {
                            Some(i) => i + 1,
                            None => {
                                if arm.planar_names.is_empty() {
                                    self.diags.push(Diag::GuardLinkKind {
                                        what: format!(
                                            "the spherical arm's links are numbered, not named: `{wanted}`"
                                        ),
                                        help: "write `link 1` (the column), `link 2` (the boom) or `link 3` (its reach)"
                                            .to_string(),
                                        span: *link_span,
                                        label: "a name".to_string(),
                                    });
                                } else {
                                    let names: Vec<&str> =
                                        arm.planar_names.iter().map(String::as_str).collect();
                                    self.diags.push(Diag::UnknownGuardLink {
                                        link: wanted.clone(),
                                        help: did_you_mean(wanted, names.iter().copied(), || {
                                            format!(
                                                "its links are {}, or number them from 1 at the base",
                                                quoted(&names)
                                            )
                                        }),
                                        span: *link_span,
                                    });
                                }
                                return None;
                            }
                        }
                    }
                };
                if index == 0 || index > count {
                    self.diags.push(Diag::GuardLinkIndex {
                        index,
                        count,
                        plural: plural(count),
                        span: *link_span,
                    });
                    return None;
                }
                let body = index - 1;
                let fraction = match along {
                    Some((a, along_span)) => {
                        if !(0.0..=1.0).contains(a) {
                            self.diags.push(Diag::GuardAlong {
                                value: crate::number::number(*a),
                                span: *along_span,
                            });
                            return None;
                        }
                        *a
                    }
                    // No `along`: the link's far end (`link 1` of a two-link arm
                    // is the elbow), unless an offset places the point itself.
                    None if node.offset.is_some() => 0.0,
                    None => 1.0,
                };
                let written = match link {
                    LinkRef::Index(index) => format!("link {index}"),
                    LinkRef::Name(name) => name.clone(),
                };
                (body, arm.link_end(body) * fraction + offset, written)
            }
        };
        Some(Guard {
            name: name.clone(),
            link: written,
            body,
            offset: [centre.x, centre.y, centre.z],
            // No radius: a point.
            radius: radius.unwrap_or(0.0),
            location: self.location(*span),
        })
    }
}

/// `a`, `b` and `c`, each in backticks.
fn quoted(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    quoted.join(", ")
}
