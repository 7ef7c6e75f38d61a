//! The one number style of imp's figures, summaries, messages and `--explain` (the
//! CLI, the compiler and the runtime's messages all write numbers through it; it lives
//! in the runtime, the lowest crate that writes numbers): at most four significant
//! digits, never `-0`, huge and tiny values in engineering notation, and one unit per
//! line — every quantity written with [`Scale`] chosen once for a group of values.
//!
//! `quantity(0.08889, "m")` is `88.89 mm`; `quantity(1e150, "m/s")` is `1e150 m/s`
//! (not 151 digits); `quantity(-0.00001, "m/s")` is `-0.01 mm/s`; a value that rounds
//! to zero is `0`, whatever its sign.

/// Significant digits unless a caller asks for others.
pub const DIGITS: usize = 4;

/// The prefixes (powers of ten, multiples of three) a unit may take, smallest first.
/// Units not listed are written only in their base form.
fn prefixes(unit: &str) -> &'static [i32] {
    match unit {
        "m" => &[-6, -3, 0],
        "s" => &[-6, -3, 0],
        "m/s" => &[-3, 0],
        "N" => &[-3, 0, 3],
        "N/m" => &[0, 3, 6, 9],
        "N*s/m" => &[0, 3],
        "J" => &[-9, -6, -3, 0, 3],
        _ => &[0],
    }
}

/// The prefix letter of a power of ten.
fn prefix_name(power: i32) -> &'static str {
    match power {
        -9 => "n",
        -6 => "µ",
        -3 => "m",
        3 => "k",
        6 => "M",
        9 => "G",
        _ => "",
    }
}

/// A unit with the prefix chosen for a group of values: every value of one line is
/// written with the same scale, so they can be compared at a glance.
#[derive(Clone, Debug, PartialEq)]
pub struct Scale {
    /// The factor the SI value is divided by.
    factor: f64,
    /// The unit as written, e.g. `mm`.
    unit: String,
}

impl Scale {
    /// The scale for values in SI `unit` (`m`, `s`, `N`, `J`, …): the base unit for
    /// magnitudes from 0.1 to 1000, else the listed prefix that puts the largest finite
    /// magnitude among `values` between 1 and 1000 (or the nearest one there is).
    pub fn for_values(unit: &str, values: &[f64]) -> Scale {
        let largest = values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .map(f64::abs)
            .fold(0.0, f64::max);
        let allowed = prefixes(unit);
        let power = if largest == 0.0 || (0.1..1000.0).contains(&largest) {
            0
        } else {
            let wanted = 3 * (largest.log10() / 3.0).floor() as i32;
            // Out of the listed range the base unit and engineering notation read best.
            if wanted < allowed[0] - 3 || wanted > allowed[allowed.len() - 1] + 3 {
                0
            } else {
                wanted.clamp(allowed[0], allowed[allowed.len() - 1])
            }
        };
        let power = if allowed.contains(&power) { power } else { 0 };
        let unit = if power == 0 {
            unit.to_string()
        } else {
            format!("{}{unit}", prefix_name(power))
        };
        Scale {
            factor: 10f64.powi(power),
            unit,
        }
    }

    /// The factor an SI value is divided by to be written in this scale (1000 for
    /// `km`, 0.001 for `mm`).
    pub fn factor(&self) -> f64 {
        self.factor
    }

    /// The unit as written.
    pub fn unit(&self) -> &str {
        &self.unit
    }

    /// The value in this scale, without the unit.
    pub fn number(&self, value: f64) -> String {
        number(value / self.factor)
    }

    /// The value in this scale with at most `digits` significant digits, no unit.
    pub fn number_with(&self, value: f64, digits: usize) -> String {
        number_with(value / self.factor, digits)
    }

    /// The value in this scale with the unit, e.g. `88.89 mm`.
    pub fn quantity(&self, value: f64) -> String {
        format!("{} {}", self.number(value), self.unit)
    }
}

/// One quantity in SI `unit`, in the scale that suits it alone.
pub fn quantity(value: f64, unit: &str) -> String {
    Scale::for_values(unit, &[value]).quantity(value)
}

/// A plain number with [`DIGITS`] significant digits.
pub fn number(value: f64) -> String {
    number_with(value, DIGITS)
}

/// A plain number with at most `digits` significant digits (at least one): positional
/// from 0.001 to 9999, engineering notation (`24.29e-3`, `1e300`) outside; trailing
/// zeros dropped; `0` for anything that rounds to zero, whatever its sign.
pub fn number_with(value: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if value.is_nan() {
        return "undefined".to_string();
    }
    if value.is_infinite() {
        return if value > 0.0 { "∞" } else { "-∞" }.to_string();
    }
    if value == 0.0 {
        return "0".to_string();
    }
    // Round to the significant digits first: the rounded value decides the notation.
    let scientific = format!("{value:.*e}", digits - 1);
    let (mantissa, exponent) = scientific.split_once('e').unwrap_or((&scientific, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let negative = mantissa.starts_with('-');
    let significant: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    if significant.chars().all(|c| c == '0') {
        return "0".to_string();
    }
    if (-3..4).contains(&exponent) {
        let rounded: f64 = scientific.parse().unwrap_or(value);
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        return trim(format!("{rounded:.decimals$}"));
    }
    // Engineering notation: one to three digits before the point, an exponent
    // divisible by three; the digits are shifted as text, so nothing is rounded twice.
    let engineering = 3 * exponent.div_euclid(3);
    let before = (exponent - engineering + 1) as usize;
    let mut whole: String = significant.chars().take(before).collect();
    while whole.len() < before {
        whole.push('0');
    }
    let fraction: String = significant.chars().skip(before).collect();
    let sign = if negative { "-" } else { "" };
    format!(
        "{sign}{}e{engineering}",
        trim(format!("{whole}.{fraction}"))
    )
}

/// Two numbers a message compares, each with the fewest significant digits (at least
/// [`DIGITS`]) at which unequal numbers print unequal: a message never says "100 N/m
/// but 100 N/m" of two numbers it found different. Equal numbers print equal.
pub fn apart(a: f64, b: f64) -> (String, String) {
    if a != b {
        for digits in DIGITS..=17 {
            let (x, y) = (number_with(a, digits), number_with(b, digits));
            if x != y {
                return (x, y);
            }
        }
    }
    (number(a), number(b))
}

/// A vector of quantities in SI `unit` for messages, every component in one scale:
/// `vector(&[0.5, 0.3], "m")` is `(0.5, 0.3) m`, `vector(&[0.002, 0.05], "m")` is
/// `(2, 50) mm`; with no unit, `(0.5, 0.3)`.
pub fn vector(values: &[f64], unit: &str) -> String {
    if unit.is_empty() {
        let parts: Vec<String> = values.iter().map(|v| number(*v)).collect();
        return format!("({})", parts.join(", "));
    }
    let scale = Scale::for_values(unit, values);
    let parts: Vec<String> = values.iter().map(|v| scale.number(*v)).collect();
    format!("({}) {}", parts.join(", "), scale.unit())
}

/// Significant digits of a run time in a message: enough to name the control tick of a
/// 1 ms run up to 1000 s (`t = 123.4567 s`), which [`DIGITS`] would not.
pub const TIME_DIGITS: usize = 7;

/// A run time `t` in a message (a fault, a divergence, a serve tick), in seconds as the
/// trace's `t` column and the serve protocol's `t` are: `0.001 s`, `123.4567 s`,
/// `1e300 s`.
pub fn seconds(t: f64) -> String {
    format!("{} s", number_with(t, TIME_DIGITS))
}

/// Drops trailing zeros after a decimal point, and the point itself.
fn trim(mut text: String) -> String {
    if text.contains('.') {
        while text.ends_with('0') {
            text.pop();
        }
        if text.ends_with('.') {
            text.pop();
        }
    }
    if text == "-0" {
        text = "0".to_string();
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_with_trailing_zeros_dropped() {
        assert_eq!(number(88.886), "88.89");
        assert_eq!(number(0.2), "0.2");
        assert_eq!(number(1.0), "1");
        assert_eq!(number(123.456), "123.5");
        assert_eq!(number(1234.6), "1235");
        assert_eq!(number(0.0012346), "0.001235");
        assert_eq!(number(9.99996), "10");
        assert_eq!(number(-2.5), "-2.5");
        assert_eq!(number_with(std::f64::consts::PI, 6), "3.14159");
        assert_eq!(number_with(std::f64::consts::PI, 0), "3");
    }

    #[test]
    fn no_negative_zero() {
        assert_eq!(number(-0.0), "0");
        assert_eq!(number(-0.00000), "0");
        assert_eq!(number(-1e-320), "-10e-321", "a subnormal is not zero");
        assert_eq!(quantity(-0.0, "m/s"), "0 m/s");
        // What `format!("{:.4}", -0.00001)` writes as `-0.0000`.
        let scale = Scale::for_values("m/s", &[2.0, -0.00001]);
        assert_eq!(scale.quantity(-0.00001), "-10e-6 m/s");
        assert_eq!(number_with(-0.00001, 1), "-10e-6");
        assert_eq!(trim("-0.0000".to_string()), "0");
    }

    #[test]
    fn huge_and_tiny_values_in_engineering_notation() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(1e-300), "1e-300");
        assert_eq!(number(2.429e-2), "0.02429");
        assert_eq!(number(2.429e-4), "242.9e-6");
        assert_eq!(number(12346.0), "12.35e3");
        assert_eq!(number(999_960.0), "1e6");
        assert_eq!(number(9999.6), "10e3");
        assert_eq!(number(-3.1e151), "-31e150");
        assert_eq!(number(f64::MAX), "179.8e306");
        assert_eq!(number(f64::MIN_POSITIVE), "22.25e-309");
        assert_eq!(number(f64::NAN), "undefined");
        assert_eq!(number(f64::INFINITY), "∞");
    }

    #[test]
    fn a_speed_bound_and_a_step_of_hundreds_of_digits_stay_short() {
        // A speed bound of 1.234e150 m/s printed with `{:.4}` has 155 characters.
        let bound = 1.234_567e150;
        assert!(format!("{bound:.4}").len() > 150);
        assert_eq!(quantity(bound, "m/s"), "1.235e150 m/s");
        // `imp serve --dt 1e-300` wrote the step with 300 digits in its hello line.
        let dt = 1e-300;
        assert!(format!("{dt}").len() > 300);
        assert_eq!(quantity(dt, "s"), "1e-300 s");
        assert_eq!(quantity(1e300, "s"), "1e300 s");
        for value in [1e300, 1e-300, 1.7e308, 5e-324, -1e200] {
            for unit in ["m", "s", "m/s", "N", "J", "kg"] {
                let text = quantity(value, unit);
                assert!(text.len() <= 16, "{value} {unit}: {text}");
            }
        }
    }

    #[test]
    fn units_take_the_prefix_that_suits_them() {
        assert_eq!(quantity(0.08889, "m"), "88.89 mm");
        assert_eq!(quantity(0.5, "m"), "0.5 m");
        assert_eq!(quantity(4.003e-6, "m"), "4.003 µm");
        assert_eq!(quantity(0.001, "s"), "1 ms");
        assert_eq!(quantity(2.115, "s"), "2.115 s");
        assert_eq!(quantity(10_000.0, "N/m"), "10 kN/m");
        // A wall of `1 GN/m` is written as it was given, not as 1000 MN/m.
        assert_eq!(quantity(1e9, "N/m"), "1 GN/m");
        assert_eq!(quantity(2.5e12, "N/m"), "2500 GN/m");
        assert_eq!(quantity(2.429e-2, "J"), "24.29 mJ");
        assert_eq!(quantity(3.0, "kg"), "3 kg");
        assert_eq!(quantity(200.0, "N*s/m"), "200 N*s/m");
        assert_eq!(quantity(2500.0, "N*s/m"), "2.5 kN*s/m");
        assert_eq!(quantity(0.001, "m"), "1 mm");
        assert_eq!(quantity(0.0, "m"), "0 m");
        // Far below the smallest prefix: the base unit in engineering notation.
        assert_eq!(quantity(1e-12, "m"), "1e-12 m");
    }

    #[test]
    fn compared_numbers_print_apart_when_they_differ() {
        assert_eq!(apart(100.0001, 100.0), ("100.0001".into(), "100".into()));
        assert_eq!(apart(2.5000001, 2.5), ("2.5000001".into(), "2.5".into()));
        assert_eq!(apart(12.3456, 98.7654), ("12.35".into(), "98.77".into()));
        assert_eq!(apart(3.0, 3.0), ("3".into(), "3".into()));
        let (a, b) = apart(1.0 + f64::EPSILON, 1.0);
        assert!(a != b, "{a} and {b}");
        // Huge values stay short: never 300 digits.
        let (a, b) = apart(1e300, 1.0001e300);
        assert_eq!((a.as_str(), b.as_str()), ("1e300", "1.0001e300"));
        for (x, y) in [
            (0.1, 0.1 + 1e-17),
            (-0.0, 0.0),
            (1e-300, 2e-300),
            (7.0, -7.0),
        ] {
            let (a, b) = apart(x, y);
            assert_eq!(a == b, x == y, "{x} {y}: {a} {b}");
        }
    }

    /// Run times keep the digits that name a tick of a 1 ms run (four significant
    /// digits would write 123.4567 s as 123.5 s), and stay short when huge.
    #[test]
    fn a_run_time_names_its_tick() {
        assert_eq!(seconds(0.0), "0 s");
        assert_eq!(seconds(0.001), "0.001 s");
        assert_eq!(seconds(123.4567), "123.4567 s");
        assert_eq!(seconds(0.1 + 0.2), "0.3 s");
        assert_eq!(seconds(-0.0), "0 s");
        assert_eq!(seconds(1e300), "1e300 s");
        assert_eq!(seconds(f64::NAN), "undefined s");
    }

    #[test]
    fn a_vector_has_one_unit() {
        assert_eq!(vector(&[0.5, 0.3], "m"), "(0.5, 0.3) m");
        assert_eq!(vector(&[0.002, 0.05], "m"), "(2, 50) mm");
        assert_eq!(vector(&[-0.0, 1e300], ""), "(0, 1e300)");
        assert_eq!(vector(&[], "m"), "() m");
    }

    #[test]
    fn one_scale_for_a_line() {
        // "88.886 mm (radius 0.1000 m)" mixed units on one line.
        let scale = Scale::for_values("m", &[0.088886, 0.1]);
        assert_eq!(scale.unit(), "m");
        assert_eq!(
            format!(
                "{} (radius {})",
                scale.quantity(0.088886),
                scale.quantity(0.1)
            ),
            "0.08889 m (radius 0.1 m)"
        );
        let scale = Scale::for_values("m", &[0.05, 0.002]);
        assert_eq!(scale.quantity(0.002), "2 mm");
        assert_eq!(scale.quantity(0.05), "50 mm");
        // Non-finite values do not choose the scale.
        let scale = Scale::for_values("m", &[f64::INFINITY, 0.004]);
        assert_eq!(scale.unit(), "mm");
    }
}
