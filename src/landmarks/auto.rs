//! Automatic landmarks and contours for a humanoid mesh in a rough A- or T-pose.

pub mod body;
pub mod convention;
pub mod extremities;
pub mod geodesic;
pub mod limbs;
pub mod place;
pub mod rings;
pub mod section;
pub mod surface;
pub mod torso;
