//! Reward-based backpropagation (S0 M6): the temporal buffer (Eq. 17) and the discounted,
//! diminishing-returns update of buffered associations at a satiation event (Eq. 18–19).
//!
//! RBP is a single-pass causal attribution over the last K_TB cycles, not a value function:
//! an association outside the buffer receives nothing, however close its similarity.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::association::AssociationId;

/// The temporal buffer TB(t) = {A(t − K), …, A(t − 1)} (S0 Eq. 17): ids with the cycle each
/// snapshot was taken.
///
/// Beside each cycle's snapshot the buffer may hold the association whose action that cycle
/// *executed*, when it is not the snapshot itself (`Params::rbp_credit_executed`): S4 (i) has a
/// seed that is acted on and followed by satiation confirmed "through standard RBP", and a
/// seed's text-grounded anchor never merges with a real snapshot (spec-notes §22). Such an
/// entry leaves the buffer with the snapshot of its cycle.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TemporalBuffer {
    depth: usize,
    entries: VecDeque<(AssociationId, u64)>,
    /// Executed associations that are not their cycle's snapshot, with that cycle.
    #[serde(default)]
    executed: VecDeque<(AssociationId, u64)>,
}

impl TemporalBuffer {
    /// A buffer of depth K_TB.
    pub fn new(depth: usize) -> Self {
        Self {
            depth: depth.max(1),
            entries: VecDeque::with_capacity(depth.max(1)),
            executed: VecDeque::new(),
        }
    }

    /// Push the snapshot of cycle `t`, dropping the oldest beyond K_TB (FIFO), with the
    /// executed associations of the cycles it drops.
    pub fn push(&mut self, id: AssociationId, t: u64) {
        if self.entries.len() == self.depth {
            self.entries.pop_front();
        }
        self.entries.push_back((id, t));
        let oldest = self.entries.front().map_or(t, |e| e.1);
        while self.executed.front().is_some_and(|e| e.1 < oldest) {
            self.executed.pop_front();
        }
    }

    /// Record that cycle `t`'s action came from `id`, which is not that cycle's snapshot
    /// (pushed after it). It is credited as the snapshot of cycle `t` would be.
    pub fn push_executed(&mut self, id: AssociationId, t: u64) {
        self.executed.push_back((id, t));
    }

    /// The buffered (id, cycle) pairs: the snapshots oldest first, then the executed
    /// associations oldest first.
    pub fn entries(&self) -> impl Iterator<Item = (AssociationId, u64)> + '_ {
        self.entries.iter().chain(&self.executed).copied()
    }

    /// Empty the buffer.
    pub fn clear(&mut self) {
        self.entries.clear();
        self.executed.clear();
    }
}

/// S0 Eq. 18: ΔIF_j = γ^(t* − t_j) · SE_PD(t*).
pub fn rbp_increment(gamma: f32, t_star: u64, t_j: u64, se_pd: f32) -> f32 {
    let lag = t_star.saturating_sub(t_j).min(i32::MAX as u64) as i32;
    gamma.powi(lag) * se_pd
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq17_fifo_of_depth_k() {
        let mut tb = TemporalBuffer::new(3);
        for t in 0..5 {
            tb.push(AssociationId(t as u32), t);
        }
        assert_eq!(tb.entries().map(|(_, t)| t).collect::<Vec<_>>(), vec![2, 3, 4]);
    }

    #[test]
    fn an_executed_entry_leaves_with_its_cycle() {
        let mut tb = TemporalBuffer::new(2);
        tb.push(AssociationId(0), 0);
        tb.push_executed(AssociationId(9), 0);
        tb.push(AssociationId(1), 1);
        assert_eq!(
            tb.entries().collect::<Vec<_>>(),
            vec![(AssociationId(0), 0), (AssociationId(1), 1), (AssociationId(9), 0)]
        );
        tb.push(AssociationId(2), 2);
        assert_eq!(
            tb.entries().collect::<Vec<_>>(),
            vec![(AssociationId(1), 1), (AssociationId(2), 2)],
            "cycle 0 left the buffer, and its executed seed with it"
        );
    }

    #[test]
    fn eq18_discount_with_lag() {
        assert!((rbp_increment(0.9, 10, 9, 1.0) - 0.9).abs() < 1e-6);
        assert!((rbp_increment(0.9, 10, 7, 0.5) - 0.5 * 0.729).abs() < 1e-6);
        assert_eq!(rbp_increment(0.9, 10, 10, 0.5), 0.5);
    }
}
