//! The task's geometry in the plot plane: the arm's links and joints, its reach, the
//! hills, walls and invaders, projected (or sliced) onto the plane a figure draws.

use imp_runtime::field::{FieldSet, Hill, HillShape, MovingPoint};
use imp_runtime::program::{Program, RobotSpec, SurfaceShape};
use imp_runtime::robot::JointKind;
use imp_runtime::world::{Arm, Scaling, Solid, build_arm};
use nalgebra::{Isometry3, Translation3, Vector3};

use super::Failure;
use super::geometry::{self, Bounds, Point};

/// The plane a figure draws, as two world axes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Plane {
    Xy,
    Xz,
    Yz,
}

impl Plane {
    /// The world axes across and up the page, and the one out of it.
    pub fn axes(self) -> (usize, usize, usize) {
        match self {
            Plane::Xy => (0, 1, 2),
            Plane::Xz => (0, 2, 1),
            Plane::Yz => (1, 2, 0),
        }
    }

    /// The axis names, e.g. `("x", "y", "z")`.
    pub fn names(self) -> (&'static str, &'static str, &'static str) {
        let name = |i: usize| ["x", "y", "z"][i];
        let (a, b, c) = self.axes();
        (name(a), name(b), name(c))
    }
}

/// The reachable region of the end-point in the plot plane: an annulus about `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach {
    /// m, world frame.
    pub center: Vector3<f64>,
    /// Outer radius, m: every link stretched out (an upper bound for 3-D chains).
    pub outer: f64,
    /// Inner radius, m (zero unless a planar arm's longest link exceeds the others).
    pub inner: f64,
}

/// A hill or a wall drawn in the plane: where its field reaches, the solid part, the
/// line to stroke, and where its name goes.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub name: String,
    /// Outline of the points the field reaches (shaded lightly); may be empty.
    pub reach: Vec<Point>,
    /// Outline of the shape itself (shaded strongly); may be empty.
    pub body: Vec<Point>,
    /// A line to stroke: a segment hill, a plane's trace; may be empty.
    pub edge: Vec<Point>,
    /// The hill's centre (for a plane: a point of its trace), where the label goes.
    pub center: Option<Point>,
}

/// A program with its arm and compiled fields, seen in one plane.
pub struct Scene<'p> {
    pub program: &'p Program,
    pub arm: Arm,
    pub plane: Plane,
    /// The compiled primitives of each phase.
    pub fields: Vec<FieldSet>,
    /// The world's invaders: name, motion (timed from the start of the run), radius m.
    pub invaders: Vec<(String, MovingPoint, f64)>,
}

impl<'p> Scene<'p> {
    /// Builds the arm (as specified, no model error) and every phase's fields.
    pub fn new(
        program: &'p Program,
        urdf: Option<&str>,
        plane: Option<Plane>,
    ) -> Result<Self, Failure> {
        let plane = plane.unwrap_or(Plane::Xy);
        if program.space == 2 && plane != Plane::Xy {
            return Err(Failure::Usage(format!(
                "task `{}` is planar: only `--plane xy` can be drawn",
                program.task
            )));
        }
        let arm = build_arm(&program.robot, Scaling::default(), 0.0, urdf)
            .map_err(|e| Failure::Task(format!("cannot build the robot: {e}")))?;
        let names: Vec<String> = program
            .world
            .invaders
            .iter()
            .map(|i| i.name.clone())
            .collect();
        let fields = program
            .phases
            .iter()
            .map(|phase| {
                FieldSet::new(phase, &names, &arm.limits).map_err(|(name, e)| {
                    Failure::Task(format!("phase `{}`: `{name}`: {e}", phase.name))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let invaders = program
            .world
            .invaders
            .iter()
            .map(|i| (i.name.clone(), MovingPoint::new(&i.motion), i.radius))
            .collect();
        Ok(Self {
            program,
            arm,
            plane,
            fields,
            invaders,
        })
    }

    /// A world point in the plot plane, m.
    pub fn project(&self, p: &Vector3<f64>) -> Point {
        let (a, b, _) = self.plane.axes();
        (p[a], p[b])
    }

    /// The world point at plane coordinates `(u, v)` and out-of-plane coordinate `w`.
    pub fn unproject(&self, (u, v): Point, w: f64) -> Vector3<f64> {
        let (a, b, c) = self.plane.axes();
        let mut p = Vector3::zeros();
        p[a] = u;
        p[b] = v;
        if self.program.space == 3 {
            p[c] = w;
        }
        p
    }

    /// The arm drawn as a chain of points, world frame: the base, each joint's body
    /// origin in turn, then the end-point. Consecutive repeats are dropped.
    ///
    /// This walks the chain's joint placements itself (as the runtime's forward
    /// kinematics does), because the workspace keeps body origins to itself.
    pub fn skeleton(&self, q: &[f64]) -> Vec<Vector3<f64>> {
        let chain = &self.arm.chain;
        let mut pose = Isometry3::identity();
        let mut points = vec![self.arm.base];
        for (joint, &value) in chain.joints().iter().zip(q) {
            pose *= joint.placement;
            let axis = joint.axis.into_inner();
            pose *= match joint.kind {
                JointKind::Revolute => Isometry3::rotation(axis * value),
                JointKind::Prismatic => Isometry3::from_parts(
                    Translation3::from(axis * value),
                    nalgebra::UnitQuaternion::identity(),
                ),
            };
            points.push(self.arm.base + pose.translation.vector);
        }
        pose *= *chain.tip();
        points.push(self.arm.base + pose.translation.vector);
        points.dedup_by(|a, b| (*a - *b).norm() < 1e-12);
        points
    }

    /// The end-point's reachable annulus. The centre is the last joint origin that
    /// no joint moves (the base of a planar arm, the shoulder of a spherical one); the
    /// outer radius adds up every placement after it, the tip offset and the longest
    /// prismatic travel.
    pub fn reach(&self) -> Reach {
        let chain = &self.arm.chain;
        let n = chain.n_joints();
        // Joint origins (before each joint's own motion) at a few fixed configurations.
        let samples: Vec<Vec<f64>> = [0.0, 0.7, -1.3, 2.1]
            .iter()
            .map(|s| {
                (0..n)
                    .map(|i| {
                        let (lo, hi) = self.arm.limits.get(i).copied().unwrap_or((-1.0, 1.0));
                        let value = s * (1.0 + 0.37 * i as f64);
                        value.clamp(lo.max(-3.0), hi.min(3.0))
                    })
                    .collect()
            })
            .collect();
        let origins = |q: &[f64]| -> Vec<Vector3<f64>> {
            let mut pose = Isometry3::identity();
            let mut out = Vec::with_capacity(n);
            for (joint, &value) in chain.joints().iter().zip(q) {
                pose *= joint.placement;
                out.push(self.arm.base + pose.translation.vector);
                let axis = joint.axis.into_inner();
                pose *= match joint.kind {
                    JointKind::Revolute => Isometry3::rotation(axis * value),
                    JointKind::Prismatic => Isometry3::from_parts(
                        Translation3::from(axis * value),
                        nalgebra::UnitQuaternion::identity(),
                    ),
                };
            }
            out
        };
        let all: Vec<Vec<Vector3<f64>>> = samples.iter().map(|q| origins(q)).collect();
        let fixed = (0..n)
            .take_while(|&i| all.iter().all(|o| (o[i] - all[0][i]).norm() < 1e-9))
            .last();
        let center = fixed.map_or(self.arm.base, |i| all[0][i]);
        // Placements after the centre, and every prismatic travel from the centre's
        // joint on (a prismatic joint at the centre moves everything after it).
        let from = fixed.unwrap_or(0);
        let mut outer = chain.tip().translation.vector.norm();
        for (i, joint) in chain.joints().iter().enumerate().skip(from) {
            if fixed.is_none_or(|f| i > f) {
                outer += joint.placement.translation.vector.norm();
            }
            if joint.kind == JointKind::Prismatic {
                let (lo, hi) = self.arm.limits.get(i).copied().unwrap_or((0.0, 0.0));
                let travel = lo.abs().max(hi.abs());
                outer += if travel.is_finite() { travel } else { 0.0 };
            }
        }
        let inner = match &self.program.robot {
            RobotSpec::Planar { links, .. } => {
                let total: f64 = links.iter().map(|l| l.length).sum();
                let longest = links.iter().map(|l| l.length).fold(0.0, f64::max);
                (2.0 * longest - total).max(0.0)
            }
            _ => 0.0,
        };
        Reach {
            center,
            outer,
            inner,
        }
    }

    /// The reach annulus cut by the plot plane at out-of-plane coordinate `w` (for a
    /// planar arm, the annulus itself): (centre, outer, inner) radii, m.
    pub fn reach_in_plane(&self, w: Option<f64>) -> Option<(Point, f64, f64)> {
        let reach = self.reach();
        let (_, _, c) = self.plane.axes();
        let center = self.project(&reach.center);
        if self.program.space == 2 {
            return Some((center, reach.outer, reach.inner));
        }
        let offset = w.map_or(0.0, |w| w - reach.center[c]);
        let section = |r: f64| (r * r - offset * offset).max(0.0).sqrt();
        (reach.outer > offset.abs()).then(|| (center, section(reach.outer), section(reach.inner)))
    }

    /// A default view: the declared workspace, or the reach box about the reach centre.
    pub fn workspace_view(&self) -> Bounds {
        if let Some((from, to)) = &self.program.limits.workspace {
            let (a, b, _) = self.plane.axes();
            let get = |v: &Vec<f64>, i: usize| v.get(i).copied().unwrap_or(0.0);
            if let Some(bounds) =
                Bounds::around([(get(from, a), get(from, b)), (get(to, a), get(to, b))])
                && bounds.width() > 0.0
                && bounds.height() > 0.0
            {
                return bounds;
            }
        }
        let reach = self.reach();
        let (cx, cy) = self.project(&reach.center);
        let r = reach.outer.max(0.1);
        Bounds {
            x0: cx - r,
            x1: cx + r,
            y0: cy - r,
            y1: cy + r,
        }
        .padded(0.03, 0.0)
    }

    /// The view framed on the task's features in the given phases: valley targets and
    /// their paths, the reach of every hill, the invaders' motion over the run, and
    /// where the walls pass nearest those; padded by a fifth. `None` when there is nothing to frame.
    pub fn feature_view(&self, phases: &[usize]) -> Option<Bounds> {
        let mut points: Vec<Point> = Vec::new();
        // Walls and half-space hills: (normal, a point of the plane), world frame.
        let mut planes: Vec<(Vector3<f64>, Vector3<f64>)> = Vec::new();
        let duration = self.program.world.duration;
        let samples = |total: f64, at: &dyn Fn(f64) -> Vector3<f64>| -> Vec<Vector3<f64>> {
            (0..=48).map(|i| at(total * i as f64 / 48.0)).collect()
        };
        for &k in phases {
            let Some(fields) = self.fields.get(k) else {
                continue;
            };
            let length = self.program.phases[k].duration.unwrap_or(duration);
            for (_, valley) in fields.valleys() {
                for p in samples(length, &|t| valley.target_at(t).0) {
                    points.push(self.project(&p));
                }
            }
            for (_, hill) in fields.hills() {
                let r = hill.radius;
                let mut extent = |c: Point, half: (f64, f64)| {
                    points.push((c.0 - half.0, c.1 - half.1));
                    points.push((c.0 + half.0, c.1 + half.1));
                };
                match &hill.shape {
                    HillShape::Sphere {
                        center,
                        invader,
                        core,
                    } if invader.is_none() => {
                        extent(self.project(center), (core + r, core + r));
                    }
                    HillShape::Segment { from, to } => {
                        extent(self.project(from), (r, r));
                        extent(self.project(to), (r, r));
                    }
                    HillShape::Box { center, half_size } => {
                        let (a, b, _) = self.plane.axes();
                        extent(self.project(center), (half_size[a] + r, half_size[b] + r));
                    }
                    // Framed below, like a wall.
                    HillShape::HalfSpace { normal, through } => {
                        planes.push((*normal, *through));
                    }
                    HillShape::Sphere { .. } => {}
                }
            }
        }
        for (_, motion, r) in &self.invaders {
            for p in samples(duration, &|t| motion.at(t).0) {
                let c = self.project(&p);
                points.extend([(c.0 - r, c.1 - r), (c.0 + r, c.1 + r)]);
            }
        }
        // A plane is infinite: it is framed where it passes nearest the other
        // features (the foot of the perpendicular from their centre), not at the
        // point that happens to define it, which may be anywhere along it; a plane
        // that does not cross the page as a line is not drawn, so not framed.
        let v = |x: &Vec<f64>| Vector3::from_fn(|i, _| x.get(i).copied().unwrap_or(0.0));
        for wall in &self.program.world.walls {
            if let Some(normal) = v(&wall.normal).try_normalize(0.0) {
                planes.push((normal, v(&wall.through)));
            }
        }
        // A finite surface is framed by its corners (a patch by its face's).
        for surface in &self.program.world.surfaces {
            let solid = Solid::new(&surface.shape, self.program.space);
            points.extend(
                self.solid_corners(&solid, 0.0)
                    .iter()
                    .map(|p| self.project(p)),
            );
        }
        let centre = Bounds::around(points.iter().copied())
            .map(|b| ((b.x0 + b.x1) / 2.0, (b.y0 + b.y1) / 2.0));
        for (normal, through) in planes {
            let Some(((na, nb), c)) = self.trace(&normal, &through, None) else {
                continue;
            };
            let (u, w) = centre.unwrap_or_else(|| self.project(&through));
            let off = (na * u + nb * w - c) / (na * na + nb * nb);
            points.push((u - off * na, w - off * nb));
        }
        let bounds = Bounds::around(points)?;
        // A lone target gets a tenth of the reach around it.
        let minimum = 0.2 * self.reach().outer.max(0.1);
        Some(bounds.padded(0.2, minimum))
    }

    /// Invader positions at run time `t` s, world frame, in the program's order.
    pub fn invaders_at(&self, t: f64) -> Vec<Vector3<f64>> {
        self.invaders.iter().map(|(_, m, _)| m.at(t).0).collect()
    }

    /// The hills of the given phases, once each by name, as regions of the plane; hills
    /// carried by invaders sit where the invaders are. `slice` is the out-of-plane
    /// coordinate of a section (3-D potential maps); `None` projects. `moving` says
    /// whether to include the hills that invaders carry.
    pub fn hill_regions(
        &self,
        phases: &[usize],
        invaders: &[Vector3<f64>],
        view: &Bounds,
        slice: Option<f64>,
        moving: bool,
    ) -> Vec<Region> {
        let mut seen: Vec<&str> = Vec::new();
        let mut regions = Vec::new();
        for &k in phases {
            let Some(fields) = self.fields.get(k) else {
                continue;
            };
            for (name, hill) in fields.hills() {
                if seen.contains(&name) || (hill.is_moving() && !moving) {
                    continue;
                }
                seen.push(name);
                if let Some(region) = self.hill_region(name, hill, invaders, view, slice) {
                    regions.push(region);
                }
            }
        }
        regions
    }

    fn hill_region(
        &self,
        name: &str,
        hill: &Hill,
        invaders: &[Vector3<f64>],
        view: &Bounds,
        slice: Option<f64>,
    ) -> Option<Region> {
        let r = hill.radius;
        let region = |reach, body, edge, center| Region {
            name: name.to_string(),
            reach,
            body,
            edge,
            center,
        };
        Some(match &hill.shape {
            HillShape::Sphere {
                center,
                invader,
                core,
            } => {
                let c = invader
                    .and_then(|i| invaders.get(i).copied())
                    .unwrap_or(*center);
                let p = self.project(&c);
                let body = if hill.has_inside() {
                    geometry::circle(p, *core, 48)
                } else {
                    Vec::new()
                };
                region(geometry::circle(p, core + r, 64), body, Vec::new(), Some(p))
            }
            HillShape::Segment { from, to } => {
                let (a, b) = (self.project(from), self.project(to));
                let mid = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
                region(
                    geometry::capsule(a, b, r),
                    Vec::new(),
                    vec![a, b],
                    Some(mid),
                )
            }
            HillShape::Box { center, half_size } => {
                let (a, b, _) = self.plane.axes();
                let c = self.project(center);
                let h = (half_size[a], half_size[b]);
                region(
                    geometry::rounded_box(c, h, r),
                    geometry::rounded_box(c, h, 0.0),
                    Vec::new(),
                    Some(c),
                )
            }
            HillShape::HalfSpace { normal, through } => {
                let (behind, edge, at) = self.half_plane(normal, through, view, slice)?;
                let band = self.band(normal, through, r, view, slice)?;
                region(band, behind, edge, Some(at))
            }
        })
    }

    /// The walls as regions: the solid side shaded, the surface stroked; then
    /// the finite surfaces ([`Scene::surface_regions`]).
    pub fn wall_regions(&self, view: &Bounds, slice: Option<f64>) -> Vec<Region> {
        let mut regions: Vec<Region> = self
            .program
            .world
            .walls
            .iter()
            .filter_map(|wall| {
                let v = |x: &Vec<f64>| Vector3::from_fn(|i, _| x.get(i).copied().unwrap_or(0.0));
                let normal = v(&wall.normal).try_normalize(0.0)?;
                let (behind, edge, at) =
                    self.half_plane(&normal, &v(&wall.through), view, slice)?;
                Some(Region {
                    name: wall.name.clone(),
                    reach: Vec::new(),
                    body: behind,
                    edge,
                    center: Some(at),
                })
            })
            .collect();
        regions.extend(self.surface_regions(view));
        regions
    }

    /// The finite surfaces (issue 13 §5) as regions: each solid's outline
    /// projected onto the page and clipped to the view, a box stroked round (its
    /// edges drawn sharp, the rounding being a few millimetres at most); a
    /// patch's solid, which extends without end behind its face, runs to the
    /// view's edge, and only its face is stroked.
    pub fn surface_regions(&self, view: &Bounds) -> Vec<Region> {
        let behind = 2.0 * (view.width() + view.height());
        self.program
            .world
            .surfaces
            .iter()
            .filter_map(|surface| {
                let solid = Solid::new(&surface.shape, self.program.space);
                let corners: Vec<Point> = self
                    .solid_corners(&solid, behind)
                    .iter()
                    .map(|p| self.project(p))
                    .collect();
                let body = geometry::clip_polygon(&geometry::convex_hull(&corners), view);
                if body.len() < 3 {
                    return None;
                }
                // A box is stroked round; a patch along its face alone.
                let outline = if matches!(surface.shape, SurfaceShape::Patch { .. }) {
                    let face: Vec<Point> = self
                        .solid_corners(&solid, 0.0)
                        .iter()
                        .map(|p| self.project(p))
                        .collect();
                    geometry::convex_hull(&face)
                } else {
                    body.clone()
                };
                let mut edge = outline.clone();
                if outline.len() > 2 {
                    edge.push(outline[0]);
                }
                let center = self.project(&solid.center);
                Some(Region {
                    name: surface.name.clone(),
                    reach: Vec::new(),
                    body,
                    edge,
                    center: Some(center),
                })
            })
            .collect()
    }

    /// The corners of a solid, world frame: its core grown by its rounding
    /// along each bounded axis; along an axis it is unbounded on one side (a
    /// patch's back) `behind` m past the other bound, and at zero along one
    /// unbounded both ways (a planar shape's z).
    fn solid_corners(&self, solid: &Solid, behind: f64) -> Vec<Vector3<f64>> {
        let r = solid.radius;
        let bounds: Vec<[f64; 2]> = (0..3)
            .map(|i| {
                let (lo, hi) = (solid.lower[i], solid.upper[i]);
                match (lo.is_finite(), hi.is_finite()) {
                    (true, true) => [lo - r, hi + r],
                    (false, true) => [hi + r - behind, hi + r],
                    (true, false) => [lo - r, lo - r + behind],
                    (false, false) => [0.0, 0.0],
                }
            })
            .collect();
        (0..8)
            .map(|mask: usize| {
                let local = Vector3::from_fn(|i, _| bounds[i][(mask >> i) & 1]);
                solid.center + solid.axes * local
            })
            .collect()
    }

    /// The plane's in-plane equation `a u + b v ≤ c` for the points behind the plane
    /// n · (x − p) = 0; `None` when the plane does not cross the plot plane as a line.
    fn trace(
        &self,
        normal: &Vector3<f64>,
        through: &Vector3<f64>,
        slice: Option<f64>,
    ) -> Option<((f64, f64), f64)> {
        let (a, b, c) = self.plane.axes();
        let in_plane = (normal[a], normal[b]);
        if in_plane.0.hypot(in_plane.1) < 1e-9 {
            return None;
        }
        let out = if self.program.space == 3 {
            normal[c]
        } else {
            0.0
        };
        let offset = match slice {
            Some(w) => normal.dot(through) - out * w,
            // A projection draws only planes that stand square to the page.
            None if out.abs() < 1e-6 => normal[a] * through[a] + normal[b] * through[b],
            None => return None,
        };
        Some((in_plane, offset))
    }

    /// The region behind a plane, its trace clipped to the view and the trace's midpoint.
    fn half_plane(
        &self,
        normal: &Vector3<f64>,
        through: &Vector3<f64>,
        view: &Bounds,
        slice: Option<f64>,
    ) -> Option<(Vec<Point>, Vec<Point>, Point)> {
        let ((a, b), c) = self.trace(normal, through, slice)?;
        let behind = geometry::clip_half_plane(&view.corners(), (a, b), c);
        let norm2 = a * a + b * b;
        let foot = (a * c / norm2, b * c / norm2);
        let span = 10.0 * (view.width() + view.height() + foot.0.abs() + foot.1.abs());
        let direction = (-b / norm2.sqrt(), a / norm2.sqrt());
        let line = [
            (foot.0 - span * direction.0, foot.1 - span * direction.1),
            (foot.0 + span * direction.0, foot.1 + span * direction.1),
        ];
        let edge = geometry::clip_polyline(&line, view).into_iter().next()?;
        let at = (
            (edge[0].0 + edge[edge.len() - 1].0) / 2.0,
            (edge[0].1 + edge[edge.len() - 1].1) / 2.0,
        );
        Some((behind, edge, at))
    }

    /// The band within `radius` in front of a plane, clipped to the view.
    fn band(
        &self,
        normal: &Vector3<f64>,
        through: &Vector3<f64>,
        radius: f64,
        view: &Bounds,
        slice: Option<f64>,
    ) -> Option<Vec<Point>> {
        let ((a, b), c) = self.trace(normal, through, slice)?;
        let scale = (a * a + b * b).sqrt();
        let near = geometry::clip_half_plane(&view.corners(), (a, b), c + radius * scale);
        Some(geometry::clip_half_plane(&near, (-a, -b), -c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imp_runtime::robot::{Workspace, forward_kinematics};

    fn planar_program() -> Program {
        let source = "robot arm = planar {\n    link a length 0.2 m, mass 1 kg\n    link b length 0.4 m, mass 2 kg\n    link c length 0.6 m, mass 3 kg\n}\nendpoint {\n    mass 3 kg\n}\ntask t {\n    valley v at (0.6 m, 0.5 m) stiffness 300 N/m\n}\nworld {\n    start q (20 deg, 30 deg, 60 deg)\n}\n";
        let compiled = imp_compiler::compile(source, "t.imp", &crate::FsFiles);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        compiled.programs.into_iter().next().expect("one task")
    }

    #[test]
    fn the_skeleton_ends_where_forward_kinematics_puts_the_tip() {
        let program = planar_program();
        let scene = Scene::new(&program, None, None).expect("scene");
        let q = [0.3, -0.7, 1.1];
        let points = scene.skeleton(&q);
        let mut ws = Workspace::new(&scene.arm.chain);
        let tip = forward_kinematics(&scene.arm.chain, &mut ws, &q).expect("fk");
        let last = points.last().expect("points");
        assert!((last - (scene.arm.base + tip.translation.vector)).norm() < 1e-12);
        assert_eq!(points.len(), 4, "base, two elbows, end-point");
    }

    #[test]
    fn a_planar_arm_reaches_the_sum_of_its_links() {
        let program = planar_program();
        let scene = Scene::new(&program, None, None).expect("scene");
        let reach = scene.reach();
        assert!((reach.outer - 1.2).abs() < 1e-12);
        assert!(reach.inner.abs() < 1e-12, "1:2:3 reaches its base");
        assert!((reach.center - scene.arm.base).norm() < 1e-12);
    }
}
