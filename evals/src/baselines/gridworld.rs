//! A five-by-five door-and-key gridworld of our own, shaped like MiniGrid's `DoorKey-5x5`
//! (`Farama-Foundation/Minigrid:minigrid/envs/doorkey.py`): an outer wall, a wall column
//! with a locked door, the key and the agent left of it, the goal in the bottom-right
//! corner; the seven MiniGrid actions; reward 1 − 0.9 · steps/max_steps on reaching the goal,
//! max_steps = 10 · 5² = 250 (truncated). It checks the baseline code before it is trusted on
//! the arena: a standard tabular learner solves DoorKey-5x5 in 20–40k steps and PPO reaches
//! 0.96 success at 100k steps (`../shared/research/evals.md` §4).
//!
//! Layout per episode seed: the door row in 1..=3 of column 2, the agent and the key in
//! different rows of column 1, the agent facing one of four directions.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::dqn::{Dqn, DqnConfig};
use super::tabular::{QConfig, QTable};
use super::{BaselineError, EpsilonSchedule, epsilon_greedy};

/// Grid side, walls included.
pub const SIZE: i32 = 5;
/// Episode cap (MiniGrid DoorKey: 10 · size²).
pub const MAX_STEPS: u32 = 250;
/// Actions: left, right, forward, pickup, drop, toggle, done.
pub const ACTIONS: usize = 7;

/// The door-and-key world.
#[derive(Clone, Debug, PartialEq)]
pub struct DoorKey {
    pos: (i32, i32),
    dir: u8,
    key: Option<(i32, i32)>,
    carrying: bool,
    door_row: i32,
    door_open: bool,
    steps: u32,
}

/// One step's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridStep {
    /// Reward.
    pub reward: f32,
    /// Goal reached.
    pub terminated: bool,
    /// Step cap reached.
    pub truncated: bool,
}

const GOAL: (i32, i32) = (3, 3);
const WALL_COL: i32 = 2;

impl DoorKey {
    /// A fresh episode from `seed`.
    pub fn reset(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let door_row = rng.random_range(1..=3);
        let agent_row = rng.random_range(1..=3);
        let mut key_row = rng.random_range(1..=2);
        if key_row >= agent_row {
            key_row += 1;
        }
        Self {
            pos: (1, agent_row),
            dir: rng.random_range(0..4),
            key: Some((1, key_row)),
            carrying: false,
            door_row,
            door_open: false,
            steps: 0,
        }
    }

    fn ahead(&self) -> (i32, i32) {
        let (dx, dy) = [(1, 0), (0, 1), (-1, 0), (0, -1)][self.dir as usize];
        (self.pos.0 + dx, self.pos.1 + dy)
    }

    fn free(&self, c: (i32, i32)) -> bool {
        if c.0 <= 0 || c.1 <= 0 || c.0 >= SIZE - 1 || c.1 >= SIZE - 1 {
            return false;
        }
        if c.0 == WALL_COL {
            return c.1 == self.door_row && self.door_open;
        }
        self.key != Some(c)
    }

    /// Take action `a` (see [`ACTIONS`]).
    pub fn step(&mut self, a: usize) -> GridStep {
        self.steps += 1;
        let mut terminated = false;
        match a {
            0 => self.dir = (self.dir + 3) % 4,
            1 => self.dir = (self.dir + 1) % 4,
            2 => {
                let c = self.ahead();
                if self.free(c) {
                    self.pos = c;
                    terminated = c == GOAL;
                }
            }
            3 if !self.carrying && self.key == Some(self.ahead()) => {
                self.key = None;
                self.carrying = true;
            }
            5 if self.carrying && self.ahead() == (WALL_COL, self.door_row) => {
                self.door_open = true;
            }
            _ => {}
        }
        let reward = if terminated {
            1.0 - 0.9 * self.steps as f32 / MAX_STEPS as f32
        } else {
            0.0
        };
        GridStep {
            reward,
            terminated,
            truncated: !terminated && self.steps >= MAX_STEPS,
        }
    }

    /// The full state as a table key.
    pub fn key(&self) -> u64 {
        let key = self.key.map_or(0, |(x, y)| (x * SIZE + y + 1) as u64);
        ((((self.pos.0 * SIZE + self.pos.1) as u64 * 4 + u64::from(self.dir)) * 2 + u64::from(self.carrying)) * 2
            + u64::from(self.door_open))
            * 32
            * 4
            + key * 4
            + self.door_row as u64
    }

    /// The full state as features: agent cell one-hot, direction one-hot, carrying, door open,
    /// key cell one-hot, door row one-hot (25 + 4 + 2 + 25 + 3).
    pub fn features(&self) -> Vec<f32> {
        let mut f = vec![0.0; FEATURES];
        f[(self.pos.0 * SIZE + self.pos.1) as usize] = 1.0;
        f[25 + self.dir as usize] = 1.0;
        f[29] = f32::from(u8::from(self.carrying));
        f[30] = f32::from(u8::from(self.door_open));
        if let Some((x, y)) = self.key {
            f[31 + (x * SIZE + y) as usize] = 1.0;
        }
        f[56 + (self.door_row - 1) as usize] = 1.0;
        f
    }
}

/// Length of [`DoorKey::features`].
pub const FEATURES: usize = 59;

/// One evaluation point of a sanity run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SanityPoint {
    /// Training steps so far.
    pub steps: u64,
    /// Greedy success rate on the evaluation episodes.
    pub success: f64,
    /// Mean steps to the goal of the successful ones.
    pub steps_to_goal: f64,
}

/// Which learner a sanity run trains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Learner {
    /// Tabular Q over the full state key.
    Tabular(QConfig),
    /// DQN over the full state features.
    Dqn(DqnConfig),
}

enum Model {
    Q(QTable),
    D(Box<Dqn>),
}

impl Model {
    fn act(&mut self, g: &DoorKey, eps: f64, rng: &mut ChaCha8Rng) -> Result<usize, BaselineError> {
        match self {
            Model::Q(q) => Ok(epsilon_greedy(&q.values(g.key()), eps, rng)),
            Model::D(d) => d.act(&g.features(), eps),
        }
    }
}

/// Steps over which ε decays in a sanity run: 20 % of the 200k-step budget of the tabular
/// anchor in evals.md §4.4 (the same schedule whatever the run's own budget).
pub const SANITY_EPSILON_STEPS: u64 = 40_000;

/// Train `learner` for `budget` steps (ε linear 1 → 0.05 over [`SANITY_EPSILON_STEPS`], as
/// the tabular anchor of evals.md §4.4), evaluating greedy success on `eval_episodes`
/// disjoint seeds (10⁶ + i) `points` times. Training episodes use seeds `1000 · seed + episode`.
pub fn sanity_run(
    learner: Learner,
    budget: u64,
    points: u64,
    eval_episodes: u64,
    seed: u64,
) -> Result<Vec<SanityPoint>, BaselineError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut model = match learner {
        Learner::Tabular(c) => Model::Q(QTable::new(c, ACTIONS)),
        Learner::Dqn(c) => Model::D(Box::new(Dqn::new(c, FEATURES, ACTIONS, seed)?)),
    };
    let schedule = EpsilonSchedule {
        fraction: 1.0,
        ..EpsilonSchedule::default()
    };
    let every = (budget / points.max(1)).max(1);
    let mut out = Vec::new();
    let mut episode = 0u64;
    let mut g = DoorKey::reset(1000 * seed);
    for step in 1..=budget {
        let eps = schedule.at(step, SANITY_EPSILON_STEPS);
        let a = model.act(&g, eps, &mut rng)?;
        let (s, f) = (g.key(), g.features());
        let r = g.step(a);
        match &mut model {
            Model::Q(q) => q.update(s, a, r.reward, g.key(), r.terminated),
            Model::D(d) => d.observe(&f, a, r.reward, &g.features(), r.terminated)?,
        }
        if r.terminated || r.truncated {
            episode += 1;
            g = DoorKey::reset(1000 * seed + episode);
        }
        if step.is_multiple_of(every) {
            let (mut wins, mut total) = (0u64, 0u64);
            for i in 0..eval_episodes {
                let mut e = DoorKey::reset(1_000_000 + i);
                loop {
                    let a = model.act(&e, 0.0, &mut rng)?;
                    let r = e.step(a);
                    if r.terminated {
                        wins += 1;
                        total += u64::from(e.steps);
                        break;
                    }
                    if r.truncated {
                        break;
                    }
                }
            }
            out.push(SanityPoint {
                steps: step,
                success: wins as f64 / eval_episodes.max(1) as f64,
                steps_to_goal: if wins > 0 { total as f64 / wins as f64 } else { f64::NAN },
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripted_solution_reaches_the_goal() {
        // Face up/down to the key, pick it up, walk to the door, open it, go through, to the goal.
        for seed in 0..30 {
            let mut g = DoorKey::reset(seed);
            let turn_to = |g: &mut DoorKey, d: u8| {
                while g.dir != d {
                    g.step(1);
                }
            };
            let key = g.key.unwrap();
            let d = if key.1 > g.pos.1 { 1 } else { 3 };
            turn_to(&mut g, d);
            while g.ahead() != key {
                g.step(2);
            }
            g.step(3);
            assert!(g.carrying);
            let door = g.door_row;
            if g.pos.1 != door {
                let d = if door > g.pos.1 { 1 } else { 3 };
                turn_to(&mut g, d);
                while g.pos.1 != door {
                    g.step(2);
                }
            }
            turn_to(&mut g, 0);
            g.step(5);
            assert!(g.door_open);
            let mut done = g.step(2).terminated;
            done |= g.step(2).terminated;
            assert_eq!(g.pos, (3, door));
            turn_to(&mut g, 1);
            for _ in 0..3 {
                done |= g.step(2).terminated;
            }
            assert!(done && g.pos == GOAL, "seed {seed}");
        }
    }

    #[test]
    fn keys_distinguish_states_and_features_are_one_hot() {
        let a = DoorKey::reset(1);
        let mut b = a.clone();
        b.step(0);
        assert_ne!(a.key(), b.key());
        let f = a.features();
        assert_eq!(f.len(), FEATURES);
        assert_eq!(f.iter().sum::<f32>(), 4.0);
    }
}
