//! `imp inspect`: kinematics and dynamics of a robot at a joint state.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use imp_runtime::robot::{
    self, Chain, RobotError, Workspace, coriolis, gravity_torque, gyration, jacobian, jdot_qd,
    mass_matrix, mobility,
};
use nalgebra::Vector3;
use serde::Serialize;

/// Flags of `imp inspect`.
#[derive(clap::Args)]
#[command(
    group(clap::ArgGroup::new("robot").required(true).args(["file", "urdf"])),
    after_help = "Units are SI: rad or m for joint values, N·m or N for torques, 1/kg for \
                  the mobility. With --json, matrices are arrays of rows, and \
                  gyration.axes[i] is the unit eigenvector of gyration.eigenvalues[i] \
                  (ascending)."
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

    /// Joint positions in rad or m, in chain order.
    #[arg(
        long,
        value_name = "Q1,Q2,…",
        value_delimiter = ',',
        allow_hyphen_values = true,
        required = true
    )]
    q: Vec<f64>,

    /// Joint velocities in rad/s or m/s, in chain order [default: all zero].
    #[arg(
        long,
        value_name = "QD1,QD2,…",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    qd: Option<Vec<f64>>,

    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

/// Everything `imp inspect` reports, in SI units, world frame; matrices are rows.
#[derive(Serialize)]
struct Inspection {
    /// Joint names in chain order.
    joints: Vec<String>,
    /// Tip origin X = L(q), m.
    position: [f64; 3],
    /// Translational Jacobian J(q), 3 × n.
    jacobian: Vec<Vec<f64>>,
    /// J̇q̇ at the tip origin, m/s².
    jdot_qd: [f64; 3],
    /// Joint-space inertia I(q), n × n.
    mass_matrix: Vec<Vec<f64>>,
    /// C(q, q̇)q̇.
    coriolis: Vec<f64>,
    /// S(q), the torque that holds the arm still against gravity.
    gravity: Vec<f64>,
    /// W = J I⁻¹ Jᵀ, 1/kg.
    mobility: [[f64; 3]; 3],
    /// The ellipsoid of gyration.
    gyration: GyrationReport,
}

#[derive(Serialize)]
struct GyrationReport {
    /// Eigenvalues of W, ascending, 1/kg.
    eigenvalues: [f64; 3],
    /// `axes[i]` is the unit eigenvector of `eigenvalues[i]`.
    axes: [[f64; 3]; 3],
}

/// Runs `imp inspect`.
pub fn run(args: InspectArgs) -> ExitCode {
    let gravity_override = match args.gravity.as_deref() {
        None => None,
        Some(&[x, y, z]) => Some(Vector3::new(x, y, z)),
        Some(values) => {
            let report = miette::miette!(
                help = "give three components in m/s², for example `--gravity 0,-9.81,0`",
                "--gravity needs 3 values, got {}",
                values.len()
            );
            eprintln!("{report:?}");
            return ExitCode::from(2);
        }
    };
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
            eprintln!("error: `imp inspect` needs FILE.imp or --urdf FILE --tip LINK");
            return ExitCode::from(2);
        };
        let text = match std::fs::read_to_string(urdf) {
            Ok(text) => text,
            Err(error) => {
                let report = miette::miette!(
                    help = "check the path given to --urdf",
                    "cannot read `{}`: {error}",
                    urdf.display()
                );
                eprintln!("{report:?}");
                return ExitCode::from(2);
            }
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
    let qd = args
        .qd
        .clone()
        .unwrap_or_else(|| vec![0.0; chain.n_joints()]);
    let mut inspection = match inspect(&chain, &args.q, &qd) {
        Ok(inspection) => inspection,
        Err(error) => return robot_error(error),
    };
    // A task's arm may stand on a base away from the world origin.
    for (p, b) in inspection.position.iter_mut().zip(base.iter()) {
        *p += b;
    }
    if args.json {
        match serde_json::to_string(&inspection) {
            Ok(json) => println!("{json}"),
            Err(error) => {
                eprintln!("error: cannot write JSON: {error}");
                return ExitCode::from(1);
            }
        }
    } else {
        print!(
            "{}",
            render(&inspection, &label, &tip, &gravity, &args.q, &qd)
        );
    }
    ExitCode::SUCCESS
}

fn robot_error(error: RobotError) -> ExitCode {
    eprintln!("{:?}", miette::Report::new(error));
    ExitCode::from(1)
}

/// Evaluates every reported quantity at (`q`, `qd`).
fn inspect(chain: &Chain, q: &[f64], qd: &[f64]) -> Result<Inspection, RobotError> {
    let mut ws = Workspace::new(chain);
    let tip = robot::forward_kinematics(chain, &mut ws, q)?
        .translation
        .vector;
    let j = jacobian(chain, &mut ws, q)?.fixed_rows::<3>(0).into_owned();
    let a = jdot_qd(chain, &mut ws, q, qd)?
        .fixed_rows::<3>(0)
        .into_owned();
    let m = mass_matrix(chain, &mut ws, q)?.clone();
    let c = coriolis(chain, &mut ws, q, qd)?.clone();
    let s = gravity_torque(chain, &mut ws, q)?.clone();
    let w = *mobility(chain, &mut ws, q)?;
    let g = *gyration(chain, &mut ws, q)?;
    let rows = |rows: usize, cols: usize, at: &dyn Fn(usize, usize) -> f64| {
        (0..rows)
            .map(|r| (0..cols).map(|c| positive_zero(at(r, c))).collect())
            .collect()
    };
    let n = chain.n_joints();
    Ok(Inspection {
        joints: chain.joint_names().map(str::to_string).collect(),
        position: [tip.x, tip.y, tip.z].map(positive_zero),
        jacobian: rows(3, n, &|r, c| j[(r, c)]),
        jdot_qd: [a.x, a.y, a.z].map(positive_zero),
        mass_matrix: rows(n, n, &|r, c| m[(r, c)]),
        coriolis: c.iter().copied().map(positive_zero).collect(),
        gravity: s.iter().copied().map(positive_zero).collect(),
        mobility: std::array::from_fn(|r| std::array::from_fn(|c| positive_zero(w[(r, c)]))),
        gyration: GyrationReport {
            eigenvalues: std::array::from_fn(|k| positive_zero(g.eigenvalues[k])),
            axes: std::array::from_fn(|k| std::array::from_fn(|r| positive_zero(g.axes[(r, k)]))),
        },
    })
}

/// `x` with a negative zero turned positive, so that reports never show `-0`.
fn positive_zero(x: f64) -> f64 {
    x + 0.0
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
        "gravity  ({}, {}, {}) m/s²",
        gravity.x, gravity.y, gravity.z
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
            "{name:<width$}  {:>12.6}  {:>12.6}  {:>12.6}  {:>12.6}",
            q[i], qd[i], inspection.coriolis[i], inspection.gravity[i]
        );
    }
    let vector = |values: &[f64]| {
        values
            .iter()
            .map(|v| format!("{v:>12.6}"))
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
            format!("apparent mass {:.6} kg", 1.0 / value)
        } else {
            "no motion possible along this axis".to_string()
        };
        let _ = writeln!(out, "  {value:>12.6}  {}   {mass}", vector(axis));
    }
    out
}
