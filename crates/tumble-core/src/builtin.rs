//! Built-in figures, tasks and terrains, embedded in the library so every install has them.

/// (name, TOML source) of every built-in figure.
pub const FIGURES: &[(&str, &str)] = &[
    ("acrobot", include_str!("../../../figures/acrobot.toml")),
    ("acrobot-pinned", include_str!("../../../figures/acrobot-pinned.toml")),
];

/// (name, TOML source) of every built-in terrain.
pub const TERRAINS: &[(&str, &str)] = &[("flat", include_str!("../../../terrains/flat.toml"))];

/// (name, TOML source) of every built-in task.
pub const TASKS: &[(&str, &str)] = &[
    ("cartwheel", include_str!("../../../tasks/cartwheel.toml")),
    ("flip", include_str!("../../../tasks/flip.toml")),
    ("double-flip", include_str!("../../../tasks/double-flip.toml")),
    ("triple-flip", include_str!("../../../tasks/triple-flip.toml")),
    ("forward-flip", include_str!("../../../tasks/forward-flip.toml")),
    ("hop", include_str!("../../../tasks/hop.toml")),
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
            let t = crate::task::parse_task(src, name, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(&t.name, name);
        }
        for (name, src) in TERRAINS {
            let t = Terrain::parse(src, name).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(&t.name, name);
        }
    }
}
