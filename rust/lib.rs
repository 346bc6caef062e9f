//! reachrl core: the numerical heart of Guenter, Hersch, Calinon & Billard (2007),
//! *Reinforcement learning for imitating constrained reaching movements*.
//!
//! Plain Rust, no Python types: the modulated dynamical system ([`ds`]), URDF
//! kinematics ([`kinematics`]), collision tests ([`collision`]), the episodic
//! Natural Actor-Critic ([`nac`]) and parallel batches of learners ([`batch`]).
//! The pyo3 bindings (`python`, behind the `python` feature) only convert
//! arguments and delegate here.

pub mod batch;
pub mod collision;
pub mod ds;
pub mod error;
pub mod kinematics;
pub mod libm4;
pub mod nac;
pub mod options;

#[cfg(feature = "python")]
mod python;

pub use error::Error;
