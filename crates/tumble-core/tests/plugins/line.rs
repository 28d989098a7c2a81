//! A toy problem for the plug-ins: a point hopping along a line with pits.
//!
//! A stage moves `0.1 + 0.6 t` m for a target t in [0, 1), times a state-dependent factor in
//! [0.8, 1.2); a landing inside a pit is pruned (clause 0, "pit"). The score is the distance,
//! plus `noise` times a state-dependent value in [-0.5, 0.5).

use tumble_core::search::{splitmix64, ControlSpace, Expansion, Input, Problem};

#[derive(Clone, Debug, PartialEq)]
pub struct Spot {
    pub x: f64,
    key: u64,
}

pub struct Line {
    space: ControlSpace,
    pits: Vec<(f64, f64)>,
    pub noise: f64,
}

fn unit(key: u64) -> f64 {
    (key >> 11) as f64 / (1u64 << 53) as f64
}

impl Line {
    /// Pits 0.3 m wide about every 1.3 m.
    pub fn new() -> Self {
        Line {
            space: ControlSpace::Continuous {
                lo: vec![0.0],
                hi: vec![1.0],
            },
            pits: (0..100)
                .map(|i| {
                    let a = 0.9 + 1.3 * i as f64 + 0.4 * unit(splitmix64(i));
                    (a, a + 0.3)
                })
                .collect(),
            noise: 0.0,
        }
    }

    /// The position a path reaches; `None` if a stage is pruned.
    pub fn replay(&mut self, inputs: &[Input]) -> Option<f64> {
        let Expansion::Survived { mut state, .. } = self.start() else {
            return None;
        };
        for (i, input) in inputs.iter().enumerate() {
            match self.expand(&state, input, i as u32 + 1) {
                Expansion::Survived { state: s, .. } => state = s,
                _ => return None,
            }
        }
        Some(state.x)
    }
}

impl Problem for Line {
    type State = Spot;

    fn control_space(&self) -> &ControlSpace {
        &self.space
    }

    fn clause_names(&self) -> Vec<String> {
        vec!["pit".into()]
    }

    fn start(&mut self) -> Expansion<Spot> {
        Expansion::Survived {
            state: Spot { x: 0.0, key: 1 },
            score: 0.0,
            steps: 1,
        }
    }

    fn expand(&mut self, parent: &Spot, input: &Input, _depth: u32) -> Expansion<Spot> {
        let Input::Targets(t) = input else {
            panic!("a continuous space")
        };
        let key = splitmix64(parent.key ^ t[0].to_bits());
        let x = parent.x + (0.1 + 0.6 * t[0]) * (0.8 + 0.4 * unit(key));
        if self.pits.iter().any(|&(a, b)| x > a && x < b) {
            return Expansion::Pruned {
                clause: 0,
                steps: 10,
            };
        }
        Expansion::Survived {
            state: Spot { x, key },
            score: x + self.noise * (unit(splitmix64(key)) - 0.5),
            steps: 10,
        }
    }
}
