//! Every diagnostic the compiler reports, with its stable code.
//!
//! Codes are grouped by phase and never renumbered: E01xx syntax (from
//! imp-grammar), E02xx names, E03xx units, E04xx task structure; W04xx are
//! warnings. E05xx–E07xx are left for the compiler's later checks, E08xx for
//! robot models. Each code has a long explanation in `docs/diagnostics/`.

use imp_grammar::SyntaxError;
use imp_grammar::ast::Span;
use miette::Diagnostic;
use thiserror::Error;

/// A diagnostic from checking one file.
#[derive(Clone, Debug, Error, Diagnostic, PartialEq)]
pub enum Diag {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Syntax(#[from] SyntaxError),

    // ------------------------------------------------------------ E012x limits of the front end
    #[error("`use` of `{name}` nests definitions deeper than {limit}")]
    #[diagnostic(
        code(E0120),
        help(
            "each `def` here uses the next ({chain}); write the innermost primitives out, or define them in fewer levels"
        )
    )]
    UseTooDeep {
        name: String,
        limit: usize,
        chain: String,
        #[label("{limit} definitions are already being expanded here")]
        span: Span,
    },
    #[error(
        "the `use`s of this file write out more than {limit} statements beyond its own {written}"
    )]
    #[diagnostic(
        code(E0121),
        help(
            "a definition that uses another three times holds three copies of it, and every level multiplies again; use fewer levels or fewer copies, or write the primitives out"
        )
    )]
    UsesExpandTooFar {
        limit: usize,
        written: usize,
        name: String,
        #[label("expanding `{name}` here passes the limit")]
        span: Span,
    },
    #[error("`{name}` is both a `let` or parameter and {what}")]
    #[diagnostic(
        code(E0122),
        help(
            "in a field expression `{name}` is {what}, and elsewhere the `let` or parameter: rename the `let` or parameter"
        )
    )]
    StateNameTaken {
        name: String,
        what: &'static str,
        #[label("which one is meant here is not clear")]
        span: Span,
    },
    #[error("`{name}` reads the time `t` in phase `{phase}`, which has no duration")]
    #[diagnostic(
        code(E0123),
        help(
            "a field that changes with time can put energy in (∂U/∂t), and the proofs bound that energy over the phase's duration: give the phase a `for` or an `after` (a task without phases is one phase: write the field in `phase NAME for 10 s {{ … }}`), or write the field without `t`"
        )
    )]
    TimeUnbounded {
        name: String,
        phase: String,
        #[label("`t` is read here")]
        span: Span,
    },
    #[error("the power `{name}` puts in as it changes with the time `t` has no finite bound")]
    #[diagnostic(
        code(E0124),
        help(
            "the proofs bound the energy a field that changes with time puts in over the {time} s its phases last, but {why}: {remedy}"
        )
    )]
    TimePower {
        name: String,
        why: String,
        remedy: &'static str,
        time: String,
        #[label("`t` is read here")]
        span: Span,
    },

    // ------------------------------------------------------------ E02xx names
    #[error("unknown name `{name}`")]
    #[diagnostic(code(E0201), help("{help}"))]
    UnknownName {
        name: String,
        help: String,
        #[label("not defined")]
        span: Span,
    },
    #[error("`{name}` is defined more than once")]
    #[diagnostic(
        code(E0202),
        help("rename one of them; names of {what} must be unique")
    )]
    Duplicate {
        name: String,
        what: &'static str,
        #[label("redefined here")]
        span: Span,
        #[label("first defined here")]
        first: Span,
    },
    #[error("unknown definition `{name}`")]
    #[diagnostic(code(E0203), help("{help}"))]
    UnknownDef {
        name: String,
        help: String,
        #[label("no `def` of this name")]
        span: Span,
    },
    #[error("`{name}` takes {expected} argument{plural}, but {found} {were} given")]
    #[diagnostic(code(E0204), help("the definition is `{signature}`"))]
    Arity {
        name: String,
        expected: usize,
        plural: &'static str,
        found: usize,
        were: &'static str,
        signature: String,
        #[label("{found} argument{found_plural}")]
        span: Span,
        found_plural: &'static str,
    },
    #[error("unknown function `{name}`")]
    #[diagnostic(code(E0205), help("{help}"))]
    UnknownFunction {
        name: String,
        help: String,
        #[label("not a built-in function")]
        span: Span,
    },
    #[error("unknown {what} `{name}`")]
    #[diagnostic(code(E0206), help("{help}"))]
    UnknownReference {
        name: String,
        what: &'static str,
        help: String,
        #[label("no {what} of this name")]
        span: Span,
    },
    #[error("the definition `{name}` uses itself: {cycle}")]
    #[diagnostic(
        code(E0208),
        help(
            "a `def` is expanded where it is used, so it cannot use itself, directly or through other definitions; write the primitives out"
        )
    )]
    RecursiveDef {
        name: String,
        cycle: String,
        #[label("`{name}` is already being expanded here")]
        span: Span,
    },
    #[error("`{name}` cannot be used here")]
    #[diagnostic(code(E0207), help("`{name}` stands for {what}; {where_allowed}"))]
    ContextVariable {
        name: String,
        /// "the end-point's position along x", "the time since the phase began".
        what: String,
        where_allowed: &'static str,
        #[label("{what} is not available here")]
        span: Span,
    },

    // ------------------------------------------------------------ E03xx units
    #[error("`{slot}` needs {expected}, found {found}")]
    #[diagnostic(code(E0301), help("{help}"))]
    DimensionMismatch {
        slot: String,
        expected: String,
        found: String,
        help: String,
        #[label("this is {found}")]
        span: Span,
    },
    #[error("`{slot}` needs {expected}, found a plain number")]
    #[diagnostic(code(E0302), help("add a unit: `{suggestion}`"))]
    MissingUnit {
        slot: String,
        expected: String,
        suggestion: String,
        #[label("no unit")]
        span: Span,
    },
    #[error("unknown unit `{word}`")]
    #[diagnostic(code(E0303), help("{help}"))]
    UnknownUnit {
        word: String,
        help: String,
        #[label("not a unit")]
        span: Span,
    },
    #[error("cannot {verb} {lhs} and {rhs}")]
    #[diagnostic(
        code(E0304),
        help("both operands of `{op}` must have the same dimension; convert one of them")
    )]
    IncompatibleOperands {
        verb: &'static str,
        op: &'static str,
        lhs: String,
        rhs: String,
        #[label("{lhs}")]
        lhs_span: Span,
        #[label("{rhs}")]
        rhs_span: Span,
    },
    #[error("invalid exponent: {reason}")]
    #[diagnostic(
        code(E0305),
        help(
            "an exponent is a constant plain number; a quantity with a dimension can only be raised to a whole number"
        )
    )]
    BadExponent {
        reason: String,
        #[label("{reason}")]
        span: Span,
    },
    #[error("`{func}` needs {expected}, found {found}")]
    #[diagnostic(code(E0306), help("{help}"))]
    FunctionArgument {
        func: String,
        expected: String,
        found: String,
        help: String,
        #[label("this is {found}")]
        span: Span,
    },
    #[error("the square root of {found} has no dimension")]
    #[diagnostic(
        code(E0307),
        help(
            "every exponent of the dimension under `sqrt` must be even, as in `sqrt(2 * k * m)` with k in N/m and m in kg"
        )
    )]
    OddRoot {
        found: String,
        #[label("this is {found}")]
        span: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0308), help("{help}"))]
    ShapeMismatch {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },

    // ------------------------------------------------------------ E04xx structure
    #[error("unknown statement `{head}` in {context}")]
    #[diagnostic(code(E0401), help("{help}"))]
    UnknownStatement {
        head: String,
        context: String,
        help: String,
        #[label("not allowed here")]
        span: Span,
    },
    #[error("unknown property `{name}` for `{head}`")]
    #[diagnostic(code(E0402), help("{help}"))]
    UnknownProperty {
        name: String,
        head: String,
        help: String,
        #[label("not a property of `{head}`")]
        span: Span,
    },
    #[error("`{head}` needs {missing}")]
    #[diagnostic(code(E0403), help("{help}"))]
    MissingProperty {
        head: String,
        missing: String,
        help: String,
        #[label("needs {missing}")]
        span: Span,
    },
    #[error("`{name}` is given more than once")]
    #[diagnostic(code(E0404), help("remove one of them"))]
    RepeatedProperty {
        name: String,
        #[label("given again here")]
        span: Span,
        #[label("first given here")]
        first: Span,
    },
    #[error("`{head}` needs a name")]
    #[diagnostic(
        code(E0405),
        help("name it, e.g. `{head} {example} …`; names appear in diagnostics, traces and plots")
    )]
    MissingName {
        head: String,
        example: &'static str,
        #[label("name missing after `{head}`")]
        span: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0406), help("{help}"))]
    ValueArity {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("`{slot}` needs {expected}, found {found}")]
    #[diagnostic(code(E0407), help("{help}"))]
    WrongKind {
        slot: String,
        expected: String,
        found: String,
        help: String,
        #[label("this is {found}")]
        span: Span,
    },
    #[error("`{a}` and `{b}` cannot both be given")]
    #[diagnostic(code(E0408), help("{help}"))]
    Conflict {
        a: String,
        b: String,
        help: String,
        #[label("`{b}` here")]
        span: Span,
        #[label("`{a}` here")]
        first: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0409), help("{help}"))]
    MissingItem {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("more than one `{item}`")]
    #[diagnostic(code(E0410), help("a file has at most one `{item}`; merge them"))]
    RepeatedItem {
        item: &'static str,
        #[label("another `{item}`")]
        span: Span,
        #[label("first `{item}` here")]
        first: Span,
    },
    #[error("phase `{name}` never ends, but phase `{next}` follows it")]
    #[diagnostic(
        code(E0411),
        help(
            "give it a duration (`phase {name} for 2 s`) or a condition (`until reached within 1 mm`); only the last phase may run to the end"
        )
    )]
    EndlessPhase {
        name: String,
        next: String,
        #[label("no `for` or `until`")]
        span: Span,
    },
    #[error("`{slot}` needs {expected} component{plural}, found {found}")]
    #[diagnostic(code(E0412), help("{help}"))]
    ComponentCount {
        slot: String,
        expected: usize,
        plural: &'static str,
        found: usize,
        help: String,
        #[label("{found} component{found_plural}")]
        span: Span,
        found_plural: &'static str,
    },
    #[error("`reached` needs a valley to reach, but phase `{phase}` has none")]
    #[diagnostic(
        code(E0413),
        help(
            "add a valley to the phase or the task, or name one: `until reached seat within 1 mm`"
        )
    )]
    NothingToReach {
        phase: String,
        #[label("no valley in scope")]
        span: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0414), help("{help}"))]
    OutOfRange {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },

    #[error("{what} would not be used: {why}")]
    #[diagnostic(
        code(E0415),
        help(
            "remove it; a rotational inertia turns the end-point's orientation, which only a valley with an `orientation` commands (the end-point's translational `mass` and the workpiece's `mass` are used)"
        )
    )]
    NoOrientation {
        what: String,
        why: String,
        #[label("would be ignored")]
        span: Span,
    },

    #[error("`{slot}` cannot be compiled into an expression the controller evaluates")]
    #[diagnostic(
        code(E0416),
        help(
            "a field is compiled per task-space component: write it with scalars and vectors (no matrices), `+ - * /`, powers with a constant exponent and the functions `sqrt`, `abs`, `sin`, `cos`, `tan`, `exp`, `ln`, `min`, `max`, `atan2`, `norm`, `dot`"
        )
    )]
    NotCompilable {
        slot: String,
        #[label("not compilable")]
        span: Span,
    },
    #[error(
        "the potential of `{name}` cannot be differentiated: `abs`, `min` and `max` have kinks"
    )]
    #[diagnostic(
        code(E0417),
        help(
            "a spring's force is the negative gradient of its potential; smooth the kink (`sqrt(x^2 + (1 mm)^2)` for `abs(x)`), or write the force itself with `field NAME force …`"
        )
    )]
    NotDifferentiable {
        name: String,
        #[label("not differentiable")]
        span: Span,
    },

    #[error("`{word}` does not fit a {path} path: {why}")]
    #[diagnostic(code(E0418), help("{help}"))]
    PathTiming {
        word: &'static str,
        path: &'static str,
        why: &'static str,
        help: String,
        #[label("on a {path}")]
        span: Span,
    },

    // ------------------------------------------------------------ E05xx physics
    #[error(
        "the {what} of `{name}` is not symmetric: {sym}[{i}][{j}] = {ij} but {sym}[{j}][{i}] = {ji}"
    )]
    #[diagnostic(
        code(E0501),
        help(
            "a {what} matrix must equal its transpose: a stiffness that does not has curl and can pump energy into the end-point (the elastic field must be curl-free, eq. 8), and the antisymmetric part of a damping does no dissipation; make {sym}[{i}][{j}] and {sym}[{j}][{i}] equal"
        )
    )]
    NotSymmetric {
        name: String,
        what: String,
        i: usize,
        j: usize,
        ij: String,
        ji: String,
        /// `K` for a stiffness, `D` for a damping.
        sym: &'static str,
        #[label("{sym}[{i}][{j}] ≠ {sym}[{j}][{i}]")]
        span: Span,
    },
    #[error("the force field `{name}` is not curl-free: {component} = {curl} at {point}")]
    #[diagnostic(
        code(E0502),
        help(
            "a field with curl is not the gradient of any potential: moving the end-point around a loop gains energy, so the task is not passive; write the field as a potential (`spring NAME potential U`), whose force is curl-free by construction"
        )
    )]
    Curl {
        name: String,
        component: String,
        curl: String,
        point: String,
        #[label("this field has curl {curl} at {point}")]
        span: Span,
    },
    #[error(
        "the damper `{name}` is not positive semidefinite: eigenvalue {eigenvalue} along {direction}"
    )]
    #[diagnostic(
        code(E0503),
        help(
            "a damper with a negative eigenvalue pushes the end-point along its motion in that direction and injects energy; every eigenvalue of the damping must be ≥ 0"
        )
    )]
    NotSemidefinite {
        name: String,
        eigenvalue: String,
        direction: String,
        #[label("negative along {direction}")]
        span: Span,
    },
    #[error("the damper `{name}` injects energy: at v = {velocity}, v · F = {power} > 0")]
    #[diagnostic(
        code(E0504),
        help(
            "a dissipative field must satisfy v · F(v) ≤ 0 for every velocity; check the sign of the force (it should oppose v)"
        )
    )]
    ActiveDamper {
        name: String,
        velocity: String,
        power: String,
        #[label("positive power at {velocity}")]
        span: Span,
    },
    #[error(
        "the stiffness of `{name}` is not positive definite: eigenvalue {eigenvalue} along {direction}"
    )]
    #[diagnostic(
        code(E0505),
        help(
            "a valley's bottom must be a minimum in every direction it holds: every eigenvalue of its stiffness must be >= 0 (a zero one is a free direction, see `free`), and at least one > 0"
        )
    )]
    NotPositiveDefinite {
        name: String,
        eigenvalue: String,
        direction: String,
        #[label("not positive along {direction}")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the fields can push with up to {bound} N, above the limit of {limit} N"
    )]
    #[diagnostic(
        code(E0530),
        help(
            "`{dominant}` alone can push with {contribution} N somewhere in the workspace; bound a valley's force with `bound`, lower its stiffness or a hill's height, or declare a smaller `workspace` (the limit is proved over every point of it)"
        )
    )]
    ForceLimit {
        phase: String,
        bound: String,
        limit: String,
        dominant: String,
        contribution: String,
        #[label("contributes up to {contribution} N")]
        span: Span,
        #[label("the fields can exceed this")]
        limit_span: Span,
    },
    /// A proved speed bound above the declared limit, linear (E0506) or angular
    /// (E0562): one diagnostic, see [`SpeedAboveLimit`].
    #[error(transparent)]
    #[diagnostic(transparent)]
    SpeedLimit(SpeedAboveLimit),
    #[error("in phase `{phase}` the speed limit of {limit} m/s cannot be proved: {why}")]
    #[diagnostic(code(E0506), help("{help}"))]
    SpeedUnprovable {
        phase: String,
        limit: String,
        why: String,
        help: String,
        #[label("not provable in phase `{phase}`")]
        span: Span,
    },
    #[error(
        "the target of `{name}` at {point} is {what}: {distance} m from {center}, the limit is {limit} m"
    )]
    #[diagnostic(
        code(E0507),
        help("move the target within the arm's reach, or move the robot's base")
    )]
    Unreachable {
        name: String,
        point: String,
        distance: String,
        what: &'static str,
        limit: String,
        center: String,
        #[label("unreachable")]
        span: Span,
    },
    #[error(
        "the target of `{name}` at {point} needs joint `{joint}` at {needed}, outside its range {range}"
    )]
    #[diagnostic(
        code(E0507),
        help(
            "within reach, but every configuration of the arm that puts the end-point there turns `{joint}` beyond its `range`: move the target, or widen the joint's range"
        )
    )]
    JointRange {
        name: String,
        point: String,
        joint: String,
        needed: String,
        range: String,
        #[label("needs `{joint}` at {needed}")]
        span: Span,
    },
    #[error(
        "the target of `{name}` at {point} is outside what the ranges of joints {joints} let the arm reach"
    )]
    #[diagnostic(
        code(E0507),
        help(
            "within reach, but no configuration of the arm with every joint inside its `range` puts the end-point within {tolerance} of it, and no one joint's range alone rules it out: move the target, or widen the ranges"
        )
    )]
    JointRanges {
        name: String,
        point: String,
        joints: String,
        tolerance: String,
        #[label("outside the joints' ranges")]
        span: Span,
    },
    #[error("the simulator refuses this program ({code}): {message}")]
    #[diagnostic(code(E0550), help("{help}"))]
    WouldNotRun {
        /// The runtime's code.
        code: String,
        message: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("the workspace from {from} to {to} has no extent along {axis}")]
    #[diagnostic(
        code(E0551),
        help(
            "the proofs (speed bound, curl, passivity, traps) hold over the declared `workspace`, and a box with no extent holds no motion: give `from` and `to` different coordinates along every axis"
        )
    )]
    FlatWorkspace {
        from: String,
        to: String,
        axis: &'static str,
        #[label("no extent along {axis}")]
        span: Span,
    },
    #[error(
        "the world's start puts the end-point at {point}, outside the declared workspace {from} – {to}"
    )]
    #[diagnostic(
        code(W0540),
        severity(Warning),
        help(
            "the speed bound and the other proofs hold for an end-point inside the declared `workspace`, so they do not cover a run that starts outside it (`imp run` may report its peak speed above the bound): widen the workspace, or choose a `start q` inside it"
        )
    )]
    StartOutsideWorkspace {
        point: String,
        from: String,
        to: String,
        #[label("the workspace the proofs cover")]
        span: Span,
    },
    /// The position's (E0506 where a `limit speed` is declared) or the spin's (E0563
    /// where a `limit rotational speed` is), one finding for both motions whose
    /// words [`Diag::sampled_unbounded`] chooses.
    #[error(
        "phase `{phase}` has no {what} bound: sampled with no {damping}, the loop gains energy {along} a stiff {direction}"
    )]
    #[diagnostic(
        code(W0541),
        severity(Warning),
        help(
            "{why}: damp that {direction} ({fix}, or a `tolerance` that derives it, eq. 33), or give the phase a duration (`for`, `after`) so its growth is bounded"
        )
    )]
    SampledUnbounded {
        phase: String,
        why: String,
        /// "speed" or "angular speed".
        what: &'static str,
        /// "damping" or "rotational damping".
        damping: &'static str,
        /// "along" or "about".
        along: &'static str,
        /// "direction" or "axis".
        direction: &'static str,
        /// The dampings that would damp it.
        fix: &'static str,
        /// "a direction" or "an axis".
        one: &'static str,
        #[label("sampled with no {damping} {along} {one} it is stiff in")]
        span: Span,
    },
    #[error(
        "the target of `{name}` at {point} is {gap} from the {boundary} of the arm's reach, where the arm is singular"
    )]
    #[diagnostic(
        code(E0531),
        help(
            "at the {boundary} of its reach the arm is {pose}: its Jacobian loses rank, the end-point cannot move along the radius, and eq. (12) has no finite torque for a force there; keep targets at least {margin} inside the reach (1 % of it), or move the robot's `base`"
        )
    )]
    NearSingular {
        name: String,
        point: String,
        gap: String,
        boundary: &'static str,
        pose: &'static str,
        margin: String,
        #[label("{gap} from the {boundary} of reach")]
        span: Span,
    },
    #[error("the target of `{name}` at {point} is outside the declared workspace {from} – {to}")]
    #[diagnostic(
        code(E0511),
        help(
            "the speed bound, the trap search and the curl checks cover the declared `workspace`; move the target into it, or widen the workspace"
        )
    )]
    OutsideWorkspace {
        name: String,
        point: String,
        from: String,
        to: String,
        #[label("outside the workspace")]
        span: Span,
    },
    #[error("{what} is infinite")]
    #[diagnostic(
        code(E0512),
        help(
            "every value must be a finite number: check for an exponent that is too large, an `exp` of a large argument, or a division by zero"
        )
    )]
    Overflow {
        what: String,
        #[label("overflows to infinity")]
        span: Span,
    },
    #[error("{what} is not a number")]
    #[diagnostic(
        code(E0513),
        help(
            "`sqrt` and `ln` of a negative value, `0/0` and `∞ − ∞` have no real value; check the signs and units of the expression"
        )
    )]
    NotANumber {
        what: String,
        #[label("not a number")]
        span: Span,
    },
    #[error("the compiled program would not run: {message}")]
    #[diagnostic(
        code(E0908),
        help("the checker should have refused this earlier; please report it with the file")
    )]
    Unrunnable {
        message: String,
        #[label("here")]
        span: Span,
    },
    #[error("cannot read the robot file `{path}`: {reason}")]
    #[diagnostic(code(E0508), help("the path is relative to the .imp file's directory"))]
    RobotFile {
        path: String,
        reason: String,
        #[label("this file")]
        span: Span,
    },
    #[error("the robot in `{path}` cannot be used: {reason}")]
    #[diagnostic(
        code(E0509),
        help(
            "check the `tip` and `base` link names and the file; `imp inspect --urdf FILE --tip LINK --q …` shows the chain it finds"
        )
    )]
    RobotModel {
        path: String,
        reason: String,
        #[label("this robot")]
        span: Span,
    },
    #[error("`{slot}` needs {expected} joint values, found {found}")]
    #[diagnostic(
        code(E0510),
        help("give one value per movable joint of the robot, from the base out")
    )]
    JointCount {
        slot: String,
        expected: usize,
        found: usize,
        #[label("{found} values")]
        span: Span,
    },
    #[error("phase `{phase}` has no damping along {direction}: sustained oscillation is possible")]
    #[diagnostic(
        code(W0501),
        severity(Warning),
        help(
            "\"the complete impedance must be planned, not just the elastic behavior\" (Hogan): add a damper, or a `tolerance` to the valley so its damping is derived (eq. 33)"
        )
    )]
    Undamped {
        phase: String,
        direction: String,
        #[label("an elastic field with nothing to dissipate its energy along {direction}")]
        span: Span,
    },

    #[error("not proved: {property}")]
    #[diagnostic(
        code(W0520),
        severity(Warning),
        help(
            "{reason}; the task is not certified for this property: write the field so that it can be settled (a `spring NAME potential U` is curl-free by construction, a polynomial damper is proved exactly), declare a smaller `workspace`, or add a `limit speed`"
        )
    )]
    NotProved {
        property: String,
        reason: String,
        #[label("could not be proved over the whole workspace")]
        span: Span,
    },

    #[error(
        "the damping of `{name}` ({equation}) assumes the interface force is measured, but the world does not sense force"
    )]
    #[diagnostic(
        code(W0521),
        severity(Warning),
        help(
            "{rule} assumes that external forces act on the commanded mass m of eq. (12), which holds only when the controller measures the interface force; with `sensing force off` they act through the arm's own mobility (its joint inertia seen at the end-point), so the response to them, and Appendix III's variances, are not what the derivation promises: add `sensing force on` to the world, or write the damping explicitly"
        )
    )]
    SensingOff {
        name: String,
        equation: String,
        rule: String,
        #[label("derived for the commanded mass")]
        span: Span,
        #[label("acts through the arm's own mobility")]
        force_span: Span,
    },

    #[error(
        "in phase `{phase}` the rest point of `{name}` is {shift} from its target, more than its tolerance of {tolerance}"
    )]
    #[diagnostic(
        code(W0502),
        severity(Warning),
        help(
            "the end-point settles where all the fields balance, at {rest}, not at the target (Fig. 3c): move the hill away from the target, or stiffen the valley"
        )
    )]
    ShiftedRest {
        name: String,
        phase: String,
        shift: String,
        tolerance: String,
        rest: String,
        #[label("comes to rest at {rest}")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the end-point can be trapped at {point}, away from every valley's target"
    )]
    #[diagnostic(
        code(W0503),
        severity(Warning),
        help(
            "the summed potential has another local minimum there, where a valley's pull and a hill's push balance (Fig. 3c); lower or move the hill, or raise the valley's `bound`"
        )
    )]
    Trap {
        phase: String,
        point: String,
        #[label("the valley's target is not the only rest point")]
        span: Span,
    },

    // ------------------------------------------------------------ warnings
    #[error("the commanded end-point inertia is not isotropic")]
    #[diagnostic(
        code(W0401),
        severity(Warning),
        help(
            "with unequal masses along the axes an applied force and the acceleration it causes are no longer co-linear (eq. 4), so the fields no longer act as drawn; use one mass unless the task needs it"
        )
    )]
    AnisotropicMass {
        #[label("different masses per axis")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the {what} is {damping}, at or below k·dt/2 = {limit}: the sampled spring gains energy every swing"
    )]
    #[diagnostic(
        code(E0570),
        help(
            "the controller holds its {held} over each period dt = {dt}, which lags the spring of stiffness {stiffness} by half a period and gives it a negative damping k·dt/2; the sampled loop is stable only for k·dt/2 < b: raise the {gain} above {limit}, lower the stiffness below {stiffness_max}, or lower `dt` below {dt_max}"
        )
    )]
    SampledSpring {
        phase: String,
        /// "damping along (1, 0)", or "rotational damping about z" for the spin.
        what: String,
        /// "force", or "torque" for the spin.
        held: &'static str,
        /// "damping", or "rotational damping".
        gain: &'static str,
        damping: String,
        limit: String,
        stiffness: String,
        stiffness_max: String,
        dt: String,
        dt_max: String,
        label: String,
        #[label("{label}")]
        span: Span,
        #[label("the control period")]
        dt_span: Option<Span>,
    },
    #[error(
        "in phase `{phase}` the {what} is {damping}, at or above 2·{m}/dt = {limit}: the sampled damper overshoots every period"
    )]
    #[diagnostic(
        code(E0571),
        help(
            "held over each period dt = {dt}, a damping b takes b·dt/{m} of the {velocity} away each period, and beyond 2 it reverses the {velocity} by more than it had ({m} = {mass}); the sampled loop is stable only for b < 2·{m}/dt: lower the {gain} below {limit}, or lower `dt` below {dt_max}"
        )
    )]
    SampledDamper {
        phase: String,
        /// As E0570's.
        what: String,
        /// "m", or "I" for the spin.
        m: &'static str,
        /// "velocity", or "angular velocity".
        velocity: &'static str,
        gain: &'static str,
        damping: String,
        limit: String,
        mass: String,
        dt: String,
        dt_max: String,
        label: String,
        #[label("{label}")]
        span: Span,
        #[label("the control period")]
        dt_span: Option<Span>,
    },
    #[error(
        "the force of press `{name}` is exact only when the interface force is measured, but the world does not sense force"
    )]
    #[diagnostic(
        code(W0430),
        severity(Warning),
        help(
            "a press asks for {force} by a valley {depth} behind the contact; at rest against a surface eq. (12) balances that valley's force against the contact only when the controller measures the interface force: with `sensing force off` the surface acts through the arm's own inertia seen at the end-point, and the steady contact force is the valley's force scaled by that inertia over the commanded mass; add `sensing force on` to the world"
        )
    )]
    PressWithoutSensing {
        name: String,
        force: String,
        depth: String,
        #[label("its contact force depends on the arm's inertia here")]
        span: Span,
    },
    #[error("press `{name}` asks for {force} but its `bound` caps its force at {bound}")]
    #[diagnostic(
        code(E0450),
        help(
            "a bounded valley pushes with at most its bound, so against a surface the press would settle at {bound}, not at {force}: raise `bound` to at least {force}, or remove it"
        )
    )]
    PressBeyondBound {
        name: String,
        force: String,
        bound: String,
        #[label("the force asked for")]
        force_span: Span,
        #[label("caps the press here")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the end-point can hit {wall} at up to {speed}, an impact force of {force}, more than the `limit force` of {limit}"
    )]
    #[diagnostic(
        code(E0572),
        help(
            "an end-point of mass m reaching a wall of stiffness k_w and damping c_w at speed v is stopped by a force of up to v (√(k_w m) + c_w); {how}; the limit holds for an approach at or below {gentle}: give the press an approach speed (`speed 20 mm/s` bounds it at its force and damps along its normal so that it drives the end-point into the surface no faster), or bound the fields that push toward the wall and damp along its normal"
        )
    )]
    ImpactForce {
        phase: String,
        /// What it hits, with its kind: "wall `table`", "box `slot`".
        wall: String,
        speed: String,
        force: String,
        limit: String,
        gentle: String,
        how: String,
        #[label("an impact on {wall} can exceed this")]
        span: Span,
        /// "wall", "patch" or "box".
        kind: &'static str,
        #[label("the {kind}")]
        wall_span: Option<Span>,
    },
    #[error("{what}: {problem}")]
    #[diagnostic(
        code(E0451),
        help(
            "a workpiece is held from the start unless a phase grasps it before any phase releases it; after that, grasps and releases alternate, one per phase at most, and each names the world's `workpiece`: {fix}"
        )
    )]
    PayloadSequence {
        what: String,
        problem: String,
        fix: String,
        #[label("{problem}")]
        span: Span,
    },
    #[error("{what}: {problem}")]
    #[diagnostic(
        code(E0452),
        help(
            "a workpiece that is not held sits still where it is: one that a phase grasps before any phase releases it needs its place, `workpiece part mass 0.5 kg at (0.6 m, 0.2 m)`, and one held from the start is at the end-point, so it has none"
        )
    )]
    WorkpieceAt {
        what: String,
        problem: String,
        #[label("{problem}")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the valleys hold at most {bound}, less than the {weight} weight of the {payload} payload the end-point carries"
    )]
    #[diagnostic(
        code(W0431),
        severity(Warning),
        help(
            "a force-bounded valley pushes with at most its `bound`, and gravity pulls the held workpiece ({payload} × {g}) with {weight}: the end-point sags away from the target until something else holds it, or falls; raise `bound` above {weight} (the controller compensates the arm's own weight, eq. 12, but not the workpiece's), or remove it"
        )
    )]
    BoundBelowPayload {
        phase: String,
        name: String,
        bound: String,
        weight: String,
        payload: String,
        g: String,
        #[label("caps the valley here")]
        span: Span,
    },
    #[error(
        "in phase `{phase}` the {payload} payload sags the end-point {sag} from the target of valley `{name}`, farther than the {within} the phase waits for"
    )]
    #[diagnostic(
        code(W0432),
        severity(Warning),
        help(
            "at rest the valley holds the payload's {weight} weight by K e = m_w g (eq. 10), so the end-point settles {sag} from the target and `reached … within {within}` never holds: the phase would wait for ever; raise the stiffness above {stiffness} (a `tolerance` derives it), or wait for a wider `within`"
        )
    )]
    PayloadSag {
        phase: String,
        name: String,
        sag: String,
        within: String,
        weight: String,
        payload: String,
        stiffness: String,
        #[label("too soft to hold the payload within the phase's tolerance")]
        span: Span,
    },
    // The supervisor's outcomes (issue 13 §6).
    #[error("{what}")]
    #[diagnostic(code(E0453), help("{help}"))]
    ConditionMetric {
        what: String,
        help: String,
        #[label("not a metric a condition can compare here")]
        span: Span,
    },
    #[error("phase `{phase}` is never entered: no phase leads to it")]
    #[diagnostic(
        code(E0454),
        help(
            "the supervisor begins with the first phase and goes from each to its outcome (`then NAME`) or, without one, to the next phase in order; {how}"
        )
    )]
    PhaseUnreachable {
        phase: String,
        how: String,
        #[label("unreachable")]
        span: Span,
    },
    #[error("the phases form a cycle: {cycle}")]
    #[diagnostic(
        code(E0455),
        help(
            "a phase is entered at most once, so that each has one summary and every run is a path through the task; write a retry out as phases of its own (`approach`, `retry_approach`), each with its timeout and its `then`"
        )
    )]
    PhaseCycle {
        cycle: String,
        #[label("leads back to an earlier phase")]
        span: Span,
    },
    #[error("{what} {problem}")]
    #[diagnostic(
        code(E0456),
        help(
            "each phase's gains and bounds were derived for the payload the phases before it in order leave it with: a jump must arrive holding what the phase just before its target holds; jump to a phase that expects it, or make the jump's target grasp or release it itself"
        )
    )]
    PayloadFlow {
        what: String,
        problem: String,
        #[label("this jump")]
        span: Span,
    },
    #[error("phase `{phase}` has both a duration and a timeout")]
    #[diagnostic(
        code(E0457),
        help(
            "`for` is the phase's planned length and `after` a timeout, and both end the phase by its clock: keep one (`for 2 s` to end it then, `until … after 5 s then fail` to give up waiting for its condition)"
        )
    )]
    TwoDurations {
        phase: String,
        #[label("a timeout")]
        span: Span,
        #[label("a duration")]
        first: Span,
    },
    #[error("a phase cannot be named `{name}`")]
    #[diagnostic(
        code(E0458),
        help(
            "`then done` and `then fail` end the task, so `done` and `fail` cannot name a phase; rename it"
        )
    )]
    ReservedPhaseName {
        name: String,
        #[label("the name of an outcome")]
        span: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0459), help("{help}"))]
    SurfaceShape {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("phase `{phase}` waits for a condition that may never hold, and has no timeout")]
    #[diagnostic(
        code(W0433),
        severity(Warning),
        help(
            "{why}: the phase would wait until the run ends; add a timeout and say where it leads, `after 5 s then fail`"
        )
    )]
    NoTimeout {
        phase: String,
        why: String,
        #[label("may never hold")]
        span: Span,
    },
    #[error("`{name}` is never used")]
    #[diagnostic(code(W0402), severity(Warning), help("remove it, or use it"))]
    Unused {
        name: String,
        #[label("defined here")]
        span: Span,
    },

    // ------------------------------------------- spatial tasks (issue 12): E0430–E0449
    #[error("the robot `{robot}` cannot hold the end-point's orientation: {why}")]
    #[diagnostic(
        code(E0430),
        help(
            "eq. (12) needs as many joints as task coordinates, and a pose has {coordinates} ({position} of position, {rotation} of orientation); remove the {what}, or use an arm with at least {coordinates} joints"
        )
    )]
    OrientationUncontrollable {
        robot: String,
        why: String,
        /// What asks for the orientation: "`orientation`", "rotational damper", ….
        what: String,
        coordinates: usize,
        position: usize,
        rotation: usize,
        #[label("an orientation this arm cannot hold")]
        span: Span,
    },
    #[error("{what} needs the end-point `inertia`")]
    #[diagnostic(
        code(E0431),
        help(
            "add `inertia 0.05 kg*m^2` to `endpoint`: the rotational inertia I of M = diag(m, m, m, I, I, I) (eq. 4) sets how the orientation responds to torque, and the rotational damping a tolerance derives, b_r = sqrt(2 k_r I) (eq. 33)"
        )
    )]
    NoEndpointInertia {
        /// "a valley with an orientation", "a rotational damper", "a bias torque".
        what: String,
        #[label("no `inertia` for the orientation to turn")]
        span: Span,
    },
    #[error("a planar arm's end-point turns about z only")]
    #[diagnostic(
        code(E0432),
        help(
            "in the plane the orientation is the end angle φ about z: write it as an angle, `orientation 30 deg` (or `rpy(0 deg, 0 deg, 30 deg)`, `axis(0, 0, 1) angle 30 deg`)"
        )
    )]
    PlanarOrientation {
        #[label("turns out of the plane")]
        span: Span,
    },

    // ------------------------------------------- spatial tasks (issue 12): E0560–E0569
    #[error(
        "the rotational stiffness of `{name}` is not positive definite: eigenvalue {eigenvalue} about {direction}"
    )]
    #[diagnostic(
        code(E0560),
        help(
            "an orientation valley's bottom must be a minimum about every axis: U = 2 εᵀ K ε has its only minimum at the target when every eigenvalue of K is > 0; about an axis with a zero or negative one the target holds nothing or repels"
        )
    )]
    RotationalNotDefinite {
        name: String,
        eigenvalue: String,
        direction: String,
        #[label("not positive about {direction}")]
        span: Span,
    },
    #[error(
        "the rotational damping of `{name}` is not positive semidefinite: eigenvalue {eigenvalue} about {direction}"
    )]
    #[diagnostic(
        code(E0561),
        help(
            "a rotational damping with a negative eigenvalue turns the end-point along its spin about that axis and injects energy; every eigenvalue must be ≥ 0"
        )
    )]
    RotationalNotSemidefinite {
        name: String,
        eigenvalue: String,
        direction: String,
        #[label("negative about {direction}")]
        span: Span,
    },
    #[error("the angular speed limit of {limit} rad/s cannot be proved{place}: {why}")]
    #[diagnostic(code(E0563), help("{help}"))]
    AngularSpeedUnprovable {
        /// " in phase `p`", or nothing when no phase of the task has a bound.
        place: String,
        limit: String,
        why: String,
        help: String,
        #[label("not provable")]
        span: Span,
    },

    // ------------------------------------------- spatial tasks (issue 12): W0420–W0429
    #[error("the commanded end-point rotational inertia is not isotropic")]
    #[diagnostic(
        code(W0420),
        severity(Warning),
        help(
            "with unequal inertias about the world axes a torque and the angular acceleration it causes are no longer co-linear (eq. 4), and the inertia stays with the world's axes while the hand turns, so orientation valleys turn the hand along curved paths; use one inertia unless the task needs it"
        )
    )]
    AnisotropicInertia {
        #[label("different inertias per axis")]
        span: Span,
    },

    // Guards on the arm's links (issue 12 §4): E0813–E0818.
    #[error("the arm has no link `{link}`")]
    #[diagnostic(code(E0813), help("{help}"))]
    UnknownGuardLink {
        link: String,
        help: String,
        #[label("no such link")]
        span: Span,
    },
    #[error("link `{link}` is fixed to the world: a guard on it never moves")]
    #[diagnostic(
        code(E0814),
        help(
            "the hills of a task push on a guard through the joints that move it, and no joint moves `{link}`; guard a link beyond the first movable joint"
        )
    )]
    GuardOnFixedLink {
        link: String,
        #[label("fixed to the base")]
        span: Span,
    },
    #[error("{what}")]
    #[diagnostic(code(E0815), help("{help}"))]
    GuardLinkKind {
        what: String,
        help: String,
        #[label("{label}")]
        span: Span,
        label: String,
    },
    #[error("link {index} does not exist")]
    #[diagnostic(
        code(E0816),
        help("the arm has {count} link{plural}, numbered from 1 at the base")
    )]
    GuardLinkIndex {
        index: usize,
        count: usize,
        plural: &'static str,
        #[label("the arm has {count} link{plural}")]
        span: Span,
    },
    #[error("`along` is {value}, but a point of the link is along it from 0 to 1")]
    #[diagnostic(
        code(E0817),
        help(
            "`along 0` is the link's joint, `along 1` the next joint (or the end-point); write a fraction in between, and `offset` for a point beside the link"
        )
    )]
    GuardAlong {
        value: String,
        #[label("not between 0 and 1")]
        span: Span,
    },
    #[error("`along` measures a built-in arm's link, and `{link}` is a link of a URDF")]
    #[diagnostic(
        code(E0818),
        help(
            "a URDF link's frame is where its joint is, and the file does not say where the link ends; place the guard with `offset (x, y, z)` in the link's frame instead"
        )
    )]
    GuardAlongUrdf {
        link: String,
        #[label("on a URDF link")]
        span: Span,
    },
}

impl Diag {
    /// The primary span: where the diagnostic is labelled first.
    pub fn span(&self) -> Span {
        use Diag::*;
        match self {
            Syntax(e) => e.span(),
            SpeedLimit(e) => e.span,
            UnknownName { span, .. }
            | UseTooDeep { span, .. }
            | UsesExpandTooFar { span, .. }
            | StateNameTaken { span, .. }
            | TimeUnbounded { span, .. }
            | TimePower { span, .. }
            | Duplicate { span, .. }
            | UnknownDef { span, .. }
            | Arity { span, .. }
            | UnknownFunction { span, .. }
            | UnknownReference { span, .. }
            | ContextVariable { span, .. }
            | RecursiveDef { span, .. }
            | DimensionMismatch { span, .. }
            | MissingUnit { span, .. }
            | UnknownUnit { span, .. }
            | BadExponent { span, .. }
            | FunctionArgument { span, .. }
            | OddRoot { span, .. }
            | ShapeMismatch { span, .. }
            | UnknownStatement { span, .. }
            | UnknownProperty { span, .. }
            | MissingProperty { span, .. }
            | RepeatedProperty { span, .. }
            | MissingName { span, .. }
            | ValueArity { span, .. }
            | WrongKind { span, .. }
            | Conflict { span, .. }
            | MissingItem { span, .. }
            | RepeatedItem { span, .. }
            | EndlessPhase { span, .. }
            | ComponentCount { span, .. }
            | NothingToReach { span, .. }
            | OutOfRange { span, .. }
            | AnisotropicMass { span }
            | AnisotropicInertia { span }
            | Unused { span, .. }
            | NotSymmetric { span, .. }
            | Curl { span, .. }
            | NotSemidefinite { span, .. }
            | ActiveDamper { span, .. }
            | NotPositiveDefinite { span, .. }
            | ForceLimit { span, .. }
            | SpeedUnprovable { span, .. }
            | Unreachable { span, .. }
            | JointRange { span, .. }
            | JointRanges { span, .. }
            | WouldNotRun { span, .. }
            | FlatWorkspace { span, .. }
            | StartOutsideWorkspace { span, .. }
            | SampledUnbounded { span, .. }
            | NearSingular { span, .. }
            | RobotFile { span, .. }
            | OutsideWorkspace { span, .. }
            | Overflow { span, .. }
            | NotANumber { span, .. }
            | Unrunnable { span, .. }
            | NoOrientation { span, .. }
            | NotCompilable { span, .. }
            | PathTiming { span, .. }
            | NotDifferentiable { span, .. }
            | RobotModel { span, .. }
            | JointCount { span, .. }
            | Undamped { span, .. }
            | NotProved { span, .. }
            | SensingOff { span, .. }
            | ShiftedRest { span, .. }
            | Trap { span, .. }
            | SampledSpring { span, .. }
            | SampledDamper { span, .. }
            | OrientationUncontrollable { span, .. }
            | NoEndpointInertia { span, .. }
            | PlanarOrientation { span }
            | RotationalNotDefinite { span, .. }
            | RotationalNotSemidefinite { span, .. }
            | AngularSpeedUnprovable { span, .. }
            | UnknownGuardLink { span, .. }
            | GuardOnFixedLink { span, .. }
            | GuardLinkKind { span, .. }
            | GuardLinkIndex { span, .. }
            | GuardAlong { span, .. }
            | GuardAlongUrdf { span, .. }
            | PressWithoutSensing { span, .. }
            | PressBeyondBound { span, .. }
            | ImpactForce { span, .. }
            | PayloadSequence { span, .. }
            | WorkpieceAt { span, .. }
            | BoundBelowPayload { span, .. }
            | PayloadSag { span, .. }
            | ConditionMetric { span, .. }
            | PhaseUnreachable { span, .. }
            | PhaseCycle { span, .. }
            | PayloadFlow { span, .. }
            | TwoDurations { span, .. }
            | ReservedPhaseName { span, .. }
            | SurfaceShape { span, .. }
            | NoTimeout { span, .. } => *span,
            IncompatibleOperands { lhs_span, .. } => *lhs_span,
        }
    }

    /// Whether this is an error (as opposed to a warning).
    pub fn is_error(&self) -> bool {
        !matches!(
            self,
            Diag::AnisotropicMass { .. }
                | Diag::AnisotropicInertia { .. }
                | Diag::Unused { .. }
                | Diag::Undamped { .. }
                | Diag::NotProved { .. }
                | Diag::SensingOff { .. }
                | Diag::PressWithoutSensing { .. }
                | Diag::BoundBelowPayload { .. }
                | Diag::PayloadSag { .. }
                | Diag::NoTimeout { .. }
                | Diag::ShiftedRest { .. }
                | Diag::Trap { .. }
                | Diag::StartOutsideWorkspace { .. }
                | Diag::SampledUnbounded { .. }
        )
    }
}

impl Diag {
    /// W0541 for `motion`: phase `phase` has no speed bound (angular speed bound)
    /// because its sampled spring gains energy, `why` in words, labelled at the
    /// valley `span`.
    pub(crate) fn sampled_unbounded(
        motion: Motion,
        phase: String,
        why: String,
        span: Span,
    ) -> Self {
        let linear = motion == Motion::Linear;
        Diag::SampledUnbounded {
            phase,
            why,
            what: if linear { "speed" } else { "angular speed" },
            damping: if linear {
                "damping"
            } else {
                "rotational damping"
            },
            along: if linear { "along" } else { "about" },
            direction: if linear { "direction" } else { "axis" },
            one: if linear { "a direction" } else { "an axis" },
            fix: if linear {
                "a `damper`, a valley's `damping`"
            } else {
                "a rotational `damper`, a valley's `rotational damping`"
            },
            span,
        }
    }
}

/// Which speed a [`SpeedAboveLimit`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// The end-point's speed, m/s (`limit speed`).
    Linear,
    /// Its angular speed, rad/s (`limit rotational speed`, issue 12).
    Angular,
}

/// In phase `phase` the speed bound the compiler proved (`bound`, shown) is above
/// the declared limit (`limit`, shown): E0506 for the end-point's speed, E0562 for its
/// angular speed. The two share every field and label and differ only in their
/// words, so they are one diagnostic whose code and wording follow `motion` (the
/// derive fixes a variant's code, hence the hand-written [`Diagnostic`]; the codes
/// as `tests/explain.rs` reads them: code(E0506), code(E0562)).
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedAboveLimit {
    pub motion: Motion,
    pub phase: String,
    pub bound: String,
    pub limit: String,
    /// Which rule gave the bound ("the bound is by …").
    pub how: String,
    /// The primitive that contributes most to the bound.
    pub dominant: String,
    /// Where `dominant` is written (the limit's span when it is not found).
    pub span: Span,
    /// Where the limit is declared.
    pub limit_span: Span,
}

impl std::fmt::Display for SpeedAboveLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Self {
            phase,
            bound,
            limit,
            ..
        } = self;
        match self.motion {
            Motion::Linear => write!(
                f,
                "in phase `{phase}` the fields can reach {bound} m/s, above the limit of {limit} m/s"
            ),
            Motion::Angular => write!(
                f,
                "in phase `{phase}` the end-point can turn at {bound} rad/s, above the angular speed limit of {limit} rad/s"
            ),
        }
    }
}

impl std::error::Error for SpeedAboveLimit {}

impl Diagnostic for SpeedAboveLimit {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(match self.motion {
            Motion::Linear => "E0506",
            Motion::Angular => "E0562",
        }))
    }

    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        let Self { how, dominant, .. } = self;
        Some(Box::new(match self.motion {
            Motion::Linear => format!(
                "{how}, and `{dominant}` contributes most; lower its stiffness, bound its force with `bound`, add damping, or declare a smaller `workspace` (`imp compile --explain` prints the bound's rule)"
            ),
            Motion::Angular => format!(
                "{how}, and `{dominant}` contributes most; lower its rotational stiffness, add rotational damping (`damper spin rotational 0.5 N*m*s/rad`), or start nearer the target orientation (`imp compile --explain` prints the bound's rule)"
            ),
        }))
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(
            [
                ("contributes most to the bound", self.span),
                ("the fields can exceed this", self.limit_span),
            ]
            .into_iter()
            .map(|(text, span)| miette::LabeledSpan::new_with_span(Some(text.to_string()), span)),
        ))
    }
}

/// "s" when `n` is not one.
pub fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// The closest of `candidates` to `word`, if close enough to be a likely typo.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= limit && *c != word)
        .min_by_key(|(d, c)| (*d, c.len()))
        .map(|(_, c)| c)
}

/// Levenshtein distance, counting a swap of two neighbours as one edit.
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            d[i][j] = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d[i][j] = d[i][j].min(d[i - 2][j - 2] + 1);
            }
        }
    }
    d[a.len()][b.len()]
}

/// "did you mean `x`?" or a fallback.
pub fn did_you_mean<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
    fallback: impl FnOnce() -> String,
) -> String {
    match closest(word, candidates) {
        Some(c) => format!("did you mean `{c}`?"),
        None => fallback(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_catch_typos_only() {
        assert_eq!(
            closest("stifness", ["stiffness", "damping"]),
            Some("stiffness")
        );
        assert_eq!(closest("vally", ["valley", "hill"]), Some("valley"));
        assert_eq!(closest("xyz", ["valley", "hill"]), None);
        assert_eq!(closest("hlil", ["hill"]), Some("hill"));
    }
}
