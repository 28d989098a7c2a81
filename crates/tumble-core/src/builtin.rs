//! Built-in figures, tasks and terrains, embedded in the library so every install has them.

/// (name, TOML source) of every built-in figure.
pub const FIGURES: &[(&str, &str)] = &[
    ("acrobot", include_str!("../../../figures/acrobot.toml")),
    ("acrobot-pinned", include_str!("../../../figures/acrobot-pinned.toml")),
    ("luxo", include_str!("../../../figures/luxo.toml")),
    ("gymnast", include_str!("../../../figures/gymnast.toml")),
];

/// (name, TOML source) of every built-in terrain.
pub const TERRAINS: &[(&str, &str)] = &[
    ("flat", include_str!("../../../terrains/flat.toml")),
    ("steps", include_str!("../../../terrains/steps.toml")),
    ("slopes", include_str!("../../../terrains/slopes.toml")),
    ("gap", include_str!("../../../terrains/gap.toml")),
    ("gaps", include_str!("../../../terrains/gaps.toml")),
];

/// (name, TOML source) of every built-in task.
pub const TASKS: &[(&str, &str)] = &[
    ("cartwheel", include_str!("../../../tasks/cartwheel.toml")),
    ("flip", include_str!("../../../tasks/flip.toml")),
    ("double-flip", include_str!("../../../tasks/double-flip.toml")),
    ("triple-flip", include_str!("../../../tasks/triple-flip.toml")),
    ("forward-flip", include_str!("../../../tasks/forward-flip.toml")),
    ("hop", include_str!("../../../tasks/hop.toml")),
    ("hopper-hop", include_str!("../../../tasks/hopper-hop.toml")),
    ("hopper-backflip", include_str!("../../../tasks/hopper-backflip.toml")),
    ("walker-backflip", include_str!("../../../tasks/walker-backflip.toml")),
    ("cheetah-backflip", include_str!("../../../tasks/cheetah-backflip.toml")),
    ("luxo", include_str!("../../../tasks/luxo.toml")),
    ("luxo-steps", include_str!("../../../tasks/luxo-steps.toml")),
    ("luxo-slopes", include_str!("../../../tasks/luxo-slopes.toml")),
    ("luxo-gap", include_str!("../../../tasks/luxo-gap.toml")),
    ("luxo-gaps", include_str!("../../../tasks/luxo-gaps.toml")),
    ("gymnast-back-tuck", include_str!("../../../tasks/gymnast-back-tuck.toml")),
    ("gymnast-back-handspring", include_str!("../../../tasks/gymnast-back-handspring.toml")),
    ("gymnast-kip-up", include_str!("../../../tasks/gymnast-kip-up.toml")),
    ("gymnast-flips", include_str!("../../../tasks/gymnast-flips.toml")),
];

pub fn task(name: &str) -> Option<&'static str> {
    TASKS.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

pub fn figure(name: &str) -> Option<&'static str> {
    FIGURES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

pub fn terrain(name: &str) -> Option<&'static str> {
    TERRAINS.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Terrain;
    use crate::model::parse_figure;

    #[test]
    fn every_builtin_parses() {
        for (name, src) in FIGURES {
            let f = parse_figure(src, name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(&f.name, name);
        }
        for (name, src) in TASKS {
            match crate::task::parse_task(src, name, &Default::default()) {
                Ok(t) => assert_eq!(&t.name, name),
                // a task on a MuJoCo model needs the Python importer (tests/test_mujoco_engine.py)
                Err(e) if src.contains("figure = \"mjcf:") => assert!(e.to_string().contains("is a MuJoCo model"), "{e}"),
                Err(e) => panic!("{e}"),
            }
        }
        for (name, src) in TERRAINS {
            let t = Terrain::parse(src, name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(&t.name, name);
        }
    }
}
