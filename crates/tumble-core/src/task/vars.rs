//! The variables a task's expressions can read, and filling their values from a state.
//!
//! For every named point p: `p.x p.y p.vx p.vy` (m, m/s); the whole figure's centre of mass:
//! `com.x com.y com.vx com.vy`; `L`, the angular momentum about the centre of mass
//! (counter-clockwise, kg m^2/s); `KE` and `PE`, kinetic and gravitational potential energy
//! (J); each generalized coordinate by name (`x`, `y`, `theta` and the joint names, m or rad)
//! and its rate with `.v` (`theta.v`, `waist.v`); each joint's commanded servo target with
//! `.target`; `depth` (stages from the start) and `t` (s).

use super::expr::{Schema, Ty, VarId};
use crate::dynamics::{Kinematics, State};
use crate::model::Figure;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    PointX(usize),
    PointY(usize),
    PointVx(usize),
    PointVy(usize),
    ComX,
    ComY,
    ComVx,
    ComVy,
    L,
    Ke,
    Pe,
    Coord(usize),
    Rate(usize),
    Target(usize),
    Depth,
    Time,
}

impl Source {
    fn needs_kinematics(self) -> bool {
        !matches!(self, Source::Coord(_) | Source::Rate(_) | Source::Target(_) | Source::Depth | Source::Time)
    }
}

/// The schema of a figure's variables and how to compute each.
#[derive(Debug, Clone)]
pub struct Vars {
    pub schema: Schema,
    sources: Vec<Source>,
}

/// Which variables to compute, precomputed from the expressions that will read them.
#[derive(Debug, Clone, Default)]
pub struct Needs {
    ids: Vec<usize>,
    kinematics: bool,
}

impl Needs {
    pub fn all(vars: &Vars) -> Needs {
        vars.needs((0..vars.sources.len()).map(VarId))
    }
}

impl Vars {
    pub fn new(fig: &Figure) -> Vars {
        let mut schema = Schema::new();
        let mut sources = Vec::new();
        let mut add = |name: String, s: Source| {
            schema.add(&name, Ty::Num);
            sources.push(s);
        };
        for (i, p) in fig.points.iter().enumerate() {
            add(format!("{}.x", p.name), Source::PointX(i));
            add(format!("{}.y", p.name), Source::PointY(i));
            add(format!("{}.vx", p.name), Source::PointVx(i));
            add(format!("{}.vy", p.name), Source::PointVy(i));
        }
        add("com.x".into(), Source::ComX);
        add("com.y".into(), Source::ComY);
        add("com.vx".into(), Source::ComVx);
        add("com.vy".into(), Source::ComVy);
        add("L".into(), Source::L);
        add("KE".into(), Source::Ke);
        add("PE".into(), Source::Pe);
        for (i, name) in fig.coord_names().into_iter().enumerate() {
            add(name.clone(), Source::Coord(i));
            add(format!("{name}.v"), Source::Rate(i));
        }
        for (j, joint) in fig.joints.iter().enumerate() {
            add(format!("{}.target", joint.name), Source::Target(j));
        }
        add("depth".into(), Source::Depth);
        add("t".into(), Source::Time);
        Vars { schema, sources }
    }

    pub fn len(&self) -> usize {
        self.sources.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sources.is_empty()
    }

    pub fn names(&self) -> Vec<String> {
        self.schema.names().map(str::to_string).collect()
    }

    pub fn needs(&self, ids: impl IntoIterator<Item = VarId>) -> Needs {
        let mut v: Vec<usize> = ids.into_iter().map(|i| i.0).collect();
        v.sort_unstable();
        v.dedup();
        let kinematics = v.iter().any(|&i| self.sources[i].needs_kinematics());
        Needs { ids: v, kinematics }
    }

    /// Write the needed variables of `state` into `out` (indexed by VarId); `kin` is scratch.
    #[allow(clippy::too_many_arguments)]
    pub fn fill(&self, needs: &Needs, fig: &Figure, gravity: f64, kin: &mut Kinematics, state: &State, targets: &[f64], depth: u32, out: &mut [f64]) {
        if needs.kinematics {
            kin.update(fig, &state.q, &state.qd);
        }
        let k = &*kin;
        let mut com: Option<([f64; 2], [f64; 2])> = None;
        for &i in &needs.ids {
            let s = self.sources[i];
            out[i] = match s {
                Source::Coord(k) => state.q[k],
                Source::Rate(k) => state.qd[k],
                Source::Target(j) => targets[j],
                Source::Depth => depth as f64,
                Source::Time => state.t,
                _ => {
                    match s {
                        Source::PointX(p) => k.point(fig.points[p].link, fig.points[p].at_local)[0],
                        Source::PointY(p) => k.point(fig.points[p].link, fig.points[p].at_local)[1],
                        Source::PointVx(p) => k.point_vel(fig.points[p].link, fig.points[p].at_local)[0],
                        Source::PointVy(p) => k.point_vel(fig.points[p].link, fig.points[p].at_local)[1],
                        Source::ComX | Source::ComY | Source::ComVx | Source::ComVy => {
                            let (c, v) = *com.get_or_insert_with(|| k.total_com(fig));
                            match s {
                                Source::ComX => c[0],
                                Source::ComY => c[1],
                                Source::ComVx => v[0],
                                _ => v[1],
                            }
                        }
                        Source::L => k.angular_momentum(fig),
                        Source::Ke => k.kinetic_energy(fig),
                        Source::Pe => k.potential_energy(fig, gravity),
                        _ => unreachable!(),
                    }
                }
            };
        }
    }
}
