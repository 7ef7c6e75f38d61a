//! `imp inspect`: kinematics and dynamics of a robot at a joint state.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use imp_compiler::number;
use imp_compiler::units::{Dim, resolve_unit};
use imp_grammar::ast::{ExprKind, UnaryOp};
use imp_runtime::inspect::{Inspection, inspect};
use imp_runtime::robot::{Chain, JointKind, RobotError};
use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::CliError;
use crate::report;

/// Flags of `imp inspect`.
#[derive(clap::Args)]
#[command(
    group(clap::ArgGroup::new("robot").required(true).args(["file", "urdf"])),
    after_help = "Joint values may carry a unit (`30deg`, `0.5rad`, `120mm`, `90deg/s`); \
                  without one they are rad or m (deg with --degrees). Results are SI: rad \
                  or m for joint values, N·m or N for torques, 1/kg for the mobility; the \
                  tip orientation's rpy angles are in deg, as `rpy(…)` is written. With \
                  --json, matrices are arrays of rows, and gyration.axes[i] is the unit \
                  eigenvector of gyration.eigenvalues[i] (ascending)."
)]
pub struct InspectArgs {
    /// A task file whose declared robot to inspect.
    #[arg(value_name = "FILE.imp", conflicts_with_all = ["urdf", "base"])]
    file: Option<PathBuf>,

    /// A URDF file describing the robot.
    #[arg(long, value_name = "FILE", requires = "tip")]
    urdf: Option<PathBuf>,

    /// The URDF link whose origin is the end point.
    #[arg(long, value_name = "LINK", requires = "urdf")]
    tip: Option<String>,

    /// The URDF link that is fixed to the world (default: the root link).
    #[arg(long, value_name = "LINK", requires = "urdf")]
    base: Option<String>,

    /// Gravitational acceleration in m/s², world frame [default for URDF: 0,0,-9.81].
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    gravity: Option<Vec<f64>>,

    /// Joint positions in chain order: `0.5rad`, `30deg`, `0.1m`, or bare rad or m.
    #[arg(
        long,
        value_name = "Q1,Q2,…",
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    q: Vec<String>,

    /// Joint velocities in chain order: `1rad/s`, `90deg/s`, or bare rad/s or m/s
    /// [default: all zero].
    #[arg(
        long,
        value_name = "QD1,QD2,…",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    qd: Option<Vec<String>>,

    /// Bare numbers in --q and --qd are degrees (and deg/s) for revolute joints.
    #[arg(long)]
    degrees: bool,

    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

/// Runs `imp inspect`.
pub fn run(args: InspectArgs) -> ExitCode {
    let gravity_override = match args.gravity.as_deref() {
        None => None,
        Some(&[x, y, z]) => Some(Vector3::new(x, y, z)),
        Some(values) => {
            return report::fail(&CliError::BadValue {
                message: format!("`--gravity` needs 3 values, got {}", values.len()),
                help: "give three components in m/s², for example `--gravity 0,-9.81,0`"
                    .to_string(),
            });
        }
    };
    if let Some(g) = gravity_override
        && !g.iter().all(|v| v.is_finite())
    {
        return report::fail(&CliError::BadValue {
            message: format!("`--gravity {},{},{}` is not finite", g.x, g.y, g.z),
            help: "give three finite components in m/s², for example `--gravity 0,-9.81,0`"
                .to_string(),
        });
    }
    // The robot: the one a task file declares, or a URDF named on the command line.
    let (chain, base, label, tip) = if let Some(file) = &args.file {
        let program = match crate::run::load_program(file, None)
            .or_else(|_| crate::run::load_program_any_task(file))
        {
            Ok(p) => p,
            Err(code) => return code,
        };
        let urdf = match crate::run::urdf_text(&program, file) {
            Ok(u) => u,
            Err(code) => return code,
        };
        let arm = match imp_runtime::world::build_arm(
            &program.robot,
            imp_runtime::world::Scaling::default(),
            0.0,
            urdf.as_deref(),
        ) {
            Ok(arm) => arm,
            Err(error) => return robot_error(error),
        };
        let tip = arm.chain.tip_name().to_string();
        (arm.chain, arm.base, file.display().to_string(), tip)
    } else {
        // The argument group guarantees --urdf (and with it --tip) when there is no FILE.
        let (Some(urdf), Some(tip)) = (&args.urdf, &args.tip) else {
            return report::fail(&CliError::Usage {
                message: "`imp inspect` needs FILE.imp or --urdf FILE --tip LINK".to_string(),
                help: None,
            });
        };
        let text = match crate::read_text(urdf) {
            Ok(text) => text,
            Err(error) => return report::fail(&error),
        };
        match Chain::from_urdf_str(&text, tip, args.base.as_deref()) {
            Ok(chain) => (
                chain,
                Vector3::zeros(),
                urdf.display().to_string(),
                tip.clone(),
            ),
            Err(error) => return robot_error(error),
        }
    };
    let gravity = gravity_override.unwrap_or(*chain.gravity());
    let chain = match chain.with_gravity(gravity) {
        Ok(chain) => chain,
        Err(error) => return robot_error(error),
    };
    let kinds: Vec<JointKind> = chain.joints().iter().map(|j| j.kind).collect();
    let q = match joint_values("--q", &args.q, &kinds, args.degrees, false) {
        Ok(q) => q,
        Err(error) => return report::fail(&error),
    };
    let qd = match &args.qd {
        Some(qd) => match joint_values("--qd", qd, &kinds, args.degrees, true) {
            Ok(qd) => qd,
            Err(error) => return report::fail(&error),
        },
        None => vec![0.0; chain.n_joints()],
    };
    // A task's arm may stand on a base away from the world origin.
    let inspection = match inspect(&chain, &base, &q, &qd) {
        Ok(inspection) => inspection,
        Err(error) => return robot_error(error),
    };
    // Finite joint values can still overflow the model's arithmetic (`--qd 1e308`):
    // such a result is refused, never printed as NaN or `null`.
    if let Some(what) = inspection.first_non_finite() {
        return report::fail(&CliError::NotFinite {
            what: what.to_string(),
        });
    }
    let text = if args.json {
        // Finite numbers, names and arrays: this always serializes.
        let mut json = serde_json::to_string(&inspection).unwrap_or_default();
        json.push('\n');
        json
    } else {
        render(&inspection, &label, &tip, &gravity, &q, &qd)
    };
    match report::out(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn robot_error(error: RobotError) -> ExitCode {
    report::fail_with(&error, 1)
}

/// Joint values as given to `flag`, in SI (rad or m, per second when `rate`):
/// each a number with an optional unit of the joint's kind (`30deg`, `0.5rad`,
/// `120mm`, `90deg/s`); bare numbers are rad or m, or deg for revolute joints with
/// `--degrees`. The count is checked by the robot model (E0803).
fn joint_values(
    flag: &str,
    texts: &[String],
    kinds: &[JointKind],
    degrees: bool,
    rate: bool,
) -> Result<Vec<f64>, CliError> {
    let per = if rate { "/s" } else { "" };
    texts
        .iter()
        .enumerate()
        .map(|(i, text)| {
            let kind = kinds.get(i).copied().unwrap_or(JointKind::Revolute);
            let (base, expected) = match (kind, rate) {
                (JointKind::Revolute, false) => ("rad", Dim::ANGLE),
                (JointKind::Revolute, true) => ("rad", Dim::new(0, 0, -1, 1)),
                (JointKind::Prismatic, false) => ("m", Dim::LENGTH),
                (JointKind::Prismatic, true) => ("m", Dim::VELOCITY),
            };
            let bad = |why: String| CliError::BadValue {
                message: format!("invalid value `{text}` for `{flag}` (joint {}): {why}", i + 1),
                help: format!(
                    "give a number with a unit such as `30deg{per}` or `0.5rad{per}` (`0.1m{per}` for a prismatic joint), or a bare number in {base}{per}"
                ),
            };
            let (value, unit) = number_with_unit(text).ok_or_else(|| bad("not a number".into()))?;
            let value = match unit {
                Some(unit) => {
                    let (scale, dim) = resolve_unit(&unit);
                    if dim != expected {
                        return Err(bad(format!(
                            "{} where {} is expected",
                            dim.phrase(),
                            expected.phrase()
                        )));
                    }
                    value * scale
                }
                None if degrees && kind == JointKind::Revolute => value.to_radians(),
                None => value,
            };
            if value.is_finite() {
                Ok(value)
            } else {
                Err(bad("not a finite number".into()))
            }
        })
        .collect()
}

/// `text` as a signed number with an optional unit (`-30 deg`), by the grammar.
fn number_with_unit(text: &str) -> Option<(f64, Option<imp_grammar::ast::Unit>)> {
    let mut expr = imp_grammar::parse_expr(text.trim()).ok()?;
    let mut sign = 1.0;
    while let ExprKind::Unary { op, operand } = expr.kind {
        if op == UnaryOp::Neg {
            sign = -sign;
        }
        expr = *operand;
    }
    match expr.kind {
        ExprKind::Number { value, unit, .. } => Some((sign * value, unit)),
        _ => None,
    }
}

/// The human-readable report: a header, a joint table and one block per quantity.
fn render(
    inspection: &Inspection,
    file: &str,
    tip: &str,
    gravity: &Vector3<f64>,
    q: &[f64],
    qd: &[f64],
) -> String {
    let mut out = String::new();
    let width = inspection
        .joints
        .iter()
        .map(|name| name.chars().count())
        .max()
        .unwrap_or(0)
        .max(5);
    let _ = writeln!(
        out,
        "robot    {file}, tip `{tip}`, {} joints",
        inspection.joints.len()
    );
    let _ = writeln!(
        out,
        "gravity  {} m/s²",
        number::vector(&[gravity.x, gravity.y, gravity.z], "")
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<width$}  {:>12}  {:>12}  {:>12}  {:>12}",
        "joint", "q", "q̇", "C(q,q̇)q̇", "S(q)"
    );
    for (i, name) in inspection.joints.iter().enumerate() {
        let _ = writeln!(
            out,
            "{name:<width$}  {:>12}  {:>12}  {:>12}  {:>12}",
            number::number(q[i]),
            number::number(qd[i]),
            number::number(inspection.coriolis[i]),
            number::number(inspection.gravity[i])
        );
    }
    let vector = |values: &[f64]| {
        values
            .iter()
            .map(|v| format!("{:>12}", number::number(*v)))
            .collect::<Vec<_>>()
            .join("")
    };
    let matrix = |out: &mut String, title: &str, rows: &[Vec<f64>]| {
        let _ = writeln!(out, "\n{title}");
        for row in rows {
            let _ = writeln!(out, "  {}", vector(row));
        }
    };
    let _ = writeln!(
        out,
        "\ntip position X (m)\n  {}",
        vector(&inspection.position)
    );
    // The orientation as the language writes it (issue 12 §5): the unit quaternion of
    // `quat(w, x, y, z)` and the angles of `rpy(roll, pitch, yaw)`, R = Rz(yaw) Ry(pitch)
    // Rx(roll), URDF's fixed-axis convention (the JSON has the quaternion and R).
    let r = &inspection.orientation.matrix;
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    ));
    let (roll, pitch, yaw) = rotation.euler_angles();
    let _ = writeln!(
        out,
        "\ntip orientation (world ← tip)\n  quaternion (w, x, y, z)  {}\n  rpy (deg; Rz(yaw) Ry(pitch) Rx(roll))  {}",
        vector(&inspection.orientation.quaternion),
        vector(&[roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()])
    );
    matrix(
        &mut out,
        "Jacobian J (m/s per joint unit/s; rows x, y, z)",
        &inspection.jacobian,
    );
    let _ = writeln!(out, "\nJ̇q̇ (m/s²)\n  {}", vector(&inspection.jdot_qd));
    matrix(&mut out, "inertia I(q)", &inspection.mass_matrix);
    let mobility: Vec<Vec<f64>> = inspection.mobility.iter().map(|r| r.to_vec()).collect();
    matrix(&mut out, "mobility W = J I⁻¹ Jᵀ (1/kg)", &mobility);
    let _ = writeln!(
        out,
        "\nellipsoid of gyration (eigenvalue 1/kg, then unit axis)"
    );
    for (value, axis) in inspection
        .gyration
        .eigenvalues
        .iter()
        .zip(&inspection.gyration.axes)
    {
        let mass = if *value > 1e-12 {
            format!("apparent mass {}", number::quantity(1.0 / value, "kg"))
        } else {
            "no motion possible along this axis".to_string()
        };
        let _ = writeln!(
            out,
            "  {:>12}  {}   {mass}",
            number::number(*value),
            vector(axis)
        );
    }
    out
}
