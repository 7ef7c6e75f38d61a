//! What lowering hands the analyses: each task's finished `Program` and the
//! span table that ties its primitives back to the `.imp` source.

use std::collections::HashMap;

use imp_grammar::ast::Span;
use imp_runtime::program::{Program, RobotSpec};

/// What lowering knows about the robot.
#[derive(Clone, Debug)]
pub(crate) struct RobotInfo {
    pub spec: RobotSpec,
    /// Joint kinds, revolute = false.
    pub prismatic: Vec<bool>,
    /// Joint ranges where known (rad, or m for prismatic joints).
    pub ranges: Vec<Option<(f64, f64)>>,
    /// Where the reachable set is centred, and its inner and outer radius, m.
    pub center: Vec<f64>,
    pub reach: (f64, f64),
    /// The URDF text of a URDF robot, for the analyses that build the arm
    /// (the start state's end-point).
    pub urdf: Option<String>,
}

/// Where one primitive of a phase came from.
#[derive(Clone, Debug)]
pub(crate) struct PrimSpans {
    /// The statement's head.
    pub head: Span,
    /// The spans of its properties' values by name (`""` for the head's value).
    pub props: crate::tree::Props,
    /// A valley's tolerance: force (N) and position (m) per axis.
    pub tolerance: Option<(Vec<f64>, Vec<f64>)>,
}

/// A lowered task: its program (certificates still empty) and its span table.
pub(crate) struct LoweredTask {
    pub program: Program,
    /// Per phase, per primitive (in the program's order).
    pub spans: Vec<Vec<PrimSpans>>,
    /// The span of the speed limit, if any, and of the task's body.
    pub speed_span: Option<Span>,
    pub body: Span,
    /// The spans of the phases' names, in order.
    pub phases: Vec<Span>,
    /// The spans of the item statements a program's values come from, by
    /// `section.slot` (`endpoint.mass`, `world.dt`, `limit.speed`) and by
    /// section (`robot`, `endpoint`, `world`).
    pub items: HashMap<String, Span>,
}
