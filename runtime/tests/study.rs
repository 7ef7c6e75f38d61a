//! Robustness studies: deterministic whatever the thread count, shards that merge
//! into the unsharded study, a worst case that reruns to its numbers, every
//! refusal with its code, and the paper's robustness claim as a study.

#[path = "run_helpers.rs"]
mod helpers;
use helpers::*;
use imp_runtime::program::{Noise, Program};
use imp_runtime::sim::{RunOptions, run};
use imp_runtime::study::{
    Partial, Shard, StudyError, StudySpec, Variation, draws, merge, run_study, variant,
};

/// A tolerance-tuned regulator (k = 2000 N/m, b = sqrt(2 k m)) on a horizontal
/// two-link arm, 5 cm from its target, with a little noise.
fn regulator() -> Program {
    let q0 = [deg(40.0), deg(60.0)];
    let x0 = planar_tip(&[0.5, 0.4], &q0);
    let target = [x0[0] + 0.04, x0[1] - 0.03];
    let (k, m) = (2000.0, 2.0);
    let mut w = world(&q0, 0.6);
    w.noise = Some(Noise {
        strength: 1e-4,
        seed: 1,
        torque: None,
    });
    program(
        two_link([0.0; 3]),
        2,
        m,
        vec![phase(
            "reach",
            vec![valley("goal", &target, k, (2.0f64 * k * m).sqrt())],
        )],
        w,
    )
}

fn spec(runs: u64) -> StudySpec {
    StudySpec {
        runs,
        seed: 42,
        variations: vec![
            Variation::parse("model error mass", Some("-30%..30%")).unwrap(),
            Variation::parse("start q", Some("-1deg..1deg")).unwrap(),
            Variation::parse("noise seed", Some("0..1000000")).unwrap(),
        ],
        duration: None,
        dt: None,
    }
}

fn study(program: &Program, spec: &StudySpec, shard: Shard, threads: usize) -> Partial {
    run_study(program, spec, shard, None, Some(threads), &|_| {}).unwrap()
}

#[test]
fn a_study_is_the_same_on_one_and_two_threads() {
    let p = regulator();
    let s = spec(8);
    assert_eq!(
        study(&p, &s, Shard::WHOLE, 1),
        study(&p, &s, Shard::WHOLE, 2)
    );
}

#[test]
fn shards_merge_into_the_unsharded_study() {
    let p = regulator();
    let s = spec(10);
    let whole = study(&p, &s, Shard::WHOLE, 2).report();
    let shards: Vec<Partial> = (1..=3)
        .map(|k| study(&p, &s, Shard::new(k, 3).unwrap(), 1))
        .collect();
    // Through the JSON a shard is written as, in any order.
    let read: Vec<Partial> = shards
        .iter()
        .rev()
        .map(|p| Partial::from_json("shard", &p.to_json()).unwrap())
        .collect();
    assert_eq!(merge(&read).unwrap(), whole);
    assert_eq!(shards[0].records.len(), 4);

    // A missing, a repeated and a foreign shard are refused.
    let code = |e: StudyError| miette::Diagnostic::code(&e).unwrap().to_string();
    assert_eq!(code(merge(&read[..2]).unwrap_err()), "E1307");
    let twice = vec![read[0].clone(), read[0].clone(), read[1].clone()];
    assert_eq!(code(merge(&twice).unwrap_err()), "E1307");
    let mut other = read.clone();
    other[1].spec.seed = 7;
    assert_eq!(code(merge(&other).unwrap_err()), "E1306");
    assert_eq!(code(merge(&[]).unwrap_err()), "E1307");
    assert_eq!(
        code(Partial::from_json("x", "{\"format\": 1}").unwrap_err()),
        "E1308"
    );
}

#[test]
fn the_worst_case_reruns_to_the_same_numbers() {
    let p = regulator();
    let s = spec(6);
    let report = study(&p, &s, Shard::WHOLE, 2).report();
    let worst = &report.worst;
    let again = run(&variant(&p, &s, worst.run), &RunOptions::default()).unwrap();
    let phase = &again.summary.phases[0];
    let outcome = &worst.phases[0];
    assert_eq!(Some(phase.valleys[0].final_error), outcome.final_error);
    assert_eq!(phase.peak_speed, outcome.peak_speed);
    assert_eq!(phase.energy_rise, outcome.energy_rise);
    assert_eq!(phase.valleys[0].settling_time, outcome.settling_time);
    // The worst case has the largest final error of all runs.
    let largest = report.phases[0].final_error.as_ref().unwrap().max;
    assert_eq!(outcome.final_error, Some(largest));
    // Its parameters are the draws applied to the program.
    let changed = variant(&p, &s, worst.run);
    assert_eq!(worst.parameters[0].0, "model error mass");
    assert_eq!(changed.world.model_error.mass, worst.parameters[0].1[0]);
    let offsets = &worst.parameters[1].1;
    for (j, offset) in offsets.iter().enumerate() {
        assert_eq!(changed.world.start_q[j], p.world.start_q[j] + offset);
    }
    assert_eq!(
        changed.world.noise.as_ref().unwrap().seed as f64,
        worst.parameters[2].1[0]
    );
}

#[test]
fn draws_lie_in_their_ranges_and_differ_between_runs() {
    let p = regulator();
    let s = spec(200);
    let all: Vec<Vec<Vec<f64>>> = (0..200).map(|i| draws(&p, &s, i)).collect();
    let masses: Vec<f64> = all.iter().map(|d| d[0][0]).collect();
    assert!(masses.iter().all(|m| (-0.3..=0.3).contains(m)));
    // Uniform on [-0.3, 0.3]: the mean is near 0 (sd of the mean 0.012), both halves are used.
    let mean = masses.iter().sum::<f64>() / 200.0;
    assert!(mean.abs() < 0.05, "mean {mean}");
    assert!(masses.iter().any(|&m| m < -0.25) && masses.iter().any(|&m| m > 0.25));
    let one_degree = 1f64.to_radians();
    assert!(
        all.iter()
            .all(|d| d[1].len() == 2 && d[1].iter().all(|q| q.abs() <= one_degree))
    );
    let seeds: std::collections::BTreeSet<u64> = all.iter().map(|d| d[2][0] as u64).collect();
    assert!(seeds.len() > 190, "{} distinct seeds", seeds.len());
    assert!(seeds.iter().all(|&s| s <= 1_000_000));
}

#[test]
fn the_tolerance_tuned_regulator_survives_thirty_percent_mass_error() {
    // The paper: stable in the face of substantial parameter errors. A horizontal
    // arm has no gravity to mis-compensate, so every run must settle.
    let p = regulator();
    let s = StudySpec {
        variations: vec![Variation::parse("model error mass", Some("-30%..30%")).unwrap()],
        ..spec(6)
    };
    let report = study(&p, &s, Shard::WHOLE, 2).report();
    assert_eq!(report.failed_runs, 0);
    assert_eq!(report.phases[0].succeeded, 6);
    assert_eq!(report.phases[0].success_rate, 1.0);
    let error = report.phases[0].final_error.as_ref().unwrap();
    assert!(error.min <= error.p50 && error.p50 <= error.max);
    assert!(error.max < 1e-3, "final error {} m", error.max);
}

#[test]
fn a_diverging_run_is_recorded_as_a_failure() {
    let p = regulator();
    let s = StudySpec {
        // ω dt = sqrt(2000 / 2) · 0.1 = 3.2: far past the integrator's limit of 2.
        dt: Some(0.1),
        duration: Some(30.0),
        ..spec(2)
    };
    let report = study(&p, &s, Shard::WHOLE, 1).report();
    assert_eq!(report.failed_runs, 2);
    assert_eq!(report.phases[0].succeeded, 0);
    // Diverged (E1006), or caught by the controller's checks first (E1010, E1011).
    let code = &report.worst.failure.as_ref().unwrap().code;
    assert!(
        ["E1006", "E1010", "E1011"].contains(&code.as_str()),
        "{code}"
    );
}

#[test]
fn refusals_have_their_codes() {
    let code = |e: StudyError| miette::Diagnostic::code(&e).unwrap().to_string();
    let p = regulator();
    assert_eq!(
        code(Variation::parse("model eror mass", Some("0..1")).unwrap_err()),
        "E1301"
    );
    assert_eq!(
        code(Variation::parse("model error mass", Some("-30%")).unwrap_err()),
        "E1302"
    );
    assert_eq!(
        code(Variation::parse("model error mass", Some("-3deg..3deg")).unwrap_err()),
        "E1302"
    );
    assert_eq!(
        code(Variation::parse("model error mass", None).unwrap_err()),
        "E1302"
    );
    assert_eq!(
        code(Variation::parse("model error mass", Some("30%..-30%")).unwrap_err()),
        "E1303"
    );
    assert_eq!(
        code(Variation::parse("model error mass", Some("-100%..0%")).unwrap_err()),
        "E1303"
    );
    assert_eq!(
        code(Variation::parse("start q", Some("0..1e999")).unwrap_err()),
        "E1303"
    );
    assert_eq!(
        code(Variation::parse("noise seed", Some("0.5..1")).unwrap_err()),
        "E1303"
    );
    assert_eq!(
        code(Variation::parse("noise seed", None).unwrap_err()),
        "E1302"
    );
    for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
        assert_eq!(code(Shard::parse(bad).unwrap_err()), "E1305", "{bad}");
    }
    let refuse =
        |s: StudySpec| code(run_study(&p, &s, Shard::WHOLE, None, Some(1), &|_| {}).unwrap_err());
    assert_eq!(refuse(spec(0)), "E1304");
    assert_eq!(refuse(spec(2_000_000)), "E1304");
    let mut twice = spec(2);
    twice.variations.push(twice.variations[0].clone());
    assert_eq!(refuse(twice), "E1310");
    let invader = StudySpec {
        variations: vec![Variation::parse("invader ghost time", Some("-10%..10%")).unwrap()],
        ..spec(2)
    };
    assert_eq!(refuse(invader), "E1309");
    let mut quiet = regulator();
    quiet.world.noise = None;
    assert_eq!(
        code(run_study(&quiet, &spec(2), Shard::WHOLE, None, Some(1), &|_| {}).unwrap_err()),
        "E1309"
    );
    // A program that cannot be set up is refused once, with the runtime's code.
    let bad_dt = StudySpec {
        dt: Some(-1.0),
        ..spec(2)
    };
    assert!(refuse(bad_dt).starts_with("E10"));
}
