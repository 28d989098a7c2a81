//! Built-in figures, tasks and terrains, embedded in the library.
