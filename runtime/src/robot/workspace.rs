//! The workspace: every buffer the algorithms write, allocated once per chain.
//!
//! Following Pinocchio's model/data split, a [`Chain`] holds constant parameters and a
//! [`Workspace`] holds all scratch and results, so no algorithm allocates after
//! [`Workspace::new`]. The workspace also remembers the joint state its stages were last
//! evaluated at: asking for the Jacobian, the mass matrix and the gravity torque at the
//! same `q` runs the forward-kinematics stage once.

use nalgebra::{
    DMatrix, DVector, Dyn, Isometry3, Matrix3, Matrix6xX, OMatrix, Rotation3, Translation3, U3,
    UnitQuaternion, Vector3, Vector6,
};

use super::{Chain, RobotError};

/// Which cached results are up to date (bit flags).
pub(crate) mod fresh {
    pub const POSITION: u32 = 1 << 0;
    pub const VELOCITY: u32 = 1 << 1;
    pub const JACOBIAN: u32 = 1 << 2;
    pub const JDOT_QD: u32 = 1 << 3;
    pub const MASS_MATRIX: u32 = 1 << 4;
    pub const CHOLESKY: u32 = 1 << 5;
    pub const CORIOLIS: u32 = 1 << 6;
    pub const GRAVITY: u32 = 1 << 7;
    pub const MOBILITY: u32 = 1 << 8;
    pub const GYRATION: u32 = 1 << 9;
    /// Everything that depends on q̇ (and on q).
    pub const VELOCITY_DEPENDENT: u32 = VELOCITY | JDOT_QD | CORIOLIS;
}

/// The ellipsoid of gyration of the paper's Appendix I: the eigen-decomposition of the
/// end-point mobility W.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyration {
    /// Eigenvalues of W in ascending order, 1/kg: the inverse apparent masses along the axes.
    pub eigenvalues: Vector3<f64>,
    /// Unit eigenvectors, world axes; column `i` belongs to `eigenvalues[i]`. Each column's
    /// largest-magnitude component is positive.
    pub axes: Matrix3<f64>,
}

/// All buffers for one [`Chain`]: sized at construction, never resized.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) n: usize,
    pub(crate) chain_id: u64,
    pub(crate) fresh: u32,
    pub(crate) q: DVector<f64>,
    pub(crate) qd: DVector<f64>,

    // Position stage (forward kinematics), world frame.
    /// Orientation of each body, world ← body.
    pub(crate) rotation: Vec<Matrix3<f64>>,
    /// Origin of each body (on its joint axis), m.
    pub(crate) origin: Vec<Vector3<f64>>,
    /// Unit axis of each joint, world axes.
    pub(crate) axis: Vec<Vector3<f64>>,
    /// Centre of mass of each body, m.
    pub(crate) com: Vec<Vector3<f64>>,
    /// Rotational inertia of each body about its centre of mass, world axes, kg·m².
    pub(crate) inertia: Vec<Matrix3<f64>>,
    /// Orientation of the tip frame, world ← tip.
    pub(crate) tip_rotation: Matrix3<f64>,
    /// Origin of the tip frame X = L(q), m.
    pub(crate) tip_position: Vector3<f64>,

    // Velocity stage, world frame, at q̈ = 0 and without gravity.
    /// Angular velocity of each body, rad/s.
    pub(crate) omega: Vec<Vector3<f64>>,
    /// Angular acceleration of each body at q̈ = 0, rad/s².
    pub(crate) omega_dot: Vec<Vector3<f64>>,
    /// Acceleration of each body origin at q̈ = 0, m/s².
    pub(crate) acceleration: Vec<Vector3<f64>>,

    // Results.
    pub(crate) jacobian: Matrix6xX<f64>,
    pub(crate) jdot_qd: Vector6<f64>,
    pub(crate) mass_matrix: DMatrix<f64>,
    pub(crate) cholesky: DMatrix<f64>,
    pub(crate) coriolis: DVector<f64>,
    pub(crate) gravity: DVector<f64>,
    pub(crate) friction: DVector<f64>,
    pub(crate) inverse_dynamics: DVector<f64>,
    pub(crate) qdd: DVector<f64>,
    pub(crate) mobility: Matrix3<f64>,
    pub(crate) gyration: Gyration,

    // Scratch.
    pub(crate) composite_mass: Vec<f64>,
    pub(crate) composite_first_moment: Vec<Vector3<f64>>,
    pub(crate) composite_inertia: Vec<Matrix3<f64>>,
    pub(crate) scratch_omega_dot: Vec<Vector3<f64>>,
    /// Angular part of each joint's unit spatial motion, world axes.
    pub(crate) motion_angular: Vec<Vector3<f64>>,
    /// Velocity of the body point at the world origin under each joint's unit motion.
    pub(crate) motion_linear: Vec<Vector3<f64>>,
    pub(crate) scratch_acceleration: Vec<Vector3<f64>>,
    pub(crate) mobility_factor: OMatrix<f64, Dyn, U3>,
}

impl Workspace {
    /// Allocates every buffer the algorithms need for `chain`.
    pub fn new(chain: &Chain) -> Self {
        let n = chain.n_joints();
        let vectors = vec![Vector3::zeros(); n];
        let matrices = vec![Matrix3::zeros(); n];
        Self {
            n,
            chain_id: chain.id(),
            fresh: 0,
            q: DVector::zeros(n),
            qd: DVector::zeros(n),
            rotation: matrices.clone(),
            origin: vectors.clone(),
            axis: vectors.clone(),
            com: vectors.clone(),
            inertia: matrices.clone(),
            tip_rotation: Matrix3::identity(),
            tip_position: Vector3::zeros(),
            omega: vectors.clone(),
            omega_dot: vectors.clone(),
            acceleration: vectors.clone(),
            jacobian: Matrix6xX::zeros(n),
            jdot_qd: Vector6::zeros(),
            mass_matrix: DMatrix::zeros(n, n),
            cholesky: DMatrix::zeros(n, n),
            coriolis: DVector::zeros(n),
            gravity: DVector::zeros(n),
            friction: DVector::zeros(n),
            inverse_dynamics: DVector::zeros(n),
            qdd: DVector::zeros(n),
            mobility: Matrix3::zeros(),
            gyration: Gyration {
                eigenvalues: Vector3::zeros(),
                axes: Matrix3::identity(),
            },
            composite_mass: vec![0.0; n],
            composite_first_moment: vectors.clone(),
            composite_inertia: matrices,
            scratch_omega_dot: vectors.clone(),
            motion_angular: vectors.clone(),
            motion_linear: vectors.clone(),
            scratch_acceleration: vectors,
            mobility_factor: OMatrix::<f64, Dyn, U3>::zeros(n),
        }
    }

    /// Number of joints this workspace was sized for.
    pub fn n_joints(&self) -> usize {
        self.n
    }

    /// Forgets every cached result, so the next call recomputes from scratch.
    pub fn invalidate(&mut self) {
        self.fresh = 0;
    }

    /// Copies every result `source` holds, with the joint state it was evaluated at,
    /// into this workspace, so that calls at that state are served from the copy
    /// instead of being recomputed. Copies only when both workspaces belong to the
    /// same chain (the same [`Chain`] or a clone of it: equal parameters, hence
    /// bit-identical results); returns whether it copied. Allocates nothing.
    ///
    /// The simulator uses this when the controller's model and the plant are one arm:
    /// the plant's forward dynamics at the state the controller just ticked at needs
    /// exactly the I(q), its Cholesky factor, C(q, q̇)q̇ and S(q) the controller formed.
    pub fn copy_results_from(&mut self, source: &Workspace) -> bool {
        if source.chain_id != self.chain_id || source.n != self.n {
            return false;
        }
        self.fresh = source.fresh;
        // The nalgebra buffers are copied as slices, one `memcpy` each (their
        // `copy_from` loops over the elements; the simulator copies twice a step).
        self.q.as_mut_slice().copy_from_slice(source.q.as_slice());
        self.qd.as_mut_slice().copy_from_slice(source.qd.as_slice());
        self.rotation.copy_from_slice(&source.rotation);
        self.origin.copy_from_slice(&source.origin);
        self.axis.copy_from_slice(&source.axis);
        self.com.copy_from_slice(&source.com);
        self.inertia.copy_from_slice(&source.inertia);
        self.tip_rotation = source.tip_rotation;
        self.tip_position = source.tip_position;
        self.omega.copy_from_slice(&source.omega);
        self.omega_dot.copy_from_slice(&source.omega_dot);
        self.acceleration.copy_from_slice(&source.acceleration);
        self.jacobian
            .as_mut_slice()
            .copy_from_slice(source.jacobian.as_slice());
        self.jdot_qd = source.jdot_qd;
        self.mass_matrix
            .as_mut_slice()
            .copy_from_slice(source.mass_matrix.as_slice());
        self.cholesky
            .as_mut_slice()
            .copy_from_slice(source.cholesky.as_slice());
        self.coriolis
            .as_mut_slice()
            .copy_from_slice(source.coriolis.as_slice());
        self.gravity
            .as_mut_slice()
            .copy_from_slice(source.gravity.as_slice());
        self.friction
            .as_mut_slice()
            .copy_from_slice(source.friction.as_slice());
        self.inverse_dynamics
            .as_mut_slice()
            .copy_from_slice(source.inverse_dynamics.as_slice());
        self.qdd
            .as_mut_slice()
            .copy_from_slice(source.qdd.as_slice());
        self.mobility = source.mobility;
        self.gyration = source.gyration;
        // Scratch that later stages may read as the intermediate of an earlier one.
        self.composite_mass.copy_from_slice(&source.composite_mass);
        self.composite_first_moment
            .copy_from_slice(&source.composite_first_moment);
        self.composite_inertia
            .copy_from_slice(&source.composite_inertia);
        self.scratch_omega_dot
            .copy_from_slice(&source.scratch_omega_dot);
        self.motion_angular.copy_from_slice(&source.motion_angular);
        self.motion_linear.copy_from_slice(&source.motion_linear);
        self.scratch_acceleration
            .copy_from_slice(&source.scratch_acceleration);
        self.mobility_factor
            .as_mut_slice()
            .copy_from_slice(source.mobility_factor.as_slice());
        true
    }

    /// Pose of the tip frame in the world frame, from the last evaluation at some q.
    pub fn tip(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.tip_position),
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                self.tip_rotation,
            )),
        )
    }

    /// Position of the tip origin X = L(q) in m, world frame.
    pub fn tip_position(&self) -> Vector3<f64> {
        self.tip_position
    }

    /// Orientation of the tip frame as a rotation matrix, world ← tip.
    pub fn tip_rotation(&self) -> &Matrix3<f64> {
        &self.tip_rotation
    }

    /// The 6 × n spatial Jacobian of the tip: rows 0–2 map q̇ to the tip-origin linear
    /// velocity (m/s), rows 3–5 to the tip angular velocity (rad/s), world axes.
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }

    /// The 3 × n translational Jacobian J(q) of the tip origin, world axes.
    pub fn linear_jacobian(
        &self,
    ) -> nalgebra::MatrixView<'_, f64, U3, Dyn, nalgebra::U1, nalgebra::U6> {
        self.jacobian.fixed_rows::<3>(0)
    }

    /// J̇q̇ as a 6-vector: tip-origin linear acceleration (m/s², rows 0–2) and angular
    /// acceleration (rad/s², rows 3–5) at q̈ = 0, world axes.
    pub fn jdot_qd(&self) -> &Vector6<f64> {
        &self.jdot_qd
    }

    /// The joint-space inertia I(q) of eq. (11), n × n.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    /// The velocity-product torque C(q, q̇) of eq. (11) (that is, C(q, q̇)q̇), N·m or N.
    pub fn coriolis(&self) -> &DVector<f64> {
        &self.coriolis
    }

    /// The gravity torque S(q) of eq. (11), N·m or N.
    pub fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }

    /// The friction torque V(q̇) of eq. (11), N·m or N.
    pub fn friction(&self) -> &DVector<f64> {
        &self.friction
    }

    /// The joint acceleration q̈ from the last [`forward_dynamics`](super::forward_dynamics).
    pub fn qdd(&self) -> &DVector<f64> {
        &self.qdd
    }

    /// The end-point mobility W = J I⁻¹ Jᵀ (Appendix I), 1/kg, world axes.
    pub fn mobility(&self) -> &Matrix3<f64> {
        &self.mobility
    }

    /// The ellipsoid of gyration from the last [`gyration`](super::gyration).
    pub fn gyration(&self) -> &Gyration {
        &self.gyration
    }

    /// Checks that this workspace fits `chain` and forgets its cache if `chain` is not the
    /// chain it last served.
    pub(crate) fn adopt(&mut self, chain: &Chain) -> Result<(), RobotError> {
        if chain.n_joints() != self.n {
            return Err(RobotError::WorkspaceMismatch {
                workspace: self.n,
                chain: chain.n_joints(),
            });
        }
        if chain.id() != self.chain_id {
            self.chain_id = chain.id();
            self.fresh = 0;
        }
        Ok(())
    }

    pub(crate) fn is_fresh(&self, flag: u32) -> bool {
        self.fresh & flag == flag
    }
}

/// Checks a joint-space input: length `n`, every entry finite.
pub(crate) fn check_joint_vector(
    what: &'static str,
    values: &[f64],
    n: usize,
) -> Result<(), RobotError> {
    if values.len() != n {
        return Err(RobotError::WrongJointCount {
            what,
            expected: n,
            got: values.len(),
        });
    }
    if let Some(index) = values.iter().position(|x| !x.is_finite()) {
        return Err(RobotError::NonFinite { what, index });
    }
    Ok(())
}

/// Whether `values` equals `cached` bit for bit.
pub(crate) fn same_values(values: &[f64], cached: &DVector<f64>) -> bool {
    values.len() == cached.len()
        && values
            .iter()
            .zip(cached.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{self, PlanarLink};

    fn bits(values: &[f64]) -> Vec<u64> {
        values.iter().map(|x| x.to_bits()).collect()
    }

    /// A workspace that copied another's results holds the source's numbers to the bit,
    /// and its cache then serves forward dynamics at the source's state exactly as a
    /// workspace that computed everything afresh: every buffer a served stage reads
    /// was copied with its flag. Another chain's results are not copied.
    #[test]
    fn copied_results_are_the_sources_to_the_bit() {
        let chain = Chain::from_urdf_str(
            include_str!("../../../examples/robots/panda.urdf"),
            "panda_hand_tcp",
            None,
        )
        .unwrap();
        let q = [0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8];
        let qd = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.6];
        let tau = [1.0, -2.0, 0.5, 3.0, -0.1, 0.2, 0.05];
        let mut source = Workspace::new(&chain);
        robot::tick(&chain, &mut source, &q, &qd).unwrap();
        robot::forward_dynamics(&chain, &mut source, &q, &qd, &tau).unwrap();
        robot::mobility(&chain, &mut source, &q).unwrap();
        // The copy was last evaluated elsewhere.
        let mut copy = Workspace::new(&chain);
        robot::tick(&chain, &mut copy, &[0.0; 7], &[0.0; 7]).unwrap();
        assert!(copy.copy_results_from(&source));
        assert_eq!(copy.fresh, source.fresh);
        for (copied, original) in [
            (copy.jacobian().as_slice(), source.jacobian().as_slice()),
            (copy.jdot_qd().as_slice(), source.jdot_qd().as_slice()),
            (
                copy.mass_matrix().as_slice(),
                source.mass_matrix().as_slice(),
            ),
            (copy.cholesky.as_slice(), source.cholesky.as_slice()),
            (copy.coriolis().as_slice(), source.coriolis().as_slice()),
            (copy.gravity().as_slice(), source.gravity().as_slice()),
            (copy.friction().as_slice(), source.friction().as_slice()),
            (copy.qdd().as_slice(), source.qdd().as_slice()),
            (copy.mobility().as_slice(), source.mobility().as_slice()),
            (
                copy.mobility_factor.as_slice(),
                source.mobility_factor.as_slice(),
            ),
            (
                copy.tip_position().as_slice(),
                source.tip_position().as_slice(),
            ),
        ] {
            assert_eq!(bits(copied), bits(original));
        }
        let other_tau = [0.5, 1.0, -1.5, 0.3, 0.2, -0.4, 0.1];
        let mut afresh = Workspace::new(&chain);
        let expected = bits(
            robot::forward_dynamics(&chain, &mut afresh, &q, &qd, &other_tau)
                .unwrap()
                .as_slice(),
        );
        let served = bits(
            robot::forward_dynamics(&chain, &mut copy, &q, &qd, &other_tau)
                .unwrap()
                .as_slice(),
        );
        assert_eq!(served, expected);

        let planar = Chain::planar(
            &[PlanarLink::uniform(0.5, 2.0), PlanarLink::uniform(0.4, 1.5)],
            Vector3::zeros(),
        )
        .unwrap();
        let mut unrelated = Workspace::new(&planar);
        assert!(!unrelated.copy_results_from(&source));
    }
}
