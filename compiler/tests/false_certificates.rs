//! The four tasks issue 10 found falsely certified by grid sampling (a ripple
//! whose curl vanishes on every grid line, a curl in a narrow band, a damper
//! that turns active above 3 m/s, a narrow potential well), shifted and scaled
//! at random: each must get its verdict wherever it falls between any grid's
//! points, and its curl-free or passive counterpart must pass.

use proptest::prelude::*;

mod common;

/// The codes `imp check` would report for a task body.
fn codes(body: &str) -> Vec<String> {
    common::codes(&format!("{}\ntask t {{\n{body}\n}}\n", common::PLANAR_ARM))
}

fn has(codes: &[String], code: &str) -> bool {
    codes.iter().any(|c| c == code)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// A 1 N ripple of wavelength 40 mm · s across y, shifted by `shift`: its
    /// curl peaks at π/(0.02 s) N/m. Along its own axis it is curl-free.
    #[test]
    fn ripples_are_caught_wherever_they_fall(shift in -0.3f64..0.3, s in 0.5f64..2.0) {
        let across = format!(
            "    field r force (-(100 N/m) * (x - 0.5 m), -(100 N/m) * (y - 0.3 m) + (1 N) * cos(3.141592653589793 * (x - {shift} m) / ({} mm)))\n    damper d 40 N*s/m",
            20.0 * s
        );
        let c = codes(&across);
        prop_assert!(has(&c, "E0502"), "{across}: {c:?}");
        let along = format!(
            "    field r force (-(100 N/m) * (x - 0.5 m) + (1 N) * cos(3.141592653589793 * (x - {shift} m) / ({} mm)), -(100 N/m) * (y - 0.3 m))\n    damper d 40 N*s/m",
            20.0 * s
        );
        let c = codes(&along);
        prop_assert!(!has(&c, "E0502") && !has(&c, "W0520"), "{along}: {c:?}");
    }

    /// A curl confined to a band 10 mm · s wide at a random place.
    #[test]
    fn narrow_bands_of_curl_are_caught(at in -0.6f64..0.6, s in 0.5f64..2.0) {
        let body = format!(
            "    field b force (-(100 N/m) * (x - 0.5 m), -(100 N/m) * (y - 0.3 m) + (2 N) * exp(-((x - {at} m) / ({} mm))^2))\n    damper d 40 N*s/m",
            5.0 * s
        );
        let c = codes(&body);
        prop_assert!(has(&c, "E0502"), "{body}: {c:?}");
    }

    /// −9 v + |v|² v / s² turns active above 3 s m/s, below the proved bound
    /// (about 29 m/s); −9 v − |v|² v never does.
    #[test]
    fn dampers_active_above_any_speed_are_caught(s in 0.5f64..2.0) {
        let body = format!(
            "    valley a at (0.5 m, 0.3 m) stiffness 500 N/m\n    damper d 40 N*s/m\n    damper c force -(9 N*s/m) * v + ({} N*s^3/m^3) * norm(v)^2 * v",
            1.0 / (s * s)
        );
        let c = codes(&body);
        prop_assert!(has(&c, "E0504"), "{body}: {c:?}");
        let passive = body.replace("+ (", "- (");
        let c = codes(&passive);
        prop_assert!(!has(&c, "E0504") && !has(&c, "W0520"), "{passive}: {c:?}");
    }

    /// A well of depth 4 s J and width σ = 3 s mm at a random place releases
    /// 4 s J: 2 √s m/s for 2 kg, above a limit of 0.8 of that and within one
    /// of 1.2 of it.
    #[test]
    fn narrow_wells_count_their_full_depth(x0 in 0.2f64..0.7, y0 in -0.4f64..0.4, s in 0.5f64..2.0) {
        let v = 2.0 * s.sqrt();
        let well = format!(
            "    spring w potential -({} J) * exp(-((x - {x0} m)^2 + (y - {y0} m)^2) / (2 * ({} mm)^2))\n    damper d 40 N*s/m",
            4.0 * s,
            3.0 * s
        );
        let c = codes(&format!("{well}\n    limit speed {} m/s", 0.8 * v));
        prop_assert!(has(&c, "E0506"), "{well}: {c:?}");
        let c = codes(&format!("{well}\n    limit speed {} m/s", 1.2 * v));
        prop_assert!(!has(&c, "E0506"), "{well}: {c:?}");
    }
}
