//! The world around the arm: blocking obstacles and forbidden volumes.
//!
//! Obstacles block the arm's links; forbidden volumes (the chess task) are
//! tested on the hand point only and never block.

use nalgebra::{Isometry3, Point3, Translation3};
use parry3d_f64::bounding_volume::Aabb;

use super::shapes::ParryShape;
use crate::error::{invalid, Error};
use crate::kinematics::{from_rpy, Primitive};

/// A primitive placed in the world, with its bounding box.
pub(crate) struct Placed {
    pub(crate) name: String,
    pub(crate) shape: ParryShape,
    pub(crate) pose: Isometry3<f64>,
    pub(crate) aabb: Aabb,
}

impl Placed {
    fn new(name: String, prim: &Primitive, pose: Isometry3<f64>) -> Result<Self, Error> {
        let shape = ParryShape::new(prim)?;
        let pose = pose * shape.correction();
        let aabb = shape.aabb(&pose);
        Ok(Self {
            name,
            shape,
            pose,
            aabb,
        })
    }
}

/// An obstacle or forbidden volume as given by the user.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    pub name: String,
    pub shape: Primitive,
    pub pose: Isometry3<f64>,
}

impl Body {
    /// A body centred at `center` with roll-pitch-yaw `rpy` (URDF convention).
    pub fn new(
        name: impl Into<String>,
        shape: Primitive,
        center: [f64; 3],
        rpy: [f64; 3],
    ) -> Result<Self, Error> {
        if !center.iter().chain(&rpy).all(|v| v.is_finite()) {
            return Err(invalid("obstacle center and rpy must be finite"));
        }
        Ok(Self {
            name: name.into(),
            shape,
            pose: Isometry3::from_parts(
                Translation3::from(center),
                from_rpy(rpy[0], rpy[1], rpy[2]),
            ),
        })
    }
}

/// The world around the arm: blocking obstacles and forbidden volumes.
pub struct Scene {
    pub(crate) obstacles: Vec<Placed>,
    forbidden: Vec<Placed>,
}

impl Scene {
    pub fn new(obstacles: &[Body], forbidden: &[Body]) -> Result<Self, Error> {
        let place = |bodies: &[Body]| -> Result<Vec<Placed>, Error> {
            bodies
                .iter()
                .map(|b| Placed::new(b.name.clone(), &b.shape, b.pose))
                .collect()
        };
        Ok(Self {
            obstacles: place(obstacles)?,
            forbidden: place(forbidden)?,
        })
    }

    pub fn empty() -> Self {
        Self {
            obstacles: Vec::new(),
            forbidden: Vec::new(),
        }
    }

    pub fn n_obstacles(&self) -> usize {
        self.obstacles.len()
    }

    pub fn n_forbidden(&self) -> usize {
        self.forbidden.len()
    }

    /// Distance from `point` to each forbidden volume (0 inside), in order.
    pub fn forbidden_distances(&self, point: &Point3<f64>) -> Vec<f64> {
        self.forbidden
            .iter()
            .map(|f| f.shape.point_distance(&f.pose, point))
            .collect()
    }

    /// Whether `point` lies inside (or on) a forbidden volume.
    pub fn in_forbidden(&self, point: &Point3<f64>) -> bool {
        self.forbidden
            .iter()
            .any(|f| f.aabb.contains_local_point(point) && f.shape.contains_point(&f.pose, point))
    }
}
