//! Lowering: the checked tree (`tree.rs`) becomes one `Program` per task —
//! SI values, every gain derived (by `analysis::gains`, the one place), every
//! phase with its full list of primitives — and a span table for the
//! analyses, which then read the finished program and change nothing.
//!
//! Lowering maps the tree mechanically: it looks nothing up by name,
//! evaluates nothing, and destructures every node without `..` (a field it
//! ignored would be an unused variable). The defaults it applies are those of
//! optional values, each documented where it is applied. What it can find
//! only now (a URDF's joints) it reports with a code.

mod guards;
mod primitives;
mod robot;
mod world;

use std::collections::HashMap;

use imp_grammar::ast::Span;
use imp_runtime::program::*;

use crate::diag::Diag;
use crate::report::SourceFile;
pub(crate) use crate::task::RobotInfo;
use crate::task::{LoweredTask, PrimSpans};
use crate::tree::{CheckedFile, PrimKind, PrimNode, TaskNode};

/// Reads the files a task names (URDFs). The command line implements it over
/// the file system; tests hand files from memory. Paths are as the compiler
/// resolved them: relative to the `.imp` file's directory.
pub trait Files {
    fn read(&self, path: &str) -> Result<String, String>;
}

/// No files at all (for sources that name none).
pub struct NoFiles;

impl Files for NoFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        Err(format!("no file `{path}` is available"))
    }
}

/// Lowers a checked file: one task per `task` item, and the diagnostics
/// lowering itself finds (robot models, joint counts of URDF arms).
pub(crate) fn lower(
    tree: &CheckedFile,
    source: &SourceFile,
    files: &dyn Files,
) -> (Vec<(LoweredTask, RobotInfo)>, Vec<Diag>) {
    let mut lowerer = Lowerer {
        source,
        file: source.name(),
        diags: Vec::new(),
        space: 2,
        endpoint_mass: Vec::new(),
        derivations: Vec::new(),
        workpiece: 0.0,
        workpiece_mass: 0.0,
        base_mass: Vec::new(),
        n_joints: 0,
        ranges: Vec::new(),
        items: HashMap::new(),
        inertia: None,
        robot_name: String::new(),
        spherical: false,
        presses: Vec::new(),
    };
    let tasks = lowerer.file(tree, files);
    (tasks, lowerer.diags)
}

pub(crate) struct Lowerer<'a> {
    /// The file's text and its one line index.
    source: &'a SourceFile<'a>,
    file: &'a str,
    diags: Vec<Diag>,
    space: usize,
    /// The mass the derived damping assumes per axis: end-point plus
    /// workpiece, kg (eq. 33).
    endpoint_mass: Vec<f64>,
    /// The task's derivations so far (eqs. 26, 30, 32–33).
    derivations: Vec<Derivation>,
    /// The payload of the phase being lowered, kg: the workpiece's mass while the
    /// phase holds it (issue 13 §5), zero otherwise.
    workpiece: f64,
    /// The world's workpiece's mass, kg (zero without one), and the commanded
    /// end-point mass alone, per axis, kg.
    workpiece_mass: f64,
    base_mass: Vec<f64>,
    n_joints: usize,
    /// The joints' own ranges, where the robot gives them (rad, or m).
    ranges: Vec<Option<(f64, f64)>>,
    /// Item spans for the validator's places (see `LoweredTask::items`).
    items: HashMap<String, Span>,
    /// The end-point's rotational inertia I (kg·m², one or one per world axis) and its
    /// span, if written.
    inertia: Option<(imp_runtime::program::Inertia, Span)>,
    /// The robot's name, and whether it is the spherical arm (for E0430).
    robot_name: String,
    spherical: bool,
    /// The task's presses so far (issue 13 §2), one per primitive name.
    presses: Vec<Press>,
}

impl Lowerer<'_> {
    fn file(&mut self, tree: &CheckedFile, files: &dyn Files) -> Vec<(LoweredTask, RobotInfo)> {
        let CheckedFile {
            robot,
            endpoint,
            world,
            tasks,
        } = tree;
        // A file with tasks has a robot and an endpoint, or the checker said
        // it has not (E0412); a file without tasks lowers to nothing.
        let (Some(robot), Some(endpoint)) = (robot, endpoint) else {
            return Vec::new();
        };
        self.items.insert("robot".to_string(), robot.span);
        let Some(info) = self.robot(robot, files) else {
            return Vec::new();
        };
        self.space = match info.spec {
            RobotSpec::Planar { .. } => 2,
            _ => 3,
        };
        self.robot_name.clone_from(&robot.name);
        self.spherical = matches!(info.spec, RobotSpec::Spherical { .. });
        let endpoint = self.endpoint(endpoint);
        let world = self.world(world.as_ref(), &info);
        self.workpiece_mass = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
        self.base_mass.clone_from(&endpoint.mass);
        self.n_joints = info.prismatic.len();
        self.ranges.clone_from(&info.ranges);
        let lowered: Vec<(LoweredTask, RobotInfo)> = tasks
            .iter()
            .map(|task| {
                let lowered = self.task(task, &info, &endpoint, &world);
                (lowered, info.clone())
            })
            .collect();
        // The end-point inertia turns orientations: used, or refused.
        if let Some((_, span)) = self.inertia
            && !lowered.iter().any(|(t, _)| t.program.has_orientation())
        {
            self.diags.push(Diag::NoOrientation {
                what: "the end-point `inertia`".to_string(),
                why: "no valley in this file has an `orientation`".to_string(),
                span,
            });
        }
        lowered
    }

    fn task(
        &mut self,
        task: &TaskNode,
        info: &RobotInfo,
        endpoint: &Endpoint,
        world: &World,
    ) -> LoweredTask {
        let TaskNode {
            name,
            body,
            primitives,
            phases: phase_nodes,
            speed,
            force,
            angular_speed,
            workspace,
            guards,
        } = task;
        self.derivations.clear();
        let guards = self.guards(guards, info);
        // The payload of each phase (issue 13 §5), by the runtime's one rule: the
        // derived damping b = √(2 k m) of each phase's valleys takes m = M plus
        // what the phase holds, so the task's own primitives are lowered once per
        // payload they are held with.
        let events: Vec<Option<bool>> = phase_nodes
            .iter()
            .map(|p| p.payload.as_ref().map(|(grasp, _, _)| *grasp))
            .collect();
        let mut payloads = imp_runtime::program::payloads(&events, self.workpiece_mass);
        if phase_nodes.is_empty() {
            // A task without phases holds the workpiece throughout.
            payloads.push(self.workpiece_mass);
        }
        let mut common_for: Vec<(f64, Vec<(Primitive, PrimSpans)>)> = Vec::new();
        let mut lowered_phases: Vec<(Vec<(Primitive, PrimSpans)>, f64)> = Vec::new();
        for (i, payload) in payloads.iter().enumerate() {
            self.workpiece = *payload;
            self.endpoint_mass = self.base_mass.iter().map(|m| m + payload).collect();
            let common = match common_for.iter().find(|(p, _)| p == payload) {
                Some((_, c)) => c.clone(),
                None => {
                    let c: Vec<(Primitive, PrimSpans)> =
                        primitives.iter().map(|p| self.primitive(p)).collect();
                    common_for.push((*payload, c.clone()));
                    c
                }
            };
            let mut all = common;
            if let Some(p) = phase_nodes.get(i) {
                all.extend(p.primitives.iter().map(|p| self.primitive(p)));
            }
            lowered_phases.push((all, *payload));
        }
        let mut phases = Vec::new();
        let mut spans = Vec::new();
        let mut phase_spans = Vec::new();
        let mut payload_spans = Vec::new();
        let mut outcome_spans = Vec::new();
        for (index, (p, (all, _))) in phase_nodes.iter().zip(&lowered_phases).enumerate() {
            let crate::tree::PhaseNode {
                name,
                name_span,
                duration,
                until,
                outcomes,
                primitives: _,
                payload,
            } = p;
            phase_spans.push(*name_span);
            // Where each `then` was written, for the validator's and the
            // analyses' diagnostics (issue 13 §6).
            for (slot, outcome) in [
                ("until then", &outcomes.on_condition),
                ("for then", &outcomes.on_duration),
            ] {
                if let Some((_, span)) = outcome {
                    outcome_spans.push((format!("phase.{index}.{slot}"), *span));
                }
            }
            let (grasp, release) = match payload {
                Some((true, workpiece, span)) => {
                    payload_spans.push((index, *span));
                    (Some(workpiece.clone()), None)
                }
                Some((false, workpiece, span)) => {
                    payload_spans.push((index, *span));
                    (None, Some(workpiece.clone()))
                }
                None => (None, None),
            };
            phases.push(Phase {
                name: name.clone(),
                primitives: all.iter().map(|(p, _)| p.clone()).collect(),
                duration: *duration,
                until: until.clone(),
                location: self.location(*name_span),
                grasp,
                release,
                on_condition: outcomes.on_condition.as_ref().map(|(n, _)| n.clone()),
                on_duration: outcomes.on_duration.as_ref().map(|(n, _)| n.clone()),
                timeout: outcomes.timeout.is_some(),
            });
            spans.push(all.iter().map(|(_, s)| s.clone()).collect());
        }
        if phases.is_empty()
            && let Some((common, _)) = lowered_phases.into_iter().next()
        {
            // A task without phases is one phase of its own primitives.
            phases.push(Phase {
                name: name.clone(),
                primitives: common.iter().map(|(p, _)| p.clone()).collect(),
                duration: None,
                until: None,
                location: self.location(*body),
                grasp: None,
                release: None,
                on_condition: None,
                on_duration: None,
                timeout: false,
            });
            spans.push(common.into_iter().map(|(_, s)| s).collect());
        }
        let mut items = self.items.clone();
        items.extend(outcome_spans);
        for (index, span) in payload_spans {
            items.insert(format!("phase.{index}.grasp"), span);
            items.insert(format!("phase.{index}.release"), span);
        }
        items.insert("task".to_string(), *body);
        // The smallest of several limits is the one that binds.
        let smallest = |all: &[(f64, Span)]| {
            all.iter()
                .copied()
                .reduce(|a, b| if b.0 < a.0 { b } else { a })
        };
        let speed = smallest(speed);
        let force = smallest(force);
        let angular_speed = smallest(angular_speed);
        if let Some((_, s)) = angular_speed {
            items.insert("limit.rotational speed".to_string(), s);
        }
        if let Some((_, s)) = speed {
            items.insert("limit.speed".to_string(), s);
        }
        if let Some((_, s)) = force {
            items.insert("limit.force".to_string(), s);
        }
        if let Some((_, _, s)) = workspace {
            items.insert("limit.workspace".to_string(), *s);
        }
        let limits = Limits {
            speed: speed.map(|(x, _)| x),
            force: force.map(|(x, _)| x),
            workspace: workspace.as_ref().map(|(a, b, _)| (a.clone(), b.clone())),
            angular_speed: angular_speed.map(|(x, _)| x),
        };
        let mut endpoint = endpoint.clone();
        let has_orientation = phases
            .iter()
            .any(|phase| phase.primitives.iter().any(|p| p.field.is_rotational()));
        if !has_orientation {
            // Only a task with orientation reads the inertia (eq. 4).
            endpoint.inertia = None;
        }
        let program = Program {
            version: VERSION,
            source: self.file.to_string(),
            task: name.clone(),
            space: self.space,
            robot: info.spec.clone(),
            endpoint,
            phases,
            guards,
            limits,
            world: world.clone(),
            certificates: Certificates::default(),
            derivations: crate::analysis::gains::distinct(std::mem::take(&mut self.derivations)),
            presses: {
                // A task-level press is lowered once per phase.
                let mut seen = std::collections::HashSet::new();
                let mut presses = std::mem::take(&mut self.presses);
                presses.retain(|p| seen.insert(p.primitive.clone()));
                presses
            },
        };
        LoweredTask {
            program,
            spans,
            speed_span: speed.map(|(_, s)| s),
            body: *body,
            phases: phase_spans,
            items,
        }
    }

    /// A barrier's joints exist (the checker knows only built-in arms'), and
    /// each has a range to keep away from: the barrier's own, or the joint's.
    fn barrier_joints(&mut self, joint: Option<(usize, Span)>, own_range: bool, head: Span) {
        let n = self.n_joints;
        if let Some((j, span)) = joint
            && j >= n
        {
            self.diags.push(Diag::OutOfRange {
                what: format!("joint {} does not exist", j + 1),
                help: format!("the robot has {n} joints, numbered from 1"),
                span,
                label: format!("the robot has {n} joints"),
            });
            return;
        }
        let joints: Vec<usize> = joint.map_or_else(|| (0..n).collect(), |(j, _)| vec![j]);
        if !own_range
            && let Some(j) = joints
                .iter()
                .find(|j| self.ranges.get(**j).is_none_or(Option::is_none))
        {
            self.diags.push(Diag::MissingProperty {
                head: "barrier".to_string(),
                missing: "`range`".to_string(),
                help: format!(
                    "joint {} has no range of its own, so the barrier would never act: give the barrier one, `range (-120 deg, 120 deg)`, or the joint its limits",
                    j + 1
                ),
                span: head,
            });
        }
    }

    fn location(&self, span: Span) -> Location {
        let (line, column) = self.source.line_column(span.start);
        Location {
            file: self.file.to_string(),
            line,
            column,
        }
    }

    /// One primitive and its span table.
    fn primitive(&mut self, p: &PrimNode) -> (Primitive, PrimSpans) {
        let PrimNode {
            name,
            at,
            head_span,
            props,
            kind,
        } = p;
        if let PrimKind::Barrier { joint, range, .. } = kind {
            self.barrier_joints(*joint, range.is_some(), *head_span);
        }
        // Every rotational field needs the pose task; the span is where the rotation
        // is written.
        let rotation = match kind {
            PrimKind::Orientation { .. } => Some(("orientation", "`orientation`")),
            PrimKind::RotationalDamper { .. } => Some(("rotational", "rotational damper")),
            PrimKind::BiasTorque { .. } => Some(("", "bias torque")),
            _ => None,
        };
        if let Some((slot, what)) = rotation {
            let span = props.get(slot).copied().unwrap_or(*head_span);
            self.orientation_controllable(span, what);
        }
        let (field, tolerance) = self.field(name, kind);
        (
            Primitive {
                name: name.clone(),
                field,
                location: self.location(*at),
            },
            PrimSpans {
                head: *head_span,
                props: props.clone(),
                tolerance,
            },
        )
    }
}
#[cfg(test)]
mod tests;
