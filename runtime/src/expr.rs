//! Allocation-free evaluation of the compiler's expression trees ([`program::Expr`]).
//!
//! A tree is compiled once, at load, into flat register code: every operation reads its
//! operands from a small register file (the six state variables, then one register per
//! level of nesting) or from a constant it carries, and writes one register. Constant
//! subtrees are folded at load with the very functions evaluation uses, and integer
//! powers are resolved then (x², x³, x⁴ as products, others by `powi`), so evaluating
//! in the control tick is one pass over the operations, touching no heap and no strings,
//! and gives bit for bit the result of evaluating the tree directly (a test pins this).
//! The variables are the end-point state in SI units, world frame: position `x, y, z`
//! (m) and velocity `vx, vy, vz` (m/s), and the time since the phase began, `t` (s;
//! issue 13 §7).
//!
//! [`program::Expr`]: crate::program::Expr

use crate::program::{Expr, Func, Var};

/// Deepest value stack an expression may need (as postfix code); deeper trees are
/// refused at load.
pub const MAX_STACK: usize = 32;

/// The state an expression reads: `[x, y, z, vx, vy, vz, t]`, m, m/s and s, world
/// frame; `t` is the time since the phase began.
pub type ExprState = [f64; STATE];

/// How many variables an expression state holds.
pub const STATE: usize = 7;

/// Registers: the seven state variables, then one temporary per stack level. A power
/// of two, so that masking an index proves it in bounds.
const REGISTERS: usize = 64;
const _: () = assert!(STATE + MAX_STACK <= REGISTERS);

/// Functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Unary {
    Neg,
    Sqrt,
    Abs,
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Square,
    Cube,
    Fourth,
    PowI(i32),
    PowF(f64),
}

/// Functions of two arguments.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Binary {
    Add,
    Sub,
    Mul,
    Div,
    Min,
    Max,
    Atan2,
}

/// One register operation. `dst`, `a` and `b` are register indices.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    /// `r[dst] = value`.
    Load {
        dst: u8,
        value: f64,
    },
    /// `r[dst] = f(r[a])`.
    Unary {
        dst: u8,
        a: u8,
        f: Unary,
    },
    Add {
        dst: u8,
        a: u8,
        b: u8,
    },
    Sub {
        dst: u8,
        a: u8,
        b: u8,
    },
    Mul {
        dst: u8,
        a: u8,
        b: u8,
    },
    Div {
        dst: u8,
        a: u8,
        b: u8,
    },
    /// `r[dst] = r[a] ∘ c` for the four arithmetic operators.
    AddC {
        dst: u8,
        a: u8,
        c: f64,
    },
    SubC {
        dst: u8,
        a: u8,
        c: f64,
    },
    MulC {
        dst: u8,
        a: u8,
        c: f64,
    },
    DivC {
        dst: u8,
        a: u8,
        c: f64,
    },
    /// `r[dst] = c ∘ r[a]`, the constant first.
    CAdd {
        dst: u8,
        a: u8,
        c: f64,
    },
    CSub {
        dst: u8,
        a: u8,
        c: f64,
    },
    CMul {
        dst: u8,
        a: u8,
        c: f64,
    },
    CDiv {
        dst: u8,
        a: u8,
        c: f64,
    },
    /// `r[dst] = f(r[a], r[b])` for min, max and atan2.
    Binary {
        dst: u8,
        a: u8,
        b: u8,
        f: Binary,
    },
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

/// An expression compiled into register code, ready for [`CompiledExpr::eval`].
#[derive(Clone, Debug, PartialEq)]
pub struct CompiledExpr {
    ops: Vec<Op>,
    /// The register holding the value once `ops` have run.
    result: u8,
    /// Registers the code touches (the state's seven and the temporaries it writes),
    /// so that evaluation sets up no larger a register file than it needs.
    registers: u8,
    /// Whether the code reads the time `t`.
    time: bool,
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

/// Where a variable sits in an [`ExprState`]: `x, y, z, vx, vy, vz, t` are 0–6. The
/// one mapping; the compiler's enclosures and polynomials index their boxes by it.
pub fn state_index(var: Var) -> usize {
    usize::from(var_index(var))
}

fn var_index(var: Var) -> u8 {
    match var {
        Var::X => 0,
        Var::Y => 1,
        Var::Z => 2,
        Var::Vx => 3,
        Var::Vy => 4,
        Var::Vz => 5,
        Var::T => 6,
    }
}

/// The power `base^exponent` as an operation: small integer exponents by repeated
/// multiplication (so that `x^2` of a negative `x` is exact and cheap), others by `powf`.
fn power(exponent: f64) -> Unary {
    if exponent == exponent.trunc() && exponent.abs() <= 16.0 {
        match exponent as i32 {
            2 => Unary::Square,
            3 => Unary::Cube,
            4 => Unary::Fourth,
            n => Unary::PowI(n),
        }
    } else {
        Unary::PowF(exponent)
    }
}

/// Applies a function of one argument. `Square`, `Cube` and `Fourth` multiply in the
/// order `powi` does (`x·x`, `x·(x·x)`, `(x·x)·(x·x)`), so all integer powers agree
/// with `powi` to the bit.
#[inline(always)]
fn apply_unary(f: Unary, a: f64) -> f64 {
    match f {
        Unary::Neg => -a,
        Unary::Sqrt => a.sqrt(),
        Unary::Abs => a.abs(),
        Unary::Sin => a.sin(),
        Unary::Cos => a.cos(),
        Unary::Tan => a.tan(),
        Unary::Exp => a.exp(),
        Unary::Ln => a.ln(),
        Unary::Square => a * a,
        Unary::Cube => a * (a * a),
        Unary::Fourth => {
            let s = a * a;
            s * s
        }
        Unary::PowI(n) => a.powi(n),
        Unary::PowF(e) => a.powf(e),
    }
}

#[inline(always)]
fn apply_binary(f: Binary, a: f64, b: f64) -> f64 {
    match f {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
        Binary::Min => a.min(b),
        Binary::Max => a.max(b),
        Binary::Atan2 => a.atan2(b),
    }
}

/// One step of the tree in postfix order.
enum Postfix {
    Const(f64),
    Var(u8),
    Unary(Unary),
    Binary(Binary),
}

/// The tree in postfix order, by an explicit stack (no recursion over the user's tree),
/// checking arities.
fn postfix(expr: &Expr) -> Result<Vec<Postfix>, ExprError> {
    let mut out = Vec::new();
    // (node, whether its children have been pushed)
    let mut pending: Vec<(&Expr, bool)> = vec![(expr, false)];
    while let Some((node, expanded)) = pending.pop() {
        if expanded {
            out.push(match node {
                Expr::Neg(_) => Postfix::Unary(Unary::Neg),
                Expr::Pow(_, exponent) => Postfix::Unary(power(*exponent)),
                Expr::Add(..) => Postfix::Binary(Binary::Add),
                Expr::Sub(..) => Postfix::Binary(Binary::Sub),
                Expr::Mul(..) => Postfix::Binary(Binary::Mul),
                Expr::Div(..) => Postfix::Binary(Binary::Div),
                Expr::Call(func, _) => match func {
                    Func::Sqrt => Postfix::Unary(Unary::Sqrt),
                    Func::Abs => Postfix::Unary(Unary::Abs),
                    Func::Sin => Postfix::Unary(Unary::Sin),
                    Func::Cos => Postfix::Unary(Unary::Cos),
                    Func::Tan => Postfix::Unary(Unary::Tan),
                    Func::Exp => Postfix::Unary(Unary::Exp),
                    Func::Ln => Postfix::Unary(Unary::Ln),
                    Func::Min => Postfix::Binary(Binary::Min),
                    Func::Max => Postfix::Binary(Binary::Max),
                    Func::Atan2 => Postfix::Binary(Binary::Atan2),
                },
                Expr::Const(_) | Expr::Var(_) => unreachable!("leaves are never expanded"),
            });
            continue;
        }
        match node {
            Expr::Const(value) => out.push(Postfix::Const(*value)),
            Expr::Var(var) => out.push(Postfix::Var(var_index(*var))),
            Expr::Neg(a) | Expr::Pow(a, _) => {
                pending.push((node, true));
                pending.push((a, false));
            }
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                // Children are popped in reverse: a first, then b.
                pending.push((node, true));
                pending.push((b, false));
                pending.push((a, false));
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
                pending.push((node, true));
                for arg in args.iter().rev() {
                    pending.push((arg, false));
                }
            }
        }
    }
    Ok(out)
}

/// What a level of the value stack holds while the register code is built.
#[derive(Clone, Copy)]
enum Slot {
    /// A constant not yet in any register (folded at load).
    Const(f64),
    /// A register: a state variable or the level's temporary.
    Reg(u8),
}

impl CompiledExpr {
    /// Compiles `expr`, checking arities and the stack depth it needs.
    ///
    /// # Errors
    ///
    /// [`ExprError::Arity`] for a call with the wrong number of arguments,
    /// [`ExprError::TooDeep`] for a tree that needs more than [`MAX_STACK`] values.
    pub fn compile(expr: &Expr) -> Result<Self, ExprError> {
        let code = postfix(expr)?;
        let mut ops = Vec::new();
        let mut stack: Vec<Slot> = Vec::new();
        // The temporary of stack level `level`.
        let temp = |level: usize| (STATE + level) as u8;
        let time = code
            .iter()
            .any(|step| matches!(step, Postfix::Var(i) if *i == var_index(Var::T)));
        for step in code {
            match step {
                Postfix::Const(value) => stack.push(Slot::Const(value)),
                Postfix::Var(index) => stack.push(Slot::Reg(index)),
                Postfix::Unary(f) => {
                    let level = stack.len() - 1;
                    stack[level] = match stack[level] {
                        Slot::Const(a) => Slot::Const(apply_unary(f, a)),
                        Slot::Reg(a) => {
                            let dst = temp(level);
                            ops.push(Op::Unary { dst, a, f });
                            Slot::Reg(dst)
                        }
                    };
                }
                Postfix::Binary(f) => {
                    let b = stack.pop().expect("postfix code is balanced");
                    let level = stack.len() - 1;
                    let dst = temp(level);
                    stack[level] = match (stack[level], b) {
                        (Slot::Const(a), Slot::Const(b)) => Slot::Const(apply_binary(f, a, b)),
                        (Slot::Reg(a), Slot::Const(c)) => {
                            let op = match f {
                                Binary::Add => Op::AddC { dst, a, c },
                                Binary::Sub => Op::SubC { dst, a, c },
                                Binary::Mul => Op::MulC { dst, a, c },
                                Binary::Div => Op::DivC { dst, a, c },
                                _ => {
                                    // `a` is a variable or this level's temporary:
                                    // the constant goes one level up.
                                    let b = temp(level + 1);
                                    ops.push(Op::Load { dst: b, value: c });
                                    Op::Binary { dst, a, b, f }
                                }
                            };
                            ops.push(op);
                            Slot::Reg(dst)
                        }
                        (Slot::Const(c), Slot::Reg(b)) => {
                            // Operands keep their order, so even NaN payloads match.
                            let op = match f {
                                Binary::Add => Op::CAdd { dst, a: b, c },
                                Binary::Sub => Op::CSub { dst, a: b, c },
                                Binary::Mul => Op::CMul { dst, a: b, c },
                                Binary::Div => Op::CDiv { dst, a: b, c },
                                _ => {
                                    // `b` may be the temporary one level up; this
                                    // level's own is free, since its slot is a constant.
                                    ops.push(Op::Load { dst, value: c });
                                    Op::Binary { dst, a: dst, b, f }
                                }
                            };
                            ops.push(op);
                            Slot::Reg(dst)
                        }
                        (Slot::Reg(a), Slot::Reg(b)) => {
                            ops.push(match f {
                                Binary::Add => Op::Add { dst, a, b },
                                Binary::Sub => Op::Sub { dst, a, b },
                                Binary::Mul => Op::Mul { dst, a, b },
                                Binary::Div => Op::Div { dst, a, b },
                                _ => Op::Binary { dst, a, b, f },
                            });
                            Slot::Reg(dst)
                        }
                    };
                }
            }
            if stack.len() > MAX_STACK {
                return Err(ExprError::TooDeep);
            }
        }
        let result = match stack.pop().expect("an expression has a value") {
            Slot::Reg(r) => r,
            Slot::Const(value) => {
                ops.push(Op::Load {
                    dst: temp(0),
                    value,
                });
                temp(0)
            }
        };
        ops.shrink_to_fit();
        let registers = ops
            .iter()
            .map(|op| match *op {
                Op::Load { dst, .. }
                | Op::Unary { dst, .. }
                | Op::Add { dst, .. }
                | Op::Sub { dst, .. }
                | Op::Mul { dst, .. }
                | Op::Div { dst, .. }
                | Op::AddC { dst, .. }
                | Op::SubC { dst, .. }
                | Op::MulC { dst, .. }
                | Op::DivC { dst, .. }
                | Op::CAdd { dst, .. }
                | Op::CSub { dst, .. }
                | Op::CMul { dst, .. }
                | Op::CDiv { dst, .. }
                | Op::Binary { dst, .. } => dst + 1,
            })
            .fold(STATE as u8, u8::max);
        Ok(Self {
            ops,
            result,
            registers,
            time,
        })
    }

    /// A constant expression.
    pub fn constant(value: f64) -> Self {
        Self {
            ops: vec![Op::Load {
                dst: STATE as u8,
                value,
            }],
            result: STATE as u8,
            registers: STATE as u8 + 1,
            time: false,
        }
    }

    /// Whether the expression reads the time since the phase began, `t`.
    pub fn reads_time(&self) -> bool {
        self.time
    }

    /// Evaluates the expression at `state` (`[x, y, z, vx, vy, vz, t]`, SI). Never
    /// allocates; IEEE rules apply (a logarithm of a negative number is NaN).
    pub fn eval(&self, state: &ExprState) -> f64 {
        // A register file of the size the code needs: zeroing 64 registers for a
        // three-operation expression would cost more than the expression.
        if self.registers <= 8 {
            self.run::<8>(state)
        } else if self.registers <= 16 {
            self.run::<16>(state)
        } else {
            self.run::<REGISTERS>(state)
        }
    }

    /// Runs the code in a register file of `N` registers (a power of two, at least
    /// [`CompiledExpr::registers`]), indices masked so that no access is checked.
    #[inline(always)]
    fn run<const N: usize>(&self, state: &ExprState) -> f64 {
        const { assert!(N.is_power_of_two() && N >= 8 && N <= REGISTERS) };
        let mask = N - 1;
        let mut r = [0.0f64; N];
        r[..STATE].copy_from_slice(state);
        for op in &self.ops {
            match *op {
                Op::Load { dst, value } => r[dst as usize & mask] = value,
                Op::Unary { dst, a, f } => {
                    r[dst as usize & mask] = apply_unary(f, r[a as usize & mask]);
                }
                Op::Add { dst, a, b } => {
                    r[dst as usize & mask] = r[a as usize & mask] + r[b as usize & mask];
                }
                Op::Sub { dst, a, b } => {
                    r[dst as usize & mask] = r[a as usize & mask] - r[b as usize & mask];
                }
                Op::Mul { dst, a, b } => {
                    r[dst as usize & mask] = r[a as usize & mask] * r[b as usize & mask];
                }
                Op::Div { dst, a, b } => {
                    r[dst as usize & mask] = r[a as usize & mask] / r[b as usize & mask];
                }
                Op::AddC { dst, a, c } => r[dst as usize & mask] = r[a as usize & mask] + c,
                Op::SubC { dst, a, c } => r[dst as usize & mask] = r[a as usize & mask] - c,
                Op::MulC { dst, a, c } => r[dst as usize & mask] = r[a as usize & mask] * c,
                Op::DivC { dst, a, c } => r[dst as usize & mask] = r[a as usize & mask] / c,
                Op::CAdd { dst, a, c } => r[dst as usize & mask] = c + r[a as usize & mask],
                Op::CSub { dst, a, c } => r[dst as usize & mask] = c - r[a as usize & mask],
                Op::CMul { dst, a, c } => r[dst as usize & mask] = c * r[a as usize & mask],
                Op::CDiv { dst, a, c } => r[dst as usize & mask] = c / r[a as usize & mask],
                Op::Binary { dst, a, b, f } => {
                    r[dst as usize & mask] =
                        apply_binary(f, r[a as usize & mask], r[b as usize & mask]);
                }
            }
        }
        r[self.result as usize & mask]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(e: Expr) -> Box<Expr> {
        Box::new(e)
    }

    /// The tree evaluated directly, as the definition of an expression's value: the
    /// register code must agree with it to the bit.
    fn tree_eval(e: &Expr, s: &ExprState) -> f64 {
        match e {
            Expr::Const(c) => *c,
            Expr::Var(v) => s[var_index(*v) as usize],
            Expr::Neg(a) => -tree_eval(a, s),
            Expr::Add(a, b) => tree_eval(a, s) + tree_eval(b, s),
            Expr::Sub(a, b) => tree_eval(a, s) - tree_eval(b, s),
            Expr::Mul(a, b) => tree_eval(a, s) * tree_eval(b, s),
            Expr::Div(a, b) => tree_eval(a, s) / tree_eval(b, s),
            Expr::Pow(a, p) => {
                let a = tree_eval(a, s);
                if *p == p.trunc() && p.abs() <= 16.0 {
                    a.powi(*p as i32)
                } else {
                    a.powf(*p)
                }
            }
            Expr::Call(f, args) => {
                let a = tree_eval(&args[0], s);
                match f {
                    Func::Sqrt => a.sqrt(),
                    Func::Abs => a.abs(),
                    Func::Sin => a.sin(),
                    Func::Cos => a.cos(),
                    Func::Tan => a.tan(),
                    Func::Exp => a.exp(),
                    Func::Ln => a.ln(),
                    Func::Min => a.min(tree_eval(&args[1], s)),
                    Func::Max => a.max(tree_eval(&args[1], s)),
                    Func::Atan2 => a.atan2(tree_eval(&args[1], s)),
                }
            }
        }
    }

    use crate::testing::{Pool, Rng, random_expr};

    const CONSTANTS: [f64; 10] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        2.5,
        -3.25,
        1e-300,
        7e300,
        f64::NAN,
        f64::INFINITY,
    ];
    const EXPONENTS: [f64; 12] = [
        2.0, 3.0, 4.0, -1.0, -2.0, 0.0, 1.0, 0.5, 1.5, 5.0, 17.0, -3.0,
    ];
    const POOL: Pool<'static> = Pool {
        constants: &CONSTANTS,
        exponents: &EXPONENTS,
    };

    #[test]
    fn register_code_agrees_with_the_tree_to_the_bit() {
        let mut rng = Rng(7);
        let values = [0.0, -0.0, 0.3, -0.7, 1.0, -2.0, 3.5, 1e-5, -40.0, 0.999];
        for _ in 0..4000 {
            let e = random_expr(&mut rng, 6, &POOL);
            let c = CompiledExpr::compile(&e).unwrap();
            for _ in 0..8 {
                let s: ExprState = std::array::from_fn(|_| rng.pick(&values));
                let (got, want) = (c.eval(&s), tree_eval(&e, &s));
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{e:?} at {s:?}: {got} against {want}"
                );
            }
        }
    }

    #[test]
    fn leaves_and_constants_alone_compile() {
        let s = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        assert_eq!(
            CompiledExpr::compile(&Expr::Var(Var::T)).unwrap().eval(&s),
            7.0
        );
        assert_eq!(
            CompiledExpr::compile(&Expr::Var(Var::Vy)).unwrap().eval(&s),
            5.0
        );
        assert_eq!(
            CompiledExpr::compile(&Expr::Const(-2.5)).unwrap().eval(&s),
            -2.5
        );
        assert_eq!(CompiledExpr::constant(4.0).eval(&s), 4.0);
        // A constant subtree is folded to one load.
        let folded = Expr::Mul(b(Expr::Const(3.0)), b(Expr::Pow(b(Expr::Const(2.0)), 3.0)));
        let c = CompiledExpr::compile(&folded).unwrap();
        assert_eq!(c.ops.len(), 1);
        assert_eq!(c.eval(&s), 24.0);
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
        let s = [-0.7, 0.3, 0.4, 2.0, 3.0, 0.0, 0.0];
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
        assert_eq!(CompiledExpr::compile(&e).unwrap().eval(&[0.0; STATE]), 41.0);
    }
}
