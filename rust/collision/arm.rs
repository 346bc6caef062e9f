//! An arm's links with their collision shapes.

use nalgebra::{Isometry3, Point3, Translation3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};

use super::reach::core_reach;
use super::scene::{Placed, Scene};
use super::shapes::{capsule_core, separation, touching, ParryShape};
use crate::error::Error;
use crate::kinematics::{about_axis, axis_of, Chain};

/// One collision primitive of a moving link.
pub(crate) struct LinkShape {
    pub(crate) link: usize,
    link_name: String,
    pub(crate) shape: ParryShape,
    /// Placement in the link frame, parry correction included.
    pub(crate) local: Isometry3<f64>,
    /// The highest configuration index that moves the shape.
    pub(crate) last_q_index: usize,
    /// The coordinate axis `local`'s rotation turns about, if one.
    local_axis: Option<usize>,
    /// Per joint index up to `last_q_index`, a bound, whatever the
    /// configuration, on how far a point of the shape's core moves per unit
    /// of that joint's motion (see [`core_reach`]); empty for shapes other
    /// than capsules, whose overlap is not measured.
    pub(crate) reach: Vec<f64>,
}

impl LinkShape {
    /// The shape's world pose, `link * local`, for its link's pose `link`
    /// (nalgebra's numbers, fewer products when `local` turns about an axis:
    /// see [`about_axis`]).
    #[inline(always)]
    pub(crate) fn placed(&self, link: &Isometry3<f64>) -> Isometry3<f64> {
        match self.local_axis {
            Some(k) => Isometry3::from_parts(
                Translation3::from(
                    link.translation.vector + link.rotation * self.local.translation.vector,
                ),
                about_axis(&link.rotation, &self.local.rotation, k),
            ),
            None => link * self.local,
        }
    }

    #[cfg(test)]
    pub(crate) fn placed_about_axis(&self) -> bool {
        self.local_axis.is_some()
    }
}

/// How much farther than the least distance so far a bound must put a
/// state for [`Arm::path_distance`] to skip it (metres): far above the
/// rounding of forward kinematics and of the distance queries.
const DISTANCE_SLACK: f64 = 1e-6;

/// An arm's kinematic chain with its links' collision shapes.
pub struct Arm {
    pub chain: Chain,
    pub(crate) shapes: Vec<LinkShape>,
    /// With self-collision: the pairs of shapes (indices into `shapes`) that
    /// can meet: on links neither adjacent nor moved by the same joints.
    pub(crate) self_pairs: Vec<(usize, usize)>,
    /// Shapes of the links fixed to the base: they never move, so a scene
    /// they do not touch at the start they never touch; only reported.
    base_shapes: Vec<LinkShape>,
    /// Per joint, a bound on how far any point of a moving shape moves per
    /// unit of the joint's motion ([`core_reach`] of the corners of each
    /// shape's box): the arm's distance to an obstacle changes by at most
    /// `sum_d reach_d |dq_d|`.
    pub(crate) distance_reach: Vec<f64>,
}

/// A link's collision shape, for drawing it.
pub struct ShapeOutline {
    pub link: usize,
    pub kind: &'static str,
    pub sizes: Vec<f64>,
    pub local: Isometry3<f64>,
    pub points: Vec<Point3<f64>>,
}

/// A link touching an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Touch {
    pub link: String,
    pub obstacle: String,
}

impl Arm {
    /// Collision shapes of every link the joints move (links fixed to the base
    /// never move, so they are not tested).
    pub fn new(chain: Chain) -> Result<Self, Error> {
        let (mut shapes, mut base_shapes) = (Vec::new(), Vec::new());
        for (i, link) in chain.links.iter().enumerate() {
            for c in &link.collisions {
                let shape = ParryShape::new(&c.primitive)
                    .map_err(|e| Error::Urdf(format!("link {:?}: {e}", c.link)))?;
                let local = c.placement * shape.correction();
                let reach = match (capsule_core(&shape), link.last_q_index) {
                    (Some(core), Some(_)) => core_reach(&chain, i, &local, &core),
                    _ => Vec::new(),
                };
                let ls = LinkShape {
                    link: i,
                    link_name: c.link.clone(),
                    shape,
                    local,
                    last_q_index: link.last_q_index.unwrap_or(0),
                    local_axis: axis_of(&local.rotation),
                    reach,
                };
                match link.last_q_index {
                    Some(_) => shapes.push(ls),
                    None => base_shapes.push(ls),
                }
            }
        }
        let mut distance_reach = vec![0.0; chain.dof()];
        for ls in &shapes {
            // a point's motion is affine in the point, so its largest is at a
            // corner of any box around the shape
            let corners = ls.shape.aabb(&Isometry3::identity()).vertices();
            let reach = core_reach(&chain, ls.link, &ls.local, &corners);
            for (r, c) in distance_reach.iter_mut().zip(reach) {
                *r = f64::max(*r, c);
            }
        }
        Ok(Self {
            chain,
            shapes,
            self_pairs: Vec::new(),
            base_shapes,
            distance_reach,
        })
    }

    /// Names of the links fixed to the base that carry collision shapes.
    pub fn base_links(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for s in &self.base_shapes {
            if !names.contains(&s.link_name) {
                names.push(s.link_name.clone());
            }
        }
        names
    }

    /// Every (base link, obstacle) pair in contact: links fixed to the base
    /// stand where they stand whatever the joints do.
    pub fn base_touches(&self, scene: &Scene) -> Vec<Touch> {
        let q: Vec<f64> = (0..self.dof())
            .map(|d| 0.0_f64.clamp(self.chain.lower[d], self.chain.upper[d]))
            .collect();
        let mut poses = vec![Isometry3::identity(); self.chain.links.len()];
        self.chain.link_poses_into(&q, &mut poses);
        let mut out = Vec::new();
        for ls in &self.base_shapes {
            let pose = ls.placed(&poses[ls.link]);
            for ob in &scene.obstacles {
                if touching(&pose, &ls.shape, &ob.pose, &ob.shape) {
                    let t = Touch {
                        link: ls.link_name.clone(),
                        obstacle: ob.name.clone(),
                    };
                    if !out.contains(&t) {
                        out.push(t);
                    }
                }
            }
        }
        out
    }

    /// The arm with its links also tested against each other, except pairs
    /// on adjacent links (they meet at their joint by construction) and on
    /// links that the same joints move (they never move relative to each
    /// other). Links fixed to the base are not part of it: put the base in
    /// the scene as an obstacle.
    pub fn with_self_collision(mut self) -> Self {
        let s = &self.shapes;
        self.self_pairs = (0..s.len())
            .flat_map(|a| (a + 1..s.len()).map(move |b| (a, b)))
            .filter(|&(a, b)| {
                s[a].link.abs_diff(s[b].link) > 1 && s[a].last_q_index != s[b].last_q_index
            })
            .collect();
        self
    }

    /// Whether self-collision is tested.
    pub fn self_collision(&self) -> bool {
        !self.self_pairs.is_empty()
    }

    /// Which self pairs touch, given the link poses; `first_moved` skips the
    /// pairs that no moved joint separates (none of their joints moved).
    pub(crate) fn self_touches(
        &self,
        poses: &[Isometry3<f64>],
        first_moved: usize,
        excluded: &[bool],
    ) -> bool {
        (0..self.self_pairs.len()).any(|k| {
            let (a, b) = self.self_pairs[k];
            let moved = self.shapes[a].last_q_index.max(self.shapes[b].last_q_index) >= first_moved;
            moved && !excluded.get(k).copied().unwrap_or(false) && self.pair_touches(poses, k)
        })
    }

    /// Whether self pair `k` touches, given the link poses.
    pub(crate) fn pair_touches(&self, poses: &[Isometry3<f64>], k: usize) -> bool {
        let (a, b) = self.self_pairs[k];
        let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
        let (pa, pb) = (sa.placed(&poses[sa.link]), sb.placed(&poses[sb.link]));
        sa.shape.aabb(&pa).intersects(&sb.shape.aabb(&pb))
            && touching(&pa, &sa.shape, &pb, &sb.shape)
    }

    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Every collision shape as a drawing needs it: its link's index in the
    /// chain, its kind, sizes and hull vertices (see
    /// [`ParryShape::outline`]), and its placement in the link frame, with
    /// the primitive's axis along z.
    pub fn outlines(&self) -> Vec<ShapeOutline> {
        self.shapes
            .iter()
            .map(|ls| {
                let (kind, sizes, points) = ls.shape.outline();
                ShapeOutline {
                    link: ls.link,
                    kind,
                    sizes,
                    local: ls.local * ls.shape.correction().inverse(),
                    points,
                }
            })
            .collect()
    }

    /// Names of the links that carry collision shapes.
    pub fn collision_links(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for s in &self.shapes {
            if !names.contains(&s.link_name) {
                names.push(s.link_name.clone());
            }
        }
        names
    }

    /// Whether any link shape moved by a joint `>= first_moved` touches an
    /// obstacle, given the link poses.
    fn collides(&self, poses: &[Isometry3<f64>], scene: &Scene, first_moved: usize) -> bool {
        self.shapes
            .iter()
            .filter(|s| s.last_q_index >= first_moved)
            .any(|ls| self.shape_collides(ls, &(ls.placed(&poses[ls.link])), scene))
    }

    /// Whether one link shape at world pose `pose` touches an obstacle.
    pub(crate) fn shape_collides(
        &self,
        ls: &LinkShape,
        pose: &Isometry3<f64>,
        scene: &Scene,
    ) -> bool {
        let mut aabb = None;
        scene.obstacles.iter().any(|ob| {
            may_touch(ls, pose, ob, &mut aabb) && touching(pose, &ls.shape, &ob.pose, &ob.shape)
        })
    }

    /// Whether the arm at `q` touches an obstacle (or, with self-collision,
    /// itself).
    pub fn in_collision(&self, q: &[f64], scene: &Scene) -> Result<bool, Error> {
        let poses = self.chain.link_poses(q)?;
        Ok(self.collides(&poses, scene, 0) || self.self_touches(&poses, 0, &[]))
    }

    /// The smallest distance between a link and an obstacle (0 when touching
    /// or penetrating; infinity without obstacles or link shapes).
    pub fn distance(&self, q: &[f64], scene: &Scene) -> Result<f64, Error> {
        Ok(self.distance_at(&self.chain.link_poses(q)?, scene))
    }

    /// The smallest link-obstacle distance given the link poses.
    pub(crate) fn distance_at(&self, poses: &[Isometry3<f64>], scene: &Scene) -> f64 {
        self.distance_below(poses, scene, f64::INFINITY)
    }

    /// [`Self::distance_at`] where only a distance up to `below` need be
    /// exact: a pair whose bounding boxes lie farther apart than the least
    /// distance so far, and than `below`, by more than [`DISTANCE_SLACK`]
    /// counts as the boxes' gap, a lower bound of its distance, without its
    /// exact query. The result is at most the distance at `poses`, and
    /// equal to it where that is at most `below` (the nearest pair's gap is
    /// never above its distance, so it is always queried).
    fn distance_below(&self, poses: &[Isometry3<f64>], scene: &Scene, below: f64) -> f64 {
        let mut best = f64::INFINITY;
        for ls in &self.shapes {
            let pose = ls.placed(&poses[ls.link]);
            let mut aabb = None;
            for ob in &scene.obstacles {
                let cutoff = best.min(below);
                // (the first pair has nothing to compare a bound with)
                let gap = if cutoff.is_finite() {
                    box_gap(aabb.get_or_insert_with(|| ls.shape.aabb(&pose)), &ob.aabb)
                } else {
                    0.0
                };
                let d = if gap > cutoff + DISTANCE_SLACK {
                    gap
                } else {
                    separation(&pose, &ls.shape, &ob.pose, &ob.shape)
                };
                best = best.min(d);
            }
        }
        best
    }

    /// The smallest link-obstacle distance along a path of configurations:
    /// the least of [`Self::distance`] over them, without computing those
    /// the last one computed proves farther. From state `k`'s distance
    /// `d_k`, state `n` lies at least `d_k - sum_d reach_d |q_n,d - q_k,d|`
    /// away; where that exceeds the least distance so far by more than
    /// [`DISTANCE_SLACK`], state `n` cannot lower it. `poses` is a buffer;
    /// `each`, if given, sees every state's link poses (the hand path of a
    /// result comes from the same forward kinematics).
    pub(crate) fn path_distance<'q>(
        &self,
        path: impl Iterator<Item = &'q [f64]>,
        poses: &mut [Isometry3<f64>],
        scene: &Scene,
        mut each: Option<PosesVisitor<'_>>,
    ) -> f64 {
        let mut best = f64::INFINITY;
        let mut anchor: Option<(&[f64], f64)> = None;
        for q in path {
            let farther = anchor.is_some_and(|(qk, dk)| {
                let moved: f64 = q
                    .iter()
                    .zip(qk)
                    .zip(&self.distance_reach)
                    .map(|((a, b), r)| r * (a - b).abs())
                    .sum();
                dk - moved > best + DISTANCE_SLACK
            });
            if farther && each.is_none() {
                continue;
            }
            self.chain.link_poses_into(q, poses);
            if let Some(f) = each.as_mut() {
                f(poses);
            }
            if farther {
                continue;
            }
            // exact where it can lower `best`, a lower bound elsewhere: both
            // serve as the anchor's distance
            let d = self.distance_below(poses, scene, best);
            best = best.min(d);
            anchor = Some((q, d));
        }
        best
    }

    /// The distance of every tested link (in [`Self::collision_links`]'
    /// order) to every obstacle at `q`, row-major links x obstacles: each
    /// link's nearest shape, 0 in contact.
    pub fn link_distances(&self, q: &[f64], scene: &Scene) -> Result<Vec<f64>, Error> {
        let poses = self.chain.link_poses(q)?;
        let names = self.collision_links();
        let n_ob = scene.obstacles.len();
        let mut out = vec![f64::INFINITY; names.len() * n_ob];
        for ls in &self.shapes {
            let row = names.iter().position(|n| *n == ls.link_name).unwrap_or(0);
            let pose = ls.placed(&poses[ls.link]);
            for (o, ob) in scene.obstacles.iter().enumerate() {
                let d = separation(&pose, &ls.shape, &ob.pose, &ob.shape);
                let cell = &mut out[row * n_ob + o];
                *cell = cell.min(d);
            }
        }
        Ok(out)
    }

    /// Every (link, obstacle) pair in contact at `q`.
    pub fn touches(&self, q: &[f64], scene: &Scene) -> Result<Vec<Touch>, Error> {
        let poses = self.chain.link_poses(q)?;
        let mut out = Vec::new();
        for ls in &self.shapes {
            let pose = ls.placed(&poses[ls.link]);
            let aabb = ls.shape.aabb(&pose);
            for ob in &scene.obstacles {
                if aabb.intersects(&ob.aabb) && touching(&pose, &ls.shape, &ob.pose, &ob.shape) {
                    let t = Touch {
                        link: ls.link_name.clone(),
                        obstacle: ob.name.clone(),
                    };
                    if !out.contains(&t) {
                        out.push(t);
                    }
                }
            }
        }
        Ok(out)
    }

    /// Whether the hand point at `q` is inside a forbidden volume.
    pub fn hand_in_forbidden(&self, q: &[f64], scene: &Scene) -> Result<bool, Error> {
        let hand = self.chain.fk(q)?.translation.vector;
        Ok(scene.in_forbidden(&Point3::from(hand)))
    }
}

/// What sees each state's link poses along a path ([`Arm::path_distance`]).
pub(crate) type PosesVisitor<'f> = &'f mut dyn FnMut(&[Isometry3<f64>]);

/// The distance between two axis-aligned boxes (0 where they overlap), at
/// most that of any two shapes they contain: their Minkowski difference's
/// distance to the origin.
fn box_gap(a: &Aabb, b: &Aabb) -> f64 {
    Aabb::new(a.mins - b.maxs.coords, a.maxs - b.mins.coords).distance_to_origin()
}

/// The cheap bounds before a pair's exact test: false when the shape's
/// sphere or box misses the obstacle's box. The shape's own box is computed
/// once (into `aabb`), and only when some obstacle is not already ruled out
/// by the sphere.
#[inline(always)]
pub(crate) fn may_touch(
    ls: &LinkShape,
    pose: &Isometry3<f64>,
    ob: &Placed,
    aabb: &mut Option<Aabb>,
) -> bool {
    !ls.shape.surely_apart(pose, &ob.aabb)
        && aabb
            .get_or_insert_with(|| ls.shape.aabb(pose))
            .intersects(&ob.aabb)
}
