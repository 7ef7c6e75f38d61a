//! Errors of robot models and of the algorithms that run on them (codes E0801–E0899).

use miette::Diagnostic;
use thiserror::Error;

/// Everything that can go wrong while building a robot model or evaluating it.
///
/// Codes are stable: a code is never renumbered or reused.
#[derive(Debug, Clone, PartialEq, Error, Diagnostic)]
pub enum RobotError {
    /// A link name that the robot description does not contain.
    #[error("unknown link `{name}`")]
    #[diagnostic(code(E0801), help("the robot's links are: {known}"))]
    UnknownLink {
        /// The name that was asked for.
        name: String,
        /// The link names that exist, comma separated.
        known: String,
    },

    /// The URDF text could not be parsed, or describes something impossible.
    #[error("malformed URDF: {reason}")]
    #[diagnostic(
        code(E0802),
        help(
            "check the file against the URDF specification (a `<robot>` of `<link>` and `<joint>` elements forming a tree)"
        )
    )]
    MalformedUrdf {
        /// What is wrong, in words.
        reason: String,
    },

    /// An element of the URDF that imp reads is malformed: a required attribute or child
    /// element is missing, a number does not parse or is not finite, a vector does not
    /// have three numbers, an element is given twice, or a joint type is unknown.
    #[error("malformed URDF element at line {line}, column {column}: {problem}")]
    #[diagnostic(code(E0812), help("{fix}"))]
    MalformedUrdfElement {
        /// The 1-based line of the element (or of the attribute's value).
        line: u32,
        /// The 1-based column, in characters.
        column: u32,
        /// What is wrong, in words.
        problem: String,
        /// How to write it instead.
        fix: String,
    },

    /// A joint-space vector with the wrong number of entries.
    #[error("expected {expected} {what} values, got {got}")]
    #[diagnostic(code(E0803), help("give one value per movable joint, in chain order"))]
    WrongJointCount {
        /// Which vector: `q`, `q̇`, `τ`, …
        what: &'static str,
        /// The number of movable joints of the chain.
        expected: usize,
        /// The number of values given.
        got: usize,
    },

    /// The tip link does not hang below the base link.
    #[error("link `{tip}` is not below link `{base}`")]
    #[diagnostic(
        code(E0804),
        help(
            "choose a base link that is an ancestor of the tip link, or omit the base to start at the root"
        )
    )]
    TipNotBelowBase {
        /// The tip link asked for.
        tip: String,
        /// The base link asked for.
        base: String,
    },

    /// No movable joint lies between the base and the tip.
    #[error("no movable joint between `{base}` and `{tip}`")]
    #[diagnostic(
        code(E0805),
        help(
            "a robot needs at least one revolute, continuous or prismatic joint on the path from its base to its tip"
        )
    )]
    NoMovableJoint {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },

    /// A joint type that a serial chain cannot represent lies on the path.
    #[error("joint `{joint}` of type `{kind}` cannot be part of a serial chain")]
    #[diagnostic(
        code(E0806),
        help(
            "only revolute, continuous, prismatic and fixed joints may lie between the base and the tip"
        )
    )]
    UnsupportedJoint {
        /// The joint name.
        joint: String,
        /// Its URDF type.
        kind: String,
    },

    /// A physical parameter that is not finite, or out of its range.
    #[error("invalid parameter: {reason}")]
    #[diagnostic(
        code(E0807),
        help(
            "masses must be finite and non-negative, lengths and inertias finite, joint axes non-zero"
        )
    )]
    InvalidParameter {
        /// What is wrong, in words.
        reason: String,
    },

    /// A workspace used with a chain it was not built for.
    #[error("workspace built for {workspace} joints used with a chain of {chain} joints")]
    #[diagnostic(
        code(E0808),
        help("build one `Workspace::new(&chain)` per chain and keep it with that chain")
    )]
    WorkspaceMismatch {
        /// Joints the workspace was sized for.
        workspace: usize,
        /// Joints of the chain.
        chain: usize,
    },

    /// The joint-space inertia is not positive definite, so it cannot be inverted.
    ///
    /// Massless links are allowed anywhere; only an inertia that cannot be inverted is
    /// refused, by the algorithms that invert it (forward dynamics, mobility, gyration).
    #[error("the joint-space inertia is not positive definite at this state: {joints}")]
    #[diagnostic(
        code(E0809),
        help(
            "give the links these joints move a mass and an inertia (a URDF `<inertial>`), or end the chain at a tip above them"
        )
    )]
    SingularInertia {
        /// Which joints, in words: the joints that move nothing, or the first joint whose
        /// motion only repeats the joints before it, or the non-finite entries.
        joints: String,
    },

    /// A joint value that is NaN or infinite: `q[1] (zero-based; joint 2 from the base)`,
    /// so that the index cannot be read as the value.
    #[error("{what}[{index}] (zero-based; joint {} from the base) is not finite", .index + 1)]
    #[diagnostic(
        code(E0810),
        help("joint positions and velocities must be finite numbers")
    )]
    NonFinite {
        /// Which vector.
        what: &'static str,
        /// The zero-based index of the offending value.
        index: usize,
    },

    /// An eigen-decomposition that did not converge (non-finite or enormous values).
    #[error("the {what} eigen-decomposition did not converge")]
    #[diagnostic(
        code(E0811),
        help(
            "this happens only with non-finite or astronomically large robot parameters; check the model's lengths and inertias"
        )
    )]
    NoConvergence {
        /// Which decomposition.
        what: &'static str,
    },
}

#[cfg(test)]
mod tests {
    use super::RobotError;

    /// E0810 names the entry by its index, zero-based as in the code and counted from
    /// the base as in the command line's "joint 2", never as "value 1".
    #[test]
    fn a_non_finite_entry_is_named_by_its_index_not_read_as_a_value() {
        let second = RobotError::NonFinite {
            what: "q",
            index: 1,
        };
        assert_eq!(
            second.to_string(),
            "q[1] (zero-based; joint 2 from the base) is not finite"
        );
        let first = RobotError::NonFinite {
            what: "q̇",
            index: 0,
        };
        assert_eq!(
            first.to_string(),
            "q̇[0] (zero-based; joint 1 from the base) is not finite"
        );
    }
}
