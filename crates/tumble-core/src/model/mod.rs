//! The figure model: a tree of rigid links joined by hinges, what never changes during a plan.
//!
//! Conventions (DESIGN.md section 2): SI units, x right, y up, angles counter-clockwise.
//! Every link has a local frame with its origin at the proximal end and its x axis along the
//! link. The root link's origin is the root point. Generalized coordinates are
//! `q = [x, y, theta, phi_1 .. phi_k]` for a free root, `q = [theta, phi_1 ..]` for a pinned one,
//! where theta is the root link's absolute angle and phi_j the angle of joint j (child relative
//! to parent).

mod file;

pub use file::parse_figure;

/// A 2-vector in the plane.
pub type V2 = [f64; 2];

/// Most links a figure may have (so at most 63 joints).
pub const MAX_LINKS: usize = 64;

/// Most named points a figure may have.
pub const MAX_POINTS: usize = 256;

/// Exactly two numbers read from a file, `[a, b]`: serde's `[f64; 2]` would silently drop a
/// third element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pair(pub V2);

impl<'de> serde::Deserialize<'de> for Pair {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Pair, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Pair;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an array of two numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Pair, A::Error> {
                use serde::de::Error;
                let a: Option<f64> = seq.next_element()?;
                let b: Option<f64> = if a.is_some() { seq.next_element()? } else { None };
                let mut n = a.is_some() as usize + b.is_some() as usize;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    n += 1;
                }
                match (a, b, n) {
                    (Some(a), Some(b), 2) => Ok(Pair([a, b])),
                    _ => Err(A::Error::invalid_length(n, &self)),
                }
            }
        }
        d.deserialize_seq(Visit)
    }
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// length from the proximal end along the local x axis, m (used for drawing and defaults)
    pub length: f64,
    /// mass, kg
    pub mass: f64,
    /// centre of mass in the link frame, m
    pub com_local: V2,
    /// moment of inertia about the centre of mass, kg m^2
    pub inertia: f64,
    /// the joint that attaches this link to its parent (None for the root link)
    pub parent_joint: Option<usize>,
}

/// A PD servo on a joint: `tau = kp (target - phi) - kd phidot`, clamped to `torque_limit`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo {
    /// proportional gain, N m/rad
    pub kp: f64,
    /// derivative gain, N m s/rad
    pub kd: f64,
    /// magnitude limit of the servo torque, N m
    pub torque_limit: Option<f64>,
    /// the joint speed at which the servo can no longer push in the direction it turns, rad/s:
    /// with a torque limit, the limit falls linearly from `torque_limit` at rest to 0 at this
    /// speed whenever the torque and the motion agree (a muscle's torque-velocity relation, in
    /// its simplest form); `None`: the limit does not depend on the speed
    pub max_speed: Option<f64>,
}

/// A hinge between a parent link and a child link.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    /// parent link index
    pub parent: usize,
    /// child link index
    pub child: usize,
    /// hinge position in the parent's frame, m
    pub at_parent: V2,
    pub servo: Servo,
    /// joint angle limits (low, high), rad; enforced by a stiff one-sided spring-damper
    pub limits: Option<(f64, f64)>,
    /// index of this joint's angle in q
    pub coord: usize,
    /// rotor inertia reflected to the joint, kg m^2: added to the mass matrix's diagonal at the
    /// joint's coordinate (MuJoCo's `armature`)
    pub armature: f64,
    /// passive viscous damping, N m s/rad: a torque `-damping phidot` that no torque limit
    /// bounds (MuJoCo's joint `damping`)
    pub damping: f64,
    /// a passive spring, N m/rad, towards `spring_angle` (rad): a torque
    /// `-stiffness (phi - spring_angle)` (MuJoCo's joint `stiffness` and `springref`)
    pub stiffness: f64,
    pub spring_angle: f64,
}

impl Joint {
    /// The passive torque at angle `phi` and rate `phid`, N m: the spring and the damping (no
    /// torque limit bounds them), and its damping for the implicit step.
    #[inline(always)]
    pub fn passive_torque_damping(&self, phi: f64, phid: f64) -> (f64, f64) {
        (-self.stiffness * (phi - self.spring_angle) - self.damping * phid, self.damping)
    }
}

/// A named key pose: target angles for some of the joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    pub name: String,
    /// (joint index, target angle, rad), in the file's order
    pub angles: Vec<(usize, f64)>,
}

/// A named point on a link, optionally a contact point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub name: String,
    pub link: usize,
    /// position in the link frame, m
    pub at_local: V2,
    pub contact: bool,
}

/// How the root link is held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Root {
    /// free-floating: q starts with x, y, theta
    Free,
    /// the root point is held by a frictionless hinge at a world point: q starts with theta
    Pinned { at: V2 },
}

/// Joint-limit spring, N m/rad, and damper, N m s/rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitSpring {
    pub stiffness: f64,
    pub damping: f64,
}

/// A whole figure. Links are ordered so that every parent comes before its children;
/// `links[0]` is the root link; `joints[j].child == j + 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub name: String,
    pub description: String,
    pub links: Vec<Link>,
    pub joints: Vec<Joint>,
    pub points: Vec<Point>,
    pub root: Root,
    /// the link whose absolute angle is the body's orientation in analysis (`body` in the
    /// file; default the root link, index 0)
    pub body: usize,
    pub limit_spring: LimitSpring,
    /// named key poses (`[poses]`), for tasks whose inputs are drawn from poses
    pub poses: Vec<Pose>,
    /// the TOML source the figure was read from (carried into motion files)
    pub source: String,
    /// how the figure maps to the MuJoCo model it was imported from (`[mjcf]`), if it was
    pub mjcf: Option<Mjcf>,
}

/// One MuJoCo joint as a coordinate of an imported figure:
/// `qpos = qpos0 + sign * (q[coord] - offset)`.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfJoint {
    pub name: String,
    /// index into q
    pub coord: usize,
    /// +1 or -1
    pub sign: f64,
    pub offset: f64,
    pub qpos0: f64,
}

impl MjcfJoint {
    /// MuJoCo's qpos from the figure's coordinate.
    #[inline]
    pub fn qpos(&self, q: f64) -> f64 {
        self.qpos0 + self.sign * (q - self.offset)
    }

    /// The figure's coordinate from MuJoCo's qpos.
    #[inline]
    pub fn coordinate(&self, qpos: f64) -> f64 {
        self.offset + self.sign * (qpos - self.qpos0)
    }
}

/// An imported figure's map to its MuJoCo model (the importer writes it: docs/mujoco.md).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mjcf {
    /// the model's file name
    pub model: String,
    /// the model's own time step, s
    pub timestep: Option<f64>,
    /// every MuJoCo joint, in the model's order
    pub joints: Vec<MjcfJoint>,
    /// every body (its origin) and site: its name and the figure's point (an index into points)
    pub points: Vec<(String, usize)>,
    /// every geom that touches the floor: its name and its contact points (indices into points)
    pub geoms: Vec<(String, Vec<usize>)>,
}

impl Mjcf {
    pub fn joint(&self, name: &str) -> Option<&MjcfJoint> {
        self.joints.iter().find(|j| j.name == name)
    }
}

impl Figure {
    /// Number of generalized coordinates.
    pub fn nq(&self) -> usize {
        self.base_dofs() + self.joints.len()
    }

    /// Number of root coordinates before the joint angles: 3 (x, y, theta) or 1 (theta).
    pub fn base_dofs(&self) -> usize {
        match self.root {
            Root::Free => 3,
            Root::Pinned { .. } => 1,
        }
    }

    /// Index of theta in q.
    pub fn theta_index(&self) -> usize {
        self.base_dofs() - 1
    }

    /// Names of the generalized coordinates, in q order.
    pub fn coord_names(&self) -> Vec<String> {
        let mut names: Vec<String> = match self.root {
            Root::Free => vec!["x".into(), "y".into(), "theta".into()],
            Root::Pinned { .. } => vec!["theta".into()],
        };
        names.extend(self.joints.iter().map(|j| j.name.clone()));
        names
    }

    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|p| p.name == name)
    }

    /// Indices (into `points`) of the contact points, in order.
    pub fn contact_points(&self) -> Vec<usize> {
        (0..self.points.len()).filter(|&i| self.points[i].contact).collect()
    }

    /// The coordinates whose sum is link `link`'s absolute angle: theta, then the joint angles
    /// along the chain from the root down to the link (absolute angle = theta + sum of phi).
    pub fn angle_coords(&self, link: usize) -> Vec<usize> {
        let mut coords = Vec::new();
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            coords.push(self.joints[j].coord);
            l = self.joints[j].parent;
        }
        coords.push(self.theta_index());
        coords.reverse();
        coords
    }

    /// Link `link`'s absolute angle in state `q`, rad (counter-clockwise from +x; continuous
    /// as q is, never wrapped).
    pub fn link_angle(&self, link: usize, q: &[f64]) -> f64 {
        self.angle_coords(link).iter().map(|&c| q[c]).sum()
    }

    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }

    /// The servo targets that hold the figure's current joint angles (phi of q).
    pub fn joint_angles<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[self.base_dofs()..]
    }
}
