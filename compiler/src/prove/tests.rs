//! Property tests of the prover against the controller's evaluator: random
//! expression trees, enclosed over random boxes, must contain every value
//! `CompiledExpr::eval` computes at states inside.

use imp_runtime::expr::{CompiledExpr, STATE};
use imp_runtime::program::{Expr, Func, Var};
pub(crate) use imp_runtime::testing::Rng;
use imp_runtime::testing::{Pool, random_expr as random_tree};
use proptest::prelude::*;

use super::*;

/// The leaves and powers of the trees the prover is tested on.
const POOL: Pool<'static> = Pool {
    constants: &[0.0, 1.0, -2.5, 0.5, 1e-3, 37.0, std::f64::consts::PI],
    exponents: &[2.0, 3.0, -1.0, 0.5, 1.5, -2.0, 0.0, 17.0],
};

/// A random tree of at most `depth` levels from the runtime's one generator
/// (`imp_runtime::testing`), over the prover's leaves.
pub(crate) fn random_expr(rng: &mut Rng, depth: u32) -> Expr {
    random_tree(rng, depth, &POOL)
}

fn random_box(rng: &mut Rng) -> (StateBox, [f64; STATE], [f64; STATE]) {
    let mut lo = [0.0; STATE];
    let mut hi = [0.0; STATE];
    for k in 0..STATE {
        let a = 4.0 * rng.unit() - 2.0;
        let w = if rng.below(3) == 0 {
            0.0
        } else {
            2.0 * rng.unit()
        };
        lo[k] = a;
        hi[k] = a + w;
    }
    // The time since the phase began is never negative.
    lo[6] = lo[6].abs();
    hi[6] = lo[6] + (hi[6] - lo[6]).abs();
    let mut b = state_box(&lo[..3], &hi[..3], &lo[3..6], &hi[3..6]);
    b[6] = Interval::new(lo[6], hi[6]);
    (b, lo, hi)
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
            let mut s = [0.0; STATE];
            for k in 0..STATE {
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
    let s = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let v = CompiledExpr::compile(&e).unwrap().eval(&s);
    let i = enclose(&e, &s.map(Interval::point));
    assert!(i.contains(v));
    assert!(i.width() < 1e-14, "{i:?}");
}
