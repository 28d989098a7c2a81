pub mod kinematic;
