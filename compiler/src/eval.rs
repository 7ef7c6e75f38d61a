//! Evaluation of expressions to SI values with dimensions.
//!
//! Constant expressions fold to numbers. Expressions over the end-point's
//! state (`x`, `y`, `z`, `p`, `v`, …, allowed only in field expressions) are
//! *symbolic*: their type and dimension are inferred, their value is left to
//! the runtime. An error is reported once, where it arises; the result is
//! then `Val::Error`, which every later operation passes through silently so
//! one mistake gives one diagnostic.

use std::collections::HashMap;
use std::ops::Mul;

use imp_grammar::ast::{BinaryOp, Expr, ExprKind, Span, UnaryOp};

use crate::diag::{Diag, did_you_mean, plural};
use crate::units::{Dim, resolve_unit};

/// A quantity: an SI value and its dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Q {
    pub value: f64,
    pub dim: Dim,
}

/// The type of a value, without numbers.
#[derive(Clone, Debug, PartialEq)]
pub enum Ty {
    Scalar(Dim),
    Vector(Vec<Dim>),
    Matrix(usize, usize, Vec<Dim>),
    Path,
    /// An orientation (`rpy`, `quat`) or a rotation axis (`axis`).
    Rotation,
}

impl Ty {
    /// "a force (N)", "a 2-vector of lengths (m)", … for messages.
    pub fn phrase(&self) -> String {
        match self {
            Ty::Scalar(d) => d.phrase(),
            Ty::Vector(dims) => vector_phrase(dims),
            Ty::Matrix(r, c, dims) => match uniform(dims) {
                Some(d) if !d.is_none() => format!("a {r}×{c} matrix in {}", d.unit_name()),
                Some(_) => format!("a {r}×{c} matrix of plain numbers"),
                None => format!("a {r}×{c} matrix of mixed dimensions"),
            },
            Ty::Path => "a path".to_string(),
            Ty::Rotation => "an orientation".to_string(),
        }
    }
}

fn vector_phrase(dims: &[Dim]) -> String {
    match uniform(dims) {
        Some(d) if d.is_none() => format!("a {}-vector of plain numbers", dims.len()),
        Some(d) => format!("a {}-vector in {}", dims.len(), d.unit_name()),
        None => {
            let units: Vec<String> = dims.iter().map(|d| d.unit_name()).collect();
            format!("a vector in ({})", units.join(", "))
        }
    }
}

/// The common dimension of all components, if they share one.
pub fn uniform(dims: &[Dim]) -> Option<Dim> {
    let first = *dims.first()?;
    dims.iter().all(|d| *d == first).then_some(first)
}

/// A path for a moving target or an invader, in SI (metres).
#[derive(Clone, Debug, PartialEq)]
pub enum PathVal {
    Line(Vec<f64>, Vec<f64>),
    Polyline(Vec<Vec<f64>>),
    Circle {
        center: Vec<f64>,
        radius: f64,
    },
    /// `spline(a, b, …)`: the clamped cubic spline through the points (issue 13 §7).
    Spline(Vec<Vec<f64>>),
}

/// An orientation written with `rpy`, `quat` or `axis` (issue 12).
#[derive(Clone, Debug, PartialEq)]
pub enum RotVal {
    /// A unit quaternion `[w, x, y, z]`, world ← target: `rpy(roll, pitch, yaw)` is
    /// `Rz(yaw) Ry(pitch) Rx(roll)` (URDF's fixed-axis convention), `quat(w, x, y, z)`
    /// normalised.
    Quaternion([f64; 4]),
    /// `axis(x, y, z)` or `axis(v)`: a unit axis in world axes; the turn about it is the
    /// valley's `angle`.
    Axis([f64; 3]),
}

/// The value of an expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Val {
    Num(Q),
    Vector(Vec<Q>),
    Matrix(Vec<Vec<Q>>),
    Path(PathVal),
    Rotation(RotVal),
    /// Depends on the end-point's state: only its type is known.
    Symbolic(Ty),
    /// An error was already reported for this expression.
    Error,
}

impl Val {
    pub fn ty(&self) -> Option<Ty> {
        Some(match self {
            Val::Num(q) => Ty::Scalar(q.dim),
            Val::Vector(v) => Ty::Vector(v.iter().map(|q| q.dim).collect()),
            Val::Matrix(rows) => Ty::Matrix(
                rows.len(),
                rows.first().map_or(0, Vec::len),
                rows.iter().flatten().map(|q| q.dim).collect(),
            ),
            Val::Path(_) => Ty::Path,
            Val::Rotation(_) => Ty::Rotation,
            Val::Symbolic(t) => t.clone(),
            Val::Error => return None,
        })
    }
}

/// Which end-point state variables an expression may use. The time since the phase
/// began, `t` (s), is in every context but `Constant` (issue 13 §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Context {
    /// No state: a constant.
    Constant,
    /// Position `x`, `y`, `z` and `p` (a potential or a force field), and `t`.
    Position,
    /// Velocity `vx`, `vy`, `vz` and `v` (a nonlinear damper), and `t`.
    Velocity,
}

/// The state variables and what they mean, for lookups and help texts.
const STATE_VARIABLES: &[(&str, Context, &str)] = &[
    ("x", Context::Position, "position along x"),
    ("y", Context::Position, "position along y"),
    ("z", Context::Position, "position along z"),
    ("p", Context::Position, "position vector"),
    ("vx", Context::Velocity, "velocity along x"),
    ("vy", Context::Velocity, "velocity along y"),
    ("vz", Context::Velocity, "velocity along z"),
    ("v", Context::Velocity, "velocity vector"),
];

/// The built-in functions, for lookups and suggestions.
pub const FUNCTIONS: &[&str] = &[
    "abs", "atan2", "axis", "circle", "cos", "dot", "exp", "line", "ln", "max", "min", "norm",
    "polyline", "quat", "rpy", "sin", "spline", "sqrt", "tan",
];

/// Names visible to an expression.
pub struct Env<'a> {
    /// `let` bindings and `def` parameters.
    pub names: &'a HashMap<String, Val>,
    pub context: Context,
    /// The number of task-space coordinates (2 for planar arms, 3 otherwise).
    pub space: usize,
}

/// Evaluates expressions, collecting diagnostics.
pub struct Evaluator<'a> {
    pub source: &'a str,
    pub diags: &'a mut Vec<Diag>,
    /// Names looked up, to find unused lets.
    pub used: &'a mut std::collections::HashSet<String>,
}

impl Evaluator<'_> {
    pub fn eval(&mut self, e: &Expr, env: &Env<'_>) -> Val {
        match &e.kind {
            ExprKind::Number { value, unit, .. } => {
                let (scale, dim) = unit.as_ref().map_or((1.0, Dim::NONE), resolve_unit);
                Val::Num(Q {
                    value: value * scale,
                    dim,
                })
            }
            ExprKind::Vector { elems, unit } => {
                let (scale, udim) = unit.as_ref().map_or((1.0, Dim::NONE), resolve_unit);
                let mut comps = Vec::with_capacity(elems.len());
                let mut symbolic = false;
                // Every component is evaluated, so each mistake in it is reported.
                for elem in elems {
                    match self.eval(elem, env) {
                        Val::Num(q) => comps.push(Some(q)),
                        Val::Symbolic(Ty::Scalar(d)) => {
                            symbolic = true;
                            comps.push(Some(Q {
                                value: f64::NAN,
                                dim: d,
                            }));
                        }
                        Val::Error => comps.push(None),
                        other => {
                            self.shape_error(
                                elem.span,
                                format!(
                                    "a vector component must be a number, found {}",
                                    phrase(&other)
                                ),
                                "vectors hold scalars; write a matrix as `[[a, b], [c, d]]`",
                                "not a scalar",
                            );
                            comps.push(None);
                        }
                    }
                }
                let Some(comps) = comps.into_iter().collect::<Option<Vec<Q>>>() else {
                    return Val::Error;
                };
                let comps: Vec<Q> = comps
                    .into_iter()
                    .map(|q| Q {
                        value: q.value * scale,
                        dim: q.dim.mul(udim),
                    })
                    .collect();
                if symbolic {
                    Val::Symbolic(Ty::Vector(comps.iter().map(|q| q.dim).collect()))
                } else {
                    Val::Vector(comps)
                }
            }
            ExprKind::Paren { inner, unit } => {
                let v = self.eval(inner, env);
                match unit {
                    Some(u) => {
                        let (scale, dim) = resolve_unit(u);
                        scale_val(v, Q { value: scale, dim })
                    }
                    None => v,
                }
            }
            ExprKind::Matrix { rows, unit } => {
                let (scale, udim) = unit.as_ref().map_or((1.0, Dim::NONE), resolve_unit);
                let width = rows.first().map_or(0, Vec::len);
                let mut out = Vec::with_capacity(rows.len());
                let mut failed = false;
                for row in rows {
                    if row.len() != width {
                        let span = row
                            .first()
                            .zip(row.last())
                            .map_or(e.span, |(a, b)| a.span.to(b.span));
                        self.shape_error(
                            span,
                            format!(
                                "matrix rows have different lengths: {width} and {}",
                                row.len()
                            ),
                            "every row of a matrix has the same number of entries",
                            &format!(
                                "{} entr{}",
                                row.len(),
                                if row.len() == 1 { "y" } else { "ies" }
                            ),
                        );
                        failed = true;
                    }
                    let mut r = Vec::with_capacity(row.len());
                    for x in row {
                        match self.eval(x, env) {
                            Val::Num(q) => r.push(Q {
                                value: q.value * scale,
                                dim: q.dim.mul(udim),
                            }),
                            Val::Error => failed = true,
                            other => {
                                self.shape_error(
                                    x.span,
                                    format!(
                                        "a matrix entry must be a constant number, found {}",
                                        phrase(&other)
                                    ),
                                    "matrix entries are constant scalars",
                                    "not a constant scalar",
                                );
                                failed = true;
                            }
                        }
                    }
                    out.push(r);
                }
                if failed { Val::Error } else { Val::Matrix(out) }
            }
            ExprKind::Name(name) => self.name(name, e.span, env),
            ExprKind::Call { func, args } => {
                let vals: Vec<Val> = args.iter().map(|a| self.eval(a, env)).collect();
                if vals.contains(&Val::Error) {
                    return Val::Error;
                }
                self.call(&func.name, func.span, e.span, args, vals)
            }
            ExprKind::Unary { op, operand } => {
                let v = self.eval(operand, env);
                match op {
                    UnaryOp::Pos => v,
                    UnaryOp::Neg => scale_val(
                        v,
                        Q {
                            value: -1.0,
                            dim: Dim::NONE,
                        },
                    ),
                }
            }
            ExprKind::Binary { op, lhs, rhs } => {
                let a = self.eval(lhs, env);
                let b = self.eval(rhs, env);
                if a == Val::Error || b == Val::Error {
                    return Val::Error;
                }
                self.binary(*op, a, b, lhs.span, rhs.span)
            }
        }
    }

    fn name(&mut self, name: &str, span: Span, env: &Env<'_>) -> Val {
        // The time since the phase began, in every field expression (issue 13 §7).
        if name == "t" && env.context != Context::Constant {
            if env.names.contains_key(name) {
                self.used.insert(name.to_string());
                self.diags.push(Diag::StateNameTaken {
                    name: name.to_string(),
                    what: "the time since the phase began",
                    span,
                });
                return Val::Error;
            }
            return Val::Symbolic(Ty::Scalar(Dim::TIME));
        }
        if name == "t" && !env.names.contains_key(name) {
            self.diags.push(Diag::ContextVariable {
                name: name.to_string(),
                what: "the time since the phase began".to_string(),
                where_allowed: "the time can be used in a `spring … potential`, a `field … force` or a `damper … force` expression",
                span,
            });
            return Val::Error;
        }
        if let Some(&(_, ctx, what)) = STATE_VARIABLES.iter().find(|(n, _, _)| *n == name) {
            if ctx == env.context {
                // A `let` or parameter of the name would be read as the state
                // here, and as itself everywhere else: neither reading is
                // taken silently.
                if env.names.contains_key(name) {
                    self.used.insert(name.to_string());
                    self.diags.push(Diag::StateNameTaken {
                        name: name.to_string(),
                        what: match ctx {
                            Context::Position => "the end-point's position",
                            _ => "the end-point's velocity",
                        },
                        span,
                    });
                    return Val::Error;
                }
                let d = if ctx == Context::Position {
                    Dim::LENGTH
                } else {
                    Dim::VELOCITY
                };
                return if name.len() == 1 && matches!(name, "p" | "v") {
                    Val::Symbolic(Ty::Vector(vec![d; env.space]))
                } else {
                    if (name.ends_with('z')) && env.space < 3 {
                        self.diags.push(Diag::ShapeMismatch {
                            what: format!("`{name}` does not exist in a planar task"),
                            help: "a planar task has coordinates x and y only".to_string(),
                            span,
                            label: "no z axis in the plane".to_string(),
                        });
                        return Val::Error;
                    }
                    Val::Symbolic(Ty::Scalar(d))
                };
            }
            if !env.names.contains_key(name) {
                let where_allowed = if ctx == Context::Position {
                    "the position (`x`, `y`, `z`, `p`) can be used in a `spring … potential` or a `field … force` expression"
                } else {
                    "the velocity (`vx`, `vy`, `vz`, `v`) can be used in a `damper … force` expression"
                };
                self.diags.push(Diag::ContextVariable {
                    name: name.to_string(),
                    what: format!("the end-point's {what}"),
                    where_allowed,
                    span,
                });
                return Val::Error;
            }
        }
        if let Some(v) = env.names.get(name) {
            if !self.used.contains(name) {
                self.used.insert(name.to_string());
            }
            return v.clone();
        }
        let candidates = env.names.keys().map(String::as_str);
        let help = if crate::units::is_unit_word(name) {
            format!(
                "`{name}` is a unit here read as a name: write units right after their number with no spaces inside, e.g. `4 N*s/m`"
            )
        } else {
            did_you_mean(name, candidates, || {
                "define it first with `let NAME = …`, or pass it as a parameter of a `def`"
                    .to_string()
            })
        };
        self.diags.push(Diag::UnknownName {
            name: name.to_string(),
            help,
            span,
        });
        Val::Error
    }

    fn shape_error(&mut self, span: Span, what: String, help: &str, label: &str) {
        self.diags.push(Diag::ShapeMismatch {
            what,
            help: help.to_string(),
            span,
            label: label.to_string(),
        });
    }

    fn binary(&mut self, op: BinaryOp, a: Val, b: Val, sa: Span, sb: Span) -> Val {
        let (ta, tb) = (a.ty().expect("not an error"), b.ty().expect("not an error"));
        match op {
            BinaryOp::Add | BinaryOp::Sub => {
                let same_shape = match (&ta, &tb) {
                    (Ty::Scalar(_), Ty::Scalar(_)) => true,
                    (Ty::Vector(x), Ty::Vector(y)) => x.len() == y.len(),
                    (Ty::Matrix(r1, c1, _), Ty::Matrix(r2, c2, _)) => r1 == r2 && c1 == c2,
                    _ => false,
                };
                let (verb, sym) = if op == BinaryOp::Add {
                    ("add", "+")
                } else {
                    ("subtract", "-")
                };
                if !same_shape || ta != tb {
                    let (lhs, rhs) = (ta.phrase(), tb.phrase());
                    if same_shape {
                        self.diags.push(Diag::IncompatibleOperands {
                            verb,
                            op: sym,
                            lhs,
                            rhs,
                            lhs_span: sa,
                            rhs_span: sb,
                        });
                    } else {
                        self.shape_error(
                            sa.to(sb),
                            format!("cannot {verb} {lhs} and {rhs}"),
                            "both sides must be scalars, vectors of the same length, or matrices of the same shape",
                            "shapes differ",
                        );
                    }
                    return Val::Error;
                }
                let sign = if op == BinaryOp::Add { 1.0 } else { -1.0 };
                zip_values(a, b, |x, y| x + sign * y).unwrap_or(Val::Symbolic(ta))
            }
            BinaryOp::Mul | BinaryOp::Div => {
                let div = op == BinaryOp::Div;
                match (&a, &b) {
                    (_, Val::Num(q)) if div && q.value == 0.0 => {
                        self.shape_error(
                            sb,
                            "division by zero".to_string(),
                            "divide by a quantity that is not zero",
                            "zero",
                        );
                        Val::Error
                    }
                    (_, Val::Num(q)) => scale_val(a, if div { q.recip() } else { *q }),
                    (Val::Num(q), _) if !div => scale_val(b, *q),
                    _ => {
                        // Symbolic or vector operands: infer the type.
                        match (&ta, &tb, div) {
                            (_, Ty::Scalar(d), _) => {
                                let d = if div { d.powi(-1) } else { *d };
                                Val::Symbolic(map_dims(&ta, |x| x.mul(d)))
                            }
                            (Ty::Scalar(d), _, false) => {
                                Val::Symbolic(map_dims(&tb, |x| x.mul(*d)))
                            }
                            (Ty::Matrix(_, c, md), Ty::Vector(vd), false) if *c == vd.len() => {
                                let rows = md.len() / c.max(&1);
                                let d = md
                                    .first()
                                    .copied()
                                    .unwrap_or(Dim::NONE)
                                    .mul(vd.first().copied().unwrap_or(Dim::NONE));
                                match (&a, &b) {
                                    (Val::Matrix(m), Val::Vector(v)) => Val::Vector(
                                        m.iter()
                                            .map(|row| Q {
                                                value: row
                                                    .iter()
                                                    .zip(v)
                                                    .map(|(x, y)| x.value * y.value)
                                                    .sum(),
                                                dim: d,
                                            })
                                            .collect(),
                                    ),
                                    _ => Val::Symbolic(Ty::Vector(vec![d; rows])),
                                }
                            }
                            _ => {
                                let what = if div { "divide" } else { "multiply" };
                                self.shape_error(
                                    sa.to(sb),
                                    format!("cannot {what} {} by {}", ta.phrase(), tb.phrase()),
                                    "scale vectors by scalars; for the scalar product write `dot(a, b)`",
                                    "unsupported operand shapes",
                                );
                                Val::Error
                            }
                        }
                    }
                }
            }
            BinaryOp::Pow => {
                let exponent = match &b {
                    Val::Num(q) if q.dim.is_none() => q.value,
                    Val::Num(q) => {
                        self.diags.push(Diag::BadExponent {
                            reason: format!("the exponent is {}", q.dim.phrase()),
                            span: sb,
                        });
                        return Val::Error;
                    }
                    _ => {
                        self.diags.push(Diag::BadExponent {
                            reason: "the exponent is not a constant number".to_string(),
                            span: sb,
                        });
                        return Val::Error;
                    }
                };
                let Ty::Scalar(d) = ta else {
                    self.shape_error(
                        sa,
                        format!("cannot raise {} to a power", ta.phrase()),
                        "only scalars have powers; for the squared length of a vector write `dot(v, v)`",
                        "not a scalar",
                    );
                    return Val::Error;
                };
                let whole = exponent.fract() == 0.0 && exponent.abs() <= 64.0;
                if !d.is_none() && !whole {
                    self.diags.push(Diag::BadExponent {
                        reason: format!("{} raised to {exponent}", d.phrase()),
                        span: sb,
                    });
                    return Val::Error;
                }
                let dim = if whole { d.powi(exponent as i32) } else { d };
                match a {
                    Val::Num(q) => Val::Num(Q {
                        value: q.value.powf(exponent),
                        dim,
                    }),
                    _ => Val::Symbolic(Ty::Scalar(dim)),
                }
            }
        }
    }

    fn call(
        &mut self,
        name: &str,
        name_span: Span,
        span: Span,
        args: &[Expr],
        vals: Vec<Val>,
    ) -> Val {
        let expect = |this: &mut Self, n: usize| -> bool {
            if vals.len() != n {
                this.diags.push(Diag::ShapeMismatch {
                    what: format!(
                        "`{name}` takes {n} argument{}, but {} were given",
                        plural(n),
                        vals.len()
                    ),
                    help: format!("call it as `{}`", signature(name)),
                    span,
                    label: format!("{} argument{}", vals.len(), plural(vals.len())),
                });
                return false;
            }
            true
        };
        let arg_ty = |i: usize| vals[i].ty().expect("not an error");
        match name {
            "sqrt" | "abs" | "sin" | "cos" | "tan" | "exp" | "ln" => {
                if !expect(self, 1) {
                    return Val::Error;
                }
                let Ty::Scalar(d) = arg_ty(0) else {
                    return self.fn_arg(name, "a scalar", &arg_ty(0), args[0].span);
                };
                let out = match name {
                    "sqrt" => match d.sqrt() {
                        Some(r) => r,
                        None => {
                            self.diags.push(Diag::OddRoot {
                                found: d.phrase(),
                                span: args[0].span,
                            });
                            return Val::Error;
                        }
                    },
                    "abs" => d,
                    "sin" | "cos" | "tan" => {
                        if !(d == Dim::ANGLE || d.is_none()) {
                            return self.fn_arg(name, "an angle", &Ty::Scalar(d), args[0].span);
                        }
                        Dim::NONE
                    }
                    _ => {
                        if !d.is_none() {
                            return self.fn_arg(
                                name,
                                "a plain number",
                                &Ty::Scalar(d),
                                args[0].span,
                            );
                        }
                        Dim::NONE
                    }
                };
                match &vals[0] {
                    Val::Num(q) => {
                        let f = match name {
                            "sqrt" => q.value.sqrt(),
                            "abs" => q.value.abs(),
                            "sin" => q.value.sin(),
                            "cos" => q.value.cos(),
                            "tan" => q.value.tan(),
                            "exp" => q.value.exp(),
                            _ => q.value.ln(),
                        };
                        Val::Num(Q { value: f, dim: out })
                    }
                    _ => Val::Symbolic(Ty::Scalar(out)),
                }
            }
            "min" | "max" | "atan2" => {
                if !expect(self, 2) {
                    return Val::Error;
                }
                let (ta, tb) = (arg_ty(0), arg_ty(1));
                let (Ty::Scalar(da), Ty::Scalar(db)) = (&ta, &tb) else {
                    let (bad, i) = if matches!(ta, Ty::Scalar(_)) {
                        (tb, 1)
                    } else {
                        (ta, 0)
                    };
                    return self.fn_arg(name, "a scalar", &bad, args[i].span);
                };
                if da != db {
                    self.diags.push(Diag::IncompatibleOperands {
                        verb: "compare",
                        op: name_static(name),
                        lhs: da.phrase(),
                        rhs: db.phrase(),
                        lhs_span: args[0].span,
                        rhs_span: args[1].span,
                    });
                    return Val::Error;
                }
                let out = if name == "atan2" { Dim::ANGLE } else { *da };
                match (&vals[0], &vals[1]) {
                    (Val::Num(a), Val::Num(b)) => Val::Num(Q {
                        value: match name {
                            "min" => a.value.min(b.value),
                            "max" => a.value.max(b.value),
                            _ => a.value.atan2(b.value),
                        },
                        dim: out,
                    }),
                    _ => Val::Symbolic(Ty::Scalar(out)),
                }
            }
            "norm" => {
                if !expect(self, 1) {
                    return Val::Error;
                }
                let Ty::Vector(dims) = arg_ty(0) else {
                    return self.fn_arg(name, "a vector", &arg_ty(0), args[0].span);
                };
                let Some(d) = uniform(&dims) else {
                    return self.fn_arg(
                        name,
                        "a vector of one dimension",
                        &arg_ty(0),
                        args[0].span,
                    );
                };
                match &vals[0] {
                    Val::Vector(v) => Val::Num(Q {
                        value: v.iter().map(|q| q.value * q.value).sum::<f64>().sqrt(),
                        dim: d,
                    }),
                    _ => Val::Symbolic(Ty::Scalar(d)),
                }
            }
            "dot" => {
                if !expect(self, 2) {
                    return Val::Error;
                }
                let (ta, tb) = (arg_ty(0), arg_ty(1));
                let (Ty::Vector(da), Ty::Vector(db)) = (&ta, &tb) else {
                    let (bad, i) = if matches!(ta, Ty::Vector(_)) {
                        (tb, 1)
                    } else {
                        (ta, 0)
                    };
                    return self.fn_arg(name, "a vector", &bad, args[i].span);
                };
                if da.len() != db.len() {
                    self.shape_error(
                        span,
                        format!("`dot` of vectors of lengths {} and {}", da.len(), db.len()),
                        "both vectors need the same number of components",
                        "lengths differ",
                    );
                    return Val::Error;
                }
                let (Some(ua), Some(ub)) = (uniform(da), uniform(db)) else {
                    return self.fn_arg(name, "vectors of one dimension each", &ta, args[0].span);
                };
                let d = ua.mul(ub);
                match (&vals[0], &vals[1]) {
                    (Val::Vector(a), Val::Vector(b)) => Val::Num(Q {
                        value: a.iter().zip(b).map(|(x, y)| x.value * y.value).sum(),
                        dim: d,
                    }),
                    _ => Val::Symbolic(Ty::Scalar(d)),
                }
            }
            "line" | "polyline" | "circle" | "spline" => self.path(name, span, args, &vals),
            "rpy" | "quat" | "axis" => self.rotation(name, span, args, &vals),
            _ => {
                let help = did_you_mean(name, FUNCTIONS.iter().copied(), || {
                    format!("the built-in functions are {}", FUNCTIONS.join(", "))
                });
                self.diags.push(Diag::UnknownFunction {
                    name: name.to_string(),
                    help,
                    span: name_span,
                });
                Val::Error
            }
        }
    }

    fn fn_arg(&mut self, func: &str, expected: &str, found: &Ty, span: Span) -> Val {
        self.diags.push(Diag::FunctionArgument {
            func: func.to_string(),
            expected: expected.to_string(),
            found: found.phrase(),
            help: format!("call it as `{}`", signature(func)),
            span,
        });
        Val::Error
    }

    /// `line(a, b)`, `polyline(a, b, …)`, `spline(a, b, …)`, `circle(center, radius)`:
    /// paths in metres.
    fn path(&mut self, name: &str, span: Span, args: &[Expr], vals: &[Val]) -> Val {
        let point = |this: &mut Self, i: usize| -> Option<Vec<f64>> {
            match &vals[i] {
                Val::Vector(v) if v.iter().all(|q| q.dim == Dim::LENGTH) => {
                    Some(v.iter().map(|q| q.value).collect())
                }
                other => {
                    this.fn_arg(
                        name,
                        "a constant position (a vector in m)",
                        &other.ty()?,
                        args[i].span,
                    );
                    None
                }
            }
        };
        let count_ok = match name {
            "line" | "circle" => vals.len() == 2,
            _ => vals.len() >= 2,
        };
        if !count_ok {
            self.shape_error(
                span,
                format!(
                    "`{name}` takes {}, but {} argument{} were given",
                    if name == "polyline" || name == "spline" {
                        "two or more points".to_string()
                    } else {
                        "2 arguments".to_string()
                    },
                    vals.len(),
                    plural(vals.len())
                ),
                &format!("call it as `{}`", signature(name)),
                "wrong number of arguments",
            );
            return Val::Error;
        }
        match name {
            "circle" => {
                let Some(center) = point(self, 0) else {
                    return Val::Error;
                };
                match &vals[1] {
                    Val::Num(q) if q.dim == Dim::LENGTH => Val::Path(PathVal::Circle {
                        center,
                        radius: q.value,
                    }),
                    other => {
                        let ty = other.ty().unwrap_or(Ty::Path);
                        self.fn_arg(name, "a radius (a length in m)", &ty, args[1].span)
                    }
                }
            }
            _ => {
                let mut points = Vec::new();
                for i in 0..vals.len() {
                    match point(self, i) {
                        Some(p) => points.push(p),
                        None => return Val::Error,
                    }
                }
                if name == "line" {
                    let b = points.pop().expect("two points");
                    let a = points.pop().expect("two points");
                    Val::Path(PathVal::Line(a, b))
                } else if name == "spline" {
                    Val::Path(PathVal::Spline(points))
                } else {
                    Val::Path(PathVal::Polyline(points))
                }
            }
        }
    }
}

impl Evaluator<'_> {
    /// `rpy(roll, pitch, yaw)` (constant angles), `quat(w, x, y, z)` (constant plain
    /// numbers, not all zero; normalised) and `axis(x, y, z)` or `axis(v)` (constant
    /// plain numbers, not all zero; normalised): orientations for a valley's
    /// `orientation`.
    fn rotation(&mut self, name: &str, span: Span, args: &[Expr], vals: &[Val]) -> Val {
        let wanted = match name {
            "rpy" => 3,
            "quat" => 4,
            // `axis(x, y, z)` or `axis(v)`.
            _ if vals.len() == 1 => 1,
            _ => 3,
        };
        if vals.len() != wanted {
            self.shape_error(
                span,
                format!(
                    "`{name}` takes {wanted} argument{}, but {} were given",
                    plural(wanted),
                    vals.len()
                ),
                &format!("call it as `{}`", signature(name)),
                "wrong number of arguments",
            );
            return Val::Error;
        }
        let scalar = |this: &mut Self, i: usize, dim: Dim, expected: &str| -> Option<f64> {
            match &vals[i] {
                Val::Num(q) if q.dim == dim => Some(q.value),
                other => {
                    let ty = other.ty().unwrap_or(Ty::Rotation);
                    this.fn_arg(name, expected, &ty, args[i].span);
                    None
                }
            }
        };
        match name {
            "rpy" => {
                let mut angles = [0.0; 3];
                for (i, angle) in angles.iter_mut().enumerate() {
                    match scalar(self, i, Dim::ANGLE, "a constant angle (rad or deg)") {
                        Some(a) => *angle = a,
                        None => return Val::Error,
                    }
                }
                let q =
                    nalgebra::UnitQuaternion::from_euler_angles(angles[0], angles[1], angles[2]);
                Val::Rotation(RotVal::Quaternion(canonical(q.quaternion().coords)))
            }
            "quat" => {
                let mut c = [0.0; 4];
                for (i, component) in c.iter_mut().enumerate() {
                    match scalar(self, i, Dim::NONE, "a constant plain number") {
                        Some(x) => *component = x,
                        None => return Val::Error,
                    }
                }
                let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    self.shape_error(
                        span,
                        "`quat` needs a quaternion that is not zero".to_string(),
                        "write the unit quaternion `quat(w, x, y, z)` of the orientation; `quat(1, 0, 0, 0)` is no turn",
                        "no orientation",
                    );
                    return Val::Error;
                }
                // nalgebra stores a quaternion as (x, y, z, w).
                let coords = nalgebra::Vector4::new(c[1], c[2], c[3], c[0]) / norm;
                Val::Rotation(RotVal::Quaternion(canonical(coords)))
            }
            _ => {
                let axis = match &vals[0] {
                    Val::Vector(v) if v.len() == 3 && v.iter().all(|q| q.dim.is_none()) => {
                        [v[0].value, v[1].value, v[2].value]
                    }
                    Val::Num(_) if vals.len() == 3 => {
                        let mut axis = [0.0; 3];
                        for (i, component) in axis.iter_mut().enumerate() {
                            match scalar(self, i, Dim::NONE, "a constant plain number") {
                                Some(x) => *component = x,
                                None => return Val::Error,
                            }
                        }
                        axis
                    }
                    other => {
                        let ty = other.ty().unwrap_or(Ty::Rotation);
                        return self.fn_arg(
                            name,
                            "a constant 3-vector of plain numbers",
                            &ty,
                            args[0].span,
                        );
                    }
                };
                let norm = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 0.0) {
                    self.shape_error(
                        args[0].span,
                        "`axis` needs a direction that is not zero".to_string(),
                        "write the axis the target is turned about, such as `axis(0, 0, 1)`",
                        "no direction",
                    );
                    return Val::Error;
                }
                Val::Rotation(RotVal::Axis(axis.map(|x| x / norm)))
            }
        }
    }
}

/// `[w, x, y, z]` of nalgebra's `(x, y, z, w)` coordinates, with w ≥ 0 (q and −q are
/// the same orientation).
fn canonical(coords: nalgebra::Vector4<f64>) -> [f64; 4] {
    let sign = if coords.w < 0.0 { -1.0 } else { 1.0 };
    [
        sign * coords.w,
        sign * coords.x,
        sign * coords.y,
        sign * coords.z,
    ]
}

/// A built-in function's name with a static lifetime, for diagnostics.
fn name_static(name: &str) -> &'static str {
    FUNCTIONS
        .iter()
        .find(|f| **f == name)
        .copied()
        .unwrap_or("the function")
}

/// How a built-in function is called.
pub fn signature(name: &str) -> &'static str {
    match name {
        "sqrt" => "sqrt(x)",
        "abs" => "abs(x)",
        "sin" => "sin(angle)",
        "cos" => "cos(angle)",
        "tan" => "tan(angle)",
        "exp" => "exp(number)",
        "ln" => "ln(number)",
        "min" => "min(a, b)",
        "max" => "max(a, b)",
        "atan2" => "atan2(y, x)",
        "norm" => "norm(vector)",
        "dot" => "dot(a, b)",
        "line" => "line(from, to)",
        "polyline" => "polyline(p1, p2, …)",
        "spline" => "spline(p1, p2, …)",
        "circle" => "circle(center, radius)",
        "rpy" => "rpy(roll, pitch, yaw)",
        "quat" => "quat(w, x, y, z)",
        "axis" => "axis(x, y, z)",
        _ => "f(…)",
    }
}

fn phrase(v: &Val) -> String {
    v.ty()
        .map_or_else(|| "an invalid value".to_string(), |t| t.phrase())
}

impl Q {
    fn recip(self) -> Q {
        Q {
            value: 1.0 / self.value,
            dim: self.dim.powi(-1),
        }
    }
}

fn map_dims(t: &Ty, f: impl Fn(Dim) -> Dim) -> Ty {
    match t {
        Ty::Scalar(d) => Ty::Scalar(f(*d)),
        Ty::Vector(ds) => Ty::Vector(ds.iter().map(|d| f(*d)).collect()),
        Ty::Matrix(r, c, ds) => Ty::Matrix(*r, *c, ds.iter().map(|d| f(*d)).collect()),
        Ty::Path => Ty::Path,
        Ty::Rotation => Ty::Rotation,
    }
}

/// Multiplies every component by a constant quantity.
fn scale_val(v: Val, s: Q) -> Val {
    let m = |q: &Q| Q {
        value: q.value * s.value,
        dim: q.dim.mul(s.dim),
    };
    match v {
        Val::Num(q) => Val::Num(m(&q)),
        Val::Vector(c) => Val::Vector(c.iter().map(m).collect()),
        Val::Matrix(rows) => Val::Matrix(rows.iter().map(|r| r.iter().map(m).collect()).collect()),
        Val::Symbolic(t) => Val::Symbolic(map_dims(&t, |d| d.mul(s.dim))),
        Val::Path(p) => Val::Path(p),
        Val::Rotation(r) => Val::Rotation(r),
        Val::Error => Val::Error,
    }
}

/// Combines two constant values of the same type component by component;
/// `None` when either is symbolic.
fn zip_values(a: Val, b: Val, f: impl Fn(f64, f64) -> f64) -> Option<Val> {
    let z = |x: &Q, y: &Q| Q {
        value: f(x.value, y.value),
        dim: x.dim,
    };
    Some(match (a, b) {
        (Val::Num(x), Val::Num(y)) => Val::Num(z(&x, &y)),
        (Val::Vector(x), Val::Vector(y)) => {
            Val::Vector(x.iter().zip(&y).map(|(p, q)| z(p, q)).collect())
        }
        (Val::Matrix(x), Val::Matrix(y)) => Val::Matrix(
            x.iter()
                .zip(&y)
                .map(|(r, s)| r.iter().zip(s).map(|(p, q)| z(p, q)).collect())
                .collect(),
        ),
        _ => return None,
    })
}
