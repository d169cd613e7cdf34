//! Acceleration: the BVH and the geometric tests its traversal runs, on the
//! host (build, and a CPU twin of traversal for tests).

pub mod bvh;
pub mod triangle;
