"""Tests of every function of imp_robot against the `imp` command line and closed forms."""

import csv
import io
import json
import math
import pathlib

import numpy as np
import pytest

import imp_robot as imp
from conftest import ROOT, run_imp

BAD = """robot r = planar {
    link a length 1 kg
}
task t {
    valley v at (1 m, 0 m) stifness 10 N/m
}
"""


def test_check_reports_what_the_cli_reports(imp_bin, tmp_path):
    path = tmp_path / "bad.imp"
    path.write_text(BAD)
    diags = imp.check(path)
    cli = run_imp(imp_bin, "check", "--message-format", "json", str(path), check=False)
    assert cli.returncode == 1
    expected = [json.loads(line) for line in cli.stdout.splitlines()]
    assert diags == expected
    assert len(diags) >= 2
    assert {d["severity"] for d in diags} == {"error"}
    assert all(d["code"].startswith("E") for d in diags)


def test_check_of_a_clean_file_is_empty():
    assert imp.check("examples/tolerance_gains.imp") == []
    assert imp.check(pathlib.Path("examples/target_and_obstacle.imp")) == []
    # The README's main example is clean too.
    assert imp.check("examples/bearing_insertion.imp") == []


def test_check_takes_source_text():
    diags = imp.check(BAD)
    assert [d["file"] for d in diags] == ["<string>"] * len(diags)
    assert diags[0]["line"] == 2


def test_compile_errors_carry_every_diagnostic_and_render_like_the_cli(imp_bin, tmp_path):
    path = tmp_path / "bad.imp"
    path.write_text(BAD)
    with pytest.raises(imp.CompileError) as caught:
        imp.compile(path)
    error = caught.value
    cli = run_imp(imp_bin, "check", str(path), check=False)
    assert str(error) == cli.stderr.rstrip("\n")
    assert [d["code"] for d in error.diagnostics] == [
        d["code"] for d in imp.check(path)
    ]
    assert error.code == error.diagnostics[0]["code"]
    assert isinstance(error, imp.ImpError)


def test_compile_derives_the_tolerance_gains():
    program = imp.compile("examples/tolerance_gains.imp")
    gains = program.gains
    # Appendix III: k = F_tol / X_tol = 10 N / 1 mm, b = sqrt(2 k m) with m = 2 kg.
    assert gains["hold.stiffness"]["value"][0] == pytest.approx(10.0 / 1e-3)
    assert gains["hold.damping"]["value"][0] == pytest.approx(math.sqrt(2 * 1e4 * 2))
    assert gains["hold.stiffness"]["equation"] == "eq. 32"
    assert program.certificates["passive"] is True
    assert program.task == "regulate"
    assert program.phases == ["regulate"]
    assert program.space == 2


def test_to_ron_is_what_imp_compile_writes_and_loads_back(imp_bin, tmp_path):
    program = imp.compile("examples/bearing_insertion.imp")
    out = tmp_path / "b.ron"
    run_imp(imp_bin, "compile", "examples/bearing_insertion.imp", "-o", str(out))
    assert program.to_ron() == out.read_text()
    assert imp.Program.from_ron(program.to_ron()) == program
    assert imp.compile(out) == program
    assert "eq. 32" in program.explain()


def test_from_ron_refuses_with_a_code():
    with pytest.raises(imp.ProgramError) as caught:
        imp.Program.from_ron("(version: 99)")
    assert caught.value.code.startswith("E09")


def test_compile_asks_for_the_task_among_several():
    source = (ROOT / "examples/tolerance_gains.imp").read_text()
    two = source + "\ntask other {\n    valley v at (0.4 m, 0.3 m) stiffness 100 N/m damping 20 N*s/m\n}\n"
    with pytest.raises(ValueError, match="several tasks"):
        imp.compile(two)
    assert imp.compile(two, task="other").task == "other"


def test_run_summary_and_trace_are_imp_runs(imp_bin, tmp_path):
    trace_file = tmp_path / "trace.csv"
    cli = run_imp(
        imp_bin, "run", "examples/bearing_insertion.imp", "--json", "--trace", str(trace_file)
    )
    result = imp.run("examples/bearing_insertion.imp")
    assert result.summary == json.loads(cli.stdout)
    assert result.phases == result.summary["phases"]
    rows = list(csv.reader(io.StringIO(trace_file.read_text())))
    assert result.columns == rows[0]
    for j, name in enumerate(rows[0]):
        column = result.trace[name]
        assert column.dtype == np.float64
        assert column.tolist() == [float(r[j]) for r in rows[1:]]


def test_run_options_and_no_trace():
    program = imp.compile("examples/tolerance_gains.imp")
    result = imp.run(program, duration=0.5, dt=0.002, seed=3, trace=False)
    assert result.summary["duration"] == pytest.approx(0.5)
    assert result.summary["dt"] == 0.002
    assert result.summary["steps"] == 250
    assert result.trace == {}
    # With a different seed the noise differs, so does the final error.
    other = imp.run(program, duration=0.5, dt=0.002, seed=4, trace=False)
    assert other.phases[0]["valleys"][0]["final_error"] != result.phases[0]["valleys"][0]["final_error"]


def test_to_pandas_has_every_column():
    pandas = pytest.importorskip("pandas")
    result = imp.run("examples/tolerance_gains.imp", duration=0.1)
    frame = result.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == result.columns
    assert np.array_equal(frame["energy"].to_numpy(), result.trace["energy"])


def test_a_diverging_run_raises_its_code():
    # 10 kN/m on 2 kg: omega dt = 70.7 rad/s * 0.1 s, far past the integrator's limit.
    with pytest.raises(imp.DivergedError) as caught:
        imp.run("examples/tolerance_gains.imp", dt=0.1, duration=20)
    # Diverged (E1006), or caught by the controller's checks first (E1010, E1011).
    assert caught.value.code in {"E1006", "E1010", "E1011"}
    assert isinstance(caught.value, imp.RunError)


def test_controller_gives_the_torques_of_imp_run():
    # Without model error, imp's own run is the controller ticked on the plant's
    # states (and sensed forces): replaying them must give its torques to the bit.
    program = imp.compile("examples/bearing_insertion.imp")
    trace = imp.run(program).trace
    controller = imp.Controller(program)
    assert controller.joint_names and controller.dt == program.dt
    changes = []
    n = len(controller.joint_names)
    for i in range(len(trace["t"])):
        q = np.array([trace[f"q{k + 1}"][i] for k in range(n)])
        qd = np.array([trace[f"qd{k + 1}"][i] for k in range(n)])
        # The trace's interface force is what the simulated sensor read.
        f_int = np.array([trace[a][i] for a in ["fx", "fy", "fz"][: program.space]])
        tau = controller.tick(trace["t"][i], q, qd, f_int if controller.force_sensing else None)
        assert tau.tolist() == [trace[f"tau{k + 1}"][i] for k in range(n)], i
        changes.extend(controller.events)
    assert [e["kind"] for e in changes][0] == "phase_change"
    assert changes[0]["from"] == program.phases[0]
    assert controller.phase in program.phases
    assert controller.x.shape == (program.space,)


def test_controller_refuses_bad_states_with_codes():
    controller = imp.Controller("examples/tolerance_gains.imp", dt=0.001)
    q = [-0.19478, 1.72945]
    good = controller.tick(0.0, q, [0.0, 0.0])
    cases = [
        ((0.001, [0.0], [0.0, 0.0]), "E1102"),
        ((0.001, [math.nan, 0.0], [0.0, 0.0]), "E1103"),
        ((0.001, q, [0.0, math.inf]), "E1103"),
        ((-1.0, q, [0.0, 0.0]), "E1104"),
        ((0.001, q, [0.0, 0.0], [1.0, 2.0, 3.0]), "E1102"),
    ]
    for args, code in cases:
        with pytest.raises(imp.StateError) as caught:
            controller.tick(*args)
        assert caught.value.code == code
        assert caught.value.help
        # The last good torque stays valid.
        assert controller.tau.tolist() == good.tolist()
    assert controller.saturated is False
    assert controller.done is False


def test_controller_reports_the_pose_as_imp_serve_version_2_does(imp_bin):
    # The Panda insertion holds the hand's orientation with force sensing on: the
    # orientation is the forward kinematics of `imp inspect`, the angle error the
    # geodesic angle to the target rpy(180°, 0, 0) (R₀ = diag(1, −1, −1)), and a sensed
    # interface torque changes the torque, where it is read at all.
    controller = imp.Controller("examples/panda_insert.imp")
    assert controller.rotational == 3
    q = [0.0, -0.1745, 0.0, -2.2689, 0.0524, 2.2166, 0.8552]
    tau = controller.tick(0.0, q, [0.0] * 7)
    cli = json.loads(run_imp(imp_bin, "inspect", "examples/panda_insert.imp", "--q=" + ",".join(map(str, q)), "--json").stdout)
    assert np.allclose(controller.orientation, cli["orientation"]["quaternion"], atol=1e-12)
    r = np.array(cli["orientation"]["matrix"]) @ np.diag([1.0, -1.0, -1.0])
    theta = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
    assert controller.orientation_errors == pytest.approx({"peg.orientation": theta}, abs=1e-9)
    assert controller.torque.shape == (3,)
    sensed = controller.tick(0.001, q, [0.0] * 7, tau_int=[0.0, 0.0, 0.5])
    assert np.linalg.norm(sensed - tau) > 0.01
    # The Panda reach of panda_down senses no force: its tau_int is refused (E1040).
    reach = imp.Controller("examples/panda_down.imp")
    with pytest.raises(imp.StateError) as caught:
        reach.tick(0.0, q, [0.0] * 7, tau_int=[0.0, 0.0, 0.5])
    assert caught.value.code == "E1040"


def test_controller_reports_the_end_of_the_last_phase():
    source = (ROOT / "examples/tolerance_gains.imp").read_text()
    program = imp.compile(source.replace(
        "    valley hold at (0.50 m, 0.30 m) tolerance (force 10 N, position 1 mm)",
        "    phase only for 5 ms {\n        valley hold at (0.50 m, 0.30 m) stiffness 100 N/m\n    }",
    ))
    controller = imp.Controller(program)
    events = []
    for i in range(10):
        controller.tick(i * 0.001, [-0.19478, 1.72945], [0.0, 0.0])
        events.extend(controller.events)
    assert [e["kind"] for e in events] == ["done"]
    assert events[0]["by"] == "duration"
    assert events[0]["t"] == pytest.approx(0.005)
    assert controller.done


@pytest.mark.parametrize(
    "target, args",
    [
        ("examples/redundant_arm.imp", ["--q", "0.3,0.5,-0.4", "--qd", "0.1,-0.2,0.3"]),
        ("examples/panda_reach.imp", ["--q", "0,-0.5,0,-2,0,1.6,0.8"]),
    ],
)
def test_inspect_has_the_keys_and_values_of_imp_inspect(imp_bin, target, args):
    cli = json.loads(run_imp(imp_bin, "inspect", target, *args, "--json").stdout)
    q = [float(v) for v in args[1].split(",")]
    qd = [float(v) for v in args[3].split(",")] if len(args) > 2 else None
    ours = imp.inspect(target, q=q, qd=qd)
    assert set(ours) == set(cli)
    assert ours["joints"] == cli["joints"]
    for key in [
        "position",
        "jacobian",
        "jdot_qd",
        "jacobian_angular",
        "jdot_qd_angular",
        "mass_matrix",
        "coriolis",
        "gravity",
        "mobility",
    ]:
        assert ours[key].tolist() == cli[key], key
    assert ours["orientation"]["quaternion"].tolist() == cli["orientation"]["quaternion"]
    assert ours["orientation"]["matrix"].tolist() == cli["orientation"]["matrix"]
    assert ours["gyration"]["eigenvalues"].tolist() == cli["gyration"]["eigenvalues"]
    assert ours["gyration"]["axes"].tolist() == cli["gyration"]["axes"]


def test_inspect_a_urdf(imp_bin):
    args = ["--urdf", "examples/robots/panda.urdf", "--tip", "panda_hand_tcp", "--q", "0,0,0,-1.5,0,1.5,0"]
    cli = json.loads(run_imp(imp_bin, "inspect", *args, "--json").stdout)
    ours = imp.inspect("examples/robots/panda.urdf", tip="panda_hand_tcp", q=[0, 0, 0, -1.5, 0, 1.5, 0])
    assert ours["position"].tolist() == cli["position"]
    assert ours["mass_matrix"].tolist() == cli["mass_matrix"]
    with pytest.raises(imp.RobotError) as caught:
        imp.inspect("examples/robots/panda.urdf", tip="no_such_link", q=[0] * 7)
    assert caught.value.code.startswith("E08")
    with pytest.raises(ValueError):
        imp.inspect("examples/robots/panda.urdf", q=[0] * 7)


def test_the_start_state_is_the_worlds_in_radians():
    program = imp.compile("examples/tolerance_gains.imp")
    # `start q (-11.16 deg, 99.09 deg)`.
    assert program.start_q == pytest.approx([math.radians(-11.16), math.radians(99.09)])


def test_the_benchmark_loop_ticks_like_tick():
    # `_tick_loop` (python/benches/tick.py) runs the same Session::tick in Rust.
    program = imp.compile("examples/bearing_insertion.imp")
    rng = np.random.default_rng(1)
    n = 40
    t = np.arange(n) * program.dt
    q = np.asarray(program.start_q) + 0.1 * rng.uniform(-1, 1, (n, 2))
    qd = 0.3 * rng.uniform(-1, 1, (n, 2))
    by_python = imp.Controller(program)
    for i in range(n):
        by_python.tick(t[i], q[i], qd[i])
    in_rust = imp.Controller(program)
    elapsed = in_rust._tick_loop(t, q, qd)
    assert isinstance(elapsed, int) and elapsed > 0
    assert in_rust.tau.tolist() == by_python.tau.tolist()
    assert in_rust.phase == by_python.phase
    with pytest.raises(ValueError):
        in_rust._tick_loop(t[:3], q, qd)
    with pytest.raises(imp.StateError):
        imp.Controller(program)._tick_loop(t[::-1].copy(), q, qd)
