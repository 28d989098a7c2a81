//! Helpers the search's tests share: settings as one parameter, a search opened on an
//! accepted start, a plan through the planner seam.

use super::*;

/// The common settings and best-first search's own, as one test parameter.
#[derive(Clone, Debug, Default)]
pub(crate) struct Config {
    pub common: Settings,
    pub own: BestFirstSettings,
}

/// The stepping search on an accepted start.
pub(crate) fn open<P: Problem>(problem: P, config: Config) -> BestFirst<P> {
    BestFirst::open(problem, config.common, config.own)
        .unwrap()
        .search()
        .expect("the start is accepted")
}

/// A whole plan through the planner seam.
pub(crate) fn plan_with<P: Problem>(
    mut problem: P,
    config: Config,
    control: &mut Control<'_>,
) -> PlanResult {
    BestFirstPlanner::new(config.common, config.own)
        .plan(&mut problem, control)
        .unwrap()
}

pub(crate) fn plan<P: Problem>(problem: P, config: Config) -> PlanResult {
    plan_with(problem, config, &mut Control::new())
}
