//! What the joint subsets of one blocked `slide` step share.
//!
//! Each joint of a subset takes one of two values (current or candidate), so
//! a link's pose depends only on the choices of the joints up to its own,
//! and so does each of its shapes' verdicts: both are computed once per
//! choice pattern instead of once per subset. The poses are the same
//! products as [`Chain::link_poses_into`]'s, so verdicts are bit-identical
//! to the direct test.

use nalgebra::Isometry3;

use crate::kinematics::{Chain, JointValue};

/// A shape's verdict for one choice pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    Unknown,
    Free,
    Blocked,
}

pub(crate) struct SubsetMemo {
    /// Per joint of the configuration: its current value and the
    /// candidate's, with their half angles' sines and cosines (two sin_cos
    /// per joint and blocked step; NaN before the first step).
    values: Vec<[JointValue; 2]>,
    /// Per link: its pose for each pattern of the joints up to its last one,
    /// valid when stamped with this step's `stamp`.
    poses: Vec<Vec<(u32, Isometry3<f64>)>>,
    /// Per link shape: its verdict for each pattern, Unknown unless stamped
    /// with this step's `stamp`.
    verdicts: Vec<Vec<(u32, Verdict)>>,
    /// The blocked step the entries are of: a new step forgets them all by
    /// moving on, without writing them.
    stamp: u32,
    /// Per link, the bits of the joints up to its last ([`Self::pattern`]'s
    /// mask, read once per link rather than from the chain's links).
    link_bits: Vec<usize>,
}

impl SubsetMemo {
    /// A memo for `chain` and its collision shapes, given by the index of
    /// the last joint that moves each one.
    pub(crate) fn new(chain: &Chain, shape_last_q: impl Iterator<Item = usize>) -> Self {
        let patterns = |last: Option<usize>| last.map_or(1, |d| 1usize << (d + 1));
        Self {
            values: vec![[JointValue::new(f64::NAN); 2]; chain.dof()],
            poses: chain
                .links
                .iter()
                .map(|l| vec![(0, Isometry3::identity()); patterns(l.last_q_index)])
                .collect(),
            verdicts: shape_last_q
                .map(|d| vec![(0, Verdict::Unknown); patterns(Some(d))])
                .collect(),
            stamp: 0,
            link_bits: chain
                .links
                .iter()
                .map(|l| Self::pattern(u32::MAX, l.last_q_index))
                .collect(),
        }
    }

    /// Forgets the last step and takes each joint's two values, at `xs` and
    /// at `cand` (`at_cand`, when the step's test of the candidate kept
    /// them). A joint's value at `xs` is usually one of its two values of the
    /// last blocked step (where it stopped or where it moved to), whose
    /// sine and cosine are reused: the same value, the same bits.
    pub(crate) fn begin(
        &mut self,
        chain: &Chain,
        xs: &[f64],
        cand: &[f64],
        at_cand: Option<&[JointValue]>,
    ) {
        for joint in &chain.joints {
            if let Some(d) = joint.q_index {
                // bit for bit: -0.0 == 0.0 but their motions' zeros differ in sign
                let same = |v: &JointValue| v.q.to_bits() == xs[d].to_bits();
                let at_xs = match self.values[d] {
                    [x, _] if same(&x) => x,
                    [_, c] if same(&c) => c,
                    _ => JointValue::new(xs[d]),
                };
                let at_cand = at_cand.map_or_else(|| JointValue::new(cand[d]), |v| v[d]);
                self.values[d] = [at_xs, at_cand];
            }
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            // after 2^32 steps: clear the stamps once rather than read an old one as new
            self.poses.iter_mut().flatten().for_each(|p| p.0 = 0);
            self.verdicts.iter_mut().flatten().for_each(|v| v.0 = 0);
            self.stamp = 1;
        }
    }

    /// Shape `i`'s verdict for pattern `key` this step.
    pub(crate) fn verdict(&self, i: usize, key: usize) -> Verdict {
        match self.verdicts[i][key] {
            (s, v) if s == self.stamp => v,
            _ => Verdict::Unknown,
        }
    }

    /// Records shape `i`'s verdict for pattern `key` this step.
    pub(crate) fn set_verdict(&mut self, i: usize, key: usize, v: Verdict) {
        self.verdicts[i][key] = (self.stamp, v);
    }

    /// Takes what the step's direct test of the candidate (every joint
    /// moved) found: the link poses `poses` and each shape's verdict.
    pub(crate) fn seed_full(
        &mut self,
        chain: &Chain,
        poses: &[Isometry3<f64>],
        verdicts: &[Verdict],
        shape_last_q: impl Iterator<Item = usize>,
    ) {
        for (k, link) in chain.links.iter().enumerate() {
            self.poses[k][Self::pattern(u32::MAX, link.last_q_index)] = (self.stamp, poses[k]);
        }
        for ((memo, &v), d) in self.verdicts.iter_mut().zip(verdicts).zip(shape_last_q) {
            if v != Verdict::Unknown {
                memo[Self::pattern(u32::MAX, Some(d))] = (self.stamp, v);
            }
        }
    }

    /// The choices of the joints up to index `last` in `mask`.
    pub(crate) fn pattern(mask: u32, last: Option<usize>) -> usize {
        last.map_or(0, |d| (mask as usize) & ((1usize << (d + 1)) - 1))
    }

    /// The pose of link `k` for the joint choices `mask`: from the nearest
    /// ancestor whose pose is known this step, down the chain.
    pub(crate) fn pose(&mut self, chain: &Chain, k: usize, mask: u32) -> Isometry3<f64> {
        let key = |l: usize| mask as usize & self.link_bits[l];
        let mut top = k;
        while top > 0 && self.poses[top][key(top)].0 != self.stamp {
            top -= 1;
        }
        let mut p = if top == 0 {
            Isometry3::identity()
        } else {
            self.poses[top][key(top)].1
        };
        for l in top + 1..=k {
            let joint = &chain.joints[l - 1];
            let value = joint
                .q_index
                .map(|d| &self.values[d][usize::from(mask & (1 << d) != 0)]);
            p = chain.place(&p, joint, value);
            self.poses[l][key(l)] = (self.stamp, p);
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{ChainSpec, HOAP3_URDF};

    #[test]
    fn a_new_step_forgets_the_last_ones_verdicts_even_as_the_stamp_wraps() {
        let chain = Chain::from_urdf_str(HOAP3_URDF, &ChainSpec::default()).unwrap();
        let mut memo = SubsetMemo::new(&chain, [1, 3].into_iter());
        let (xs, cand) = ([0.0; 4], [0.1; 4]);
        for start in [0, u32::MAX - 1] {
            memo.stamp = start;
            memo.begin(&chain, &xs, &cand, None);
            memo.set_verdict(1, 5, Verdict::Blocked);
            let pose = memo.pose(&chain, chain.links.len() - 1, 0b1111);
            assert_eq!(memo.verdict(1, 5), Verdict::Blocked);
            memo.begin(&chain, &xs, &cand, None);
            assert_eq!(memo.verdict(1, 5), Verdict::Unknown, "from stamp {start}");
            assert_eq!(memo.verdict(0, 1), Verdict::Unknown);
            assert_eq!(memo.pose(&chain, chain.links.len() - 1, 0b1111), pose);
        }
    }
}
