//! Tabular Q-learning (Watkins) over a discrete state key: one-step targets, terminated
//! transitions not bootstrapped, truncated ones bootstrapped (Gymnasium's time-limit rule).

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::argmax;

/// Q-learning hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QConfig {
    /// Step size α.
    pub alpha: f32,
    /// Discount γ.
    pub gamma: f32,
    /// Initial value of an unseen state-action.
    pub init: f32,
}

impl Default for QConfig {
    fn default() -> Self {
        Self {
            alpha: 0.5,
            gamma: 0.99,
            init: 0.0,
        }
    }
}

/// A Q-table over `actions` actions.
#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    config: QConfig,
    actions: usize,
    table: HashMap<u64, Vec<f32>>,
}

impl QTable {
    /// An empty table.
    pub fn new(config: QConfig, actions: usize) -> Self {
        Self {
            config,
            actions,
            table: HashMap::new(),
        }
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &QConfig {
        &self.config
    }

    /// Number of states visited.
    pub fn states(&self) -> usize {
        self.table.len()
    }

    /// Number of stored values (states × actions): the parameter count.
    pub fn parameters(&self) -> usize {
        self.table.len() * self.actions
    }

    /// Action values of `state` (the initial value for an unseen state).
    pub fn values(&self, state: u64) -> Vec<f32> {
        self.table
            .get(&state)
            .cloned()
            .unwrap_or_else(|| vec![self.config.init; self.actions])
    }

    /// The greedy action in `state`.
    pub fn greedy(&self, state: u64) -> usize {
        argmax(&self.values(state))
    }

    /// One Q-learning update; `terminated` cuts the bootstrap (a truncation does not).
    pub fn update(&mut self, state: u64, action: usize, reward: f32, next: u64, terminated: bool) {
        let target = if terminated {
            reward
        } else {
            let best = self.values(next).into_iter().fold(f32::NEG_INFINITY, f32::max);
            reward + self.config.gamma * best
        };
        let (alpha, init, n) = (self.config.alpha, self.config.init, self.actions);
        let q = self.table.entry(state).or_insert_with(|| vec![init; n]);
        q[action] += alpha * (target - q[action]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn update_moves_toward_the_target_and_terminal_cuts_bootstrap() {
        let mut q = QTable::new(
            QConfig {
                alpha: 0.5,
                gamma: 0.9,
                init: 0.0,
            },
            2,
        );
        q.update(2, 1, 1.0, 3, true);
        assert_eq!(q.values(2), vec![0.0, 0.5]);
        // From state 1, action 0 to state 2 (best 0.5): target 0 + 0.9 · 0.5 = 0.45.
        q.update(1, 0, 0.0, 2, false);
        assert!((q.values(1)[0] - 0.225).abs() < 1e-6);
        assert_eq!(q.greedy(2), 1);
        assert_eq!(q.states(), 2);
        assert_eq!(q.parameters(), 4);
    }
}
