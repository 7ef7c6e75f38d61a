"""imp, a task language for robot manipulation, in-process: compile, simulate, control.

Values are SI (m, s, kg, N, rad), world frame. Errors with a diagnostic code raise a
subclass of `ImpError` whose `code` (e.g. ``"E1006"``) `imp explain CODE` explains.
"""

import os
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

SourceOrPath = Union[str, os.PathLike[str]]
"""A `pathlib.Path`, a one-line string ending in `.imp` or `.ron` (a file), or the text of a task file."""

FloatVector = Union[npt.NDArray[np.float64], Sequence[float]]

class ImpError(Exception):
    """Base of every error imp reports with a diagnostic code."""

    code: Optional[str]
    help: Optional[str]
    message: str

class CompileError(ImpError):
    """A task file has errors; `str()` renders every one as `imp check` does."""

    diagnostics: list[dict[str, Any]]

class ProgramError(ImpError):
    """A program (RON) cannot be loaded (E09xx)."""

class RobotError(ImpError):
    """A robot model cannot be built or evaluated (E08xx)."""

class RunError(ImpError):
    """A run cannot be set up or failed while running (E10xx)."""

class DivergedError(RunError):
    """The run became unusable: it diverged (E1006) or met a non-finite torque (E1010) or state (E1011)."""

class StateError(ImpError):
    """A state given to `Controller.tick` was refused (E11xx); the last good torque stays valid."""

class StudyError(ImpError):
    """A study cannot be set up, or partial studies cannot be merged (E13xx)."""

class Program:
    """A compiled task: SI units, every gain derived, with the compiler's certificates."""

    @staticmethod
    def from_ron(text: str) -> "Program":
        """Loads the RON text `imp compile` writes; raises `ProgramError`."""
    def to_ron(self) -> str:
        """The program as RON, exactly as `imp compile` writes it."""
    def to_dict(self) -> dict[str, Any]:
        """The whole program as plain data."""
    def explain(self) -> str:
        """The text of `imp compile --explain`."""
    @property
    def task(self) -> str: ...
    @property
    def space(self) -> int:
        """Task-space coordinates: 2 (x–y) or 3 (x–y–z)."""
    @property
    def phases(self) -> list[str]: ...
    @property
    def dt(self) -> float:
        """The world's control step, s."""
    @property
    def duration(self) -> float:
        """The world's simulated time, s."""
    @property
    def start_q(self) -> list[float]:
        """The world's start joint positions, rad or m, in chain order."""
    @property
    def gains(self) -> dict[str, dict[str, Any]]:
        """Every derived number by `primitive.quantity`: `rule`, `inputs`, `value` (SI), `unit`, `equation`, `overridden_by`."""
    @property
    def certificates(self) -> dict[str, Any]:
        """`passive`, `reasons`, `speed_bounds`, `active_sources`, `hill_peaks`."""

class RunResult:
    """What `run` produced."""

    @property
    def summary(self) -> dict[str, Any]:
        """The summary, as `imp run --json` prints it."""
    @property
    def phases(self) -> list[dict[str, Any]]:
        """Per phase: `name`, `start`, `end`, `ended_by`, `valleys`, `peak_interface_force`, `peak_speed`, …"""
    @property
    def trace(self) -> dict[str, npt.NDArray[np.float64]]:
        """Column name (`t`, `x`, `y`, `vx`, …, `energy`, `q1`…, `qd1`…, `tau1`…) to values, one per step."""
    @property
    def columns(self) -> list[str]: ...
    def to_pandas(self) -> Any:
        """The trace as a `pandas.DataFrame`; raises `ImportError` without pandas."""

class Controller:
    """A program's controller for an external plant, with the semantics of `imp serve`."""

    def __init__(self, program: Union[Program, SourceOrPath], dt: Optional[float] = None) -> None: ...
    def tick(
        self,
        t: float,
        q: FloatVector,
        qd: FloatVector,
        f_int: Optional[FloatVector] = None,
        tau_int: Optional[FloatVector] = None,
    ) -> npt.NDArray[np.float64]:
        """Joint torques (N·m or N) for the measured state at plant time `t` s; raises `StateError`."""
    @property
    def tau(self) -> npt.NDArray[np.float64]:
        """The last good torque."""
    @property
    def phase(self) -> str: ...
    @property
    def phase_index(self) -> int: ...
    @property
    def events(self) -> list[dict[str, Any]]:
        """At most one: `{"kind": "phase_change", "from", "to", "by", "t"}` or `{"kind": "done", "phase", "by", "t"}`."""
    @property
    def saturated(self) -> bool: ...
    @property
    def done(self) -> bool: ...
    @property
    def x(self) -> npt.NDArray[np.float64]:
        """End-point position on the controller's model, m."""
    @property
    def v(self) -> npt.NDArray[np.float64]:
        """End-point velocity, m/s."""
    @property
    def f(self) -> npt.NDArray[np.float64]:
        """Commanded end-point force, N."""
    @property
    def torque(self) -> npt.NDArray[np.float64]:
        """Commanded end-point torque, N·m, world axes (`rotational` values)."""
    @property
    def orientation(self) -> npt.NDArray[np.float64]:
        """End-point orientation on the model, unit quaternion [w, x, y, z], w ≥ 0."""
    @property
    def orientation_errors(self) -> dict[str, float]:
        """Each orientation valley's angle error, rad, by name."""
    @property
    def rotational(self) -> int:
        """Rotational task coordinates: 0, 1 (planar end angle) or 3."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def phases(self) -> list[str]: ...
    @property
    def dt(self) -> float: ...
    @property
    def space(self) -> int: ...
    @property
    def force_sensing(self) -> bool: ...

def check(source_or_path: SourceOrPath) -> list[dict[str, Any]]:
    """Every diagnostic, with the keys of `imp check --message-format json`."""

def compile(source_or_path: SourceOrPath, task: Optional[str] = None) -> Program:
    """Compiles a task file (or loads a `.ron`); raises `CompileError` with every diagnostic."""

def run(
    program: Union[Program, SourceOrPath],
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    seed: Optional[int] = None,
    trace: bool = True,
) -> RunResult:
    """Simulates the task as `imp run` does; raises `DivergedError` or `RunError`."""

def inspect(
    urdf_or_program: Union[Program, SourceOrPath],
    q: Sequence[float],
    qd: Optional[Sequence[float]] = None,
    tip: Optional[str] = None,
    base: Optional[str] = None,
    gravity: Optional[Sequence[float]] = None,
) -> dict[str, Any]:
    """Kinematics and dynamics at a joint state, with the keys of `imp inspect --json`.

    Raises `RobotError` (E08xx), and `ValueError` when a result is not finite.
    """

class Study:
    """The runs of a study (or of one shard) and their report."""

    @property
    def report(self) -> dict[str, Any]:
        """As `imp study --json`: per phase the success rate and quantiles; `worst` with its exact parameters."""
    @property
    def runs(self) -> list[dict[str, Any]]:
        """Every run: `run`, `draws`, `phases`, `failure`."""
    @property
    def shard(self) -> tuple[int, int]: ...
    def to_json(self) -> str:
        """The partial result `merge` and `imp study merge` read."""
    def program(self, run: Optional[int] = None) -> Program:
        """The program run `run` (default: the worst) simulated; `run()` on it gives its numbers."""

def study(
    program: Union[Program, SourceOrPath],
    vary: Union[dict[str, Union[str, tuple[float, float]]], Sequence[tuple[str, Union[str, tuple[float, float]]]], None] = None,
    runs: int = 100,
    seed: int = 0,
    duration: Optional[float] = None,
    dt: Optional[float] = None,
    threads: Optional[int] = None,
    shard: Optional[tuple[int, int]] = None,
) -> Study:
    """Runs a robustness study as `imp study` does; raises `StudyError` (E13xx)."""

def merge(partials: list[Union[Study, str]]) -> dict[str, Any]:
    """The report of the whole study from all its shards (equal to the unsharded report)."""
