//! Test support shared by the workspace's property tests (built for this
//! crate's tests and, with the `testing` feature, for other crates' tests):
//! one seeded generator of random expression trees, so that the runtime's
//! bit-equality test and the compiler's enclosure test draw from one
//! definition of "a random expression".

use crate::program::{Expr, Func, Var};

/// splitmix64: a deterministic stream from a seed (a proptest seed, or a
/// fixed one), so a failing tree is reproduced by its seed.
#[derive(Clone, Debug)]
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in 0..n (n > 0).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }

    /// A number in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// One element of a non-empty slice.
    pub fn pick<T: Copy>(&mut self, from: &[T]) -> T {
        from[self.below(from.len() as u64) as usize]
    }
}

/// What the leaves and powers of a random tree are drawn from.
#[derive(Clone, Copy, Debug)]
pub struct Pool<'a> {
    /// Constant leaves.
    pub constants: &'a [f64],
    /// Exponents of `Pow` nodes.
    pub exponents: &'a [f64],
}

/// Every variable of an expression state.
pub const VARS: [Var; 7] = [Var::X, Var::Y, Var::Z, Var::Vx, Var::Vy, Var::Vz, Var::T];

/// Every function an expression may call.
pub const FUNCS: [Func; 10] = [
    Func::Sqrt,
    Func::Abs,
    Func::Sin,
    Func::Cos,
    Func::Tan,
    Func::Exp,
    Func::Ln,
    Func::Min,
    Func::Max,
    Func::Atan2,
];

/// A random tree of at most `depth` levels over every operation `Expr` has,
/// each call with the arity the runtime requires.
pub fn random_expr(rng: &mut Rng, depth: u32, pool: &Pool<'_>) -> Expr {
    let leaf = depth == 0 || rng.below(4) == 0;
    if leaf {
        return if rng.below(3) == 0 {
            Expr::Const(rng.pick(pool.constants))
        } else {
            Expr::Var(rng.pick(&VARS))
        };
    }
    let sub = |rng: &mut Rng| Box::new(random_expr(rng, depth - 1, pool));
    match rng.below(7) {
        0 => Expr::Neg(sub(rng)),
        1 => Expr::Add(sub(rng), sub(rng)),
        2 => Expr::Sub(sub(rng), sub(rng)),
        3 => Expr::Mul(sub(rng), sub(rng)),
        4 => Expr::Div(sub(rng), sub(rng)),
        5 => {
            let a = sub(rng);
            Expr::Pow(a, rng.pick(pool.exponents))
        }
        _ => {
            let f = rng.pick(&FUNCS);
            let two = matches!(f, Func::Min | Func::Max | Func::Atan2);
            let args = (0..1 + usize::from(two))
                .map(|_| random_expr(rng, depth - 1, pool))
                .collect();
            Expr::Call(f, args)
        }
    }
}
