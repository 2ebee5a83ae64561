//! The planar two-link manipulator (placeholder, being written).
