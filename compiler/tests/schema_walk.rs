//! Every property the schema accepts does what it says, or is refused with a
//! code (issue 10 §7).
//!
//! The test walks the schema (`imp_compiler::schema`, the one place the
//! language's heads and properties are defined): every head of every block,
//! its own value, every property and every property of a group. Each must have
//! a case below, two versions of one statement that differ only in that
//! property (its value, or the property against an alternative to it). Both
//! versions are compiled in a small file; the first must compile cleanly, and
//! the second must either compile to a different program (lowering consumed
//! the property) or be refused with the stated code. A property that lowering
//! drops makes the two programs equal, and a property added to the schema
//! without a case fails the walk.

use imp_compiler::schema::{self, Block, Kind};
use imp_compiler::{Files, compile};

/// Where a case's statement goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Host {
    Planar,
    Spherical,
    Urdf,
    /// After `urdf "…"`: the statement replaces the robot's first line.
    UrdfClauses,
    Endpoint,
    Task,
    /// A task on the Panda with an end-point inertia (orientation, issue 12).
    Spatial,
    World,
}

/// What the second version must do.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// Compile to a different program.
    Differs,
    /// Be refused with this code.
    Refused(&'static str),
}

struct Case {
    /// `head.property`, `head` for the head's own value, `head.group.property`.
    slot: &'static str,
    host: Host,
    a: &'static str,
    b: &'static str,
    expect: Expect,
}

const fn case(slot: &'static str, host: Host, a: &'static str, b: &'static str) -> Case {
    Case {
        slot,
        host,
        a,
        b,
        expect: Expect::Differs,
    }
}

const fn refused(
    slot: &'static str,
    host: Host,
    a: &'static str,
    b: &'static str,
    code: &'static str,
) -> Case {
    Case {
        slot,
        host,
        a,
        b,
        expect: Expect::Refused(code),
    }
}

use Host::*;

const LINK: &str = "link c length 0.2 m, mass 1 kg";

const CASES: &[Case] = &[
    // ---------------------------------------------------------- planar robot
    case(
        "link.length",
        Planar,
        LINK,
        "link c length 0.1 m, mass 1 kg",
    ),
    case("link.mass", Planar, LINK, "link c length 0.2 m, mass 2 kg"),
    case(
        "link.com",
        Planar,
        "link c length 0.2 m, mass 1 kg, com 0.05 m",
        "link c length 0.2 m, mass 1 kg, com 0.1 m",
    ),
    case(
        "link.inertia",
        Planar,
        "link c length 0.2 m, mass 1 kg, inertia 0.01 kg*m^2",
        "link c length 0.2 m, mass 1 kg, inertia 0.02 kg*m^2",
    ),
    case(
        "link.friction",
        Planar,
        "link c length 0.2 m, mass 1 kg, friction 0.1 N*m*s/rad",
        "link c length 0.2 m, mass 1 kg, friction 0.2 N*m*s/rad",
    ),
    case(
        "link.effort",
        Planar,
        "link c length 0.2 m, mass 1 kg, effort 50 N*m",
        "link c length 0.2 m, mass 1 kg, effort 60 N*m",
    ),
    case(
        "link.range",
        Planar,
        "link c length 0.2 m, mass 1 kg, range (-170 deg, 170 deg)",
        "link c length 0.2 m, mass 1 kg, range (-160 deg, 170 deg)",
    ),
    case(
        "gravity",
        Planar,
        "gravity (0, -9.81) m/s^2",
        "gravity (0, -5) m/s^2",
    ),
    case("base", Planar, "base (0 m, 0 m)", "base (0.01 m, 0 m)"),
    // ------------------------------------------------------- spherical robot
    case("height", Spherical, "height 0.5 m", "height 0.4 m"),
    case(
        "travel",
        Spherical,
        "travel (0.3 m, 1.0 m)",
        "travel (0.2 m, 1.0 m)",
    ),
    case(
        "column.mass",
        Spherical,
        "column mass 8 kg, inertia 0.2 kg*m^2",
        "column mass 9 kg, inertia 0.2 kg*m^2",
    ),
    case(
        "column.inertia",
        Spherical,
        "column mass 8 kg, inertia 0.2 kg*m^2",
        "column mass 8 kg, inertia 0.3 kg*m^2",
    ),
    case(
        "boom.mass",
        Spherical,
        "boom mass 4 kg, length 1.0 m",
        "boom mass 5 kg, length 1.0 m",
    ),
    case(
        "boom.length",
        Spherical,
        "boom mass 4 kg, length 1.0 m",
        "boom mass 4 kg, length 0.9 m",
    ),
    case(
        "boom.inertia",
        Spherical,
        "boom mass 4 kg, length 1.0 m, inertia 0.3 kg*m^2",
        "boom mass 4 kg, length 1.0 m, inertia 0.4 kg*m^2",
    ),
    case(
        "friction",
        Spherical,
        "friction 0.1 N*m*s/rad",
        "friction 0.2 N*m*s/rad",
    ),
    case("effort", Spherical, "effort 100 N*m", "effort 110 N*m"),
    // ------------------------------------------------------------ URDF robot
    case(
        "urdf.tip",
        UrdfClauses,
        "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\" {",
        "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand\" {",
    ),
    case(
        "urdf.base",
        UrdfClauses,
        "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\" base \"panda_link0\" {",
        "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\" base \"panda_link1\" {",
    ),
    case(
        "gravity@urdf",
        Urdf,
        "gravity (0, 0, -9.81) m/s^2",
        "gravity (0, 0, -5) m/s^2",
    ),
    // -------------------------------------------------------------- endpoint
    case("mass@endpoint", Endpoint, "mass 2 kg", "mass 3 kg"),
    refused(
        "inertia@endpoint",
        Endpoint,
        "mass 2 kg",
        "mass 2 kg\n    inertia 0.1 kg*m^2",
        "E0415",
    ),
    // ---------------------------------------------------------------- guard
    case(
        "guard.link",
        Task,
        "guard g link 1 radius 30 mm",
        "guard g link 2 radius 30 mm",
    ),
    case(
        "guard.along",
        Task,
        "guard g link 1 along 0.5 radius 30 mm",
        "guard g link 1 along 0.8 radius 30 mm",
    ),
    case(
        "guard.offset",
        Task,
        "guard g link 1 offset (0.1 m, 0 m) radius 30 mm",
        "guard g link 1 offset (0.1 m, 0.02 m) radius 30 mm",
    ),
    case(
        "guard.radius",
        Task,
        "guard g link 1 radius 30 mm",
        "guard g link 1 radius 40 mm",
    ),
    // ---------------------------------------------------------------- valley
    case(
        "valley.at",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m",
        "valley v at (0.45 m, 0.3 m) stiffness 100 N/m",
    ),
    case(
        "valley.path",
        Task,
        "valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) over 2 s stiffness 100 N/m",
        "valley v path line((0.3 m, 0.25 m), (0.6 m, 0.3 m)) over 2 s stiffness 100 N/m",
    ),
    case(
        "valley.over",
        Task,
        "valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) over 2 s stiffness 100 N/m",
        "valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) over 3 s stiffness 100 N/m",
    ),
    case(
        "valley.period",
        Task,
        "valley v path circle((0.4 m, 0.3 m), 50 mm) period 4 s stiffness 100 N/m",
        "valley v path circle((0.4 m, 0.3 m), 50 mm) period 5 s stiffness 100 N/m",
    ),
    case(
        "valley.smooth",
        Task,
        "valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) over 2 s stiffness 100 N/m",
        "valley v path line((0.3 m, 0.2 m), (0.6 m, 0.3 m)) over 2 s smooth stiffness 100 N/m",
    ),
    case(
        "valley.stiffness",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m",
        "valley v at (0.5 m, 0.3 m) stiffness 120 N/m",
    ),
    case(
        "valley.damping",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m damping 5 N*s/m",
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m damping 6 N*s/m",
    ),
    case(
        "valley.tolerance",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m",
        "valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position 1 mm)",
    ),
    case(
        "valley.tolerance.force",
        Task,
        "valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position 1 mm)",
        "valley v at (0.5 m, 0.3 m) tolerance (force 12 N, position 1 mm)",
    ),
    case(
        "valley.tolerance.position",
        Task,
        "valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position 1 mm)",
        "valley v at (0.5 m, 0.3 m) tolerance (force 10 N, position 2 mm)",
    ),
    case(
        "valley.orientation",
        Spatial,
        "valley v orientation rpy(180 deg, 0 deg, 0 deg) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
        "valley v orientation rpy(180 deg, 0 deg, 90 deg) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    case(
        "valley.angle",
        Spatial,
        "valley v orientation axis(0, 0, 1) angle 30 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
        "valley v orientation axis(0, 0, 1) angle 40 deg rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    case(
        "valley.to",
        Spatial,
        "valley v orientation rpy(180 deg, 0 deg, 0 deg) to rpy(180 deg, 0 deg, 90 deg) over 2 s rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
        "valley v orientation rpy(180 deg, 0 deg, 0 deg) to rpy(180 deg, 0 deg, 45 deg) over 2 s rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    case(
        "valley.rotational stiffness",
        Spatial,
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 12 N*m/rad rotational damping 1 N*m*s/rad",
    ),
    case(
        "valley.rotational damping",
        Spatial,
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad",
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 10 N*m/rad rotational damping (1, 2, 1) N*m*s/rad",
    ),
    case(
        "valley.tolerance.torque",
        Spatial,
        "valley v orientation quat(0, 1, 0, 0) tolerance (torque 1 N*m, angle 2 deg)",
        "valley v orientation quat(0, 1, 0, 0) tolerance (torque 2 N*m, angle 2 deg)",
    ),
    case(
        "valley.tolerance.angle",
        Spatial,
        "valley v orientation quat(0, 1, 0, 0) tolerance (torque 1 N*m, angle 2 deg)",
        "valley v orientation quat(0, 1, 0, 0) tolerance (torque 1 N*m, angle 3 deg)",
    ),
    case(
        "valley.bound",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m bound 2 N",
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m bound 3 N",
    ),
    case(
        "valley.free",
        Task,
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m free (1, 0) damping 20 N*s/m",
        "valley v at (0.5 m, 0.3 m) stiffness 100 N/m free (0, 1) damping 20 N*s/m",
    ),
    // ----------------------------------------------------------------- press
    case(
        "press.at",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m",
        "press p at (0.5 m, 0.31 m) normal (0, -1) force 10 N stiffness 2 kN/m",
    ),
    case(
        "press.normal",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m",
        "press p at (0.5 m, 0.3 m) normal (0, 1) force 10 N stiffness 2 kN/m",
    ),
    case(
        "press.force",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 12 N stiffness 2 kN/m",
    ),
    case(
        "press.stiffness",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 3 kN/m",
    ),
    case(
        "press.tolerance",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N tolerance (force 10 N, position 5 mm)",
    ),
    case(
        "press.tolerance.force",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N tolerance (force 10 N, position 5 mm)",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N tolerance (force 12 N, position 5 mm)",
    ),
    case(
        "press.tolerance.position",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N tolerance (force 10 N, position 5 mm)",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N tolerance (force 10 N, position 4 mm)",
    ),
    case(
        "press.damping",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m damping 60 N*s/m",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m damping 70 N*s/m",
    ),
    case(
        "press.speed",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m speed 50 mm/s",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m speed 40 mm/s",
    ),
    case(
        "press.bound",
        Task,
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m bound 20 N",
        "press p at (0.5 m, 0.3 m) normal (0, -1) force 10 N stiffness 2 kN/m bound 30 N",
    ),
    // ------------------------------------------------------------------ hill
    case(
        "hill.point",
        Task,
        "hill h point at (0.4 m, 0.2 m) radius 50 mm height 0.5 J",
        "hill h sphere at (0.4 m, 0.2 m) core 10 mm radius 50 mm height 0.5 J",
    ),
    case(
        "hill.sphere",
        Task,
        "hill h sphere at (0.4 m, 0.2 m) core 10 mm radius 50 mm height 0.5 J",
        "hill h point at (0.4 m, 0.2 m) radius 50 mm height 0.5 J",
    ),
    case(
        "hill.segment",
        Task,
        "hill h segment from (0.2 m, 0.5 m) to (0.6 m, 0.5 m) radius 30 mm height 0.5 J",
        "hill h box at (0.4 m, 0.5 m) size (0.4 m, 0.001 m) radius 30 mm height 0.5 J",
    ),
    case(
        "hill.box",
        Task,
        "hill h box at (0.1 m, 0.6 m) size (0.1 m, 0.05 m) radius 20 mm height 1 J",
        "hill h sphere at (0.1 m, 0.6 m) core 50 mm radius 20 mm height 1 J",
    ),
    case(
        "hill.halfspace",
        Task,
        "hill h halfspace normal (0, 1) through (0 m, 0.05 m) radius 30 mm height 2 J",
        "hill h segment from (-1 m, 0.05 m) to (1 m, 0.05 m) radius 30 mm height 2 J",
    ),
    case(
        "hill.at",
        Task,
        "hill h at (0.4 m, 0.2 m) radius 50 mm height 0.5 J",
        "hill h at (0.4 m, 0.25 m) radius 50 mm height 0.5 J",
    ),
    case(
        "hill.follows",
        Task,
        "hill h follows ball radius 50 mm height 0.5 J",
        "hill h follows cart radius 50 mm height 0.5 J",
    ),
    case(
        "hill.core",
        Task,
        "hill h sphere at (0.4 m, 0.2 m) core 10 mm radius 50 mm height 0.5 J",
        "hill h sphere at (0.4 m, 0.2 m) core 20 mm radius 50 mm height 0.5 J",
    ),
    case(
        "hill.from",
        Task,
        "hill h segment from (0.2 m, 0.5 m) to (0.6 m, 0.5 m) radius 30 mm height 0.5 J",
        "hill h segment from (0.25 m, 0.5 m) to (0.6 m, 0.5 m) radius 30 mm height 0.5 J",
    ),
    case(
        "hill.to",
        Task,
        "hill h segment from (0.2 m, 0.5 m) to (0.6 m, 0.5 m) radius 30 mm height 0.5 J",
        "hill h segment from (0.2 m, 0.5 m) to (0.65 m, 0.5 m) radius 30 mm height 0.5 J",
    ),
    case(
        "hill.size",
        Task,
        "hill h box at (0.1 m, 0.6 m) size (0.1 m, 0.05 m) radius 20 mm height 1 J",
        "hill h box at (0.1 m, 0.6 m) size (0.1 m, 0.06 m) radius 20 mm height 1 J",
    ),
    case(
        "hill.normal",
        Task,
        "hill h halfspace normal (0, 1) through (0 m, 0.05 m) radius 30 mm height 2 J",
        "hill h halfspace normal (0.1, 1) through (0 m, 0.05 m) radius 30 mm height 2 J",
    ),
    case(
        "hill.through",
        Task,
        "hill h halfspace normal (0, 1) through (0 m, 0.05 m) radius 30 mm height 2 J",
        "hill h halfspace normal (0, 1) through (0 m, 0.06 m) radius 30 mm height 2 J",
    ),
    case(
        "hill.radius",
        Task,
        "hill h at (0.4 m, 0.2 m) radius 50 mm height 0.5 J",
        "hill h at (0.4 m, 0.2 m) radius 60 mm height 0.5 J",
    ),
    case(
        "hill.height",
        Task,
        "hill h at (0.4 m, 0.2 m) radius 50 mm height 0.5 J",
        "hill h at (0.4 m, 0.2 m) radius 50 mm height 0.6 J",
    ),
    // ---------------------------------------------------------------- damper
    case("damper", Task, "damper d 5 N*s/m", "damper d 6 N*s/m"),
    case(
        "damper.damping",
        Task,
        "damper d damping 5 N*s/m",
        "damper d damping 6 N*s/m",
    ),
    case(
        "damper.force",
        Task,
        "damper d force -(5 N*s/m) * v",
        "damper d force -(6 N*s/m) * v",
    ),
    case(
        "damper.reference",
        Task,
        "damper d 5 N*s/m reference (0.1 m/s, 0 m/s)",
        "damper d 5 N*s/m reference (0.2 m/s, 0 m/s)",
    ),
    case(
        "damper.admittance",
        Task,
        "damper d admittance 0.01 m/N/s power",
        "damper d admittance 0.02 m/N/s power",
    ),
    case(
        "damper.power",
        Task,
        "damper d admittance 0.01 m/N/s power",
        "damper d admittance 0.01 m/N/s manipulation weight 20 N^2*s^2/m^2",
    ),
    case(
        "damper.manipulation",
        Task,
        "damper d admittance 0.01 m/N/s manipulation weight 20 N^2*s^2/m^2",
        "damper d admittance 0.01 m/N/s power",
    ),
    case(
        "damper.weight",
        Task,
        "damper d admittance 0.01 m/N/s manipulation weight 20 N^2*s^2/m^2",
        "damper d admittance 0.01 m/N/s manipulation weight 30 N^2*s^2/m^2",
    ),
    case(
        "damper.rotational",
        Spatial,
        "damper d rotational 0.5 N*m*s/rad",
        "damper d rotational (0.5, 0.5, 0.2) N*m*s/rad",
    ),
    // ---------------------------------------------- spring, field and force
    case(
        "spring.potential",
        Task,
        "spring s potential 0.5 * 10 N/m * ((x - 0.5 m)^2 + (y - 0.3 m)^2)",
        "spring s potential 0.5 * 20 N/m * ((x - 0.5 m)^2 + (y - 0.3 m)^2)",
    ),
    case(
        "field.force",
        Task,
        "field f force -(10 N/m) * (p - (0.5 m, 0.3 m))",
        "field f force -(20 N/m) * (p - (0.5 m, 0.3 m))",
    ),
    case(
        "force",
        Task,
        "force push (1 N, 0 N)",
        "force push (2 N, 0 N)",
    ),
    case(
        "torque",
        Spatial,
        "torque twist (0 N*m, 0 N*m, 0.1 N*m)",
        "torque twist (0 N*m, 0.1 N*m, 0.1 N*m)",
    ),
    // --------------------------------------------------- joint-space fields
    case(
        "posture.q",
        Task,
        "posture r q (0 deg, 90 deg) stiffness 1 N*m/rad",
        "posture r q (10 deg, 90 deg) stiffness 1 N*m/rad",
    ),
    case(
        "posture.stiffness",
        Task,
        "posture r q (0 deg, 90 deg) stiffness 1 N*m/rad",
        "posture r q (0 deg, 90 deg) stiffness 2 N*m/rad",
    ),
    case(
        "posture.damping",
        Task,
        "posture r q (0 deg, 90 deg) stiffness 1 N*m/rad damping 0.1 N*m*s/rad",
        "posture r q (0 deg, 90 deg) stiffness 1 N*m/rad damping 0.2 N*m*s/rad",
    ),
    case(
        "barrier.joints",
        Task,
        "barrier b joints range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
    ),
    case(
        "barrier.joint",
        Task,
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
        "barrier b joint 2 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
    ),
    case(
        "barrier.range",
        Task,
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
        "barrier b joint 1 range (-160 deg, 170 deg) margin 10 deg height 0.2 J",
    ),
    case(
        "barrier.margin",
        Task,
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
        "barrier b joint 1 range (-170 deg, 170 deg) margin 12 deg height 0.2 J",
    ),
    case(
        "barrier.height",
        Task,
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.2 J",
        "barrier b joint 1 range (-170 deg, 170 deg) margin 10 deg height 0.3 J",
    ),
    // ---------------------------------------------------- limit, workspace
    case(
        "limit.speed",
        Task,
        "limit speed 100 m/s",
        "limit speed 200 m/s",
    ),
    case(
        "limit.rotational speed",
        Spatial,
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad; limit rotational speed 100 rad/s",
        "valley v orientation quat(0, 1, 0, 0) rotational stiffness 10 N*m/rad rotational damping 1 N*m*s/rad; limit rotational speed 200 rad/s",
    ),
    case(
        "limit.force",
        Task,
        "limit force 1000 N",
        "limit force 2000 N",
    ),
    case(
        "workspace.from",
        Task,
        "workspace from (0 m, 0 m) to (0.8 m, 0.8 m)",
        "workspace from (0.05 m, 0 m) to (0.8 m, 0.8 m)",
    ),
    case(
        "workspace.to",
        Task,
        "workspace from (0 m, 0 m) to (0.8 m, 0.8 m)",
        "workspace from (0 m, 0 m) to (0.85 m, 0.8 m)",
    ),
    // ----------------------------------------------------------------- world
    case(
        "start.q",
        World,
        "start q (40 deg, 60 deg)",
        "start q (45 deg, 60 deg)",
    ),
    case(
        "start.qd",
        World,
        "start q (40 deg, 60 deg) qd (0 rad/s, 0 rad/s)",
        "start q (40 deg, 60 deg) qd (0.1 rad/s, 0 rad/s)",
    ),
    case(
        "wall.normal",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m",
        "wall w normal (0.1, 1) through (0 m, 0.1 m) stiffness 50 kN/m",
    ),
    case(
        "wall.through",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m",
        "wall w normal (0, 1) through (0 m, 0.05 m) stiffness 50 kN/m",
    ),
    case(
        "wall.stiffness",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m",
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 60 kN/m",
    ),
    case(
        "wall.friction",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m friction 0.3",
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m friction 0.4",
    ),
    case(
        "wall.viscous",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m viscous 2 N*s/m",
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m viscous 3 N*s/m",
    ),
    case(
        "wall.damping",
        World,
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m damping 10 N*s/m",
        "wall w normal (0, 1) through (0 m, 0.1 m) stiffness 50 kN/m damping 20 N*s/m",
    ),
    case(
        "patch.at",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
        "patch p at (0.3 m, 0.55 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
    ),
    case(
        "patch.normal",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
        "patch p at (0.3 m, 0.5 m) normal (0.1, 1) size 100 mm stiffness 50 kN/m",
    ),
    case(
        "patch.size",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 120 mm stiffness 50 kN/m",
    ),
    case(
        "patch.along",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m along (-1, 0)",
    ),
    case(
        "patch.radius",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m radius 1 mm",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m radius 2 mm",
    ),
    case(
        "patch.stiffness",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 60 kN/m",
    ),
    case(
        "patch.damping",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m damping 10 N*s/m",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m damping 20 N*s/m",
    ),
    case(
        "patch.friction",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m friction 0.3",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m friction 0.4",
    ),
    case(
        "patch.viscous",
        World,
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m viscous 2 N*s/m",
        "patch p at (0.3 m, 0.5 m) normal (0, 1) size 100 mm stiffness 50 kN/m viscous 3 N*s/m",
    ),
    case(
        "box.at",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m",
        "box b at (0.3 m, 0.55 m) size (40 mm, 100 mm) stiffness 50 kN/m",
    ),
    case(
        "box.size",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m",
        "box b at (0.3 m, 0.5 m) size (50 mm, 100 mm) stiffness 50 kN/m",
    ),
    case(
        "box.orientation",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m orientation 20 deg",
    ),
    case(
        "box.angle",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m orientation axis(0, 0, 1) angle 20 deg",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m orientation axis(0, 0, 1) angle 30 deg",
    ),
    case(
        "box.radius",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m radius 1 mm",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m radius 2 mm",
    ),
    case(
        "box.stiffness",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 60 kN/m",
    ),
    case(
        "box.damping",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m damping 10 N*s/m",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m damping 20 N*s/m",
    ),
    case(
        "box.friction",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m friction 0.3",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m friction 0.4",
    ),
    case(
        "box.viscous",
        World,
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m viscous 2 N*s/m",
        "box b at (0.3 m, 0.5 m) size (40 mm, 100 mm) stiffness 50 kN/m viscous 3 N*s/m",
    ),
    case(
        "workpiece.mass",
        World,
        "workpiece part mass 0.5 kg",
        "workpiece part mass 0.6 kg",
    ),
    refused(
        "workpiece.inertia",
        World,
        "workpiece part mass 0.5 kg",
        "workpiece part mass 0.5 kg inertia 0.001 kg*m^2",
        "E0415",
    ),
    // Where a workpiece waits is read only for one a phase grasps before any
    // releases it (issue 13 §5); held from the start, as here, it is refused.
    refused(
        "workpiece.at",
        World,
        "workpiece part mass 0.5 kg",
        "workpiece part mass 0.5 kg at (0.5 m, 0.3 m)",
        "E0452",
    ),
    case(
        "noise.strength",
        World,
        "noise strength 0.01 N^2*s",
        "noise strength 0.02 N^2*s",
    ),
    case(
        "noise.torque",
        World,
        "noise strength 0.01 N^2*s torque 0.001 N^2*m^2*s",
        "noise strength 0.01 N^2*s torque 0.002 N^2*m^2*s",
    ),
    case(
        "noise.seed",
        World,
        "noise strength 0.01 N^2*s seed 1",
        "noise strength 0.01 N^2*s seed 2",
    ),
    case(
        "invader.path",
        World,
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s",
        "invader third path line((0 m, 0.75 m), (0.8 m, 0.7 m)) over 5 s",
    ),
    case(
        "invader.over",
        World,
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s",
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 6 s",
    ),
    case(
        "invader.period",
        World,
        "invader third path circle((0.4 m, 0.3 m), 0.2 m) period 4 s",
        "invader third path circle((0.4 m, 0.3 m), 0.2 m) period 5 s",
    ),
    case(
        "invader.smooth",
        World,
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s",
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s smooth",
    ),
    case(
        "invader.radius",
        World,
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s radius 10 mm",
        "invader third path line((0 m, 0.7 m), (0.8 m, 0.7 m)) over 5 s radius 20 mm",
    ),
    refused(
        "model.error",
        World,
        "model error mass +20 %",
        "model mass +20 %",
        "E0403",
    ),
    case(
        "model.mass",
        World,
        "model error mass +20 %",
        "model error mass +30 %",
    ),
    case(
        "model.length",
        World,
        "model error length +2 %",
        "model error length +3 %",
    ),
    case(
        "model.friction",
        World,
        "model error friction +20 %",
        "model error friction +30 %",
    ),
    case(
        "sensing.force",
        World,
        "sensing force on",
        "sensing force off",
    ),
    case("duration", World, "duration 2 s", "duration 3 s"),
    case("dt", World, "dt 1 ms", "dt 2 ms"),
];

const PLANAR: &str = "robot arm = planar {
    link upper length 0.5 m, mass 2 kg
    link fore length 0.4 m, mass 1.5 kg
    gravity (0, -9.81) m/s^2
";

const SPHERICAL: &str = "robot arm = spherical {
    height 0.5 m
    travel (0.3 m, 1.0 m)
    column mass 8 kg, inertia 0.2 kg*m^2
    boom mass 4 kg, length 1.0 m
    gravity (0, 0, -9.81) m/s^2
";

const URDF: &str = "robot panda = urdf \"robots/panda.urdf\" tip \"panda_hand_tcp\" {
    gravity (0, 0, -9.81) m/s^2
";

/// The file a case's statement is placed in. Lines of the template with the
/// statement's head are replaced by it (a robot's links are added to).
fn file(host: Host, line: &str) -> String {
    let head = line.split_whitespace().next().unwrap_or("");
    let put = |template: &str, at: Host| -> String {
        let mut lines: Vec<String> = template
            .lines()
            .filter(|l| host != at || head == "link" || l.split_whitespace().next() != Some(head))
            .map(str::to_string)
            .collect();
        if host == at {
            lines.push(format!("    {line}"));
        }
        lines.join("\n") + "\n"
    };
    let planar = !matches!(host, Spherical | Urdf | UrdfClauses | Spatial);
    let mut out = String::new();
    match host {
        Spherical => out += &put(SPHERICAL, Spherical),
        Urdf | Spatial => out += &put(URDF, Urdf),
        UrdfClauses => {
            let mut lines: Vec<&str> = URDF.lines().collect();
            lines[0] = line;
            out += &(lines.join("\n") + "\n");
        }
        _ => out += &put(PLANAR, Planar),
    }
    out += "}\n";
    out += "endpoint {\n";
    out += &put("    mass 2 kg\n", Endpoint);
    if host == Spatial {
        out += "    inertia 0.05 kg*m^2\n";
    }
    out += "}\n";
    let (goal, ball, cart) = if planar {
        (
            "(0.5 m, 0.3 m)",
            "circle((0.4 m, 0.3 m), 0.1 m) period 4 s",
            "line((0 m, 0.6 m), (0.8 m, 0.6 m)) over 5 s",
        )
    } else {
        (
            "(0.45 m, 0.2 m, 0.7 m)",
            "circle((0.4 m, 0.3 m, 0.6 m), 0.1 m) period 4 s",
            "line((0 m, 0.6 m, 0.5 m), (0.8 m, 0.6 m, 0.5 m)) over 5 s",
        )
    };
    let task = format!(
        "task t {{\n    valley goal at {goal} stiffness 100 N/m\n    damper air 20 N*s/m\n"
    );
    out += &put(&task, if host == Spatial { Spatial } else { Task });
    out += "}\n";
    let world = format!("world {{\n    invader ball path {ball}\n    invader cart path {cart}\n");
    out += &put(&world, World);
    out += "}\n";
    out
}

/// The URDFs the templates name, from memory.
struct Robots;

impl Files for Robots {
    fn read(&self, path: &str) -> Result<String, String> {
        match path {
            "examples/robots/panda.urdf" => {
                Ok(include_str!("../../examples/robots/panda.urdf").to_string())
            }
            other => Err(format!("no file `{other}` in this test")),
        }
    }
}

fn codes(diags: &[imp_compiler::Diag]) -> Vec<String> {
    diags
        .iter()
        .filter(|d| d.is_error())
        .map(|d| {
            let code = miette::Diagnostic::code(d).map_or_else(String::new, |c| c.to_string());
            format!("{code} {d}")
        })
        .collect()
}

/// Every slot of the schema, as the cases name them.
fn slots() -> Vec<String> {
    let mut out = Vec::new();
    for block in schema::BLOCKS {
        let suffix = match block {
            Block::Urdf => "@urdf",
            Block::Endpoint => "@endpoint",
            _ => "",
        };
        for head in block.heads() {
            // Heads shared between blocks are the same statement; the
            // primitives of a phase are those of a task.
            let name = |tail: &str| format!("{}{tail}{suffix}", head.name);
            if head.value.is_some() {
                out.push(name(""));
            }
            for prop in head.props {
                out.push(name(&format!(".{}", prop.name)));
                if let Kind::Group(inner) = prop.kind {
                    for p in inner {
                        out.push(name(&format!(".{}.{}", prop.name, p.name)));
                    }
                }
            }
        }
    }
    for prop in schema::URDF_CLAUSES {
        out.push(format!("urdf.{}", prop.name));
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_property_of_the_schema_has_a_case() {
    let missing: Vec<String> = slots()
        .into_iter()
        .filter(|s| !CASES.iter().any(|c| c.slot == s))
        .collect();
    assert!(
        missing.is_empty(),
        "these slots of the schema have no case in schema_walk.rs: {missing:?}"
    );
    let stale: Vec<&str> = CASES
        .iter()
        .map(|c| c.slot)
        .filter(|c| !slots().iter().any(|s| s == c))
        .collect();
    assert!(
        stale.is_empty(),
        "cases for slots the schema does not have: {stale:?}"
    );
}

#[test]
fn every_property_is_consumed_or_refused() {
    let mut failures = Vec::new();
    for c in CASES {
        let (fa, fb) = (file(c.host, c.a), file(c.host, c.b));
        let a = compile(&fa, "examples/walk.imp", &Robots);
        let b = compile(&fb, "examples/walk.imp", &Robots);
        if a.has_errors() {
            failures.push(format!(
                "{}: the first version does not compile: {:?}\n{fa}",
                c.slot,
                codes(&a.diags)
            ));
            continue;
        }
        match c.expect {
            Expect::Differs => {
                if b.has_errors() {
                    failures.push(format!(
                        "{}: the second version does not compile: {:?}\n{fb}",
                        c.slot,
                        codes(&b.diags)
                    ));
                    continue;
                }
                let ra: Vec<String> = a.programs.iter().map(|p| p.to_ron()).collect();
                let rb: Vec<String> = b.programs.iter().map(|p| p.to_ron()).collect();
                if ra == rb {
                    failures.push(format!(
                        "{}: changing it does not change the program (lowering ignores it)",
                        c.slot
                    ));
                }
            }
            Expect::Refused(code) => {
                let found = codes(&b.diags);
                if !found.iter().any(|d| d.starts_with(code)) {
                    failures.push(format!(
                        "{}: expected {code} for the second version, found {found:?}",
                        c.slot
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
