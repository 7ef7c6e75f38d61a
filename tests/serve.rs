//! `imp serve` as a child process: a reference client that closes the loop with
//! imp's own plant reproduces `imp run` to 1e-9, every refused line gets its code,
//! its line number and the held torque without stopping the server, and a session
//! tick allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;

use imp_runtime::program::{Program, RobotSpec};
use imp_runtime::session::{Event, Session};
use imp_runtime::sim::{PhaseEnd, PhaseSummary, Plant, RunOptions, TaskResult};
use imp_runtime::world::{Environment, Scaling, build_arm};
use nalgebra::Vector3;
use serde_json::{Value, json};

/// Counts allocations on the threads that arm it.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: defers to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// A running `imp serve`, spoken to line by line.
struct Server {
    child: Child,
    stdin: Option<ChildStdin>,
    stdout: BufReader<ChildStdout>,
    stderr: Option<JoinHandle<String>>,
    hello: Value,
}

impl Server {
    /// Starts `imp serve FILE ARGS…` and reads its hello.
    fn start(file: &str, args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_imp"))
            .arg("serve")
            .arg(file)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start imp serve");
        let stdin = child.stdin.take();
        let stdout = BufReader::new(child.stdout.take().expect("stdout"));
        // The log is drained on its own thread so it can never fill its pipe.
        let mut err = child.stderr.take().expect("stderr");
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            s
        });
        let mut server = Self {
            child,
            stdin,
            stdout,
            stderr: Some(stderr),
            hello: Value::Null,
        };
        server.hello = server.read();
        server
    }

    /// Reads one line and parses it; every line imp writes is JSON.
    fn read(&mut self) -> Value {
        let mut line = String::new();
        let n = self.stdout.read_line(&mut line).expect("read a line");
        assert!(n > 0, "imp serve closed its output");
        assert!(line.ends_with('\n'), "a line ends with a newline: {line:?}");
        serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line:?}"))
    }

    /// Sends raw bytes (a line without its newline) and reads the answer.
    fn send_raw(&mut self, bytes: &[u8]) -> Value {
        let stdin = self.stdin.as_mut().expect("stdin open");
        stdin.write_all(bytes).expect("write");
        stdin.write_all(b"\n").expect("write");
        stdin.flush().expect("flush");
        self.read()
    }

    fn send(&mut self, line: &str) -> Value {
        self.send_raw(line.as_bytes())
    }

    /// Closes the input and waits: the exit status, the log, and what was left on stdout.
    fn finish(mut self) -> (ExitStatus, String, String) {
        drop(self.stdin.take());
        let status = self.child.wait().expect("wait for imp serve");
        let mut rest = String::new();
        let _ = self.stdout.read_to_string(&mut rest);
        let log = self
            .stderr
            .take()
            .map(|h| h.join().unwrap_or_default())
            .unwrap_or_default();
        (status, log, rest)
    }
}

/// Reads the files a task names.
struct FsFiles;

impl imp_compiler::Files for FsFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// The program of a task file, and its URDF text for a URDF robot.
fn compile(file: &str) -> (Program, Option<String>) {
    let source = std::fs::read_to_string(file).expect("read the task");
    let compiled = imp_compiler::compile(&source, file, &FsFiles);
    assert!(!compiled.has_errors(), "{file} has errors");
    let program = compiled.programs.into_iter().next().expect("a task");
    let urdf = match &program.robot {
        RobotSpec::Urdf { path, .. } => Some(std::fs::read_to_string(path).expect("read URDF")),
        _ => None,
    };
    (program, urdf)
}

fn as_vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// A good state line: the start state of a two-joint arm at time `t`.
fn state(t: f64) -> String {
    json!({"t": t, "q": [0.1071, 1.331], "qd": [0.0, 0.0]}).to_string()
}

/// The reference client: runs `file` through `imp serve` with imp's own plant and
/// world in the loop (the force sensor of `Simulation::step`), for as many steps as
/// `imp run` takes (at most `duration` s), and compares q, q̇ and τ at every step
/// with the trace of `imp_runtime::sim::run`.
fn reference_client_matches_imp_run(file: &str, duration: Option<f64>) {
    let (program, urdf) = compile(file);
    reference_client_matches(file, &program, urdf, duration);
}

/// The ticks of a reference client's run at which the passivity controller acted:
/// the session's (its replies with `passivity_damping`, up to where `imp run` stopped)
/// and `imp run`'s (its summary's `passivity_ticks`).
struct Acted {
    served: u64,
    run: u64,
}

/// [`reference_client_matches_imp_run`] for a program already compiled from `file`
/// (a `.imp` or `.ron` file `imp serve` loads). The client speaks protocol version 2
/// and declares with each state its plant's energy error over the last period
/// (`energy_error`), computed as `Simulation::step` computes the error allowance it
/// hands to its passivity observer: `|(F + F_walls) · δx| + |p · δv|` with the
/// plant's error estimate `(δx, δv)` at the end-point, the commanded force `F` the
/// period was held with and the momentum `p` of the end-point mass and the workpiece.
/// So the session observes as `imp run` does, with the same allowance, and the two
/// agree over the whole run, where the passivity controller acts too.
fn reference_client_matches(
    file: &str,
    program: &Program,
    urdf: Option<String>,
    duration: Option<f64>,
) -> Acted {
    let expected = imp_runtime::sim::run(
        program,
        &RunOptions {
            duration,
            trace: true,
            urdf: urdf.clone(),
            ..RunOptions::default()
        },
    )
    .expect("imp run");
    let endpoint_mass =
        Vector3::from_fn(|i, _| program.endpoint.mass.get(i).copied().unwrap_or(0.0));
    let trace = expected.trace.as_ref().expect("a trace");

    // imp's plant and world, built as the simulator builds them.
    let world = &program.world;
    let dt = world.dt;
    let space = program.space;
    let gravity = match &program.robot {
        RobotSpec::Planar { gravity, .. }
        | RobotSpec::Spherical { gravity, .. }
        | RobotSpec::Urdf { gravity, .. } => Vector3::from(*gravity),
    };
    let workpiece = world.workpiece.as_ref().map_or(0.0, |w| w.mass);
    let arm = build_arm(
        &program.robot,
        Scaling::default(),
        workpiece,
        urdf.as_deref(),
    )
    .expect("plant arm");
    let n = arm.chain.n_joints();
    let mut plant = Plant::new(arm.chain, arm.base, space, &world.start_q, &world.start_qd);
    let mut env = Environment::new(world, dt, space, gravity, None);
    plant
        .choose_substeps(dt, env.max_wall_stiffness())
        .expect("substeps");

    let mut server = Server::start(file, &["--protocol", "2"]);
    assert_eq!(server.hello["protocol"], "imp-serve");
    assert_eq!(server.hello["version"], 2);
    assert_eq!(server.hello["joints"].as_array().map(Vec::len), Some(n));
    assert_eq!(server.hello["dt"].as_f64(), Some(dt));

    let column = |name: &str| trace.column_index(name).expect("a trace column");
    let (q0, qd0, tau0) = (column("q1"), column("qd1"), column("tau1"));
    let (mut x, mut v) = plant.end_point().expect("end-point");
    let mut acceleration = Vector3::zeros();
    let mut worst = 0.0_f64;
    // The replies in which the session's passivity controller acted, before `imp run`
    // stopped.
    let mut acted = 0;
    // The plant's energy error over the last period (none before the first step).
    let mut energy_error: Option<f64> = None;
    let mut changes = Vec::new();
    let mut changes_to: Vec<String> = Vec::new();
    // The task ended (into `done` or `fail`, issue 13 §6) before the run's duration.
    let ended_early = expected.summary.result != TaskResult::Unfinished;
    // The step at which `imp run` stopped: after its last row, or, for a task
    // that ended, at it (the trace's last row is the state the task ended in).
    let stop = if ended_early {
        trace.len() - 1
    } else {
        trace.len()
    };
    for k in 0..=stop {
        let t = k as f64 * dt;
        // The force sensor of `Simulation::step`: walls, noise and the workpiece.
        let noise = env
            .noise
            .as_mut()
            .map_or_else(Vector3::zeros, |noise| noise.sample());
        let mut f_int = env.wall_force(&x, &v) + noise;
        if env.workpiece_mass > 0.0 {
            f_int += -(acceleration - env.gravity) * env.workpiece_mass;
        }
        let mut state = json!({
            "t": t,
            "q": plant.q,
            "qd": plant.qd,
            "f_int": f_int.as_slice()[..space],
        });
        if let Some(error) = energy_error {
            state["energy_error"] = json!(error);
        }
        let reply = server.send(&state.to_string());
        assert!(reply.get("error").is_none(), "{file}: step {k}: {reply}");
        if reply.get("passivity_damping").is_some() && k < stop {
            acted += 1;
        }
        if k == stop {
            // `imp run` stopped here: its last phase ended (the session goes on).
            if ended_early {
                assert_eq!(reply["events"][0]["event"], "done", "{file}: {reply}");
                let failed = expected.summary.result == TaskResult::Failed;
                assert_eq!(
                    reply["events"][0]["result"],
                    if failed { "failed" } else { "done" },
                    "{file}: {reply}"
                );
            }
            break;
        }
        let tau = as_vec(&reply["tau"]);
        let row = trace.row(k);
        for j in 0..n {
            worst = worst
                .max((row[q0 + j] - plant.q[j]).abs())
                .max((row[qd0 + j] - plant.qd[j]).abs())
                .max((row[tau0 + j] - tau[j]).abs());
        }
        // The commanded force this period is held with (the reply's `f`).
        let mut force = Vector3::zeros();
        for (i, value) in as_vec(&reply["f"]).iter().enumerate() {
            force[i] = *value;
        }
        for event in reply["events"].as_array().expect("events") {
            changes.push((event["event"].clone(), event["t"].as_f64().expect("t")));
            if event["event"] == "phase" {
                changes_to.push(event["to"].as_str().unwrap_or("").to_string());
            }
        }
        plant.step(dt, &tau, &env, noise).expect("plant step");
        let (x_next, v_next) = plant.end_point().expect("end-point");
        let (dx, dv) = plant.error_estimate().expect("error estimate");
        let momentum = v_next.component_mul(&endpoint_mass) + v_next * env.workpiece_mass;
        let walls = env.wall_force(&x_next, &v_next);
        energy_error = Some((force + walls).dot(&dx).abs() + momentum.dot(&dv).abs());
        acceleration = (v_next - v) / dt;
        (x, v) = (x_next, v_next);
    }
    let run_acted: u64 = expected
        .summary
        .phases
        .iter()
        .map(|p| p.passivity_ticks)
        .sum();
    eprintln!(
        "{file}: largest difference from `imp run` {worst:e}; the passivity controller acted in {acted} served ticks, {run_acted} of `imp run`"
    );
    assert!(
        worst <= 1e-9,
        "{file}: served trajectory differs from `imp run` by {worst:e}"
    );
    assert_eq!(
        acted, run_acted,
        "{file}: ticks the passivity controller acted"
    );

    // The phases began when `imp run` began them, to the bit.
    let phases = &expected.summary.phases;
    let starts: Vec<f64> = changes
        .iter()
        .filter(|(kind, _)| kind == "phase")
        .map(|(_, t)| *t)
        .collect();
    // The phases the supervisor entered, in the order it entered them.
    let mut entered: Vec<&PhaseSummary> = phases
        .iter()
        .filter(|p| p.ended_by != PhaseEnd::NotEntered)
        .collect();
    entered.sort_by(|a, b| a.start.total_cmp(&b.start));
    let expected_starts: Vec<f64> = entered.iter().skip(1).map(|p| p.start).collect();
    assert_eq!(starts, expected_starts, "{file}: phase changes");
    let targets: Vec<String> = changes_to.iter().map(|t| t.to_string()).collect();
    let expected_targets: Vec<String> = entered.iter().skip(1).map(|p| p.name.clone()).collect();
    assert_eq!(
        targets, expected_targets,
        "{file}: the phases the supervisor went to"
    );
    let (status, log, rest) = server.finish();
    assert!(status.success(), "{file}: {status}\n{log}");
    assert!(rest.is_empty(), "nothing after the last answer: {rest:?}");
    Acted {
        served: acted,
        run: run_acted,
    }
}

#[test]
fn reference_client_reproduces_imp_run_with_walls_workpiece_and_conditions() {
    reference_client_matches_imp_run("examples/bearing_insertion.imp", None);
}

#[test]
fn reference_client_reproduces_imp_run_through_a_timeout_into_fail() {
    reference_client_matches_imp_run("tests/run/timeout_fail.imp", None);
}

#[test]
fn reference_client_reproduces_imp_run_across_four_phases() {
    reference_client_matches_imp_run("tests/run/phases.imp", None);
}

#[test]
fn reference_client_reproduces_imp_run_with_noise() {
    reference_client_matches_imp_run("tests/run/noise_seeded.imp", None);
}

#[test]
fn reference_client_reproduces_imp_run_with_a_moving_invader() {
    reference_client_matches_imp_run("examples/moving_invader.imp", Some(2.0));
}

#[test]
fn reference_client_reproduces_imp_run_on_a_redundant_arm() {
    reference_client_matches_imp_run("examples/redundant_arm.imp", Some(1.0));
}

#[test]
fn reference_client_reproduces_imp_run_on_a_urdf_panda() {
    reference_client_matches_imp_run("examples/panda_reach.imp", Some(0.5));
}

/// Sends `bad` between two good lines and checks the error line and that the
/// server goes on; returns the error line.
fn refused(bad: &[u8], code: &str) -> Value {
    let mut server = Server::start("examples/bearing_insertion.imp", &[]);
    let good = server.send(&state(0.0));
    let held = as_vec(&good["tau"]);
    let error = server.send_raw(bad);
    assert_eq!(
        error["error"],
        code,
        "{}: {error}",
        String::from_utf8_lossy(bad)
    );
    assert_eq!(error["line"], 2, "the input line number: {error}");
    assert!(
        error["message"].as_str().is_some_and(|m| !m.is_empty()),
        "{error}"
    );
    assert_eq!(as_vec(&error["tau"]), held, "the last good torque is held");
    let next = server.send(&state(0.001));
    assert!(
        next.get("tau").is_some() && next.get("error").is_none(),
        "{next}"
    );
    let (status, log, _) = server.finish();
    assert!(status.success(), "{status}\n{log}");
    assert!(log.contains(&format!("line 2: {code}")), "logged: {log}");
    error
}

#[test]
fn a_line_that_is_not_json_is_e1101() {
    refused(b"{\"t\": 0.001, \"q\": [0.1, 1.3", "E1101");
    refused(b"hello", "E1101");
}

#[test]
fn a_missing_unknown_repeated_or_mistyped_field_is_e1101() {
    refused(br#"{"t": 0.001, "q": [0.1, 1.3]}"#, "E1101");
    refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [0, 0], "qdd": [0, 0]}"#,
        "E1101",
    );
    refused(
        br#"{"t": 0.001, "t": 0.002, "q": [0.1, 1.3], "qd": [0, 0]}"#,
        "E1101",
    );
    refused(br#"{"t": "now", "q": [0.1, 1.3], "qd": [0, 0]}"#, "E1101");
    refused(br#"[0.001, [0.1, 1.3], [0, 0]]"#, "E1101");
}

#[test]
fn an_empty_line_bad_utf8_and_an_overlong_line_are_e1101() {
    refused(b"", "E1101");
    refused(
        b"{\"t\": 0.001, \"q\": [0.1, 1.3], \"qd\": [0, \xff]}",
        "E1101",
    );
    let long = vec![b' '; (1 << 20) + 10];
    let e = refused(&long, "E1101");
    assert!(e["message"].as_str().is_some_and(|m| m.contains("longer")));
}

#[test]
fn a_vector_of_the_wrong_length_is_e1102() {
    refused(br#"{"t": 0.001, "q": [0.1], "qd": [0, 0]}"#, "E1102");
    refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [0, 0, 0]}"#,
        "E1102",
    );
    let e = refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [0, 0], "f_int": [1, 2, 3]}"#,
        "E1102",
    );
    assert!(e["message"].as_str().is_some_and(|m| m.contains("f_int")));
}

#[test]
fn nan_and_infinite_values_are_e1103() {
    let e = refused(br#"{"t": 0.001, "q": [0.1, NaN], "qd": [0, 0]}"#, "E1103");
    assert!(
        e["message"].as_str().is_some_and(|m| m.contains("q[1]")),
        "{e}"
    );
    refused(
        br#"{"t": Infinity, "q": [0.1, 1.3], "qd": [0, 0]}"#,
        "E1103",
    );
    refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [-Infinity, 0]}"#,
        "E1103",
    );
    refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [0, 1e999]}"#,
        "E1103",
    );
    refused(
        br#"{"t": 0.001, "q": [0.1, 1.3], "qd": [0, 0], "f_int": [0, NaN]}"#,
        "E1103",
    );
}

#[test]
fn time_running_backwards_is_e1104_and_a_repeated_time_is_not() {
    refused(br#"{"t": -0.001, "q": [0.1, 1.3], "qd": [0, 0]}"#, "E1104");
    let mut server = Server::start("examples/bearing_insertion.imp", &[]);
    let a = server.send(&state(0.5));
    let b = server.send(&state(0.5));
    assert_eq!(a["tau"], b["tau"], "the same state at the same time");
    server.finish();
}

#[test]
fn before_the_first_good_state_the_held_torque_is_zero() {
    let mut server = Server::start("examples/bearing_insertion.imp", &[]);
    let e = server.send("{}");
    assert_eq!(e["error"], "E1101");
    assert_eq!(e["line"], 1);
    assert_eq!(as_vec(&e["tau"]), vec![0.0, 0.0]);
    server.finish();
}

#[test]
fn many_refused_lines_in_a_row_do_not_stop_the_server() {
    let mut server = Server::start("examples/bearing_insertion.imp", &[]);
    for (i, bad) in ["x", "{}", r#"{"t": NaN, "q": [], "qd": []}"#, "[]"]
        .iter()
        .cycle()
        .take(200)
        .enumerate()
    {
        let e = server.send(bad);
        assert_eq!(e["line"], i + 1);
    }
    assert!(server.send(&state(0.0)).get("tau").is_some());
    let (status, log, _) = server.finish();
    assert!(status.success());
    assert!(log.contains("201 lines (200 refused)"), "{log}");
}

#[test]
fn the_hello_describes_the_task_and_stdout_carries_only_the_protocol() {
    let mut server = Server::start("tests/run/phases.imp", &["--dt", "0.002"]);
    let hello = server.hello.clone();
    assert_eq!(hello["protocol"], "imp-serve");
    assert_eq!(hello["version"], 1);
    assert_eq!(hello["task"], "press");
    assert_eq!(hello["joints"], json!(["joint1", "joint2"]));
    assert_eq!(hello["dt"], 0.002);
    assert_eq!(hello["space"], 2);
    assert_eq!(hello["phases"], json!(["wait", "approach", "push", "hold"]));
    assert_eq!(hello["force_sensing"], true);
    let reply = server.send(&state(0.0));
    for key in ["tau", "phase", "x", "f", "saturated", "events"] {
        assert!(reply.get(key).is_some(), "`{key}` in {reply}");
    }
    assert_eq!(reply["phase"], "wait");
    assert_eq!(reply["x"].as_array().map(Vec::len), Some(2));
    // A last line without a newline is answered too.
    let stdin = server.stdin.as_mut().expect("stdin");
    stdin.write_all(state(0.001).as_bytes()).expect("write");
    drop(server.stdin.take());
    let last = server.read();
    assert!(last.get("tau").is_some(), "{last}");
    let (status, _, rest) = server.finish();
    assert!(status.success());
    assert!(rest.is_empty());
}

#[test]
fn end_of_input_before_any_state_exits_zero() {
    let server = Server::start("examples/bearing_insertion.imp", &[]);
    let (status, log, rest) = server.finish();
    assert!(status.success(), "{log}");
    assert!(rest.is_empty());
    assert!(log.contains("end of input after 0 lines"), "{log}");
}

/// The counts serve prints agree with their nouns: one line, one refused.
#[test]
fn the_counts_in_the_log_agree_with_their_nouns() {
    let mut server = Server::start("examples/bearing_insertion.imp", &[]);
    assert!(server.send("nonsense").get("error").is_some());
    let (status, log, _) = server.finish();
    assert!(status.success(), "{log}");
    assert!(log.contains("2 joints, 2 task coordinates"), "{log}");
    assert!(
        log.contains("end of input after 1 line (1 refused)\n"),
        "{log}"
    );
}

#[test]
fn a_bad_program_or_flag_stops_before_the_hello() {
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["serve", "examples/bearing_insertion.imp", "--dt", "-1"])
        .stdin(Stdio::null())
        .output()
        .expect("run imp serve");
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["serve", "no/such/file.imp"])
        .stdin(Stdio::null())
        .output()
        .expect("run imp serve");
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
}

/// Two phases of 0.1 s each.
const TWO_PHASES: &str = "
robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
}

endpoint {
    mass 2 kg
}

task two {
    damper air 30 N*s/m
    phase first for 0.1 s {
        valley here at (0.55 m, 0.45 m) stiffness 300 N/m
    }
    phase second for 0.1 s {
        valley there at (0.50 m, 0.40 m) stiffness 300 N/m
    }
}

world {
    start q (6.14 deg, 76.26 deg)
}
";

#[test]
fn after_the_last_phase_ends_its_fields_stay_commanded() {
    let compiled = imp_compiler::compile(TWO_PHASES, "two.imp", &FsFiles);
    assert!(!compiled.has_errors(), "{:?}", compiled.diags);
    let program = compiled.programs.into_iter().next().expect("a task");
    let mut session = Session::new(&program, None, None).expect("a session");
    let (q, qd) = (program.world.start_q.clone(), vec![0.0; 2]);
    let mut events = Vec::new();
    let mut last_tau = Vec::new();
    for k in 0..=300 {
        let out = session
            .tick(10.0 + k as f64 * 1e-3, &q, &qd, None)
            .expect("a tick");
        events.extend(out.events().iter().map(|e| (k, *e)));
        last_tau = out.tau().to_vec();
    }
    // Time is the client's: the first tick (t = 10 s) starts the first phase.
    assert!(
        matches!(
            events.as_slice(),
            [
                (
                    100,
                    Event::PhaseChange {
                        from: 0,
                        to: 1,
                        by: PhaseEnd::Duration,
                        ..
                    }
                ),
                (
                    200,
                    Event::Done {
                        phase: 1,
                        by: PhaseEnd::Duration,
                        ..
                    }
                )
            ]
        ),
        "{events:?}"
    );
    assert!(session.is_done());
    assert_eq!(session.phase(), 1);
    assert!(
        last_tau.iter().any(|t| t.abs() > 1e-3),
        "the second valley still pulls: {last_tau:?}"
    );
}

#[test]
fn a_session_tick_allocates_nothing() {
    for file in [
        "examples/bearing_insertion.imp",
        "examples/moving_invader.imp",
        "examples/redundant_arm.imp",
        "examples/panda_reach.imp",
        "examples/panda_insert.imp",
        "examples/planar_end_angle.imp",
    ] {
        let (program, urdf) = compile(file);
        let mut session = Session::new(&program, urdf.as_deref(), None).expect("a session");
        let q = program.world.start_q.clone();
        let qd = vec![0.01; q.len()];
        let f = vec![0.5; program.space];
        // With orientation and force sensing, the interface torque too (version 2).
        let torque = vec![0.05; session.rotational()];
        let tau_int = (session.force_sensing() && !torque.is_empty()).then_some(torque.as_slice());
        let _ = session.tick_with_interface_torque(0.0, &q, &qd, Some(&f), tau_int);
        ARMED.with(|a| a.set(true));
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        for k in 1..2000 {
            let out =
                session.tick_with_interface_torque(k as f64 * 1e-3, &q, &qd, Some(&f), tau_int);
            if let Ok(out) = out {
                let _ = (out.torque(), out.orientation(), out.angle_errors());
            }
        }
        let _ = session.tick_with_interface_torque(3.0, &q, &qd, None, Some(&[0.0; 2]));
        // Refused states allocate nothing either.
        let _ = session.tick(0.0, &q, &qd, None);
        let _ = session.tick(f64::NAN, &q, &qd, None);
        let _ = session.tick(3.0, &q[1..], &qd, None);
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        ARMED.with(|a| a.set(false));
        assert_eq!(after - before, 0, "{file}: allocations during ticks");
    }
}

/// An example of a doc: the arguments of `imp serve` and the exchange, `>` for
/// a line sent and `<` for a line received.
type Example = (Vec<String>, Vec<(char, String)>);

/// The ```text blocks of a markdown text that start with `$ imp serve`.
fn serve_examples(markdown: &str) -> Vec<Example> {
    let mut examples = Vec::new();
    let mut rest = markdown;
    while let Some(start) = rest.find("```text\n") {
        let body = &rest[start + "```text\n".len()..];
        let Some(end) = body.find("```") else { break };
        let mut lines = body[..end].lines();
        if let Some(args) = lines.next().and_then(|l| l.strip_prefix("$ imp serve ")) {
            let exchange = lines
                .filter_map(|l| {
                    let (side, text) = l.split_at_checked(2)?;
                    let side = side.trim_end().chars().next()?;
                    matches!(side, '>' | '<').then(|| (side, text.to_string()))
                })
                .collect();
            examples.push((
                args.split_whitespace().map(str::to_string).collect(),
                exchange,
            ));
        }
        rest = &body[end + 3..];
    }
    examples
}

#[path = "../runtime/tests/run_helpers.rs"]
mod run_helpers;

/// The redundant 3-link arm stretched at q (−0.7, 0, 0), turning as a whole at 5 m/s
/// at the tip, held by a valley at its start (400 N/m) and an air damper (3 N·s/m)
/// over 0.6 s: one phase, or with `split` two of the same fields, the first `split`
/// s long.
fn fast_passage(split: Option<f64>) -> Program {
    use run_helpers::{damper, phase, program, three_link, valley, world};
    let q0 = [-0.7, 0.0, 0.0];
    let reach = 1.2;
    let mut w = world(&q0, 0.6);
    w.start_qd = vec![5.0 / reach, 0.0, 0.0];
    let tip = [reach * (-0.7f64).cos(), reach * (-0.7f64).sin()];
    let fields = || vec![valley("goal", &tip, 400.0, 0.0), damper("air", 2, 3.0)];
    let phases = match split {
        None => vec![phase("sweep", fields())],
        Some(first) => {
            let mut start = phase("start", fields());
            start.duration = Some(first);
            vec![start, phase("sweep", fields())]
        }
    };
    program(three_link(), 2, 3.0, phases, w)
}

/// `imp serve` runs the passivity observer and controller of `imp run`
/// (runtime/src/controller/passivity.rs) and says when it acted: the redundant 3-link
/// arm turning through its stretched configuration at 5 m/s at the tip (a `.ron`
/// program: the compiler refuses a target at the edge of reach, E0531), closed
/// through `imp serve` with imp's plant, gets replies with `passivity_damping` near
/// the singular configuration and none elsewhere, and the log counts them.
#[test]
fn serve_runs_the_passivity_controller_and_reports_it_in_the_reply() {
    let p = fast_passage(None);
    let file = std::env::temp_dir().join(format!("imp-serve-passivity-{}.ron", std::process::id()));
    std::fs::write(&file, p.to_ron()).expect("write the program");
    let arm = build_arm(&p.robot, Scaling::default(), 0.0, None).expect("plant arm");
    let dt = p.world.dt;
    let mut plant = Plant::new(arm.chain, arm.base, 2, &p.world.start_q, &p.world.start_qd);
    let env = Environment::new(&p.world, dt, 2, Vector3::zeros(), None);
    let mut server = Server::start(file.to_str().expect("utf-8"), &[]);
    let mut acted = Vec::new();
    for k in 0..600 {
        let reply =
            server.send(&json!({"t": k as f64 * dt, "q": plant.q, "qd": plant.qd}).to_string());
        assert!(reply.get("error").is_none(), "step {k}: {reply}");
        if let Some(beta) = reply.get("passivity_damping") {
            let beta = beta.as_f64().expect("a number");
            assert!(beta > 0.0 && beta <= 1.0 / dt, "step {k}: β = {beta}");
            acted.push(k);
        }
        plant
            .step(dt, &as_vec(&reply["tau"]), &env, Vector3::zeros())
            .expect("plant step");
    }
    let (status, log, _) = server.finish();
    let _ = std::fs::remove_file(&file);
    assert!(status.success(), "{status}\n{log}");
    assert!(
        !acted.is_empty(),
        "the passivity controller never acted: {log}"
    );
    // Not at the start, apart from the first reply (since stop 26 the position task
    // predicts the held period at every tick, the first one included): the arm leaves
    // the stretched configuration slowly at first.
    let later: Vec<usize> = acted.iter().copied().filter(|&k| k > 0).collect();
    assert!(
        later.first().is_some_and(|&k| k > 100),
        "acted at steps {acted:?}"
    );
    let replies = if acted.len() == 1 { "reply" } else { "replies" };
    assert!(
        log.contains(&format!(
            "the passivity controller acted in {} {replies} ",
            acted.len()
        )),
        "{log}"
    );
}

/// The served passivity observer and controller are `imp run`'s, act where they act
/// and nowhere else, with the same damping: the reference client (which declares its
/// plant's energy error, as `imp run` hands its own to its observer) closes the loop
/// on the fast passage of `serve_runs_the_passivity_controller_and_reports_it_in_the_reply`,
/// where `imp run`'s controller acts, and the served q, q̇ and τ equal `imp run`'s to
/// 1e-9 at every step, in as many acting ticks. The passage is split into two phases
/// of the same fields (the first 50 ms long), so that the allowance starts over with
/// the second, as `imp run`'s does. A session that observed otherwise than the
/// simulator (another phase, period, allowance or rule) would part from it at the
/// first tick where the controller acts differently (stop 27: breaking the session's
/// observer on purpose, by not handing it the declared allowance, by not starting
/// the allowance over at a phase change, or by observing no phase, fails this test).
#[test]
fn a_session_observes_and_damps_like_the_simulator() {
    let p = fast_passage(Some(0.05));
    let file = std::env::temp_dir().join(format!("imp-serve-observes-{}.ron", std::process::id()));
    std::fs::write(&file, p.to_ron()).expect("write the program");
    let acted = reference_client_matches(file.to_str().expect("utf-8"), &p, None, None);
    let _ = std::fs::remove_file(&file);
    assert!(
        acted.run > 0,
        "imp run's passivity controller acts on this passage"
    );
    assert_eq!(acted.served, acted.run);
}

// ---------------------------------------------------------------------------------
// Protocol version 2 (issue 12 §5): the orientation in the hello and the replies, the
// interface torque in a state.

/// A line's text with every number outside strings replaced by `#`, and the numbers:
/// two lines with the same skeleton have the same fields, in the same order, with the
/// same strings.
fn skeleton(line: &str) -> (String, Vec<f64>) {
    let mut text = String::new();
    let mut numbers = Vec::new();
    let mut chars = line.chars().peekable();
    let mut in_string = false;
    let mut escaped = false;
    while let Some(c) = chars.next() {
        if in_string {
            text.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '-' || c.is_ascii_digit() {
            let mut number = c.to_string();
            while let Some(d) = chars.next_if(|d| d.is_ascii_digit() || ".eE+-".contains(*d)) {
                number.push(d);
            }
            numbers.push(number.parse().unwrap_or(f64::NAN));
            text.push('#');
        } else {
            in_string = c == '"';
            text.push(c);
        }
    }
    (text, numbers)
}

/// Checks that `got` (a line imp wrote) is `shown` (a doc's line): the same fields in
/// the same order with the same strings, and numbers equal to 1e-9 (relative), so that
/// a change in the last digits of the controller's arithmetic does not fail it and
/// anything else does.
fn assert_same_line(got: &str, shown: &str, context: &str) {
    let (got_text, got_numbers) = skeleton(got);
    let (shown_text, shown_numbers) = skeleton(shown);
    assert_eq!(got_text, shown_text, "{context}: fields\n{got}\n{shown}");
    assert_eq!(got_numbers.len(), shown_numbers.len(), "{context}");
    for (a, b) in got_numbers.iter().zip(&shown_numbers) {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
            "{context}: {a} against the doc's {b}\n{got}\n{shown}"
        );
    }
}

/// Runs every `$ imp serve …` exchange of `doc` and checks imp's output, line by line
/// as written, against the doc's `<` lines (the hello, then one answer per `>` line);
/// returns how many ran.
fn check_doc_exchanges(doc: &str) -> usize {
    let text = std::fs::read_to_string(doc).expect("the doc");
    let examples = serve_examples(&text);
    for (args, exchange) in &examples {
        let sent: Vec<&str> = exchange
            .iter()
            .filter(|(side, _)| *side == '>')
            .map(|(_, line)| line.as_str())
            .collect();
        let shown: Vec<&str> = exchange
            .iter()
            .filter(|(side, _)| *side == '<')
            .map(|(_, line)| line.as_str())
            .collect();
        let got = raw_exchange(
            &args[0],
            &args[1..].iter().map(String::as_str).collect::<Vec<_>>(),
            &sent,
        );
        assert_eq!(got.len(), shown.len(), "{doc} {args:?}: lines");
        for (got, shown) in got.iter().zip(&shown) {
            assert_same_line(got, shown, &format!("{doc} {args:?}"));
        }
    }
    examples.len()
}

#[test]
fn the_exchanges_of_the_protocol_doc_are_what_imp_answers() {
    // Version 1's complete exchange and version 2's.
    assert_eq!(check_doc_exchanges("docs/protocol.md"), 2);
}

/// The raw lines of a session: the hello and one answer per line sent.
fn raw_exchange(file: &str, args: &[&str], lines: &[&str]) -> Vec<String> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_imp"))
        .arg("serve")
        .arg(file)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start imp serve");
    {
        let mut stdin = child.stdin.take().expect("stdin");
        for line in lines {
            writeln!(stdin, "{line}").expect("write");
        }
    }
    let out = child.wait_with_output().expect("imp serve");
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .expect("UTF-8")
        .lines()
        .map(str::to_string)
        .collect()
}

const HELLO_2: &str = r#"{"protocol": "imp-serve", "version": 2}"#;

#[test]
fn version_1_is_unchanged_and_a_client_hello_asks_for_version_2() {
    let states = [state(0.0), state(0.001)];
    let states: Vec<&str> = states.iter().map(String::as_str).collect();
    // A version-1 client gets the same bytes with or without `--protocol 1`: no
    // field of version 2 in the hello or the replies.
    let v1 = raw_exchange("examples/bearing_insertion.imp", &[], &states);
    let pinned = raw_exchange(
        "examples/bearing_insertion.imp",
        &["--protocol", "1"],
        &states,
    );
    assert_eq!(v1, pinned);
    assert_eq!(v1.len(), 3);
    let keys = |line: &str| -> Vec<String> {
        let (text, _) = skeleton(line);
        text.split('"')
            .skip(1)
            .step_by(2)
            .map(str::to_string)
            .collect()
    };
    assert_eq!(
        keys(&v1[0]),
        [
            "protocol",
            "imp-serve",
            "version",
            "task",
            "insert",
            "joints",
            "joint1",
            "joint2",
            "dt",
            "space",
            "phases",
            "approach",
            "seat",
            "force_sensing"
        ]
    );
    assert_eq!(
        keys(&v1[1]),
        ["tau", "phase", "approach", "x", "f", "saturated", "events"]
    );

    // The client's hello, as the first line, is answered with the hello of version 2,
    // the very line `--protocol 2` starts with; then the replies carry version 2.
    let mut asked = vec![HELLO_2];
    asked.extend(&states);
    let v2 = raw_exchange("examples/bearing_insertion.imp", &[], &asked);
    let fixed = raw_exchange(
        "examples/bearing_insertion.imp",
        &["--protocol", "2"],
        &states,
    );
    assert_eq!(v2.len(), 4);
    assert_eq!(v2[0], v1[0], "the first hello is version 1's");
    assert_eq!(v2[1], fixed[0], "the answer to the client's hello");
    assert_eq!(&v2[2..], &fixed[1..]);
    let hello: Value = serde_json::from_str(&v2[1]).expect("JSON");
    assert_eq!(
        (hello["version"].clone(), hello["rotational"].clone()),
        (json!(2), json!(0))
    );
    let reply: Value = serde_json::from_str(&v2[2]).expect("JSON");
    assert_eq!(reply["torque"], json!([]), "no rotational coordinate");
    assert_eq!(reply["orientation_errors"], json!([]));
    // The replies of version 2 are version 1's with fields added after them.
    assert!(
        v2[2].starts_with(v1[1].trim_end_matches("]}")),
        "{}\n{}",
        v2[2],
        v1[1]
    );

    // `--protocol 1` is a version-1 server, as every server before version 2: the
    // client's hello is not a state message (E1101), and the client speaks version 1.
    let old = raw_exchange(
        "examples/bearing_insertion.imp",
        &["--protocol", "1"],
        &asked,
    );
    let refused: Value = serde_json::from_str(&old[1]).expect("JSON");
    assert_eq!(refused["error"], "E1101", "{refused}");
    assert_eq!(&old[2..], &v1[1..]);
    // A version imp does not speak is E1101 too, and the session stays at version 1;
    // so is a hello after the first line.
    let three = raw_exchange(
        "examples/bearing_insertion.imp",
        &[],
        &[
            r#"{"protocol": "imp-serve", "version": 3}"#,
            states[0],
            HELLO_2,
        ],
    );
    let e: Value = serde_json::from_str(&three[1]).expect("JSON");
    assert_eq!(e["error"], "E1101", "{e}");
    assert!(
        e["message"]
            .as_str()
            .is_some_and(|m| m.contains("version 3")),
        "{e}"
    );
    assert_eq!(three[2], v1[1]);
    let late: Value = serde_json::from_str(&three[3]).expect("JSON");
    assert_eq!(late["error"], "E1101", "{late}");
    // `--protocol` takes 1 or 2.
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["serve", "examples/bearing_insertion.imp", "--protocol", "3"])
        .stdin(Stdio::null())
        .output()
        .expect("run imp serve");
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
}

#[test]
fn the_hello_of_version_2_counts_the_rotational_coordinates() {
    for (file, rotational) in [
        ("examples/bearing_insertion.imp", 0),
        ("examples/planar_end_angle.imp", 1),
        ("examples/panda_reach.imp", 0),
        ("examples/panda_insert.imp", 3),
    ] {
        let server = Server::start(file, &["--protocol", "2"]);
        assert_eq!(server.hello["version"], 2, "{file}");
        assert_eq!(server.hello["rotational"], rotational, "{file}");
        let (status, _, _) = server.finish();
        assert!(status.success());
    }
}

/// The Panda holding a pose with linear gains, force sensing on: closed forms for
/// its commanded wrench. Written where the test can point at the URDF.
fn panda_pose_task() -> String {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/robots/panda.urdf");
    let source = format!(
        r#"robot panda = urdf "{urdf}" tip "panda_hand_tcp" {{
    gravity (0, 0, -9.81) m/s^2
}}

endpoint {{
    mass 3 kg
    inertia 0.05 kg*m^2
}}

task hold {{
    valley grasp at (0.5 m, 0 m, 0.3 m) stiffness 400 N/m damping 40 N*s/m orientation rpy(180 deg, 0 deg, 0 deg) rotational stiffness 30 N*m/rad rotational damping 2 N*m*s/rad
    posture ready q (0 deg, -10 deg, 0 deg, -130 deg, 0 deg, 120 deg, 45 deg) stiffness 5 N*m/rad damping 1 N*m*s/rad
}}

world {{
    start q (0 deg, -10 deg, 0 deg, -130 deg, 3 deg, 127 deg, 49 deg)
    sensing force on
}}
"#
    );
    let file = std::env::temp_dir().join(format!("imp-serve-pose-{}.imp", std::process::id()));
    std::fs::write(&file, source).expect("write the task");
    file.to_str().expect("UTF-8").to_string()
}

/// `imp inspect --json` of `file` at `q`, `qd`.
fn inspect(file: &str, q: &[f64], qd: &[f64]) -> Value {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let out = Command::new(env!("CARGO_BIN_EXE_imp"))
        .args(["inspect", file, "--json"])
        .arg(format!("--q={}", list(q)))
        .arg(format!("--qd={}", list(qd)))
        .output()
        .expect("run imp inspect");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn as_matrix(v: &Value) -> nalgebra::DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().expect("rows").iter().map(as_vec).collect();
    nalgebra::DMatrix::from_fn(rows.len(), rows[0].len(), |r, c| rows[r][c])
}

/// Version 2's replies on a pose task against closed forms at the state sent: the
/// orientation is the forward kinematics (`imp inspect`); the commanded wrench is
/// the valley's `F = −k (x − x₀) − b v` and `τ = −k_r sin θ n − b_r ω` (the gradient
/// of `U = k_r (1 − cos θ)`, the scalar-stiffness `2 k_r |ε|²`, with θ n the rotation
/// vector of `R R₀ᵀ`); the angle error is that θ; and a sensed interface torque
/// changes the joint torque by the closed form of eq. (12) with M = diag(m, m, m, I,
/// I, I) for the redundant arm, `Δτ = J_dᵀ W⁻¹ M⁻¹ (0, Δτ_int) − J_ωᵀ Δτ_int` with
/// `W = J_d I(q)⁻¹ J_dᵀ`, so that on the model the end-point's rotation obeys
/// `I ω̇ = τ + τ_int` and its position does not feel it.
#[test]
fn version_2_replies_on_a_pose_task_match_closed_forms() {
    let file = panda_pose_task();
    let q = [0.0, -0.1745, 0.0, -2.2689, 0.0524, 2.2166, 0.8552];
    let qd = [0.05, -0.03, 0.02, 0.04, -0.05, 0.03, 0.1];
    let mut server = Server::start(&file, &["--protocol", "2"]);
    assert_eq!(server.hello["rotational"], 3);
    let send = |server: &mut Server, t: f64, tau_int: Option<[f64; 3]>| {
        let mut line = json!({"t": t, "q": q, "qd": qd});
        if let Some(tau) = tau_int {
            line["tau_int"] = json!(tau);
        }
        let reply = server.send(&line.to_string());
        assert!(reply.get("error").is_none(), "{reply}");
        assert_eq!(reply["saturated"], false, "{reply}");
        assert!(reply.get("passivity_damping").is_none(), "{reply}");
        reply
    };
    let reply = send(&mut server, 0.0, None);
    let truth = inspect(&file, &q, &qd);

    // The orientation is the forward kinematics'.
    let orientation = as_vec(&reply["orientation"]);
    let shown = as_vec(&truth["orientation"]["quaternion"]);
    for (a, b) in orientation.iter().zip(&shown) {
        assert!((a - b).abs() < 1e-12, "{orientation:?} against {shown:?}");
    }
    assert!(orientation[0] >= 0.0);
    let x = nalgebra::Vector3::from_vec(as_vec(&reply["x"]));
    let x_fk = nalgebra::Vector3::from_vec(as_vec(&truth["position"]));
    assert!((x - x_fk).norm() < 1e-12, "{x} against {x_fk}");

    // The commanded force: the linear valley's.
    let qd_v = nalgebra::DVector::from_column_slice(&qd);
    let jacobian = as_matrix(&truth["jacobian"]);
    let angular = as_matrix(&truth["jacobian_angular"]);
    let v = &jacobian * &qd_v;
    let omega = &angular * &qd_v;
    let target = nalgebra::Vector3::new(0.5, 0.0, 0.3);
    let force = -400.0 * (x - target) - 40.0 * nalgebra::Vector3::new(v[0], v[1], v[2]);
    let f = nalgebra::Vector3::from_vec(as_vec(&reply["f"]));
    assert!((f - force).norm() < 1e-9, "{f} against {force}");

    // The commanded torque and the angle error from the rotation matrices:
    // R₀ = rpy(180°, 0, 0) = diag(1, −1, −1).
    let r = as_matrix(&truth["orientation"]["matrix"]);
    let r0 = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, -1.0, -1.0]));
    let error = &r * r0.transpose();
    let skew = (&error - error.transpose()) / 2.0;
    let sin_axis = nalgebra::Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]);
    let theta = ((error.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    let torque = -30.0 * sin_axis - 2.0 * nalgebra::Vector3::new(omega[0], omega[1], omega[2]);
    let got = nalgebra::Vector3::from_vec(as_vec(&reply["torque"]));
    assert!((got - torque).norm() < 1e-9, "{got} against {torque}");
    assert!(theta > 0.05, "a real orientation error: θ = {theta}");
    let errors = reply["orientation_errors"].as_array().expect("an array");
    assert_eq!(errors.len(), 1, "{reply}");
    assert_eq!(errors[0]["valley"], "grasp.orientation");
    let angle = errors[0]["angle"].as_f64().expect("a number");
    assert!((angle - theta).abs() < 1e-9, "{angle} against {theta}");

    // A sensed interface torque, about each world axis in turn.
    let tau0 = nalgebra::DVector::from_vec(as_vec(&reply["tau"]));
    let inertia = as_matrix(&truth["mass_matrix"]);
    let mut task = nalgebra::DMatrix::zeros(6, 7);
    task.rows_mut(0, 3).copy_from(&jacobian);
    task.rows_mut(3, 3).copy_from(&angular);
    let mobility =
        &task * inertia.clone().try_inverse().expect("I(q) invertible") * task.transpose();
    let mobility_inverse = mobility
        .try_inverse()
        .expect("W invertible away from singularities");
    let m = nalgebra::DVector::from_vec(vec![3.0, 3.0, 3.0, 0.05, 0.05, 0.05]);
    for axis in 0..3 {
        let mut tau_int = [0.0; 3];
        tau_int[axis] = 0.5;
        let reply = send(&mut server, 0.001 * (axis + 1) as f64, Some(tau_int));
        let delta = nalgebra::DVector::from_vec(as_vec(&reply["tau"])) - &tau0;
        let mut wrench = nalgebra::DVector::zeros(6);
        wrench[3 + axis] = 0.5;
        let expected = task.transpose() * &mobility_inverse * wrench.component_div(&m)
            - angular.row(axis).transpose() * 0.5;
        assert!(
            (&delta - &expected).norm() < 1e-9 * (1.0 + expected.norm()),
            "axis {axis}: Δτ {delta} against {expected}"
        );
        assert!(
            expected.norm() > 0.1,
            "the torque moves the arm: {expected}"
        );
        // On the model: J_d I⁻¹ (Δτ + J_ωᵀ Δτ_int) = M⁻¹ (0, Δτ_int).
        let accel = &task
            * inertia.clone().try_inverse().expect("I(q)")
            * (&delta + angular.row(axis).transpose() * 0.5);
        let closed = wrench.component_div(&m);
        assert!((&accel - &closed).norm() < 1e-8, "{accel} against {closed}");
        // The commanded wrench does not include the sensed torque.
        assert_eq!(reply["torque"], json!(as_vec(&reply["torque"])));
    }
    // Without `tau_int` the next tick is as the first: the sensed torque is this
    // tick's, never the last one's.
    let again = send(&mut server, 0.004, None);
    let tau = nalgebra::DVector::from_vec(as_vec(&again["tau"]));
    assert!((tau - &tau0).norm() < 1e-12);
    let (status, log, _) = server.finish();
    let _ = std::fs::remove_file(&file);
    assert!(status.success(), "{log}");
}

/// Sends `bad` after a good line in a session of `file` (started with `args`, the
/// client's hello first when `hello`) and checks the code, the held torque and that
/// the next good line gets a reply; returns the error line.
fn refused_in(file: &str, args: &[&str], good: &str, next: &str, bad: &str, code: &str) -> Value {
    let mut server = Server::start(file, args);
    let reply = server.send(good);
    assert!(reply.get("error").is_none(), "{reply}");
    let error = server.send(bad);
    assert_eq!(error["error"], code, "{bad}: {error}");
    assert_eq!(error["line"], 2, "{error}");
    if code != "E1011" {
        assert_eq!(error["tau"], reply["tau"], "the last good torque is held");
    }
    let after = server.send(next);
    assert!(after.get("error").is_none(), "poisoned by {bad}: {after}");
    let (status, log, _) = server.finish();
    assert!(status.success(), "{log}");
    error
}

#[test]
fn hostile_version_2_lines_get_codes_and_the_session_carries_on() {
    let insert = "examples/panda_insert.imp";
    let q = "[0, -0.1745, 0, -2.2689, 0.0524, 2.2166, 0.8552]";
    let qd = "[0, 0, 0, 0, 0, 0, 0]";
    let at = |t: &str, extra: &str| format!(r#"{{"t": {t}, "q": {q}, "qd": {qd}{extra}}}"#);
    let v2 = ["--protocol", "2"];
    for (bad, code) in [
        (r#", "tau_int": [0, NaN, 0]"#, "E1103"),
        (r#", "tau_int": [0, Infinity, 0]"#, "E1103"),
        (r#", "tau_int": [0, 1e999, 0]"#, "E1103"),
        (r#", "tau_int": [0, 0.1]"#, "E1102"),
        (r#", "tau_int": [0, 0.1, 0, 0]"#, "E1102"),
        (r#", "tau_int": 0.1"#, "E1101"),
        (r#", "tau_int": [0, "x", 0]"#, "E1101"),
        (r#", "tau_int": [0, 0, 0], "tau_int": [0, 0, 0]"#, "E1101"),
        (r#", "tau_int": [0, 2e9, 0]"#, "E1011"),
        (r#", "torque": [0, 0, 0]"#, "E1101"),
    ] {
        let e = refused_in(
            insert,
            &v2,
            &at("0", ""),
            &at("0.002", ""),
            &at("0.001", bad),
            code,
        );
        assert!(e["message"].as_str().is_some_and(|m| !m.is_empty()), "{e}");
    }
    // The same field in a version-1 session is unknown (E1101), as it always was.
    let e = refused_in(
        insert,
        &[],
        &at("0", ""),
        &at("0.002", ""),
        &at("0.001", r#", "tau_int": [0, 0, 0.1]"#),
        "E1101",
    );
    assert!(
        e["message"]
            .as_str()
            .is_some_and(|m| m.contains("unknown field `tau_int`")),
        "{e}"
    );
    // A `tau_int` that nothing would read is E1040: force sensing off (panda_down),
    // or no orientation commanded (bearing_insertion).
    let e = refused_in(
        "examples/panda_down.imp",
        &v2,
        &at("0", ""),
        &at("0.002", ""),
        &at("0.001", r#", "tau_int": [0, 0, 0.1]"#),
        "E1040",
    );
    assert!(
        e["message"]
            .as_str()
            .is_some_and(|m| m.contains("force sensing is off")),
        "{e}"
    );
    let e = refused_in(
        "examples/bearing_insertion.imp",
        &v2,
        &state(0.0),
        &state(0.002),
        r#"{"t": 0.001, "q": [0.1071, 1.331], "qd": [0, 0], "tau_int": [0.1]}"#,
        "E1040",
    );
    assert!(
        e["message"]
            .as_str()
            .is_some_and(|m| m.contains("no orientation")),
        "{e}"
    );
}

/// On a planar arm the orientation is the end angle φ = Σ qᵢ about z: the reply's
/// quaternion is ±(cos φ/2, 0, 0, sin φ/2) with w ≥ 0, its torque one value (about z), and the
/// angle error |φ − φ₀| with φ₀ = 90° (examples/planar_end_angle.imp).
#[test]
fn version_2_replies_on_a_planar_arm_give_the_end_angle() {
    let mut server = Server::start("examples/planar_end_angle.imp", &["--protocol", "2"]);
    for (k, q) in [[0.35, 0.52, 1.05], [0.3, 0.4, 0.5], [1.2, 1.0, 1.1]]
        .iter()
        .enumerate()
    {
        let reply =
            server.send(&json!({"t": k as f64 * 1e-3, "q": q, "qd": [0, 0, 0]}).to_string());
        assert!(reply.get("error").is_none(), "{reply}");
        let phi: f64 = q.iter().sum();
        let o = as_vec(&reply["orientation"]);
        // The representative with w ≥ 0 (φ = 3.3 rad is past a half turn).
        let sign = (phi / 2.0).cos().signum();
        let expected = [sign * (phi / 2.0).cos(), 0.0, 0.0, sign * (phi / 2.0).sin()];
        for (a, b) in o.iter().zip(&expected) {
            assert!((a - b).abs() < 1e-12, "{o:?} against {expected:?}");
        }
        assert_eq!(as_vec(&reply["torque"]).len(), 1, "{reply}");
        let angle = reply["orientation_errors"][0]["angle"]
            .as_f64()
            .expect("an angle");
        let wrapped = (phi - std::f64::consts::FRAC_PI_2).abs();
        assert!((angle - wrapped).abs() < 1e-12, "{angle} against {wrapped}");
    }
    let (status, _, _) = server.finish();
    assert!(status.success());
}
