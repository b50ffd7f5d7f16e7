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
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TemporalBuffer {
    depth: usize,
    entries: VecDeque<(AssociationId, u64)>,
}

impl TemporalBuffer {
    /// A buffer of depth K_TB.
    pub fn new(depth: usize) -> Self {
        Self {
            depth: depth.max(1),
            entries: VecDeque::with_capacity(depth.max(1)),
        }
    }

    /// Push the snapshot of cycle `t`, dropping the oldest beyond K_TB (FIFO).
    pub fn push(&mut self, id: AssociationId, t: u64) {
        if self.entries.len() == self.depth {
            self.entries.pop_front();
        }
        self.entries.push_back((id, t));
    }

    /// The buffered (id, cycle) pairs, oldest first.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = (AssociationId, u64)> + '_ {
        self.entries.iter().copied()
    }

    /// Empty the buffer.
    pub fn clear(&mut self) {
        self.entries.clear();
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
    fn eq18_discount_with_lag() {
        assert!((rbp_increment(0.9, 10, 9, 1.0) - 0.9).abs() < 1e-6);
        assert!((rbp_increment(0.9, 10, 7, 0.5) - 0.5 * 0.729).abs() < 1e-6);
        assert_eq!(rbp_increment(0.9, 10, 10, 0.5), 0.5);
    }
}
