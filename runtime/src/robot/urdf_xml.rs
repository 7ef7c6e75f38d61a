//! Reading URDF text: the XML elements imp uses, each with its line, and nothing else.
//!
//! imp reads a link's `<inertial>` and a joint's type, `<origin>`, `<parent>`, `<child>`,
//! `<axis>`, `<limit>` and `<dynamics>`. Everything else a URDF may hold — visuals,
//! collisions, materials and textures, meshes, `package://` URIs, transmissions, Gazebo
//! and other simulator tags, sensors, mimic and calibration elements, unknown elements
//! and attributes — is skipped without being looked at, as Pinocchio's reader does, so
//! a file written for another tool never fails over a part imp ignores. What imp does
//! read must be well formed: a missing required attribute, a number that does not parse
//! or is not finite, a vector of the wrong length, an element given twice, is
//! [`RobotError::MalformedUrdfElement`] (E0812) at the element's line and column, with
//! what the element needs. XML that does not parse is [`RobotError::MalformedUrdf`]
//! (E0802) at the reader's position.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::RobotError;

/// A link: its name and, when it has one, its `<inertial>` element.
pub(super) struct LinkElement {
    pub name: String,
    /// Line of the `<link>` element, 1-based.
    pub line: u32,
    pub inertial: Option<InertialElement>,
}

/// A link's `<inertial>`: mass in kg, the inertia about the centre of mass in kg·m²
/// (ixx, ixy, ixz, iyy, iyz, izz) in the frame `origin` places in the link frame.
pub(super) struct InertialElement {
    pub origin: Isometry3<f64>,
    pub mass: f64,
    pub inertia: [f64; 6],
}

/// The URDF joint types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum JointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
}

impl JointType {
    /// The word the URDF file uses for this type.
    pub fn word(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Floating => "floating",
            Self::Planar => "planar",
        }
    }

    const ALL: [Self; 6] = [
        Self::Revolute,
        Self::Continuous,
        Self::Prismatic,
        Self::Fixed,
        Self::Floating,
        Self::Planar,
    ];
}

/// A joint's `<limit>`: positions in rad or m, speed in rad/s or m/s, effort in N·m or N.
/// An attribute the file leaves out is 0, as in the URDF specification.
#[derive(Clone, Copy, Default)]
pub(super) struct LimitElement {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

/// A joint with what imp reads of it.
pub(super) struct JointElement {
    pub name: String,
    /// Line of the `<joint>` element, 1-based.
    pub line: u32,
    pub kind: JointType,
    /// The joint frame in the parent link's frame (identity when there is no `<origin>`).
    pub origin: Isometry3<f64>,
    pub parent: String,
    pub child: String,
    /// The axis in the joint frame, as written (not normalised); (1, 0, 0) by default.
    pub axis: Vector3<f64>,
    pub limit: LimitElement,
    /// Viscous damping (N·m·s/rad or N·s/m) and Coulomb friction (N·m or N).
    pub damping: f64,
    pub friction: f64,
}

/// The links and joints of a `<robot>`, in file order.
pub(super) struct RobotElement {
    pub links: Vec<LinkElement>,
    pub joints: Vec<JointElement>,
}

/// Parses URDF text into the elements imp uses.
pub(super) fn read(text: &str) -> Result<RobotElement, RobotError> {
    let document = roxmltree::Document::parse(text).map_err(|error| {
        let pos = error.pos();
        // roxmltree writes its position as `at ROW:COL` inside its message: say it once.
        let message = error.to_string().replace(&format!(" at {pos}"), "");
        RobotError::MalformedUrdf {
            reason: format!(
                "the XML does not parse at line {}, column {}: {message}",
                pos.row, pos.col
            ),
        }
    })?;
    let reader = Reader {
        document: &document,
    };
    let root = document.root_element();
    if root.tag_name().name() != "robot" {
        let (line, column) = reader.position(root);
        return Err(RobotError::MalformedUrdf {
            reason: format!(
                "the root element at line {line}, column {column} is `<{}>`, not `<robot>`",
                root.tag_name().name()
            ),
        });
    }
    let mut robot = RobotElement {
        links: Vec::new(),
        joints: Vec::new(),
    };
    for child in root.children().filter(roxmltree::Node::is_element) {
        match child.tag_name().name() {
            "link" => robot.links.push(reader.link(child)?),
            "joint" => robot.joints.push(reader.joint(child)?),
            // Materials, transmissions, Gazebo tags and anything else: not imp's business.
            _ => {}
        }
    }
    Ok(robot)
}

/// Reads elements of one document, turning byte offsets into lines and columns.
struct Reader<'d, 'input> {
    document: &'d roxmltree::Document<'input>,
}

type Node<'d, 'input> = roxmltree::Node<'d, 'input>;

impl<'d, 'input> Reader<'d, 'input> {
    /// The 1-based line and column where `node` starts.
    fn position(&self, node: Node<'d, 'input>) -> (u32, u32) {
        let pos = self.document.text_pos_at(node.range().start);
        (pos.row, pos.col)
    }

    /// E0812 at `node`, or at its attribute `attribute` when it has one.
    fn malformed(
        &self,
        node: Node<'d, 'input>,
        attribute: Option<&str>,
        problem: String,
        fix: String,
    ) -> RobotError {
        let start = attribute
            .and_then(|name| node.attribute_node(name))
            .map_or(node.range().start, |attr| attr.range_value().start);
        let pos = self.document.text_pos_at(start);
        RobotError::MalformedUrdfElement {
            line: pos.row,
            column: pos.col,
            problem,
            fix,
        }
    }

    /// The one child element `name` of `node`, if present; two of them is an error.
    fn only_child(
        &self,
        node: Node<'d, 'input>,
        name: &str,
    ) -> Result<Option<Node<'d, 'input>>, RobotError> {
        let mut found = node
            .children()
            .filter(|child| child.is_element() && child.tag_name().name() == name);
        let first = found.next();
        if let Some(second) = found.next() {
            let (line, _) = first.map_or((0, 0), |first| self.position(first));
            return Err(self.malformed(
                second,
                None,
                format!(
                    "`<{}>` has a second `<{name}>` (the first is on line {line})",
                    node.tag_name().name()
                ),
                format!("keep one `<{name}>` in each `<{}>`", node.tag_name().name()),
            ));
        }
        Ok(first)
    }

    /// The required child `name` of `node`.
    fn required_child(
        &self,
        node: Node<'d, 'input>,
        name: &str,
        fix: &str,
    ) -> Result<Node<'d, 'input>, RobotError> {
        self.only_child(node, name)?.ok_or_else(|| {
            self.malformed(
                node,
                None,
                format!("`<{}>` has no `<{name}>`", node.tag_name().name()),
                fix.to_string(),
            )
        })
    }

    /// The required attribute `name` of `node`, as text.
    fn required_attribute(
        &self,
        node: Node<'d, 'input>,
        name: &str,
        fix: &str,
    ) -> Result<&'d str, RobotError> {
        node.attribute(name)
            .ok_or_else(|| self.missing_attribute(node, name, fix))
    }

    /// E0812: `node` lacks the attribute `name`.
    fn missing_attribute(&self, node: Node<'d, 'input>, name: &str, fix: &str) -> RobotError {
        self.malformed(
            node,
            None,
            format!("`<{}>` has no `{name}` attribute", node.tag_name().name()),
            fix.to_string(),
        )
    }

    /// The attribute `name` of `node` as a finite number; `default` when it is absent.
    fn number(
        &self,
        node: Node<'d, 'input>,
        name: &str,
        default: Option<f64>,
        fix: &str,
    ) -> Result<f64, RobotError> {
        let Some(text) = node.attribute(name) else {
            return default.ok_or_else(|| self.missing_attribute(node, name, fix));
        };
        parse_finite(text).ok_or_else(|| {
            self.malformed(
                node,
                Some(name),
                format!(
                    "`{name}=\"{}\"` of `<{}>` is not a finite number",
                    shorten(text),
                    node.tag_name().name()
                ),
                fix.to_string(),
            )
        })
    }

    /// The attribute `name` of `node` as three finite numbers separated by spaces.
    fn vector(
        &self,
        node: Node<'d, 'input>,
        name: &str,
        default: [f64; 3],
        fix: &str,
    ) -> Result<Vector3<f64>, RobotError> {
        let Some(text) = node.attribute(name) else {
            return Ok(Vector3::from(default));
        };
        let mut values = [0.0; 3];
        let mut count = 0;
        let mut parts = text.split_ascii_whitespace();
        for part in parts.by_ref() {
            let value = parse_finite(part);
            match (values.get_mut(count), value) {
                (Some(slot), Some(value)) => *slot = value,
                _ => {
                    count = usize::MAX;
                    break;
                }
            }
            count += 1;
        }
        if count != 3 {
            return Err(self.malformed(
                node,
                Some(name),
                format!(
                    "`{name}=\"{}\"` of `<{}>` is not three finite numbers",
                    shorten(text),
                    node.tag_name().name()
                ),
                fix.to_string(),
            ));
        }
        Ok(Vector3::from(values))
    }

    /// An optional `<origin xyz rpy>` child of `node`: the identity when absent.
    fn origin(&self, node: Node<'d, 'input>) -> Result<Isometry3<f64>, RobotError> {
        let Some(origin) = self.only_child(node, "origin")? else {
            return Ok(Isometry3::identity());
        };
        let fix = "write `<origin xyz=\"X Y Z\" rpy=\"ROLL PITCH YAW\"/>` in m and rad";
        let xyz = self.vector(origin, "xyz", [0.0; 3], fix)?;
        let rpy = self.vector(origin, "rpy", [0.0; 3], fix)?;
        // URDF's rpy is fixed-axis roll about x, then pitch about y, then yaw about z.
        Ok(Isometry3::from_parts(
            Translation3::from(xyz),
            UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
        ))
    }

    fn link(&self, node: Node<'d, 'input>) -> Result<LinkElement, RobotError> {
        let name =
            self.required_attribute(node, "name", "give the link a name: `<link name=\"…\">`")?;
        let inertial = match self.only_child(node, "inertial")? {
            Some(inertial) => Some(self.inertial(inertial)?),
            None => None,
        };
        Ok(LinkElement {
            name: name.to_string(),
            line: self.position(node).0,
            inertial,
        })
    }

    fn inertial(&self, node: Node<'d, 'input>) -> Result<InertialElement, RobotError> {
        let mass = self.required_child(
            node,
            "mass",
            "give the `<inertial>` a `<mass value=\"…\"/>` in kg, or remove the `<inertial>` for a massless link",
        )?;
        let mass = self.number(
            mass,
            "value",
            None,
            "write the mass in kg: `<mass value=\"1.5\"/>`",
        )?;
        let fix = "write all six moments in kg·m²: `ixx`, `ixy`, `ixz`, `iyy`, `iyz`, `izz`";
        let inertia = self.required_child(node, "inertia", fix)?;
        let mut moments = [0.0; 6];
        for (slot, name) in moments
            .iter_mut()
            .zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"])
        {
            *slot = self.number(inertia, name, None, fix)?;
        }
        Ok(InertialElement {
            origin: self.origin(node)?,
            mass,
            inertia: moments,
        })
    }

    fn joint(&self, node: Node<'d, 'input>) -> Result<JointElement, RobotError> {
        let name = self.required_attribute(
            node,
            "name",
            "give the joint a name: `<joint name=\"…\" type=\"…\">`",
        )?;
        let types = JointType::ALL.map(JointType::word).join("`, `");
        let type_fix = format!("the joint types are `{types}`");
        let word = self.required_attribute(node, "type", &type_fix)?;
        let kind = JointType::ALL
            .into_iter()
            .find(|kind| kind.word() == word)
            .ok_or_else(|| {
                self.malformed(
                    node,
                    Some("type"),
                    format!("joint `{name}` has unknown type `{}`", shorten(word)),
                    type_fix.clone(),
                )
            })?;
        let link_of = |element: &str| -> Result<String, RobotError> {
            let fix = format!("name the joint's {element} link: `<{element} link=\"…\"/>`");
            let node = self.required_child(node, element, &fix)?;
            Ok(self.required_attribute(node, "link", &fix)?.to_string())
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let axis = match self.only_child(node, "axis")? {
            Some(axis) => self.vector(
                axis,
                "xyz",
                [1.0, 0.0, 0.0],
                "write the axis as three numbers in the joint frame: `<axis xyz=\"0 0 1\"/>`",
            )?,
            None => Vector3::x(),
        };
        let limit = match self.only_child(node, "limit")? {
            Some(limit) => {
                let fix = "write limits as numbers: `<limit lower=\"…\" upper=\"…\" velocity=\"…\" effort=\"…\"/>` (rad or m, per s, N·m or N)";
                LimitElement {
                    lower: self.number(limit, "lower", Some(0.0), fix)?,
                    upper: self.number(limit, "upper", Some(0.0), fix)?,
                    velocity: self.number(limit, "velocity", Some(0.0), fix)?,
                    effort: self.number(limit, "effort", Some(0.0), fix)?,
                }
            }
            None => LimitElement::default(),
        };
        let (damping, friction) = match self.only_child(node, "dynamics")? {
            Some(dynamics) => {
                let fix = "write `<dynamics damping=\"…\" friction=\"…\"/>` as numbers";
                (
                    self.number(dynamics, "damping", Some(0.0), fix)?,
                    self.number(dynamics, "friction", Some(0.0), fix)?,
                )
            }
            None => (0.0, 0.0),
        };
        Ok(JointElement {
            name: name.to_string(),
            line: self.position(node).0,
            kind,
            origin: self.origin(node)?,
            parent,
            child,
            axis,
            limit,
            damping,
            friction,
        })
    }
}

/// A number as URDF writes it (decimal, optional exponent), when it is finite.
fn parse_finite(text: &str) -> Option<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|value| value.is_finite())
}

/// At most 40 characters of a user's text, for quoting in a message.
fn shorten(text: &str) -> String {
    match text.char_indices().nth(40) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}
