//! Robot kinematics from URDF: a serial chain from a base link to a tip
//! link ([`urdf`]), forward kinematics of every link and the hand point's
//! position Jacobian ([`chain`]), and damped least-squares inverse
//! kinematics within the joint limits ([`ik`]).
//!
//! Parsing is urdf-rs's; the math is nalgebra's, the same types parry uses,
//! so link poses go to the collision tests without conversion.

mod chain;
mod ik;
mod mesh;
mod pose_ik;
mod rotation;
mod urdf;

pub use chain::{
    about_axis, axis_of, AttachedLink, Chain, ChainJoint, ChainLink, JointKind, JointValue,
    LinkCollision, OriginKind, Primitive, MIN_SIZE,
};
pub use ik::{IkOptions, IkResult, PostureOptions};
pub use pose_ik::{PoseIkResult, PoseOptions};
pub use rotation::{about_unit_axis, from_rpy, scaled_axis};
pub use urdf::ChainSpec;

/// The HOAP-3 right arm of the paper's experiments, shipped in the crate.
pub const HOAP3_URDF: &str = include_str!("../../urdf/hoap3_right_arm.urdf");
