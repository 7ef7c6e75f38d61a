//! What the compiler proves before anything moves: gains from tolerances
//! (eqs. 32–33), symmetric and definite stiffness and damping, curl-free force
//! fields, passive dampers, dynamic stability, the speed bound, reachability,
//! and the certificates written into the program.

use std::collections::HashSet;

use imp_grammar::ast::{self, Span, Stmt};
use imp_runtime::program::{Expr as E, *};
use nalgebra::DMatrix;

use crate::diag::Diag;
use crate::lower::{Lowered, Lowerer, RobotInfo, clause, diagonal, scalar, vector};
use crate::symbolic::{self, State};

/// The peak force of a hill of this height and radius: the profile
/// U = h (1 − s²)² has its steepest slope 8/(3√3) · h/r at s = 1/√3.
pub fn hill_peak_force(height: f64, radius: f64) -> f64 {
    8.0 / (3.0 * 3f64.sqrt()) * height / radius
}

/// The box the analyses sample: the declared workspace, or the box around
/// the robot's reachable set.
#[derive(Clone, Debug)]
struct Region {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Region {
    fn corners(&self) -> Vec<Vec<f64>> {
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

    fn center(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(a, b)| 0.5 * (a + b))
            .collect()
    }

    fn diagonal(&self) -> f64 {
        distance(&self.lo, &self.hi)
    }

    /// A grid of `per_axis` points along each axis.
    fn grid(&self, per_axis: usize) -> Vec<Vec<f64>> {
        let n = self.lo.len();
        let total = per_axis.pow(n as u32);
        (0..total)
            .map(|mut k| {
                (0..n)
                    .map(|i| {
                        let step = k % per_axis;
                        k /= per_axis;
                        self.lo[i] + (self.hi[i] - self.lo[i]) * step as f64 / (per_axis - 1) as f64
                    })
                    .collect()
            })
            .collect()
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn norm(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn state_at(x: &[f64]) -> State {
    let mut s = State::default();
    for (d, v) in s.x.iter_mut().zip(x) {
        *d = *v;
    }
    s
}

fn velocity_state(v: &[f64]) -> State {
    let mut s = State::default();
    for (d, x) in s.v.iter_mut().zip(v) {
        *d = *x;
    }
    s
}

fn matrix(m: &Matrix) -> DMatrix<f64> {
    let n = m.len();
    DMatrix::from_fn(n, n, |i, j| m[i][j])
}

/// The eigenvalues and unit eigenvectors of a symmetric matrix, smallest first.
fn eigen(m: &Matrix) -> Vec<(f64, Vec<f64>)> {
    let e = matrix(m).symmetric_eigen();
    let mut pairs: Vec<(f64, Vec<f64>)> = e
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(i, l)| (*l, e.eigenvectors.column(i).iter().copied().collect()))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}

fn largest_eigenvalue(m: &Matrix) -> f64 {
    eigen(m).last().map_or(0.0, |p| p.0)
}

/// A vector for messages: `(0.5, 0.3)` with a unit.
fn show(v: &[f64], unit: &str) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{}", round(*x))).collect();
    if unit.is_empty() {
        format!("({})", parts.join(", "))
    } else {
        format!("({}) {unit}", parts.join(", "))
    }
}

/// A number rounded to four significant digits, for messages.
pub fn round(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let digits = 4 - x.abs().log10().floor() as i32 - 1;
    let scale = 10f64.powi(digits);
    let r = (x * scale).round() / scale;
    if r == 0.0 { 0.0 } else { r }
}

pub(crate) fn analyse(
    lw: &mut Lowerer<'_>,
    task: &str,
    info: &RobotInfo,
    endpoint: Endpoint,
    world: World,
    mut phases: Vec<(Phase, Vec<Lowered>)>,
    body: &ast::Block,
) -> Option<Program> {
    let space = lw.space;
    let n_joints = info.prismatic.len();
    let workpiece = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
    let (limits, speed_span) = limits(lw, body);
    let region = match &limits.workspace {
        Some((lo, hi)) => Region {
            lo: lo.iter().zip(hi).map(|(a, b)| a.min(*b)).collect(),
            hi: lo.iter().zip(hi).map(|(a, b)| a.max(*b)).collect(),
        },
        None => Region {
            lo: info.center.iter().map(|c| c - info.reach.1).collect(),
            hi: info.center.iter().map(|c| c + info.reach.1).collect(),
        },
    };
    let mut derivations: Vec<Derivation> = Vec::new();
    let mut checked: HashSet<String> = HashSet::new();
    let mut active: Vec<ActiveSource> = Vec::new();
    let mut hill_peaks: Vec<(String, f64)> = Vec::new();
    let mut reasons: Vec<String> = Vec::new();

    for (phase, lowered) in &mut phases {
        for l in lowered.iter_mut() {
            let first = checked.insert(l.primitive.name.clone());
            let name = l.primitive.name.clone();
            let span = |p: &str| l.props.get(p).copied().unwrap_or(l.head);
            match &mut l.primitive.field {
                Field::Valley {
                    target,
                    stiffness,
                    damping,
                    bound,
                } => {
                    // Gains from tolerances (eqs. 32–33).
                    if let Some((f_tol, x_tol)) = &l.tolerance {
                        let written_k = l.props.contains_key("stiffness");
                        let derived_k: Vec<f64> =
                            f_tol.iter().zip(x_tol).map(|(f, x)| f / x).collect();
                        let k_used: Vec<f64> = if written_k {
                            (0..space).map(|i| stiffness[i][i]).collect()
                        } else {
                            derived_k.clone()
                        };
                        let m: Vec<f64> = endpoint.mass.iter().map(|m| m + workpiece).collect();
                        let derived_b: Vec<f64> = k_used
                            .iter()
                            .zip(&m)
                            .map(|(k, m)| (2.0 * k * m).sqrt())
                            .collect();
                        if first {
                            derivations.push(Derivation {
                                quantity: format!("{name}.stiffness"),
                                rule: "F_tol / X_tol".to_string(),
                                inputs: per_axis_inputs("F_tol", f_tol, "N")
                                    .into_iter()
                                    .chain(per_axis_inputs("X_tol", x_tol, "m"))
                                    .collect(),
                                value: derived_k.clone(),
                                unit: "N/m".to_string(),
                                equation: "eq. 32".to_string(),
                                overridden_by: written_k.then(|| stiffness[0][0]),
                            });
                            let inputs = per_axis_inputs("k", &k_used, "N/m")
                                .into_iter()
                                .chain(per_axis_inputs("m", &m, "kg"))
                                .collect();
                            derivations.push(Derivation {
                                quantity: format!("{name}.damping"),
                                rule: if workpiece > 0.0 {
                                    "sqrt(2 k m), m = end-point + workpiece".to_string()
                                } else {
                                    "sqrt(2 k m)".to_string()
                                },
                                inputs,
                                value: derived_b.clone(),
                                unit: "N*s/m".to_string(),
                                equation: "eq. 33".to_string(),
                                overridden_by: damping.as_ref().map(|d| d[0][0]),
                            });
                        }
                        if !written_k {
                            *stiffness = diagonal(&derived_k);
                        }
                        if damping.is_none() {
                            *damping = Some(diagonal(&derived_b));
                        }
                    }
                    if first {
                        check_symmetric(
                            lw,
                            &name,
                            "stiffness",
                            "N/m",
                            stiffness,
                            span("stiffness"),
                        );
                        check_definite(lw, &name, stiffness, span("stiffness"));
                        if let Some(d) = damping {
                            check_symmetric(lw, &name, "damping", "N*s/m", d, span("damping"));
                            check_semidefinite(lw, &name, d, span("damping"));
                        }
                        let at = span(if matches!(target, Target::Fixed(_)) {
                            "at"
                        } else {
                            "path"
                        });
                        check_reachable(lw, info, &name, target, at);
                        check_in_workspace(lw, &name, target, &limits.workspace, at);
                        if let Target::Moving(motion) = target {
                            let speed = motion_speed(motion);
                            let force = bound.unwrap_or_else(|| {
                                largest_eigenvalue(stiffness) * region.diagonal()
                            });
                            active.push(ActiveSource {
                                primitive: name.clone(),
                                kind: "moving target".to_string(),
                                energy: None,
                                power: Some(force * speed),
                                note: format!(
                                    "the target moves at {} m/s; the valley's force is at most {} N{}",
                                    round(speed),
                                    round(force),
                                    if bound.is_some() { " (its bound)" } else { " over the workspace" }
                                ),
                            });
                        }
                    }
                }
                Field::Hill {
                    shape,
                    radius,
                    height,
                } => {
                    if first {
                        hill_peaks.push((name.clone(), hill_peak_force(*height, *radius)));
                        if let Shape::Point {
                            center: Anchor::Invader(i),
                        }
                        | Shape::Sphere {
                            center: Anchor::Invader(i),
                            ..
                        } = shape
                            && let Some(inv) = world.invaders.iter().find(|v| &v.name == i)
                        {
                            let speed = motion_speed(&inv.motion);
                            let peak = hill_peak_force(*height, *radius);
                            active.push(ActiveSource {
                                primitive: name.clone(),
                                kind: "moving invader".to_string(),
                                energy: None,
                                power: Some(peak * speed),
                                note: format!(
                                    "follows `{i}` at up to {} m/s; its force is at most {} N",
                                    round(speed),
                                    round(peak)
                                ),
                            });
                        }
                    }
                }
                Field::Damper { damping, reference } => {
                    if first && let Some((y, weight)) = l.admittance {
                        let written = l.props.contains_key("") || l.props.contains_key("damping");
                        let (rule, equation, value, inputs) = match weight {
                            None => (
                                "1 / Y",
                                "eq. 26",
                                1.0 / y,
                                vec![("Y".to_string(), y, "m/N/s".to_string())],
                            ),
                            Some(p2) => (
                                "p² Y",
                                "eq. 30",
                                p2 * y,
                                vec![
                                    ("p²".to_string(), p2, "N^2*s^2/m^2".to_string()),
                                    ("Y".to_string(), y, "m/N/s".to_string()),
                                ],
                            ),
                        };
                        derivations.push(Derivation {
                            quantity: format!("{name}.damping"),
                            rule: rule.to_string(),
                            inputs,
                            value: vec![value; space],
                            unit: "N*s/m".to_string(),
                            equation: equation.to_string(),
                            overridden_by: written.then(|| damping[0][0]),
                        });
                    }
                    if first {
                        let s = if l.props.contains_key("") {
                            span("")
                        } else {
                            span("damping")
                        };
                        check_symmetric(lw, &name, "damping", "N*s/m", damping, s);
                        check_semidefinite(lw, &name, damping, s);
                        // D (v₀ − v) with v₀ ≠ 0 drives the end-point towards
                        // v₀, like a conveyor: it can inject energy.
                        if norm(reference) > 0.0 {
                            let v0 = nalgebra::DVector::from_column_slice(reference);
                            let push = matrix(damping) * &v0;
                            active.push(ActiveSource {
                                primitive: name.clone(),
                                kind: "moving reference".to_string(),
                                energy: None,
                                power: Some(0.25 * push.dot(&v0)),
                                note: format!(
                                    "drags the end-point towards {}; at most D v₀ · v₀ / 4 of power",
                                    show(reference, "m/s")
                                ),
                            });
                        }
                    }
                }
                Field::NonlinearDamper { force } => {
                    if first {
                        check_nonlinear_damper(lw, &name, force, limits.speed, span("force"));
                    }
                }
                Field::ForceField { force } => {
                    if first {
                        check_curl(lw, &name, force, &region, span("force"));
                    }
                }
                Field::Bias { force } => {
                    if first {
                        let f = norm(force);
                        active.push(ActiveSource {
                            primitive: name.clone(),
                            kind: "bias force".to_string(),
                            energy: Some(f * region.diagonal()),
                            power: None,
                            note: format!(
                                "{} N times the distance travelled, at most the {} m diagonal of the workspace",
                                round(f),
                                round(region.diagonal())
                            ),
                        });
                    }
                }
                Field::Barrier { joints, .. } => {
                    if joints.is_empty() {
                        *joints = (0..n_joints).collect();
                    }
                }
                Field::Potential { .. } | Field::Posture { .. } => {}
            }
            if first
                && let Field::Posture { q, .. } = &l.primitive.field
                && q.len() != n_joints
            {
                lw.diags.push(Diag::JointCount {
                    slot: "q".to_string(),
                    expected: n_joints,
                    found: q.len(),
                    span: span("q"),
                });
            }
        }
        phase.primitives = lowered.iter().map(|l| l.primitive.clone()).collect();
    }

    // Per phase: dynamic stability and the speed bound.
    let mut speed_bounds = Vec::new();
    // An indefinite or active damper is already an error; warning that it
    // leaves a direction undamped would only repeat it.
    let dampers_valid = !lw.diags.iter().any(|d| {
        matches!(
            d,
            Diag::NotSemidefinite { .. } | Diag::ActiveDamper { .. } | Diag::NotSymmetric { .. }
        )
    });
    for (phase, lowered) in &phases {
        if dampers_valid {
            stability(lw, phase, lowered, space);
        }
        if !lw.diags.iter().any(Diag::is_error) {
            rest_points(lw, phase, lowered, &world, space, &region);
        }
        let bound = speed_bound(phase, lowered, &region, info, &endpoint);
        if let (Some(limit), None) = (limits.speed, bound.speed) {
            lw.diags.push(Diag::SpeedUnprovable {
                phase: phase.name.clone(),
                limit: round(limit),
                active: bound.dominant.clone().unwrap_or_default(),
                span: speed_span.unwrap_or(body.span),
            });
        }
        if let (Some(limit), Some(v)) = (limits.speed, bound.speed)
            && v > limit * (1.0 + 1e-9)
        {
            let dominant = bound.dominant.clone().unwrap_or_default();
            lw.diags.push(Diag::SpeedLimit {
                phase: phase.name.clone(),
                bound: round(v),
                limit: round(limit),
                energy: round(bound.energy.unwrap_or(0.0)),
                dominant,
                span: speed_span.unwrap_or(body.span),
            });
        }
        speed_bounds.push(bound);
    }

    // The certificate.
    let passive = active.is_empty();
    if passive {
        reasons.push(
            "no active sources: no bias force, no moving target, no moving invader, no moving damper reference"
                .to_string(),
        );
    }
    for a in &active {
        reasons.push(format!(
            "`{}` is an active source ({}): {}",
            a.primitive, a.kind, a.note
        ));
    }
    reasons.push(
        "every stiffness is symmetric positive definite and every damper positive semidefinite"
            .to_string(),
    );
    let fields: Vec<&str> = checked_names(&phases, |f| matches!(f, Field::ForceField { .. }));
    if !fields.is_empty() {
        reasons.push(format!(
            "the force fields {} are curl-free",
            fields
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }

    let mut world_final = world;
    if world_final.start_qd.len() != world_final.start_q.len() {
        world_final.start_qd = vec![0.0; world_final.start_q.len()];
    }

    Some(Program {
        version: VERSION,
        source: lw.file.to_string(),
        task: task.to_string(),
        space,
        robot: info.spec.clone(),
        endpoint,
        phases: phases.into_iter().map(|(p, _)| p).collect(),
        limits,
        world: world_final,
        certificates: Certificates {
            passive,
            reasons,
            speed_bounds,
            active_sources: active,
            hill_peaks,
        },
        derivations,
    })
}

fn checked_names(phases: &[(Phase, Vec<Lowered>)], pick: impl Fn(&Field) -> bool) -> Vec<&str> {
    let mut names: Vec<&str> = Vec::new();
    for (p, _) in phases {
        for prim in &p.primitives {
            if pick(&prim.field) && !names.contains(&prim.name.as_str()) {
                names.push(&prim.name);
            }
        }
    }
    names
}

/// Warns when hills shift a valley's rest point by more than its position
/// tolerance, and when the workspace holds another rest point where the
/// end-point can be trapped (Fig. 3c).
fn rest_points(
    lw: &mut Lowerer<'_>,
    phase: &Phase,
    lowered: &[Lowered],
    world: &World,
    space: usize,
    region: &Region,
) {
    let tolerance = |name: &str| {
        lowered
            .iter()
            .find(|l| l.primitive.name == name)
            .and_then(|l| l.tolerance.as_ref())
            .map(|(_, x)| x.iter().copied().fold(0.0, f64::max))
    };
    let separation = lowered
        .iter()
        .filter_map(|l| l.tolerance.as_ref())
        .map(|(_, x)| 2.0 * x.iter().copied().fold(0.0, f64::max))
        .fold(0.01 * region.diagonal(), f64::max);
    let Some(found) =
        crate::equilibrium::equilibria(phase, world, space, &region.lo, &region.hi, separation)
    else {
        return;
    };
    let head = |name: &str| {
        lowered
            .iter()
            .find(|l| l.primitive.name == name)
            .map_or(Span::default(), |l| l.head)
    };
    for (name, target, rest) in &found.near_targets {
        let shift = distance(target, rest);
        if let Some(tol) = tolerance(name)
            && shift > tol
        {
            lw.diags.push(Diag::ShiftedRest {
                name: name.clone(),
                phase: phase.name.clone(),
                shift: crate::explain::quantity(shift, "m"),
                tolerance: crate::explain::quantity(tol, "m"),
                rest: show(rest, "m"),
                span: head(name),
            });
        }
    }
    if let Some(trap) = found.traps.first() {
        let first_valley = found
            .near_targets
            .first()
            .map_or_else(String::new, |t| t.0.clone());
        lw.diags.push(Diag::Trap {
            phase: phase.name.clone(),
            point: show(trap, "m"),
            span: head(&first_valley),
        });
    }
}

/// A derivation's input: one entry when every axis has the same value, else
/// one entry per axis under the same name.
fn per_axis_inputs(name: &str, values: &[f64], unit: &str) -> Vec<(String, f64, String)> {
    let uniform = values.windows(2).all(|w| w[0] == w[1]);
    let values = if uniform {
        &values[..values.len().min(1)]
    } else {
        values
    };
    values
        .iter()
        .map(|v| (name.to_string(), *v, unit.to_string()))
        .collect()
}

/// The task's `limit` and `workspace` statements, and the span of the speed limit.
fn limits(lw: &mut Lowerer<'_>, body: &ast::Block) -> (Limits, Option<Span>) {
    let mut limits = Limits::default();
    let mut span = None;
    for stmt in &body.stmts {
        let Stmt::Statement(s) = stmt else { continue };
        match s.head.name.as_str() {
            "limit" => {
                if let Some(v) = clause(s, "speed")
                    && let Some(x) = scalar(&eval_value(lw, v))
                    && limits.speed.is_none_or(|old| x < old)
                {
                    limits.speed = Some(x);
                    span = Some(v.span());
                }
                if let Some(v) = clause(s, "force")
                    && let Some(x) = scalar(&eval_value(lw, v))
                {
                    limits.force = Some(limits.force.map_or(x, |old: f64| old.min(x)));
                }
            }
            "workspace" => {
                let from = clause(s, "from").map(|v| vector(&eval_value(lw, v)));
                let to = clause(s, "to").map(|v| vector(&eval_value(lw, v)));
                if let (Some(a), Some(b)) = (from, to) {
                    limits.workspace = Some((a, b));
                }
            }
            _ => {}
        }
    }
    (limits, span)
}

fn eval_value(lw: &mut Lowerer<'_>, v: &ast::Value) -> crate::eval::Val {
    match v {
        ast::Value::Expr(e) => lw.eval(e, crate::eval::Context::Constant),
        _ => crate::eval::Val::Error,
    }
}

fn check_symmetric(
    lw: &mut Lowerer<'_>,
    name: &str,
    what: &str,
    unit: &str,
    m: &Matrix,
    span: Span,
) {
    let n = m.len();
    let scale = m
        .iter()
        .flatten()
        .fold(0.0f64, |a, x| a.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    // Index loops: both m[i][j] and m[j][i] are read.
    #[allow(clippy::needless_range_loop)]
    for i in 0..n {
        for j in i + 1..n {
            if (m[i][j] - m[j][i]).abs() > 1e-9 * scale {
                lw.diags.push(Diag::NotSymmetric {
                    name: name.to_string(),
                    what: what.to_string(),
                    i: i + 1,
                    j: j + 1,
                    ij: format!("{} {unit}", round(m[i][j])),
                    ji: format!("{} {unit}", round(m[j][i])),
                    span,
                });
                return;
            }
        }
    }
}

fn symmetric_part(m: &Matrix) -> Matrix {
    let n = m.len();
    (0..n)
        .map(|i| (0..n).map(|j| 0.5 * (m[i][j] + m[j][i])).collect())
        .collect()
}

fn check_definite(lw: &mut Lowerer<'_>, name: &str, k: &Matrix, span: Span) {
    if let Some((l, dir)) = eigen(&symmetric_part(k)).into_iter().next()
        && l <= 0.0
    {
        lw.diags.push(Diag::NotPositiveDefinite {
            name: name.to_string(),
            eigenvalue: format!("{} N/m", round(l)),
            direction: show(&dir, ""),
            span,
        });
    }
}

fn check_semidefinite(lw: &mut Lowerer<'_>, name: &str, d: &Matrix, span: Span) {
    let scale = d.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if let Some((l, dir)) = eigen(&symmetric_part(d)).into_iter().next()
        && l < -1e-12 * scale.max(1.0)
    {
        lw.diags.push(Diag::NotSemidefinite {
            name: name.to_string(),
            eigenvalue: format!("{} N*s/m", round(l)),
            direction: show(&dir, ""),
            span,
        });
    }
}

/// Proves a force field curl-free: its crossed partial derivatives are
/// compared symbolically; where they do not simplify to the same tree they
/// are compared on a dense sample of the workspace.
fn check_curl(lw: &mut Lowerer<'_>, name: &str, force: &[E], region: &Region, span: Span) {
    let vars = [Var::X, Var::Y, Var::Z];
    let n = force.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .collect();
    let mut residual: Vec<(usize, usize, E)> = Vec::new();
    for (i, j) in pairs {
        // curl component: ∂F_j/∂x_i − ∂F_i/∂x_j
        let a = symbolic::derivative(&force[j], vars[i]);
        let b = symbolic::derivative(&force[i], vars[j]);
        match (a, b) {
            (Some(a), Some(b)) => {
                let c = symbolic::simplify(E::Sub(Box::new(a), Box::new(b)));
                if c != E::Const(0.0) {
                    residual.push((i, j, c));
                }
            }
            _ => {
                // Not differentiable symbolically: finite differences on the sample.
                residual.push((i, j, E::Const(f64::NAN)));
            }
        }
    }
    if residual.is_empty() {
        return;
    }
    let per_axis = if n == 2 { 41 } else { 13 };
    // Nearest the centre first, so a uniform curl is reported at the centre.
    let center = region.center();
    let mut points = region.grid(per_axis);
    points.sort_by(|a, b| distance(a, &center).total_cmp(&distance(b, &center)));
    // The scale of the field's gradient, to tell curl from rounding.
    let mut worst: Option<(f64, Vec<f64>, usize, usize)> = None;
    let h = 1e-6 * region.diagonal().max(1e-3);
    for p in &points {
        let s = state_at(p);
        for (i, j, c) in &residual {
            let value = if c.is_nan_marker() {
                let fd = |k: usize, axis: usize| {
                    let (mut a, mut b) = (s, s);
                    a.x[axis] += h;
                    b.x[axis] -= h;
                    (symbolic::evaluate(&force[k], &a) - symbolic::evaluate(&force[k], &b))
                        / (2.0 * h)
                };
                fd(*j, *i) - fd(*i, *j)
            } else {
                symbolic::evaluate(c, &s)
            };
            let scale = gradient_scale(force, &s, h);
            if value.is_finite()
                && value.abs() > 1e-6 * scale.max(1e-9)
                && worst.as_ref().is_none_or(|w| value.abs() > w.0.abs())
            {
                worst = Some((value, p.clone(), *i, *j));
            }
        }
    }
    if let Some((value, point, i, j)) = worst {
        let axes = ["x", "y", "z"];
        lw.diags.push(Diag::Curl {
            name: name.to_string(),
            component: format!("∂F{}/∂{} − ∂F{}/∂{}", axes[j], axes[i], axes[i], axes[j]),
            curl: format!("{} N/m", round(value)),
            point: show(&point, "m"),
            span,
        });
    }
}

trait NanMarker {
    fn is_nan_marker(&self) -> bool;
}

impl NanMarker for E {
    fn is_nan_marker(&self) -> bool {
        matches!(self, E::Const(c) if c.is_nan())
    }
}

fn gradient_scale(force: &[E], s: &State, h: f64) -> f64 {
    let mut scale: f64 = 0.0;
    for f in force {
        for axis in 0..force.len() {
            let (mut a, mut b) = (*s, *s);
            a.x[axis] += h;
            b.x[axis] -= h;
            let d = (symbolic::evaluate(f, &a) - symbolic::evaluate(f, &b)) / (2.0 * h);
            if d.is_finite() {
                scale = scale.max(d.abs());
            }
        }
    }
    scale
}

/// A nonlinear damper is passive when v · F(v) ≤ 0 for every velocity; this
/// is checked over a sample of directions and speeds up to the speed limit
/// (or 2 m/s).
fn check_nonlinear_damper(
    lw: &mut Lowerer<'_>,
    name: &str,
    force: &[E],
    limit: Option<f64>,
    span: Span,
) {
    let n = force.len();
    let top = limit.unwrap_or(2.0).max(1e-3);
    let directions: Vec<Vec<f64>> = if n == 2 {
        (0..72)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 72.0;
                vec![a.cos(), a.sin()]
            })
            .collect()
    } else {
        let mut d = Vec::new();
        for i in 0..12 {
            let polar = (i as f64 + 0.5) * std::f64::consts::PI / 12.0;
            for j in 0..24 {
                let az = j as f64 * std::f64::consts::TAU / 24.0;
                d.push(vec![
                    polar.sin() * az.cos(),
                    polar.sin() * az.sin(),
                    polar.cos(),
                ]);
            }
        }
        d
    };
    for dir in &directions {
        for step in 1..=20 {
            let speed = top * step as f64 / 20.0;
            let v: Vec<f64> = dir.iter().map(|d| d * speed).collect();
            let s = velocity_state(&v);
            let power: f64 = force
                .iter()
                .zip(&v)
                .map(|(f, vi)| symbolic::evaluate(f, &s) * vi)
                .sum();
            if power > 1e-9 * (1.0 + speed) {
                lw.diags.push(Diag::ActiveDamper {
                    name: name.to_string(),
                    velocity: show(&v, "m/s"),
                    power: format!("{} W", round(power)),
                    span,
                });
                return;
            }
        }
    }
}

fn target_points(t: &Target) -> Vec<Vec<f64>> {
    match t {
        Target::Fixed(x) => vec![x.clone()],
        Target::Moving(m) => path_points(&m.path),
    }
}

/// Points that bound a path: its vertices, or a circle's extreme points.
fn path_points(p: &Path) -> Vec<Vec<f64>> {
    match p {
        Path::Line { from, to } => vec![from.clone(), to.clone()],
        Path::Polyline { points } => points.clone(),
        Path::Circle { center, radius } => {
            let mut pts = Vec::new();
            for (dx, dy) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let mut q = center.clone();
                q[0] += dx * radius;
                if q.len() > 1 {
                    q[1] += dy * radius;
                }
                pts.push(q);
            }
            pts
        }
    }
}

/// The highest speed along a motion, m/s.
fn motion_speed(m: &Motion) -> f64 {
    let length = match &m.path {
        Path::Line { from, to } => distance(from, to),
        Path::Polyline { points } => points.windows(2).map(|w| distance(&w[0], &w[1])).sum(),
        Path::Circle { radius, .. } => std::f64::consts::TAU * radius,
    };
    if m.time > 0.0 {
        length / m.time
    } else {
        f64::INFINITY
    }
}

/// The nearest and farthest points of a target's set (a point, or every point
/// along its path) from `c`: (distance, point) each.
fn distance_range(t: &Target, c: &[f64]) -> ((f64, Vec<f64>), (f64, Vec<f64>)) {
    let segment_nearest = |a: &[f64], b: &[f64]| -> Vec<f64> {
        let ab: Vec<f64> = b.iter().zip(a).map(|(x, y)| x - y).collect();
        let len2: f64 = ab.iter().map(|x| x * x).sum();
        let t = if len2 > 0.0 {
            (c.iter()
                .zip(a)
                .zip(&ab)
                .map(|((ci, ai), d)| (ci - ai) * d)
                .sum::<f64>()
                / len2)
                .clamp(0.0, 1.0)
        } else {
            0.0
        };
        a.iter().zip(&ab).map(|(ai, d)| ai + t * d).collect()
    };
    let mut near = (f64::INFINITY, Vec::new());
    let mut far = (f64::NEG_INFINITY, Vec::new());
    let mut consider = |p: Vec<f64>| {
        let d = distance(&p, c);
        if d < near.0 {
            near = (d, p.clone());
        }
        if d > far.0 {
            far = (d, p);
        }
    };
    match t {
        Target::Fixed(x) => consider(x.clone()),
        Target::Moving(m) => match &m.path {
            Path::Line { from, to } => {
                consider(from.clone());
                consider(to.clone());
                consider(segment_nearest(from, to));
            }
            Path::Polyline { points } => {
                for w in points.windows(2) {
                    consider(w[0].clone());
                    consider(w[1].clone());
                    consider(segment_nearest(&w[0], &w[1]));
                }
            }
            Path::Circle { center, radius } => {
                // The circle lies in the horizontal plane through its centre:
                // its nearest and farthest points lie along the horizontal
                // direction from `c` to the centre.
                let (dx, dy) = (
                    center[0] - c[0],
                    center.get(1).copied().unwrap_or(0.0) - c.get(1).copied().unwrap_or(0.0),
                );
                let h = (dx * dx + dy * dy).sqrt();
                let (ux, uy) = if h > 0.0 {
                    (dx / h, dy / h)
                } else {
                    (1.0, 0.0)
                };
                for sign in [-1.0, 1.0] {
                    let mut p = center.clone();
                    p[0] += sign * radius * ux;
                    if p.len() > 1 {
                        p[1] += sign * radius * uy;
                    }
                    consider(p);
                }
            }
        },
    }
    (near, far)
}

fn check_reachable(lw: &mut Lowerer<'_>, info: &RobotInfo, name: &str, t: &Target, span: Span) {
    let ((near, near_point), (far, far_point)) = distance_range(t, &info.center);
    let (inner, outer) = info.reach;
    let tol = 1e-9 * outer.max(1.0);
    let (what, limit, r, p) = if far > outer + tol {
        ("beyond the arm's reach", outer, far, far_point)
    } else if near < inner - tol {
        ("inside the arm's inner limit", inner, near, near_point)
    } else {
        return;
    };
    lw.diags.push(Diag::Unreachable {
        name: name.to_string(),
        point: show(&p, "m"),
        distance: round(r),
        what,
        limit: round(limit),
        center: show(&info.center, "m"),
        span,
    });
}

/// A target outside the declared workspace: the speed bound, the traps and
/// the curl checks all assume the task stays in it.
fn check_in_workspace(
    lw: &mut Lowerer<'_>,
    name: &str,
    t: &Target,
    workspace: &Option<(Vec<f64>, Vec<f64>)>,
    span: Span,
) {
    let Some((a, b)) = workspace else { return };
    let points = target_points(t);
    let outside = points.iter().find(|p| {
        p.iter()
            .zip(a.iter().zip(b))
            .any(|(x, (lo, hi))| *x < lo.min(*hi) - 1e-12 || *x > lo.max(*hi) + 1e-12)
    });
    if let Some(p) = outside {
        lw.diags.push(Diag::OutsideWorkspace {
            name: name.to_string(),
            point: show(p, "m"),
            from: show(a, "m"),
            to: show(b, "m"),
            span,
        });
    }
}

/// Warns when an elastic field has no dissipation along some direction: the
/// end-point can oscillate without end (Hogan: "the complete impedance must
/// be planned, not just the elastic behavior").
fn stability(lw: &mut Lowerer<'_>, phase: &Phase, lowered: &[Lowered], space: usize) {
    let mut d = vec![vec![0.0; space]; space];
    let mut elastic: Option<Span> = None;
    for l in lowered {
        let add = |d: &mut Matrix, m: &Matrix| {
            for i in 0..space {
                for j in 0..space {
                    d[i][j] += m[i][j];
                }
            }
        };
        match &l.primitive.field {
            Field::Valley { damping, .. } => {
                elastic.get_or_insert(l.head);
                if let Some(m) = damping {
                    add(&mut d, m);
                }
            }
            Field::Hill { .. } | Field::Potential { .. } | Field::ForceField { .. } => {
                elastic.get_or_insert(l.head);
            }
            Field::Damper { damping, .. } => add(&mut d, damping),
            Field::NonlinearDamper { force } => {
                // The damping it gives at small speeds, by columns: −F(ε eᵢ)/ε.
                let eps = 1e-3;
                for i in 0..space {
                    let mut v = vec![0.0; space];
                    v[i] = eps;
                    let s = velocity_state(&v);
                    for (j, f) in force.iter().enumerate() {
                        d[j][i] -= symbolic::evaluate(f, &s) / eps;
                    }
                }
            }
            _ => {}
        }
    }
    let Some(span) = elastic else { return };
    let pairs = eigen(&symmetric_part(&d));
    let scale = pairs.last().map_or(0.0, |p| p.0.abs());
    if let Some((l, dir)) = pairs.first()
        && *l <= 1e-9 * scale.max(1e-12)
    {
        lw.diags.push(Diag::Undamped {
            phase: phase.name.clone(),
            direction: show(dir, ""),
            span,
        });
    }
}

/// From rest, ½ m v² cannot exceed the energy the fields can release: valleys
/// over the workspace (or up to their force bound), hills by their height,
/// user potentials by their range over the workspace, joint-space fields by
/// their range over the joints, bias forces by the work they do across the
/// workspace.
fn speed_bound(
    phase: &Phase,
    lowered: &[Lowered],
    region: &Region,
    info: &RobotInfo,
    endpoint: &Endpoint,
) -> SpeedBound {
    let corners = region.corners();
    let mut parts: Vec<(String, f64)> = Vec::new();
    for l in lowered {
        let name = l.primitive.name.clone();
        let energy = match &l.primitive.field {
            Field::Valley {
                target,
                stiffness,
                bound,
                ..
            } => {
                let targets = target_points(target);
                match bound {
                    None => {
                        let k = matrix(stiffness);
                        let mut worst: f64 = 0.0;
                        for t in &targets {
                            for c in &corners {
                                let e = nalgebra::DVector::from_iterator(
                                    c.len(),
                                    c.iter().zip(t).map(|(a, b)| a - b),
                                );
                                worst = worst.max(0.5 * (e.transpose() * &k * &e)[(0, 0)]);
                            }
                        }
                        worst
                    }
                    Some(b) => {
                        let k = largest_eigenvalue(stiffness);
                        let d = targets
                            .iter()
                            .flat_map(|t| corners.iter().map(move |c| distance(c, t)))
                            .fold(0.0, f64::max);
                        if k * d <= *b {
                            0.5 * k * d * d
                        } else {
                            b * d - b * b / (2.0 * k)
                        }
                    }
                }
            }
            Field::Hill { height, .. } => *height,
            Field::Potential { potential, .. } => {
                let per_axis = if region.lo.len() == 2 { 41 } else { 13 };
                let values: Vec<f64> = region
                    .grid(per_axis)
                    .iter()
                    .map(|p| symbolic::evaluate(potential, &state_at(p)))
                    .filter(|u| u.is_finite())
                    .collect();
                let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                if values.is_empty() { 0.0 } else { max - min }
            }
            Field::ForceField { force } => field_energy_range(force, region),
            Field::Bias { force } => norm(force) * region.diagonal(),
            Field::Posture { q, stiffness, .. } => q
                .iter()
                .enumerate()
                .map(|(i, q0)| {
                    let (lo, hi) = info.ranges.get(i).copied().flatten().unwrap_or(
                        if info.prismatic.get(i) == Some(&true) {
                            (0.0, info.reach.1)
                        } else {
                            (q0 - std::f64::consts::PI, q0 + std::f64::consts::PI)
                        },
                    );
                    let dq = (q0 - lo).abs().max((hi - q0).abs());
                    0.5 * stiffness.get(i).copied().unwrap_or(0.0) * dq * dq
                })
                .sum(),
            Field::Barrier { joints, height, .. } => height * joints.len() as f64,
            Field::Damper { .. } | Field::NonlinearDamper { .. } => 0.0,
        };
        if energy > 0.0 {
            parts.push((name, energy));
        }
    }
    // A moving target, a hill carried by an invader and a damper with a
    // moving reference keep injecting energy: from rest, nothing bounds the
    // speed they can build up.
    let unbounded = lowered.iter().find(|l| match &l.primitive.field {
        Field::Valley { target, .. } => matches!(target, Target::Moving(_)),
        Field::Hill { shape, .. } => matches!(
            shape,
            Shape::Point {
                center: Anchor::Invader(_)
            } | Shape::Sphere {
                center: Anchor::Invader(_),
                ..
            }
        ),
        Field::Damper { reference, .. } => norm(reference) > 0.0,
        _ => false,
    });
    if let Some(source) = unbounded {
        return SpeedBound {
            phase: phase.name.clone(),
            speed: None,
            energy: None,
            dominant: Some(source.primitive.name.clone()),
        };
    }
    let total: f64 = parts.iter().map(|p| p.1).sum();
    let mass = endpoint.mass.iter().copied().fold(f64::INFINITY, f64::min);
    let dominant = parts
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0.clone());
    SpeedBound {
        phase: phase.name.clone(),
        speed: (total.is_finite() && mass > 0.0).then(|| (2.0 * total / mass).sqrt()),
        energy: total.is_finite().then_some(total),
        dominant,
    }
}

/// The range of the potential of a curl-free force field over the region:
/// U(p) = −∫ F · dl along the straight line from the region's centre.
fn field_energy_range(force: &[E], region: &Region) -> f64 {
    let c = region.center();
    let per_axis = if c.len() == 2 { 21 } else { 9 };
    let mut min: f64 = 0.0;
    let mut max: f64 = 0.0;
    for p in region.grid(per_axis) {
        let steps = 32;
        let mut u = 0.0;
        for k in 0..steps {
            // Midpoint rule along the segment.
            let t = (k as f64 + 0.5) / steps as f64;
            let x: Vec<f64> = c.iter().zip(&p).map(|(a, b)| a + t * (b - a)).collect();
            let s = state_at(&x);
            let dl: Vec<f64> = c
                .iter()
                .zip(&p)
                .map(|(a, b)| (b - a) / steps as f64)
                .collect();
            u -= force
                .iter()
                .zip(&dl)
                .map(|(f, d)| symbolic::evaluate(f, &s) * d)
                .sum::<f64>();
        }
        if u.is_finite() {
            min = min.min(u);
            max = max.max(u);
        }
    }
    max - min
}
