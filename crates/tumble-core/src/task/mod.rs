//! Tasks: what motion is wanted (figure, terrain, gains, control space, score, prune clauses).

pub mod expr;
