//! Dimensions and units: exponents over mass, length, time and angle, the
//! unit vocabulary with SI prefixes, and readable names for dimensions.
//!
//! Units exist only in the compiler: everything after lowering is SI `f64`.

use std::fmt;
use std::ops::{Div, Mul};

use imp_grammar::ast::{UNIT_BASES, UNIT_PREFIXES, Unit};

/// A physical dimension: integer exponents of mass (kg), length (m), time (s)
/// and plane angle (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Dim {
    pub mass: i8,
    pub length: i8,
    pub time: i8,
    pub angle: i8,
}

impl Dim {
    pub const NONE: Dim = Dim::new(0, 0, 0, 0);
    pub const MASS: Dim = Dim::new(1, 0, 0, 0);
    pub const LENGTH: Dim = Dim::new(0, 1, 0, 0);
    pub const TIME: Dim = Dim::new(0, 0, 1, 0);
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 1);
    pub const VELOCITY: Dim = Dim::new(0, 1, -1, 0);
    pub const ACCELERATION: Dim = Dim::new(0, 1, -2, 0);
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0);
    pub const ENERGY: Dim = Dim::new(1, 2, -2, 0);
    /// N/m = kg/s².
    pub const STIFFNESS: Dim = Dim::new(1, 0, -2, 0);
    /// N·s/m = kg/s.
    pub const DAMPING: Dim = Dim::new(1, 0, -1, 0);
    pub const MOMENT_OF_INERTIA: Dim = Dim::new(1, 2, 0, 0);
    /// N·m, a joint torque.
    pub const TORQUE: Dim = Dim::new(1, 2, -2, 0);
    /// N·m/rad, a joint stiffness.
    pub const JOINT_STIFFNESS: Dim = Dim::new(1, 2, -2, -1);
    /// N·m·s/rad, a joint damping or viscous friction.
    pub const JOINT_DAMPING: Dim = Dim::new(1, 2, -1, -1);
    /// N²·s, the strength of white-noise force.
    pub const NOISE_STRENGTH: Dim = Dim::new(2, 2, -3, 0);
    /// N²·m²·s, the strength of white-noise torque.
    pub const TORQUE_NOISE_STRENGTH: Dim = Dim::new(2, 4, -3, 0);
    /// m/(N·s) = s/kg, an admittance.
    pub const ADMITTANCE: Dim = Dim::new(-1, 0, 1, 0);

    pub const fn new(mass: i8, length: i8, time: i8, angle: i8) -> Dim {
        Dim {
            mass,
            length,
            time,
            angle,
        }
    }

    pub fn powi(self, n: i32) -> Dim {
        let p = |e: i8| (i32::from(e) * n).clamp(i8::MIN.into(), i8::MAX.into()) as i8;
        Dim::new(p(self.mass), p(self.length), p(self.time), p(self.angle))
    }

    /// The square root, when every exponent is even.
    pub fn sqrt(self) -> Option<Dim> {
        let h = |e: i8| (e % 2 == 0).then_some(e / 2);
        Some(Dim::new(
            h(self.mass)?,
            h(self.length)?,
            h(self.time)?,
            h(self.angle)?,
        ))
    }

    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }

    /// The conventional unit for this dimension, e.g. `N/m`, `N*s/m`, `kg*m^2`.
    pub fn unit_name(self) -> String {
        for (dim, name, _) in NAMED {
            if *dim == self {
                return (*name).to_string();
            }
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (e, sym) in [
            (self.mass, "kg"),
            (self.length, "m"),
            (self.time, "s"),
            (self.angle, "rad"),
        ] {
            match e {
                0 => {}
                1 => num.push(sym.to_string()),
                -1 => den.push(sym.to_string()),
                e if e > 0 => num.push(format!("{sym}^{e}")),
                e => den.push(format!("{sym}^{}", -e)),
            }
        }
        let num = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        if den.is_empty() {
            num
        } else {
            format!("{num}/{}", den.join("/"))
        }
    }

    /// What the dimension is, in words, when it has a common name.
    pub fn description(self) -> Option<&'static str> {
        NAMED
            .iter()
            .find(|(d, _, _)| *d == self)
            .map(|(_, _, what)| *what)
    }

    /// "a stiffness (N/m)" or "a quantity in kg*m/s" for messages.
    pub fn phrase(self) -> String {
        match self.description() {
            Some("dimensionless") => "a plain number".to_string(),
            Some(what) => format!("{} {what} ({})", article(what), self.unit_name()),
            None => format!("a quantity in {}", self.unit_name()),
        }
    }
}

fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

impl Mul for Dim {
    type Output = Dim;

    /// The dimension of a product: exponents add.
    fn mul(self, o: Dim) -> Dim {
        Dim::new(
            self.mass.saturating_add(o.mass),
            self.length.saturating_add(o.length),
            self.time.saturating_add(o.time),
            self.angle.saturating_add(o.angle),
        )
    }
}

impl Div for Dim {
    type Output = Dim;

    /// The dimension of a quotient: exponents subtract.
    fn div(self, o: Dim) -> Dim {
        self * o.powi(-1)
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.unit_name())
    }
}

/// Dimensions with a conventional unit and a name, most specific first.
const NAMED: &[(Dim, &str, &str)] = &[
    (Dim::NONE, "1", "dimensionless"),
    (Dim::MASS, "kg", "mass"),
    (Dim::LENGTH, "m", "length"),
    (Dim::TIME, "s", "time"),
    (Dim::ANGLE, "rad", "angle"),
    (Dim::VELOCITY, "m/s", "velocity"),
    (Dim::ACCELERATION, "m/s^2", "acceleration"),
    (Dim::FORCE, "N", "force"),
    (Dim::ENERGY, "J", "energy"),
    (Dim::STIFFNESS, "N/m", "stiffness"),
    (Dim::DAMPING, "N*s/m", "damping"),
    (Dim::MOMENT_OF_INERTIA, "kg*m^2", "moment of inertia"),
    (Dim::JOINT_STIFFNESS, "N*m/rad", "joint stiffness"),
    (Dim::JOINT_DAMPING, "N*m*s/rad", "joint damping"),
    (Dim::NOISE_STRENGTH, "N^2*s", "noise strength"),
    (
        Dim::TORQUE_NOISE_STRENGTH,
        "N^2*m^2*s",
        "torque noise strength",
    ),
    (Dim::ADMITTANCE, "m/N/s", "admittance"),
    (Dim::new(2, 0, -2, 0), "N^2*s^2/m^2", "squared damping"),
    (Dim::new(0, 0, -1, 0), "Hz", "frequency"),
    (Dim::new(0, 0, -1, 1), "rad/s", "angular velocity"),
    (Dim::new(1, 2, -3, 0), "W", "power"),
    (Dim::new(1, -1, -2, 0), "Pa", "pressure"),
    (Dim::new(0, 2, 0, 0), "m^2", "area"),
];

/// The SI scale of a prefix.
fn prefix_scale(prefix: &str) -> Option<f64> {
    Some(match prefix {
        "G" => 1e9,
        "M" => 1e6,
        "k" => 1e3,
        "c" => 1e-2,
        "m" => 1e-3,
        "u" | "µ" => 1e-6,
        "n" => 1e-9,
        _ => return None,
    })
}

/// The SI scale and dimension of a base unit word.
fn base_unit(base: &str) -> Option<(f64, Dim)> {
    Some(match base {
        "m" => (1.0, Dim::LENGTH),
        // The gram: `kg` is the prefix `k` on `g`.
        "g" => (1e-3, Dim::MASS),
        "s" => (1.0, Dim::TIME),
        "rad" => (1.0, Dim::ANGLE),
        "deg" => (std::f64::consts::PI / 180.0, Dim::ANGLE),
        "N" => (1.0, Dim::FORCE),
        "J" => (1.0, Dim::ENERGY),
        "W" => (1.0, Dim::new(1, 2, -3, 0)),
        "Hz" => (1.0, Dim::new(0, 0, -1, 0)),
        "Pa" => (1.0, Dim::new(1, -1, -2, 0)),
        "%" => (0.01, Dim::NONE),
        _ => return None,
    })
}

/// The SI scale and dimension of a written unit: `kN/m` is `(1000, N/m)`.
pub fn resolve_unit(unit: &Unit) -> (f64, Dim) {
    let mut scale = 1.0;
    let mut dim = Dim::NONE;
    for term in &unit.terms {
        // The grammar admits only known prefixes and bases, so lookups succeed.
        let prefix = term.prefix.and_then(prefix_scale).unwrap_or(1.0);
        let (base_scale, base_dim) = base_unit(term.base).unwrap_or((1.0, Dim::NONE));
        scale *= (prefix * base_scale).powi(term.power);
        dim = dim.mul(base_dim.powi(term.power));
    }
    (scale, dim)
}

/// Whether `word` is exactly a unit of the vocabulary (`s`, `mm`, `kN`).
pub fn is_unit_word(word: &str) -> bool {
    base_unit(word).is_some_and(|_| word != "%")
        || UNIT_PREFIXES.iter().any(|p| {
            word.strip_prefix(p)
                .is_some_and(|rest| rest != "%" && base_unit(rest).is_some())
        })
}

/// Whether `word` could be meant as a unit (used to tell a misspelt unit such
/// as `Nm` from a misspelt property).
pub fn looks_like_unit(word: &str) -> bool {
    let letters = [
        "m", "g", "s", "N", "J", "W", "Hz", "rad", "deg", "Pa", "k", "M",
    ];
    !word.is_empty() && word.len() <= 5 && word.chars().any(|c| c.is_ascii_uppercase()) && {
        let mut rest = word;
        while !rest.is_empty() {
            match letters.iter().find(|l| rest.starts_with(*l)) {
                Some(l) => rest = &rest[l.len()..],
                None => return false,
            }
        }
        true
    }
}

/// A suggested spelling for a unit word written without `*`, e.g. `Nm` → `N*m`.
pub fn suggest_unit(word: &str) -> Option<String> {
    // The unit words of the grammar's vocabulary, longest first as it lists them.
    let bases: Vec<&str> = UNIT_BASES.iter().copied().filter(|b| *b != "%").collect();
    let mut parts = Vec::new();
    let mut rest = word;
    while !rest.is_empty() {
        let prefix = ["k", "M"].iter().find(|p| {
            rest.starts_with(*p)
                && bases
                    .iter()
                    .any(|b| rest[p.len()..].starts_with(b) && !rest.starts_with("m"))
        });
        let (p, after) = match prefix {
            Some(p) => (*p, &rest[p.len()..]),
            None => ("", rest),
        };
        let b = bases.iter().find(|b| after.starts_with(*b))?;
        parts.push(format!("{p}{b}"));
        rest = &after[b.len()..];
    }
    (parts.len() > 1).then(|| parts.join("*"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_grammar::ast::{Expr, ExprKind};

    fn unit_of(src: &str) -> Unit {
        match imp_grammar::parse_expr(src).unwrap() {
            Expr {
                kind: ExprKind::Number { unit: Some(u), .. },
                ..
            } => u,
            other => panic!("not a quantity: {other:?}"),
        }
    }

    #[test]
    fn every_word_of_the_vocabulary_has_a_meaning() {
        // The grammar's unit words (imp_grammar::ast) are the one list; this
        // file gives each a scale and a dimension, and no word is left out.
        for base in UNIT_BASES {
            assert!(base_unit(base).is_some(), "`{base}` has no meaning");
        }
        for prefix in UNIT_PREFIXES {
            assert!(
                prefix_scale(prefix).is_some(),
                "prefix `{prefix}` has no scale"
            );
            assert!(is_unit_word(&format!("{prefix}m")), "`{prefix}m`");
        }
        assert!(!is_unit_word("%") && !is_unit_word("k%") && !is_unit_word("x"));
    }

    #[test]
    fn prefixed_units_scale() {
        let (s, d) = resolve_unit(&unit_of("1 kN/m"));
        assert_eq!((s, d), (1000.0, Dim::STIFFNESS));
        let (s, d) = resolve_unit(&unit_of("1 mm"));
        assert!((s - 1e-3).abs() < 1e-18 && d == Dim::LENGTH);
        let (s, d) = resolve_unit(&unit_of("1 kg"));
        assert!((s - 1.0).abs() < 1e-15 && d == Dim::MASS);
        let (s, d) = resolve_unit(&unit_of("1 N*s/m"));
        assert_eq!((s, d), (1.0, Dim::DAMPING));
        let (s, d) = resolve_unit(&unit_of("1 ms"));
        assert!((s - 1e-3).abs() < 1e-18 && d == Dim::TIME);
        let (s, d) = resolve_unit(&unit_of("1 m/s^2"));
        assert_eq!((s, d), (1.0, Dim::ACCELERATION));
        let (s, d) = resolve_unit(&unit_of("1 N^2*s"));
        assert_eq!((s, d), (1.0, Dim::NOISE_STRENGTH));
        let (s, d) = resolve_unit(&unit_of("180 deg"));
        assert!((s * 180.0 - std::f64::consts::PI).abs() < 1e-15 && d == Dim::ANGLE);
    }

    #[test]
    fn dimensions_have_readable_names() {
        assert_eq!(Dim::STIFFNESS.unit_name(), "N/m");
        assert_eq!(Dim::FORCE.phrase(), "a force (N)");
        assert_eq!(Dim::new(1, 1, -1, 0).unit_name(), "kg*m/s");
        assert_eq!(Dim::ENERGY.sqrt(), None);
        assert_eq!(Dim::new(0, 2, -2, 0).sqrt(), Some(Dim::VELOCITY));
    }

    #[test]
    fn misspelt_units_are_recognised() {
        assert!(looks_like_unit("Nm"));
        assert!(!looks_like_unit("stiffnes"));
        assert_eq!(suggest_unit("Nm").as_deref(), Some("N*m"));
        assert_eq!(suggest_unit("Ns").as_deref(), Some("N*s"));
    }
}
