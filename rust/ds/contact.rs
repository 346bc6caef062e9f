//! What happens when a step would put the arm into an obstacle.
//!
//! The paper says only that the arm "is blocked". `freeze` reads it
//! literally: the arm keeps its position and loses its velocity. `slide`
//! (the default) lets the joints that can still move do so: freezing makes
//! every blocked rollout end at the first contact, which hides the way round
//! the obstacle from the learner.

use super::Workspace;
use crate::error::Error;

/// Largest number of joints the `slide` contact model enumerates subsets for.
pub const MAX_SLIDE_JOINTS: usize = 16;

/// How the arm responds when a step would put it into an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Keep the step of the largest collision-free subset of joints (ties: the
    /// one that moves farthest); freeze only if no subset is free. Default.
    Slide,
    /// The literal reading of "the arm is blocked": keep the position, zero the
    /// velocity.
    Freeze,
}

/// A test that can block a step: the collision layer's `ArmInScene` tests the
/// arm's links against a scene; [`Unobstructed`] never blocks.
pub trait Obstruction {
    /// Whether the arm at configuration `q` is blocked. `first_moved` is the
    /// lowest index of a joint that differs from the last free configuration:
    /// links before it have not moved and need not be tested again.
    fn blocks(&mut self, q: &[f64], first_moved: usize) -> bool;

    /// Checks a rollout's start: an error naming what touches if the arm is
    /// blocked there. Every state a rollout accepts is free, which is what
    /// the `first_moved` shortcut of [`Self::blocks`] relies on; a start in
    /// collision would break it, so the validated rollouts refuse one.
    fn check_start(&mut self, _q: &[f64]) -> Result<(), Error> {
        Ok(())
    }

    /// Called at a rollout's start. An implementation that remembers its
    /// last queries to answer the next ones faster forgets them here, so
    /// that a rollout's verdicts depend on its own path alone, not on the
    /// rollouts the same checker ran before (a learner's lanes run its
    /// trials on checkers of their own).
    fn begin_rollout(&mut self) {}

    /// Called when a blocked step starts trying subsets of its joints: every
    /// configuration [`Self::blocks_subset`] then sees takes each joint from
    /// either `xs` or `cand`, so an implementation may share work between them.
    fn begin_subsets(&mut self, _xs: &[f64], _cand: &[f64]) {}

    /// Whether the arm is blocked at `trial`: joint i at `cand[i]` if bit i of
    /// `mask` is set, else at `xs[i]` (the pair given to `begin_subsets`).
    fn blocks_subset(&mut self, trial: &[f64], _mask: u32, first_moved: usize) -> bool {
        self.blocks(trial, first_moved)
    }

    /// The first of `masks` whose subset step from `xs` toward `cand` (the
    /// pair given to `begin_subsets`) is free, asked in order; `trial` is
    /// room for a configuration. An implementation may answer the masks
    /// together; the default asks [`Self::blocks_subset`] of each.
    fn first_free(
        &mut self,
        xs: &[f64],
        cand: &[f64],
        masks: &[u32],
        trial: &mut [f64],
    ) -> Option<u32> {
        each_subset(self, xs, cand, masks, trial)
    }
}

/// [`Obstruction::first_free`] by [`Obstruction::blocks_subset`], one mask
/// after the other.
pub(crate) fn each_subset<O: Obstruction + ?Sized>(
    obstruction: &mut O,
    xs: &[f64],
    cand: &[f64],
    masks: &[u32],
    trial: &mut [f64],
) -> Option<u32> {
    let moved = moved_joints(xs, cand);
    masks.iter().copied().find(|&mask| {
        subset_step(mask, xs, cand, trial);
        !obstruction.blocks_subset(trial, mask, first_moved(mask, moved))
    })
}

/// Writes into `trial` the step of the joints in `mask`: joint i at
/// `cand[i]` where bit i is set, else at `xs[i]`.
pub(crate) fn subset_step(mask: u32, xs: &[f64], cand: &[f64], trial: &mut [f64]) {
    for (i, (t, (&x, &c))) in trial.iter_mut().zip(xs.iter().zip(cand)).enumerate() {
        *t = if mask & (1 << i) != 0 { c } else { x };
    }
}

/// The joints (as a bit mask) whose candidate differs from `xs`.
pub(crate) fn moved_joints(xs: &[f64], cand: &[f64]) -> u32 {
    xs.iter()
        .zip(cand)
        .enumerate()
        .fold(0, |m, (i, (x, c))| if c != x { m | 1 << i } else { m })
}

/// The lowest joint of `mask` that moves (bits `moved`), `usize::MAX` if
/// none does: the `first_moved` of [`Obstruction::blocks`].
pub(crate) fn first_moved(mask: u32, moved: u32) -> usize {
    match mask & moved {
        0 => usize::MAX,
        m => m.trailing_zeros() as usize,
    }
}

/// Free space: nothing ever blocks the arm.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobstructed;

impl Obstruction for Unobstructed {
    fn blocks(&mut self, _q: &[f64], _first_moved: usize) -> bool {
        false
    }
}

/// The proper non-empty subsets of the joints that `slide` tries, as bit
/// masks grouped by size, largest first.
#[derive(Debug, Clone)]
pub(crate) struct SlideSubsets {
    masks: Vec<u32>,
    /// `groups[i]` is the range of `masks` of one size.
    groups: Vec<(usize, usize)>,
}

impl SlideSubsets {
    /// All proper non-empty subsets of `s` joints, grouped by size from
    /// `s - 1` down to 1, each group in increasing mask order.
    pub(crate) fn new(s: usize) -> Self {
        let mut masks = Vec::new();
        let mut groups = Vec::new();
        for size in (1..s).rev() {
            let begin = masks.len();
            masks.extend((1u32..(1u32 << s) - 1).filter(|m| m.count_ones() as usize == size));
            groups.push((begin, masks.len()));
        }
        Self { masks, groups }
    }

    /// The `slide` step: among the proper subsets of joints, largest first,
    /// find a collision-free partial step from `ws.xs` toward `ws.cand`; of
    /// equal-size free subsets the one that moves farthest wins. Leaves it in
    /// `ws.trial`; false if none is free.
    pub(crate) fn slide<O: Obstruction>(&self, ws: &mut Workspace, obstruction: &mut O) -> bool {
        obstruction.begin_subsets(&ws.xs, &ws.cand);
        for (d2, (c, x)) in ws.step2.iter_mut().zip(ws.cand.iter().zip(&ws.xs)) {
            *d2 = (c - x).powi(2);
        }
        for &(begin, end) in &self.groups {
            ws.ranked.clear();
            for &mask in &self.masks[begin..end] {
                // the joints of the mask in increasing order, as a filter over all of them
                let len2: f64 = set_bits(mask).map(|i| ws.step2[i]).sum();
                if len2 > 0.0 {
                    ws.ranked.push((len2, mask));
                }
            }
            // Farthest first; equal lengths keep enumeration order (stable sort).
            ws.ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
            ws.order.clear();
            ws.order.extend(ws.ranked.iter().map(|&(_, mask)| mask));
            let free = obstruction.first_free(&ws.xs, &ws.cand, &ws.order, &mut ws.trial);
            if let Some(mask) = free {
                subset_step(mask, &ws.xs, &ws.cand, &mut ws.trial);
                return true;
            }
        }
        false
    }
}

/// The indices of the set bits of `mask`, lowest first.
pub(crate) fn set_bits(mask: u32) -> impl Iterator<Item = usize> {
    std::iter::successors((mask != 0).then_some(mask), |&m| {
        let rest = m & (m - 1);
        (rest != 0).then_some(rest)
    })
    .map(|m| m.trailing_zeros() as usize)
}

/// The largest binomial coefficient `C(s, s/2)`: how many subsets one size
/// group holds at most.
pub(crate) fn largest_group(s: usize) -> usize {
    let k = s / 2;
    (0..k).fold(1usize, |acc, i| acc * (s - i) / (i + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_are_ordered_largest_first() {
        let subsets = SlideSubsets::new(3);
        assert_eq!(
            subsets.masks,
            vec![0b011, 0b101, 0b110, 0b001, 0b010, 0b100]
        );
        assert_eq!(subsets.groups, vec![(0, 3), (3, 6)]);
        assert_eq!(set_bits(0b1011).collect::<Vec<_>>(), vec![0, 1, 3]);
        assert_eq!(set_bits(0).count(), 0);
        assert_eq!(set_bits(1 << 31).collect::<Vec<_>>(), vec![31]);
        assert_eq!(largest_group(4), 6);
        assert_eq!(largest_group(7), 35);
    }
}
