//! Units: every value against the kind and dimension its slot needs (E03xx),
//! component counts and shapes, and positive sizes.

use super::*;

impl<'a> Checker<'a> {
    /// Checks a value against the kind its slot needs.
    /// Checks a value against the kind its slot needs and resolves it.
    pub(super) fn value(&mut self, v: &Value, kind: Kind, slot: &str) -> Got {
        match (kind, v) {
            (Kind::Str | Kind::Link, Value::Str(s)) => Got::Str(s.value.clone()),
            (Kind::Bool, Value::Bool(b, _)) => Got::Bool(*b),
            (
                Kind::Reference | Kind::WorkpieceName,
                Value::Expr(Expr {
                    kind: ExprKind::Name(name),
                    ..
                }),
            ) => Got::Name(name.clone()),
            (Kind::Group(props), Value::Group(entries, span)) => {
                let pseudo = Head {
                    name: "",
                    named: false,
                    value: None,
                    value_required: false,
                    props,
                    doc: "",
                };
                Got::Group(self.clauses(slot, &pseudo, entries, *span, None))
            }
            (Kind::Field(ctx, result), Value::Expr(e)) => {
                let val = self.eval(e, ctx);
                let want = match result {
                    FieldResult::Potential => Kind::Quantity(Dim::ENERGY),
                    FieldResult::Force => Kind::SpaceVector(Dim::FORCE),
                };
                let errors = self.errors();
                self.expect_kind(&val, want, slot, e);
                if val == Val::Error || self.errors() > errors {
                    return Got::Nothing;
                }
                match crate::symbolic::lower(e, &self.lets, self.space) {
                    Some(c) => Got::Field(c),
                    None => {
                        self.diags.push(Diag::NotCompilable {
                            slot: slot.to_string(),
                            span: e.span,
                        });
                        Got::Nothing
                    }
                }
            }
            (
                Kind::Str | Kind::Bool | Kind::Group(_) | Kind::Reference | Kind::WorkpieceName,
                _,
            )
            | (_, Value::Str(_) | Value::Bool(..) | Value::Group(..)) => {
                let found = match v {
                    Value::Str(_) => "a string".to_string(),
                    Value::Bool(..) => "`on`/`off`".to_string(),
                    Value::Group(..) => "a group".to_string(),
                    Value::Expr(_) => "a number or expression".to_string(),
                };
                let help = match kind {
                    Kind::Str => format!("write it in quotes: `{slot} \"…\"`"),
                    Kind::Bool => format!("write `{slot} on` or `{slot} off`"),
                    Kind::Reference => format!("write the name alone: `{slot} ball`"),
                    Kind::WorkpieceName => {
                        format!("write the workpiece's name alone: `{slot} part`")
                    }
                    Kind::Group(props) => {
                        let names: Vec<String> =
                            props.iter().map(|p| format!("{} …", p.name)).collect();
                        format!("write `{slot} ({})`", names.join(", "))
                    }
                    other => format!("write {}", other.phrase(self.space)),
                };
                self.diags.push(Diag::WrongKind {
                    slot: slot.to_string(),
                    expected: kind.phrase(self.space),
                    found,
                    help,
                    span: v.span(),
                });
                Got::Nothing
            }
            (kind, Value::Expr(e)) => {
                let val = self.eval(e, Context::Constant);
                self.expect_kind(&val, kind, slot, e);
                Got::Val(val)
            }
        }
    }

    /// Checks the shape and dimension of an evaluated value.
    pub(super) fn expect_kind(&mut self, v: &Val, kind: Kind, slot: &str, e: &Expr) {
        let Some(ty) = v.ty() else { return };
        let space = self.space;
        let wrong = |this: &mut Self| {
            let found = ty.phrase();
            // In a torque slot a value of the torque's dimension is a torque, not an
            // energy (the two dimensions are one).
            let found = if matches!(kind, Kind::RotationalVector(Dim::TORQUE)) {
                found
                    .replace("an energy (J)", "a torque (N*m)")
                    .replace(" in J", " in N*m")
            } else {
                found
            };
            this.diags.push(Diag::WrongKind {
                slot: slot.to_string(),
                expected: kind.phrase(space),
                found,
                help: format!("write {}", kind.phrase(space)),
                span: this.blame(e),
            });
        };
        match kind {
            Kind::Quantity(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                _ => wrong(self),
            },
            Kind::Ratio => match &ty {
                Ty::Scalar(found) if found.is_none() => {}
                Ty::Scalar(found) => self.dim_error(slot, Dim::NONE, *found, e),
                _ => wrong(self),
            },
            Kind::Link => match v {
                Val::Num(q) if q.dim.is_none() && q.value.fract() == 0.0 && q.value >= 1.0 => {}
                _ => wrong(self),
            },
            Kind::Index => match v {
                Val::Num(q) if q.dim.is_none() && q.value.fract() == 0.0 && q.value >= 1.0 => {
                    if let Some(n) = self.joints.as_ref().map(Vec::len)
                        && slot == "joint"
                        && q.value as usize > n
                    {
                        self.diags.push(Diag::OutOfRange {
                            what: format!("joint {} does not exist", q.value),
                            help: format!("the robot has {n} joint{}, numbered from 1", plural(n)),
                            span: self.blame(e),
                            label: format!("the robot has {n} joint{}", plural(n)),
                        });
                    }
                }
                _ => wrong(self),
            },
            Kind::Position | Kind::Direction | Kind::SpaceVector(_) => {
                let d = match kind {
                    Kind::Position => Dim::LENGTH,
                    Kind::Direction => Dim::NONE,
                    Kind::SpaceVector(d) => d,
                    _ => unreachable!(),
                };
                match &ty {
                    Ty::Vector(dims) => self.vector_dims(slot, dims, space, d, e),
                    _ => wrong(self),
                }
                if kind == Kind::Direction
                    && let Val::Vector(c) = v
                    && c.iter().all(|q| q.value == 0.0)
                {
                    self.diags.push(Diag::OutOfRange {
                        what: format!("`{slot}` is the zero vector"),
                        help: "a direction needs at least one non-zero component".to_string(),
                        span: self.blame(e),
                        label: "no direction".to_string(),
                    });
                }
            }
            Kind::Gain(d) | Kind::ScalarOrVector(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) => self.vector_dims(slot, dims, space, d, e),
                Ty::Matrix(r, c, dims) if matches!(kind, Kind::Gain(_)) => {
                    if *r != space || *c != space {
                        self.diags.push(Diag::ShapeMismatch {
                            what: format!("`{slot}` needs a {space}×{space} matrix, found {r}×{c}"),
                            help: format!("the task space has {space} coordinates"),
                            span: self.blame(e),
                            label: format!("{r}×{c}"),
                        });
                    } else if let Some(found) = dims.iter().find(|x| **x != d) {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                _ => wrong(self),
            },
            Kind::JointPositions | Kind::JointVelocities => {
                let Ty::Vector(dims) = &ty else {
                    wrong(self);
                    return;
                };
                let velocity = kind == Kind::JointVelocities;
                match self.joints.clone() {
                    Some(joints) => {
                        if dims.len() != joints.len() {
                            self.count_error(
                                slot,
                                joints.len(),
                                dims.len(),
                                e,
                                "the robot has this many joints",
                            );
                            return;
                        }
                        for (i, (found, joint)) in dims.iter().zip(&joints).enumerate() {
                            let want = joint_dim(*joint, velocity);
                            if *found != want {
                                self.component_error(slot, i, want, *found, e);
                            }
                        }
                    }
                    None => {
                        for (i, found) in dims.iter().enumerate() {
                            let ok = [JointKind::Revolute, JointKind::Prismatic]
                                .iter()
                                .any(|j| joint_dim(*j, velocity) == *found);
                            if !ok {
                                self.component_error(
                                    slot,
                                    i,
                                    joint_dim(JointKind::Revolute, velocity),
                                    *found,
                                    e,
                                );
                            }
                        }
                    }
                }
            }
            Kind::JointGain(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) => {
                    if let Some(n) = self.joints.as_ref().map(Vec::len)
                        && dims.len() != n
                    {
                        self.count_error(slot, n, dims.len(), e, "one value per joint");
                        return;
                    }
                    // Prismatic joints take the linear counterpart (N/m for N*m/rad).
                    for (i, found) in dims.iter().enumerate() {
                        let prismatic = self
                            .joints
                            .as_ref()
                            .and_then(|j| j.get(i))
                            .is_some_and(|j| *j == JointKind::Prismatic);
                        let want = if prismatic {
                            prismatic_counterpart(d)
                        } else {
                            d
                        };
                        if *found != want {
                            self.component_error(slot, i, want, *found, e);
                        }
                    }
                }
                _ => wrong(self),
            },
            Kind::Range(d) => match (&ty, v) {
                (Ty::Vector(dims), _) if dims.len() != 2 => {
                    self.count_error(slot, 2, dims.len(), e, "a range is `(min, max)`");
                }
                (Ty::Vector(dims), Val::Vector(c)) => {
                    if let Some(found) = dims.iter().find(|x| **x != d) {
                        self.dim_error(slot, d, *found, e);
                    } else if c[0].value >= c[1].value {
                        self.diags.push(Diag::OutOfRange {
                            what: format!(
                                "`{slot}` is empty: its minimum is not below its maximum"
                            ),
                            help: "write the range as `(min, max)` with min < max".to_string(),
                            span: self.blame(e),
                            label: "min ≥ max".to_string(),
                        });
                    }
                }
                _ => wrong(self),
            },
            Kind::Path => {
                if let Val::Path(p) = v {
                    let dims = match p {
                        PathVal::Line(a, b) => vec![a.len(), b.len()],
                        PathVal::Polyline(ps) | PathVal::Spline(ps) => {
                            ps.iter().map(Vec::len).collect()
                        }
                        PathVal::Circle { center, .. } => vec![center.len()],
                    };
                    if let Some(n) = dims.iter().find(|n| **n != space) {
                        self.count_error(
                            slot,
                            space,
                            *n,
                            e,
                            "path points are task-space positions",
                        );
                    }
                } else {
                    wrong(self);
                }
            }
            Kind::Orientation => match &ty {
                Ty::Rotation => {}
                // The planar end angle φ.
                Ty::Scalar(found) if space == 2 => {
                    if *found != Dim::ANGLE {
                        self.dim_error(slot, Dim::ANGLE, *found, e);
                    }
                }
                _ => wrong(self),
            },
            Kind::RotationalGain(d) => {
                let r = if space == 2 { 1 } else { 3 };
                match &ty {
                    Ty::Scalar(found) => {
                        if *found != d {
                            self.dim_error(slot, d, *found, e);
                        }
                    }
                    Ty::Vector(dims) if r == 3 => self.vector_dims(slot, dims, 3, d, e),
                    Ty::Matrix(rows, cols, dims) if r == 3 => {
                        if *rows != 3 || *cols != 3 {
                            self.diags.push(Diag::ShapeMismatch {
                                what: format!("`{slot}` needs a 3×3 matrix, found {rows}×{cols}"),
                                help: "an orientation has 3 rotational coordinates".to_string(),
                                span: self.blame(e),
                                label: format!("{rows}×{cols}"),
                            });
                        } else if let Some(found) = dims.iter().find(|x| **x != d) {
                            self.dim_error(slot, d, *found, e);
                        }
                    }
                    _ => wrong(self),
                }
            }
            Kind::RotationalVector(d) => match &ty {
                Ty::Scalar(found) if space == 2 => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) if space == 3 => self.vector_dims(slot, dims, 3, d, e),
                _ => wrong(self),
            },
            Kind::RotationalAxes(d) => match &ty {
                Ty::Scalar(found) => {
                    if *found != d {
                        self.dim_error(slot, d, *found, e);
                    }
                }
                Ty::Vector(dims) if space == 3 => self.vector_dims(slot, dims, 3, d, e),
                _ => wrong(self),
            },
            // A patch's edges: one in the plane, two in space (issue 13 §5).
            Kind::PatchSize => match &ty {
                Ty::Scalar(found) if space == 2 => {
                    if *found != Dim::LENGTH {
                        self.dim_error(slot, Dim::LENGTH, *found, e);
                    }
                }
                Ty::Vector(dims) if space == 3 => self.vector_dims(slot, dims, 2, Dim::LENGTH, e),
                _ => wrong(self),
            },
            Kind::Str
            | Kind::Bool
            | Kind::Flag
            | Kind::Group(_)
            | Kind::Field(..)
            | Kind::Reference
            | Kind::WorkpieceName => {}
        }
    }

    pub(super) fn vector_dims(&mut self, slot: &str, dims: &[Dim], space: usize, d: Dim, e: &Expr) {
        if dims.len() != space {
            self.count_error(
                slot,
                space,
                dims.len(),
                e,
                "the task space has this many coordinates",
            );
            return;
        }
        for (i, found) in dims.iter().enumerate() {
            if *found != d {
                self.component_error(slot, i, d, *found, e);
                if uniform(dims).is_some() {
                    break;
                }
            }
        }
    }

    pub(super) fn count_error(
        &mut self,
        slot: &str,
        expected: usize,
        found: usize,
        e: &Expr,
        why: &str,
    ) {
        self.diags.push(Diag::ComponentCount {
            slot: slot.to_string(),
            expected,
            plural: plural(expected),
            found,
            help: format!("write {expected} component{}: {why}", plural(expected)),
            span: self.blame(e),
            found_plural: plural(found),
        });
    }

    /// A dimension error on component `i` of a vector, labelled at the
    /// component when it is written out.
    pub(super) fn component_error(
        &mut self,
        slot: &str,
        i: usize,
        want: Dim,
        found: Dim,
        e: &Expr,
    ) {
        let target = match &e.kind {
            ExprKind::Vector { elems, unit: None } if elems.len() > i => &elems[i],
            _ => e,
        };
        self.dim_error(slot, want, found, target);
    }

    /// E0302 for a bare number where a quantity is needed, E0301 otherwise.
    pub(super) fn dim_error(&mut self, slot: &str, want: Dim, found: Dim, e: &Expr) {
        let span = self.blame(e);
        let text = &self.source[span.start..span.end];
        let bare = found.is_none() && is_bare_literal(e);
        let (want_phrase, want_unit) = slot_words(slot, want);
        if bare && !want.is_none() {
            self.diags.push(Diag::MissingUnit {
                slot: slot.to_string(),
                expected: want_phrase,
                suggestion: format!("{text} {want_unit}"),
                span,
            });
            return;
        }
        let example = match &e.kind {
            ExprKind::Number { text, .. } => format!("`{text} {want_unit}`"),
            _ => format!("a value in {want_unit}"),
        };
        let help = if want.is_none() {
            format!("`{slot}` is a plain number; remove the unit")
        } else {
            format!("`{slot}` is measured in {want_unit}; write {example}")
        };
        self.diags.push(Diag::DimensionMismatch {
            slot: slot.to_string(),
            expected: want_phrase,
            found: found.phrase(),
            help,
            span,
        });
    }

    pub(super) fn positive(&mut self, v: &Val, slot: &str, span: Span, why: &str) {
        let values: &[crate::eval::Q] = match v {
            Val::Num(q) => std::slice::from_ref(q),
            Val::Vector(c) => c,
            _ => &[],
        };
        // A value that is not finite is not a size at all: say so (E0512, E0513)
        // rather than "not positive" (1e400 overflows to +∞, which is positive).
        if let Some(q) = values.iter().find(|q| !q.value.is_finite()) {
            let what = format!("`{slot}`");
            self.diags.push(if q.value.is_nan() {
                Diag::NotANumber { what, span }
            } else {
                Diag::Overflow { what, span }
            });
            return;
        }
        if values.iter().any(|q| q.value <= 0.0) {
            self.diags.push(Diag::OutOfRange {
                what: format!("`{slot}` must be positive"),
                help: why.to_string(),
                span,
                label: "not positive".to_string(),
            });
        }
    }
}

/// The prismatic counterpart of a revolute joint quantity: "per radian"
/// becomes "per metre" and a moment becomes a force, so N*m/rad → N/m,
/// N*m*s/rad → N*s/m and N*m → N.
pub(super) fn prismatic_counterpart(d: Dim) -> Dim {
    let a = i32::from(d.angle);
    d.mul(Dim::ANGLE.powi(-a)).mul(Dim::LENGTH.powi(-(1 - a)))
}

pub(super) fn joint_dim(joint: JointKind, velocity: bool) -> Dim {
    let base = match joint {
        JointKind::Revolute => Dim::ANGLE,
        JointKind::Prismatic => Dim::LENGTH,
    };
    if velocity { base.div(Dim::TIME) } else { base }
}

/// Whether an expression is written without any unit: `100`, `(1, 2)`, `-3`.
pub(super) fn is_bare_literal(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Number { unit, .. } => unit.is_none(),
        ExprKind::Vector { elems, unit } => unit.is_none() && elems.iter().all(is_bare_literal),
        ExprKind::Matrix { rows, unit } => {
            unit.is_none() && rows.iter().flatten().all(is_bare_literal)
        }
        ExprKind::Unary { operand, .. } => is_bare_literal(operand),
        _ => false,
    }
}

/// What a slot needs, in words and as a unit: a torque slot (a `torque`, a joint's
/// `effort`) says N·m, where the dimension alone (kg·m²/s², an energy's too) would say J.
fn slot_words(slot: &str, want: Dim) -> (String, String) {
    if want == Dim::TORQUE && matches!(slot, "torque" | "effort") {
        ("a torque (N*m)".to_string(), "N*m".to_string())
    } else {
        (want.phrase(), want.unit_name())
    }
}
