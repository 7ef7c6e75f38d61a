//! Latency of `imp serve`: one round trip through pipes, from the client writing
//! a state line to the client having read the torque line, for a planar arm with
//! walls and force sensing and for a 7-joint URDF Panda; beside it, the same
//! round trip through `cat` (the pipes and the scheduler alone) and the session
//! tick alone (the controller without the protocol).

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use divan::Bencher;
use serde_json::json;

fn main() {
    divan::main();
}

/// Reads the files a task names.
struct FsFiles;

impl imp_compiler::Files for FsFiles {
    fn read(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(path).map_err(|e| e.to_string())
    }
}

/// The start state of the task in `file`, and its task-space dimension.
fn start_state(file: &str) -> (Vec<f64>, usize) {
    let source = std::fs::read_to_string(file).unwrap_or_default();
    let compiled = imp_compiler::compile(&source, file, &FsFiles);
    compiled
        .programs
        .first()
        .map(|p| (p.world.start_q.clone(), p.space))
        .unwrap_or_default()
}

const FILES: [&str; 2] = ["examples/bearing_insertion.imp", "examples/panda_reach.imp"];

#[divan::bench(args = FILES, sample_count = 2000)]
fn round_trip(bencher: Bencher, file: &str) {
    pipe_round_trip(
        bencher,
        file,
        Command::new(env!("CARGO_BIN_EXE_imp")).args(["serve", file]),
    );
}

/// The same lines echoed by `cat`: what the pipes and two wake-ups cost.
#[divan::bench(args = FILES, sample_count = 2000)]
fn round_trip_through_cat(bencher: Bencher, file: &str) {
    pipe_round_trip(bencher, file, &mut Command::new("cat"));
}

/// One controller tick of a session, in process.
#[divan::bench(args = FILES, sample_count = 2000)]
fn session_tick(bencher: Bencher, file: &str) {
    let source = std::fs::read_to_string(file).unwrap_or_default();
    let compiled = imp_compiler::compile(&source, file, &FsFiles);
    let Some(program) = compiled.programs.first() else {
        panic!("no program in {file}");
    };
    let urdf = match &program.robot {
        imp_runtime::program::RobotSpec::Urdf { path, .. } => std::fs::read_to_string(path).ok(),
        _ => None,
    };
    let Ok(mut session) = imp_runtime::session::Session::new(program, urdf.as_deref(), None) else {
        panic!("no session for {file}");
    };
    let q = program.world.start_q.clone();
    let qd = vec![0.0; q.len()];
    let f_int = vec![0.0; program.space];
    let mut k = 0_u64;
    bencher.bench_local(|| {
        k += 1;
        let _ = divan::black_box(session.tick(k as f64 * 1e-3, &q, &qd, Some(&f_int)));
    });
}

/// Writes a state line to `command`'s stdin and reads one line back, per iteration.
fn pipe_round_trip(bencher: Bencher, file: &str, command: &mut Command) {
    let echo = command.get_program() == "cat";
    let (q, space) = start_state(file);
    let qd = vec![0.0; q.len()];
    let f_int = vec![0.0; space];
    let Ok(mut child) = command
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
    else {
        panic!("cannot start imp serve");
    };
    let (Some(mut stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
        panic!("no pipes");
    };
    let mut stdout = BufReader::new(stdout);
    let mut line = String::new();
    if !echo {
        let _ = stdout.read_line(&mut line); // the hello
    }
    let mut out = Vec::with_capacity(512);
    let mut k = 0_u64;
    bencher.bench_local(|| {
        // The client's side of a tick: write the state, wait for the torque.
        k += 1;
        out.clear();
        let state = json!({"t": k as f64 * 1e-3, "q": q, "qd": qd, "f_int": f_int});
        let _ = serde_json::to_writer(&mut out, &state);
        out.push(b'\n');
        let _ = stdin.write_all(&out);
        let _ = stdin.flush();
        line.clear();
        let _ = stdout.read_line(&mut line);
        assert!(echo || line.starts_with("{\"tau\""), "{line}");
    });
    drop(stdin);
    let _ = child.wait();
}
