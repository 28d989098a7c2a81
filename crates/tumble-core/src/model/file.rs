//! Reading a figure from its TOML file, with every refusal naming the file, the line and the fault.

use std::collections::HashMap;

use serde::Deserialize;
use toml::Spanned;

use indexmap::IndexMap;

use super::{Figure, Joint, LimitSpring, Link, Pair, Point, Pose, Root, Servo, MAX_LINKS, MAX_POINTS, V2};
use crate::error::{show, suggest, ErrorKind, Location, TumbleError};
use crate::task::expr::{CONSTANTS, FUNCTIONS, KEYWORDS};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FigureFile {
    name: String,
    #[serde(default)]
    description: String,
    /// the link whose absolute angle is the body's orientation in analysis (default: the root link)
    #[serde(default)]
    body: Option<Spanned<String>>,
    #[serde(default)]
    root: Option<Spanned<RootFile>>,
    #[serde(default)]
    limit_spring: Option<Spanned<LimitSpringFile>>,
    #[serde(rename = "link", default)]
    links: Vec<Spanned<LinkFile>>,
    #[serde(rename = "joint", default)]
    joints: Vec<Spanned<JointFile>>,
    #[serde(rename = "point", default)]
    points: Vec<Spanned<PointFile>>,
    /// named key poses: joint name to target angle (a number or a constant expression)
    #[serde(default)]
    poses: IndexMap<String, IndexMap<String, Spanned<crate::task::Num>>>,
    /// the map to the MuJoCo model the figure was imported from
    mjcf: Option<Spanned<MjcfFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MjcfFile {
    model: String,
    timestep: Option<f64>,
    #[serde(default)]
    joints: IndexMap<String, Spanned<MjcfJointFile>>,
    #[serde(default)]
    points: IndexMap<String, Spanned<String>>,
    #[serde(default)]
    geoms: IndexMap<String, Spanned<Vec<String>>>,
    /// the geoms' shapes, for drawing only (the renderer reads them from the source)
    #[serde(default)]
    #[allow(dead_code)]
    shapes: Vec<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MjcfJointFile {
    coord: String,
    sign: f64,
    offset: f64,
    qpos0: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RootFile {
    link: Option<Spanned<String>>,
    #[serde(default = "free")]
    kind: Spanned<String>,
    pin: Option<Spanned<Pair>>,
}

fn free() -> Spanned<String> {
    Spanned::new(0..0, "free".to_string())
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitSpringFile {
    stiffness: Spanned<f64>,
    damping: Spanned<f64>,
}

/// A position on a link: a distance along its axis, or an (x, y) pair in its frame.
#[derive(Clone, Copy)]
enum Pos {
    Along(f64),
    Xy([f64; 2]),
}

impl<'de> Deserialize<'de> for Pos {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Pos, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Pos;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a distance along the link (a number) or a position [x, y] in its frame")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Pos, E> {
                Ok(Pos::Along(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Pos, E> {
                Ok(Pos::Along(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Pos, E> {
                Ok(Pos::Along(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Pos, A::Error> {
                Pair::deserialize(serde::de::value::SeqAccessDeserializer::new(seq)).map(|p| Pos::Xy(p.0))
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Pos {
    fn v2(self) -> V2 {
        match self {
            Pos::Along(s) => [s, 0.0],
            Pos::Xy(v) => v,
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkFile {
    name: Spanned<String>,
    length: Spanned<f64>,
    mass: Spanned<f64>,
    /// centre of mass: along the axis or (x, y); default the midpoint
    com: Option<Spanned<Pos>>,
    /// inertia about the centre of mass; default that of a thin rod, m l^2 / 12
    inertia: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: Spanned<String>,
    parent: Spanned<String>,
    child: Spanned<String>,
    /// hinge position on the parent; default the parent's distal end
    at: Option<Spanned<Pos>>,
    #[serde(default)]
    kp: Option<Spanned<f64>>,
    #[serde(default)]
    kd: Option<Spanned<f64>>,
    torque_limit: Option<Spanned<f64>>,
    max_speed: Option<Spanned<f64>>,
    limits: Option<Spanned<Pair>>,
    /// rotor inertia added at the joint, kg m^2 (default 0)
    armature: Option<Spanned<f64>>,
    /// passive viscous damping, N m s/rad (default 0)
    damping: Option<Spanned<f64>>,
    /// a passive spring, N m/rad (default 0), towards `spring_angle` (rad, default 0)
    stiffness: Option<Spanned<f64>>,
    spring_angle: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PointFile {
    name: Spanned<String>,
    link: Spanned<String>,
    at: Spanned<Pos>,
    #[serde(default)]
    contact: bool,
}

/// Names the task language uses for its own variables (besides its keywords, constants and
/// functions, also reserved).
const RESERVED: &[&str] = &["x", "y", "theta", "t", "depth", "L", "KE", "PE", "com"];

fn is_reserved(n: &str) -> bool {
    [RESERVED, KEYWORDS, CONSTANTS, FUNCTIONS].iter().any(|list| list.contains(&n))
}

struct Ctx<'a> {
    file: &'a str,
    src: &'a str,
}

impl Ctx<'_> {
    fn err(&self, span: std::ops::Range<usize>, msg: impl Into<String>) -> TumbleError {
        TumbleError::new(ErrorKind::Figure, msg)
            .at(Some(self.file), Some(Location::of_offset(self.src, span.start)))
    }

    fn positive(&self, v: &Spanned<f64>, what: &str, owner: &str) -> Result<f64, TumbleError> {
        let x = *v.get_ref();
        if !(x.is_finite() && x > 0.0) {
            return Err(self.err(v.span(), format!("{owner}: {what} must be positive and finite, got {}", show(x))));
        }
        Ok(x)
    }

    fn non_negative(&self, v: &Spanned<f64>, what: &str, owner: &str) -> Result<f64, TumbleError> {
        let x = *v.get_ref();
        if !(x.is_finite() && x >= 0.0) {
            return Err(self.err(v.span(), format!("{owner}: {what} must be zero or more and finite, got {}", show(x))));
        }
        Ok(x)
    }

    /// An optional number of zero or more: 0 when it is not given.
    fn zero_or_more(&self, v: &Option<Spanned<f64>>, what: &str, owner: &str) -> Result<f64, TumbleError> {
        v.as_ref().map_or(Ok(0.0), |v| self.non_negative(v, what, owner))
    }

    fn finite(&self, v: &Spanned<f64>, what: &str, owner: &str) -> Result<f64, TumbleError> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.err(v.span(), format!("{owner}: {what} must be finite, got {}", show(x))));
        }
        Ok(x)
    }

    fn finite_pos(&self, v: &Spanned<Pos>, what: &str, owner: &str) -> Result<V2, TumbleError> {
        let p = v.get_ref().v2();
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(self.err(v.span(), format!("{owner}: {what} must be finite, got [{}, {}]", show(p[0]), show(p[1]))));
        }
        Ok(p)
    }
}

/// Parse and check a figure file. `file` names it in error messages.
pub fn parse_figure(src: &str, file: &str) -> Result<Figure, TumbleError> {
    let ctx = Ctx { file, src };
    TumbleError::check_source_size(ErrorKind::Figure, file, src)?;
    let f: FigureFile =
        toml::from_str(src).map_err(|e| TumbleError::from_toml(ErrorKind::Figure, file, src, &e))?;
    if f.links.is_empty() {
        return Err(TumbleError::new(ErrorKind::Figure, "a figure needs at least one [[link]]")
            .at(Some(file), None));
    }
    // sizes first, before anything is built from them
    if f.links.len() > MAX_LINKS {
        return Err(ctx.err(f.links[MAX_LINKS].span(), format!("a figure has at most {MAX_LINKS} links, got {}", f.links.len())));
    }
    if f.joints.len() > MAX_LINKS - 1 {
        return Err(ctx.err(
            f.joints[MAX_LINKS - 1].span(),
            format!("a figure has at most {} joints, got {}", MAX_LINKS - 1, f.joints.len()),
        ));
    }
    if f.points.len() > MAX_POINTS {
        return Err(ctx.err(f.points[MAX_POINTS].span(), format!("a figure has at most {MAX_POINTS} points, got {}", f.points.len())));
    }

    // Links, in file order first; reordered parents-first below.
    let mut names: HashMap<String, std::ops::Range<usize>> = HashMap::new();
    let mut check_unique = |name: &Spanned<String>, what: &str| -> Result<(), TumbleError> {
        let n = name.get_ref();
        if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || n.chars().next().is_some_and(|c| c.is_ascii_digit())
        {
            return Err(ctx.err(
                name.span(),
                format!("{what} name '{n}' must be letters, digits and '_', not starting with a digit"),
            ));
        }
        if is_reserved(n) {
            return Err(ctx.err(name.span(), format!("{what} name '{n}' is reserved for a task variable")));
        }
        if let Some(prev) = names.insert(n.clone(), name.span()) {
            let l = Location::of_offset(src, prev.start).line;
            return Err(ctx.err(name.span(), format!("duplicate name '{n}' (first used on line {l})")));
        }
        Ok(())
    };
    let mut file_links = Vec::new();
    for sl in &f.links {
        let l = sl.get_ref();
        check_unique(&l.name, "link")?;
        let owner = format!("link '{}'", l.name.get_ref());
        let length = ctx.positive(&l.length, "length", &owner)?;
        let mass = ctx.positive(&l.mass, "mass", &owner)?;
        let com_local = match &l.com {
            Some(c) => ctx.finite_pos(c, "com", &owner)?,
            None => [length / 2.0, 0.0],
        };
        let inertia = match &l.inertia {
            Some(i) => ctx.positive(i, "inertia", &owner)?,
            None => mass * length * length / 12.0,
        };
        if !(inertia.is_finite() && inertia > 0.0) {
            return Err(ctx.err(
                sl.span(),
                format!("{owner}: its default inertia m l^2 / 12 = {} is not a positive finite number; give 'inertia'", show(inertia)),
            ));
        }
        file_links.push(Link {
            name: l.name.get_ref().clone(),
            length,
            mass,
            com_local,
            inertia,
            parent_joint: None,
        });
    }
    let link_of = |name: &Spanned<String>, what: &str| -> Result<usize, TumbleError> {
        file_links.iter().position(|l| &l.name == name.get_ref()).ok_or_else(|| {
            ctx.err(name.span(), format!("{what} '{}' is not a link of this figure", name.get_ref()))
        })
    };

    // Root.
    let (root_link, root) = match &f.root {
        None => (0, Root::Free),
        Some(r) => {
            let rf = r.get_ref();
            let link = match &rf.link {
                Some(n) => link_of(n, "root link")?,
                None => 0,
            };
            let root = match rf.kind.get_ref().as_str() {
                "free" => {
                    if let Some(p) = &rf.pin {
                        return Err(ctx.err(p.span(), "root: 'pin' is only for kind = \"pinned\""));
                    }
                    Root::Free
                }
                "pinned" => {
                    let at = rf.pin.as_ref().map_or([0.0, 0.0], |p| p.get_ref().0);
                    if !(at[0].is_finite() && at[1].is_finite()) {
                        let span = rf.pin.as_ref().map_or(r.span(), |p| p.span());
                        return Err(ctx.err(span, format!("root: pin must be finite, got [{}, {}]", show(at[0]), show(at[1]))));
                    }
                    Root::Pinned { at }
                }
                other => {
                    return Err(ctx.err(
                        rf.kind.span(),
                        format!("root: kind must be \"free\" or \"pinned\", got \"{other}\""),
                    ))
                }
            };
            (link, root)
        }
    };

    // Joints: each non-root link has exactly one parent joint; the links form a tree.
    struct J {
        name: String,
        parent: usize,
        child: usize,
        at: V2,
        servo: Servo,
        limits: Option<(f64, f64)>,
        armature: f64,
        damping: f64,
        stiffness: f64,
        spring_angle: f64,
    }
    let mut js: Vec<J> = Vec::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; file_links.len()];
    for sj in &f.joints {
        let j = sj.get_ref();
        check_unique(&j.name, "joint")?;
        let owner = format!("joint '{}'", j.name.get_ref());
        let parent = link_of(&j.parent, "parent")?;
        let child = link_of(&j.child, "child")?;
        if parent == child {
            return Err(ctx.err(j.child.span(), format!("{owner}: a link cannot be its own parent")));
        }
        if child == root_link {
            return Err(ctx.err(
                j.child.span(),
                format!("{owner}: the root link '{}' cannot be a child", file_links[child].name),
            ));
        }
        if parent_of[child].is_some() {
            return Err(ctx.err(
                j.child.span(),
                format!("{owner}: link '{}' already has a parent joint", file_links[child].name),
            ));
        }
        parent_of[child] = Some(js.len());
        let at = match &j.at {
            Some(p) => ctx.finite_pos(p, "at", &owner)?,
            None => [file_links[parent].length, 0.0],
        };
        let kp = ctx.zero_or_more(&j.kp, "kp", &owner)?;
        let kd = ctx.zero_or_more(&j.kd, "kd", &owner)?;
        let torque_limit = match &j.torque_limit {
            Some(v) => Some(ctx.positive(v, "torque_limit", &owner)?),
            None => None,
        };
        let max_speed = match &j.max_speed {
            Some(v) if torque_limit.is_none() => {
                return Err(ctx.err(v.span(), format!("{owner}: max_speed needs a torque_limit (it scales the limit)")))
            }
            Some(v) => Some(ctx.positive(v, "max_speed", &owner)?),
            None => None,
        };
        let limits = match &j.limits {
            Some(v) => {
                let [lo, hi] = v.get_ref().0;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(ctx.err(
                        v.span(),
                        format!("{owner}: limits must be [low, high], finite with low < high, got [{}, {}]", show(lo), show(hi)),
                    ));
                }
                Some((lo, hi))
            }
            None => None,
        };
        let armature = ctx.zero_or_more(&j.armature, "armature", &owner)?;
        let damping = ctx.zero_or_more(&j.damping, "damping", &owner)?;
        let stiffness = ctx.zero_or_more(&j.stiffness, "stiffness", &owner)?;
        let spring_angle = match &j.spring_angle {
            Some(v) => ctx.finite(v, "spring_angle", &owner)?,
            None => 0.0,
        };
        js.push(J {
            name: j.name.get_ref().clone(),
            parent,
            child,
            at,
            servo: Servo { kp, kd, torque_limit, max_speed },
            limits,
            armature,
            damping,
            stiffness,
            spring_angle,
        });
    }
    for (i, p) in parent_of.iter().enumerate() {
        if i != root_link && p.is_none() {
            return Err(ctx.err(
                f.links[i].span(),
                format!("link '{}' is not attached: no joint has it as child", file_links[i].name),
            ));
        }
    }

    // Order links parents-first (breadth first from the root); a cycle leaves links unreached.
    let mut order = vec![root_link];
    let mut k = 0;
    while k < order.len() {
        let p = order[k];
        for j in &js {
            if j.parent == p {
                order.push(j.child);
            }
        }
        k += 1;
    }
    if order.len() != file_links.len() {
        let lost = (0..file_links.len()).find(|i| !order.contains(i)).unwrap();
        return Err(ctx.err(
            f.links[lost].span(),
            format!("link '{}' is not connected to the root (the joints form a cycle)", file_links[lost].name),
        ));
    }
    let mut new_index = vec![0; file_links.len()];
    for (n, &old) in order.iter().enumerate() {
        new_index[old] = n;
    }
    let base = match root {
        Root::Free => 3,
        Root::Pinned { .. } => 1,
    };
    let mut links: Vec<Link> = order.iter().map(|&o| file_links[o].clone()).collect();
    let mut joints = Vec::new();
    for (n, &old) in order.iter().enumerate().skip(1) {
        let j = &js[parent_of[old].unwrap()];
        let ji = n - 1;
        links[n].parent_joint = Some(ji);
        joints.push(Joint {
            name: j.name.clone(),
            parent: new_index[j.parent],
            child: n,
            at_parent: j.at,
            servo: j.servo,
            limits: j.limits,
            coord: base + ji,
            armature: j.armature,
            damping: j.damping,
            stiffness: j.stiffness,
            spring_angle: j.spring_angle,
        });
    }

    let mut points = Vec::new();
    for sp in &f.points {
        let p = sp.get_ref();
        check_unique(&p.name, "point")?;
        let owner = format!("point '{}'", p.name.get_ref());
        let link = new_index[link_of(&p.link, "link")?];
        let at_local = ctx.finite_pos(&p.at, "at", &owner)?;
        points.push(Point { name: p.name.get_ref().clone(), link, at_local, contact: p.contact });
    }

    let limit_spring = match &f.limit_spring {
        Some(sl) => {
            let l = sl.get_ref();
            let stiffness = ctx.non_negative(&l.stiffness, "stiffness", "limit_spring")?;
            let damping = ctx.non_negative(&l.damping, "damping", "limit_spring")?;
            LimitSpring { stiffness, damping }
        }
        None => LimitSpring { stiffness: 2000.0, damping: 50.0 },
    };
    let poses = read_poses(&ctx, &f.poses, &joints)?;
    let body = match &f.body {
        Some(b) => new_index[link_of(b, "body")?],
        None => 0,
    };
    let mjcf = match &f.mjcf {
        Some(m) => Some(mjcf_map(&ctx, m, &root, &joints, &points)?),
        None => None,
    };
    Ok(Figure {
        mjcf,
        poses,
        name: f.name,
        description: f.description,
        links,
        joints,
        points,
        root,
        body,
        limit_spring,
        source: src.to_string(),
    })
}

/// The `[mjcf]` table: every joint maps to a coordinate by a sign of +-1 and finite numbers,
/// every point and geom to points of the figure (a geom's to contact points).
fn mjcf_map(ctx: &Ctx, m: &Spanned<MjcfFile>, root: &Root, joints: &[Joint], points: &[Point]) -> Result<super::Mjcf, TumbleError> {
    let f = m.get_ref();
    let mut coords: Vec<String> = match root {
        Root::Free => vec!["x".into(), "y".into(), "theta".into()],
        Root::Pinned { .. } => vec!["theta".into()],
    };
    coords.extend(joints.iter().map(|j| j.name.clone()));
    let mut out = super::Mjcf { model: f.model.clone(), timestep: f.timestep, ..Default::default() };
    if let Some(dt) = f.timestep {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ctx.err(m.span(), format!("[mjcf] timestep must be positive, got {}", show(dt))));
        }
    }
    for (name, j) in &f.joints {
        let v = j.get_ref();
        let coord = coords.iter().position(|c| *c == v.coord).ok_or_else(|| {
            ctx.err(j.span(), format!("[mjcf] joint '{name}': no coordinate '{}' (the figure has {})", v.coord, coords.join(", ")))
        })?;
        if !(v.sign == 1.0 || v.sign == -1.0) || !v.offset.is_finite() || !v.qpos0.is_finite() {
            return Err(ctx.err(j.span(), format!("[mjcf] joint '{name}': sign must be 1 or -1 and offset and qpos0 finite")));
        }
        out.joints.push(super::MjcfJoint { name: name.clone(), coord, sign: v.sign, offset: v.offset, qpos0: v.qpos0 });
    }
    for (name, p) in &f.points {
        match points.iter().position(|q| q.name == *p.get_ref()) {
            Some(i) => out.points.push((name.clone(), i)),
            None => return Err(ctx.err(p.span(), format!("[mjcf] point '{name}': '{}' is not a point of the figure", p.get_ref()))),
        }
    }
    for (name, g) in &f.geoms {
        let mut ids = Vec::new();
        for p in g.get_ref() {
            match points.iter().position(|q| q.name == *p && q.contact) {
                Some(i) => ids.push(i),
                None => return Err(ctx.err(g.span(), format!("[mjcf] geom '{name}': '{p}' is not a contact point of the figure"))),
            }
        }
        out.geoms.push((name.clone(), ids));
    }
    Ok(out)
}

/// The `[poses]` table: every joint named is a joint of the figure, every angle finite and
/// inside the joint's limits.
fn read_poses(
    ctx: &Ctx<'_>,
    poses: &IndexMap<String, IndexMap<String, Spanned<crate::task::Num>>>,
    joints: &[Joint],
) -> Result<Vec<Pose>, TumbleError> {
    let mut out = Vec::new();
    for (name, table) in poses {
        let mut angles = Vec::new();
        for (joint, v) in table {
            let Some(j) = joints.iter().position(|jt| &jt.name == joint) else {
                let hint = suggest(joint, joints.iter().map(|jt| jt.name.as_str()))
                    .map(|n| format!(" (did you mean '{n}'?)"))
                    .unwrap_or_default();
                return Err(ctx.err(v.span(), format!("poses.{name}: '{joint}' is not a joint of this figure{hint}")));
            };
            let x = v.get_ref().value().map_err(|m| ctx.err(v.span(), format!("poses.{name}.{joint}: {m}")))?;
            if let Some((lo, hi)) = joints[j].limits {
                if !(lo..=hi).contains(&x) {
                    return Err(ctx.err(
                        v.span(),
                        format!("poses.{name}.{joint} = {} is outside the joint's limits [{}, {}]", show(x), show(lo), show(hi)),
                    ));
                }
            }
            angles.push((j, x));
        }
        out.push(Pose { name: name.clone(), angles });
    }
    Ok(out)
}
