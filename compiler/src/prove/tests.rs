//! Property tests of the prover against the controller's evaluator: random
//! expression trees, enclosed over random boxes, must contain every value
//! `CompiledExpr::eval` computes at states inside.

use imp_runtime::expr::CompiledExpr;
use imp_runtime::program::{Expr, Func, Var};
use proptest::prelude::*;

use super::*;

/// splitmix64, driven by proptest's seed: deterministic trees of bounded size.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

const VARS: [Var; 6] = [Var::X, Var::Y, Var::Z, Var::Vx, Var::Vy, Var::Vz];
const FUNCS: [Func; 10] = [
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

/// A random tree of at most `depth` levels over every operation `Expr` has.
pub(crate) fn random_expr(rng: &mut Rng, depth: u32) -> Expr {
    let leaf = depth == 0 || rng.below(4) == 0;
    if leaf {
        return if rng.below(2) == 0 {
            Expr::Var(VARS[rng.below(6) as usize])
        } else {
            let c = [0.0, 1.0, -2.5, 0.5, 1e-3, 37.0, std::f64::consts::PI][rng.below(7) as usize];
            Expr::Const(c)
        };
    }
    let sub = |rng: &mut Rng| Box::new(random_expr(rng, depth - 1));
    match rng.below(7) {
        0 => Expr::Neg(sub(rng)),
        1 => Expr::Add(sub(rng), sub(rng)),
        2 => Expr::Sub(sub(rng), sub(rng)),
        3 => Expr::Mul(sub(rng), sub(rng)),
        4 => Expr::Div(sub(rng), sub(rng)),
        5 => {
            let p = [2.0, 3.0, -1.0, 0.5, 1.5, -2.0, 0.0, 17.0][rng.below(8) as usize];
            Expr::Pow(sub(rng), p)
        }
        _ => {
            let f = FUNCS[rng.below(10) as usize];
            let two = matches!(f, Func::Min | Func::Max | Func::Atan2);
            let mut args = vec![random_expr(rng, depth - 1)];
            if two {
                args.push(random_expr(rng, depth - 1));
            }
            Expr::Call(f, args)
        }
    }
}

fn random_box(rng: &mut Rng) -> (StateBox, [f64; 6], [f64; 6]) {
    let mut lo = [0.0; 6];
    let mut hi = [0.0; 6];
    for k in 0..6 {
        let a = 4.0 * rng.unit() - 2.0;
        let w = if rng.below(3) == 0 {
            0.0
        } else {
            2.0 * rng.unit()
        };
        lo[k] = a;
        hi[k] = a + w;
    }
    (state_box(&lo[..3], &hi[..3], &lo[3..], &hi[3..]), lo, hi)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// At a degenerate box (one state) and at states inside a wide one, the
    /// enclosure holds the controller's value, NaN included.
    #[test]
    fn enclosures_contain_the_controllers_values(seed in any::<u64>()) {
        let mut rng = Rng(seed);
        let e = random_expr(&mut rng, 5);
        let Ok(c) = CompiledExpr::compile(&e) else { return Ok(()) };
        let (b, lo, hi) = random_box(&mut rng);
        let wide = enclose(&e, &b);
        for _ in 0..16 {
            let mut s = [0.0; 6];
            for k in 0..6 {
                s[k] = lo[k] + (hi[k] - lo[k]) * rng.unit();
            }
            let v = c.eval(&s);
            let point: StateBox = s.map(Interval::point);
            let at = enclose(&e, &point);
            prop_assert!(at.contains(v), "{e:?} at {s:?}: {v} not in {at:?}");
            prop_assert!(wide.contains(v), "{e:?} over {b:?} at {s:?}: {v} not in {wide:?}");
        }
    }
}

#[test]
fn a_point_enclosure_is_a_few_ulps_wide() {
    // At one state, a smooth expression's enclosure is the controller's
    // value give or take rounding: the prover and the controller agree.
    let x = || Box::new(Expr::Var(Var::X));
    let e = Expr::Add(
        Box::new(Expr::Call(Func::Sin, vec![Expr::Var(Var::X)])),
        Box::new(Expr::Mul(x(), Box::new(Expr::Pow(x(), 3.0)))),
    );
    let s = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
    let v = CompiledExpr::compile(&e).unwrap().eval(&s);
    let i = enclose(&e, &s.map(Interval::point));
    assert!(i.contains(v));
    assert!(i.width() < 1e-14, "{i:?}");
}
