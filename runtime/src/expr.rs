//! Allocation-free evaluation of the compiler's expression trees ([`program::Expr`]).
//!
//! A tree is flattened once, at load, into postfix code over a fixed-size value
//! stack; evaluating it in the control tick touches no heap and no strings. The
//! variables are the end-point state in SI units, world frame: position `x, y, z`
//! (m) and velocity `vx, vy, vz` (m/s).

use crate::program::{Expr, Func, Var};

/// Deepest value stack an expression may need; deeper trees are refused at load.
pub const MAX_STACK: usize = 32;

/// The state an expression reads: `[x, y, z, vx, vy, vz]`, m and m/s, world frame.
pub type ExprState = [f64; 6];

/// One postfix instruction.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    Var(usize),
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    Pow(f64),
    Unary(Func),
    Binary(Func),
}

/// Why an expression cannot be compiled.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ExprError {
    /// A function called with the wrong number of arguments.
    Arity {
        /// The function, lower case.
        func: &'static str,
        /// Arguments it takes.
        expected: usize,
        /// Arguments it was given.
        got: usize,
    },
    /// The expression needs more than [`MAX_STACK`] values at once.
    TooDeep,
}

impl std::fmt::Display for ExprError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExprError::Arity {
                func,
                expected,
                got,
            } => write!(f, "`{func}` takes {expected} argument(s), got {got}"),
            ExprError::TooDeep => write!(
                f,
                "the expression is nested more than {MAX_STACK} levels deep"
            ),
        }
    }
}

/// An expression flattened into postfix code, ready for [`CompiledExpr::eval`].
#[derive(Clone, Debug, PartialEq)]
pub struct CompiledExpr {
    ops: Vec<Op>,
}

fn func_name(func: Func) -> &'static str {
    match func {
        Func::Sqrt => "sqrt",
        Func::Abs => "abs",
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Exp => "exp",
        Func::Ln => "ln",
        Func::Min => "min",
        Func::Max => "max",
        Func::Atan2 => "atan2",
    }
}

fn arity(func: Func) -> usize {
    match func {
        Func::Min | Func::Max | Func::Atan2 => 2,
        _ => 1,
    }
}

fn var_index(var: Var) -> usize {
    match var {
        Var::X => 0,
        Var::Y => 1,
        Var::Z => 2,
        Var::Vx => 3,
        Var::Vy => 4,
        Var::Vz => 5,
    }
}

impl CompiledExpr {
    /// Flattens `expr`, checking arities and the stack depth it needs.
    ///
    /// # Errors
    ///
    /// [`ExprError::Arity`] for a call with the wrong number of arguments,
    /// [`ExprError::TooDeep`] for a tree that needs more than [`MAX_STACK`] values.
    pub fn compile(expr: &Expr) -> Result<Self, ExprError> {
        let mut ops = Vec::new();
        emit(expr, &mut ops)?;
        // Simulate the stack once so that evaluation can never overflow it.
        let mut depth = 0usize;
        let mut deepest = 0usize;
        for op in &ops {
            match op {
                Op::Const(_) | Op::Var(_) => depth += 1,
                Op::Neg | Op::Pow(_) | Op::Unary(_) => {}
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Binary(_) => depth -= 1,
            }
            deepest = deepest.max(depth);
        }
        if deepest > MAX_STACK {
            return Err(ExprError::TooDeep);
        }
        Ok(Self { ops })
    }

    /// A constant expression.
    pub fn constant(value: f64) -> Self {
        Self {
            ops: vec![Op::Const(value)],
        }
    }

    /// Evaluates the expression at `state` (`[x, y, z, vx, vy, vz]`, SI). Never
    /// allocates; IEEE rules apply (a logarithm of a negative number is NaN).
    pub fn eval(&self, state: &ExprState) -> f64 {
        let mut stack = [0.0f64; MAX_STACK];
        let mut top = 0usize;
        for op in &self.ops {
            match *op {
                Op::Const(value) => {
                    stack[top] = value;
                    top += 1;
                }
                Op::Var(index) => {
                    stack[top] = state[index];
                    top += 1;
                }
                Op::Neg => stack[top - 1] = -stack[top - 1],
                Op::Pow(exponent) => stack[top - 1] = power(stack[top - 1], exponent),
                Op::Unary(func) => stack[top - 1] = unary(func, stack[top - 1]),
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Binary(_) => {
                    let b = stack[top - 1];
                    let a = stack[top - 2];
                    top -= 1;
                    stack[top - 1] = match *op {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        Op::Binary(Func::Min) => a.min(b),
                        Op::Binary(Func::Max) => a.max(b),
                        Op::Binary(_) => a.atan2(b),
                        _ => unreachable!("only binary operators reach here"),
                    };
                }
            }
        }
        stack[0]
    }
}

/// `base^exponent`, with small integer exponents by repeated multiplication so
/// that `x^2` of a negative `x` is exact and cheap.
fn power(base: f64, exponent: f64) -> f64 {
    if exponent == exponent.trunc() && exponent.abs() <= 16.0 {
        base.powi(exponent as i32)
    } else {
        base.powf(exponent)
    }
}

fn unary(func: Func, a: f64) -> f64 {
    match func {
        Func::Sqrt => a.sqrt(),
        Func::Abs => a.abs(),
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Exp => a.exp(),
        Func::Ln => a.ln(),
        // Binary functions never reach here (checked at compile).
        Func::Min | Func::Max | Func::Atan2 => f64::NAN,
    }
}

/// Appends the postfix code of `expr` to `ops`.
fn emit(expr: &Expr, ops: &mut Vec<Op>) -> Result<(), ExprError> {
    match expr {
        Expr::Const(value) => ops.push(Op::Const(*value)),
        Expr::Var(var) => ops.push(Op::Var(var_index(*var))),
        Expr::Neg(a) => {
            emit(a, ops)?;
            ops.push(Op::Neg);
        }
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            emit(a, ops)?;
            emit(b, ops)?;
            ops.push(match expr {
                Expr::Add(..) => Op::Add,
                Expr::Sub(..) => Op::Sub,
                Expr::Mul(..) => Op::Mul,
                _ => Op::Div,
            });
        }
        Expr::Pow(a, exponent) => {
            emit(a, ops)?;
            ops.push(Op::Pow(*exponent));
        }
        Expr::Call(func, args) => {
            let expected = arity(*func);
            if args.len() != expected {
                return Err(ExprError::Arity {
                    func: func_name(*func),
                    expected,
                    got: args.len(),
                });
            }
            for arg in args {
                emit(arg, ops)?;
            }
            ops.push(if expected == 2 {
                Op::Binary(*func)
            } else {
                Op::Unary(*func)
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(e: Expr) -> Box<Expr> {
        Box::new(e)
    }

    #[test]
    fn evaluates_against_closed_forms() {
        // U = 3 x² + sin(y) · vx − atan2(z, 2) / max(1, vy)
        let e = Expr::Sub(
            b(Expr::Add(
                b(Expr::Mul(
                    b(Expr::Const(3.0)),
                    b(Expr::Pow(b(Expr::Var(Var::X)), 2.0)),
                )),
                b(Expr::Mul(
                    b(Expr::Call(Func::Sin, vec![Expr::Var(Var::Y)])),
                    b(Expr::Var(Var::Vx)),
                )),
            )),
            b(Expr::Div(
                b(Expr::Call(
                    Func::Atan2,
                    vec![Expr::Var(Var::Z), Expr::Const(2.0)],
                )),
                b(Expr::Call(
                    Func::Max,
                    vec![Expr::Const(1.0), Expr::Var(Var::Vy)],
                )),
            )),
        );
        let c = CompiledExpr::compile(&e).unwrap();
        let s = [-0.7, 0.3, 0.4, 2.0, 3.0, 0.0];
        let truth = 3.0 * 0.49 + 0.3f64.sin() * 2.0 - 0.4f64.atan2(2.0) / 3.0;
        assert!((c.eval(&s) - truth).abs() < 1e-15);
    }

    #[test]
    fn refuses_wrong_arity_and_deep_trees() {
        let e = Expr::Call(Func::Min, vec![Expr::Const(1.0)]);
        assert!(matches!(
            CompiledExpr::compile(&e),
            Err(ExprError::Arity { .. })
        ));
        // A right-leaning chain 1 + (1 + (1 + …)) needs one slot per level.
        let mut e = Expr::Const(1.0);
        for _ in 0..40 {
            e = Expr::Add(b(Expr::Const(1.0)), b(e));
        }
        assert_eq!(CompiledExpr::compile(&e), Err(ExprError::TooDeep));
        // A left-leaning chain of the same length needs two.
        let mut e = Expr::Const(1.0);
        for _ in 0..40 {
            e = Expr::Add(b(e), b(Expr::Const(1.0)));
        }
        assert_eq!(CompiledExpr::compile(&e).unwrap().eval(&[0.0; 6]), 41.0);
    }
}
