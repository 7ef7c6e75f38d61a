//! Lowering `endpoint` and `world`: the checked nodes become the runtime's
//! `Endpoint` and `World`, with the documented defaults of what was not
//! written, and the joint counts only a URDF arm's chain can check (E0409).

use imp_runtime::program::{Endpoint, Inertia, ModelError, World};

use super::{Lowerer, RobotInfo};
use crate::diag::Diag;
use crate::tree::{Each, EndpointNode, WorldNode};

/// `imp run` simulates this long when the world does not say, s.
const DEFAULT_DURATION: f64 = 5.0;
/// The control and integration step when the world does not say, s (1 kHz).
const DEFAULT_DT: f64 = 1e-3;

impl Lowerer<'_> {
    pub(super) fn endpoint(&mut self, node: &EndpointNode) -> Endpoint {
        let EndpointNode {
            span,
            mass,
            mass_span,
            inertia,
        } = node;
        self.items.insert("endpoint".to_string(), *span);
        self.items.insert("endpoint.mass".to_string(), *mass_span);
        // One inertia, or one per world axis (the checker allows three components only
        // in a spatial task); unequal ones are W0420's, as unequal masses are W0401's.
        let inertia = inertia.as_ref().map(|(each, s)| {
            self.items.insert("endpoint.inertia".to_string(), *s);
            let value = match each {
                Each::All(i) => Inertia::Isotropic(*i),
                Each::Each(v) => {
                    let axis = |k: usize| v.get(k).copied().unwrap_or(f64::NAN);
                    Inertia::Axes([axis(0), axis(1), axis(2)])
                }
            };
            if let Inertia::Axes(a) = value
                && a.iter()
                    .any(|i| (i - a[0]).abs() > 1e-12 * a[0].abs().max(1.0))
            {
                self.diags.push(Diag::AnisotropicInertia { span: *s });
            }
            (value, *s)
        });
        self.inertia = inertia;
        Endpoint {
            mass: mass.expand(self.space),
            // Kept only in the programs of tasks with orientation (`Lowerer::task`);
            // E0415 when no task has any.
            inertia: inertia.map(|(i, _)| i),
        }
    }

    pub(super) fn world(&mut self, node: Option<&WorldNode>, info: &RobotInfo) -> World {
        let n = info.prismatic.len();
        let Some(node) = node else {
            // No world: the arm starts at rest at q = 0.
            return World {
                start_q: vec![0.0; n],
                start_qd: vec![0.0; n],
                walls: Vec::new(),
                surfaces: Vec::new(),
                workpiece: None,
                noise: None,
                invaders: Vec::new(),
                model_error: ModelError::default(),
                force_sensing: false,
                duration: DEFAULT_DURATION,
                dt: DEFAULT_DT,
            };
        };
        let WorldNode {
            span,
            start_q,
            start_qd,
            walls,
            surfaces,
            workpiece,
            noise,
            invaders,
            model_error,
            force_sensing,
            duration,
            dt,
            spans,
            surface_spans,
        } = node;
        self.items.insert("world".to_string(), *span);
        for (head, span) in spans {
            self.items.insert(format!("world.{head}"), *span);
        }
        for (name, span) in surface_spans {
            self.items.insert(format!("surface.{name}"), *span);
        }
        // The checker knows the joints of built-in arms; a URDF arm's are
        // known only now.
        let mut joints = |slot: &str, v: &Option<(Vec<f64>, imp_grammar::ast::Span)>| match v {
            Some((v, span)) => {
                if v.len() != n {
                    self.diags.push(Diag::JointCount {
                        slot: slot.to_string(),
                        expected: n,
                        found: v.len(),
                        span: *span,
                    });
                }
                v.clone()
            }
            // Not written: the arm starts at q = 0.
            None => vec![0.0; n],
        };
        let start_q = joints("start q", start_q);
        let start_qd = match start_qd {
            // A wrong count is reported; at rest stands in for it, so the
            // program's start state is not refused a second time.
            Some((qd, _)) if qd.len() != n => {
                joints("start qd", start_qd);
                vec![0.0; start_q.len()]
            }
            Some(_) => joints("start qd", start_qd),
            // Not written: at rest (as many zeros as `q` has values, so a
            // wrong `q` is reported once).
            None => vec![0.0; start_q.len()],
        };
        World {
            start_q,
            start_qd,
            walls: walls.clone(),
            surfaces: surfaces.clone(),
            workpiece: workpiece.clone(),
            noise: noise.clone(),
            invaders: invaders.clone(),
            // No `model error`: the controller's model is the arm.
            model_error: model_error.clone().unwrap_or_default(),
            // No `sensing`: the interface force is not measured.
            force_sensing: force_sensing.unwrap_or(false),
            duration: duration.unwrap_or(DEFAULT_DURATION),
            dt: dt.unwrap_or(DEFAULT_DT),
        }
    }
}
