//! A DQN (Mnih et al. 2015, in the CleanRL `dqn.py` form) written with candle: an MLP
//! Q-network, a uniform replay buffer, a periodically copied target network, MSE on the
//! one-step target r + γ (1 − terminated) max_a Q_target(s′, a), Adam. Weights are drawn
//! from the run's own seeded generator (LeCun-uniform), so a run is reproducible on the CPU.

use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{BaselineError, epsilon_greedy};

/// DQN hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DqnConfig {
    /// Width of each of the two hidden layers.
    pub hidden: usize,
    /// Adam learning rate.
    pub lr: f64,
    /// Discount γ.
    pub gamma: f32,
    /// Minibatch size.
    pub batch: usize,
    /// Replay capacity (transitions).
    pub buffer: usize,
    /// Transitions collected before the first update.
    pub learning_starts: u64,
    /// One update every this many steps.
    pub train_every: u64,
    /// The target network is copied every this many steps.
    pub target_every: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self {
            hidden: 64,
            lr: 5e-4,
            gamma: 0.99,
            batch: 32,
            buffer: 20_000,
            learning_starts: 1_000,
            train_every: 4,
            target_every: 500,
        }
    }
}

#[derive(Clone, Debug)]
struct Transition {
    obs: Vec<f32>,
    action: u32,
    reward: f32,
    next: Vec<f32>,
    terminated: bool,
}

/// A three-layer MLP: in → hidden → hidden → actions, ReLU.
struct Mlp {
    vars: Vec<Var>,
}

impl Mlp {
    fn new(inputs: usize, hidden: usize, outputs: usize, rng: &mut ChaCha8Rng) -> Result<Self, BaselineError> {
        let mut vars = Vec::new();
        for (i, o) in [(inputs, hidden), (hidden, hidden), (hidden, outputs)] {
            let bound = (1.0 / i as f32).sqrt();
            let w: Vec<f32> = (0..i * o).map(|_| rng.random_range(-bound..bound)).collect();
            let b: Vec<f32> = (0..o).map(|_| rng.random_range(-bound..bound)).collect();
            vars.push(Var::from_tensor(&Tensor::from_vec(w, (o, i), &Device::Cpu)?)?);
            vars.push(Var::from_tensor(&Tensor::from_vec(b, o, &Device::Cpu)?)?);
        }
        Ok(Self { vars })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor, BaselineError> {
        let mut h = x.clone();
        for (k, pair) in self.vars.chunks(2).enumerate() {
            h = h
                .matmul(&pair[0].as_tensor().t()?)?
                .broadcast_add(pair[1].as_tensor())?;
            if k < 2 {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    fn copy(&self) -> Result<Self, BaselineError> {
        Ok(Self {
            vars: self
                .vars
                .iter()
                .map(|v| Var::from_tensor(&v.as_tensor().copy()?))
                .collect::<Result<_, _>>()?,
        })
    }

    fn load_from(&self, other: &Mlp) -> Result<(), BaselineError> {
        for (a, b) in self.vars.iter().zip(&other.vars) {
            a.set(&b.as_tensor().copy()?)?;
        }
        Ok(())
    }

    fn parameters(&self) -> usize {
        self.vars.iter().map(|v| v.as_tensor().elem_count()).sum()
    }
}

/// A DQN learner over `inputs` real features and `actions` discrete actions.
pub struct Dqn {
    config: DqnConfig,
    inputs: usize,
    actions: usize,
    q: Mlp,
    target: Mlp,
    opt: AdamW,
    replay: Vec<Transition>,
    next_slot: usize,
    rng: ChaCha8Rng,
    steps: u64,
    updates: u64,
}

impl std::fmt::Debug for Dqn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Dqn")
            .field("config", &self.config)
            .field("inputs", &self.inputs)
            .field("actions", &self.actions)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

fn adam(vars: &[Var], lr: f64) -> Result<AdamW, BaselineError> {
    Ok(AdamW::new(
        vars.to_vec(),
        ParamsAdamW {
            lr,
            weight_decay: 0.0,
            ..ParamsAdamW::default()
        },
    )?)
}

impl Dqn {
    /// A fresh learner; `seed` draws its weights and its replay samples.
    pub fn new(config: DqnConfig, inputs: usize, actions: usize, seed: u64) -> Result<Self, BaselineError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = Mlp::new(inputs, config.hidden, actions, &mut rng)?;
        let target = q.copy()?;
        let opt = adam(&q.vars, config.lr)?;
        Ok(Self {
            config,
            inputs,
            actions,
            q,
            target,
            opt,
            replay: Vec::new(),
            next_slot: 0,
            rng,
            steps: 0,
            updates: 0,
        })
    }

    /// An independent copy (weights, target, replay; a fresh optimiser state), reseeded.
    pub fn fork(&self, seed: u64) -> Result<Self, BaselineError> {
        let q = self.q.copy()?;
        let opt = adam(&q.vars, self.config.lr)?;
        Ok(Self {
            config: self.config,
            inputs: self.inputs,
            actions: self.actions,
            target: self.target.copy()?,
            q,
            opt,
            replay: self.replay.clone(),
            next_slot: self.next_slot,
            rng: ChaCha8Rng::seed_from_u64(seed),
            steps: self.steps,
            updates: self.updates,
        })
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &DqnConfig {
        &self.config
    }

    /// Trainable parameters of the Q-network.
    pub fn parameters(&self) -> usize {
        self.q.parameters()
    }

    /// Gradient updates made so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Multiply-adds of one forward pass on one observation.
    pub fn forward_macs(&self) -> usize {
        let h = self.config.hidden;
        self.inputs * h + h * h + h * self.actions
    }

    /// Q-values of one observation.
    pub fn values(&self, obs: &[f32]) -> Result<Vec<f32>, BaselineError> {
        let x = Tensor::from_slice(obs, (1, self.inputs), &Device::Cpu)?;
        Ok(self.q.forward(&x)?.squeeze(0)?.to_vec1::<f32>()?)
    }

    /// ε-greedy action for `obs`.
    pub fn act(&mut self, obs: &[f32], epsilon: f64) -> Result<usize, BaselineError> {
        if self.rng.random::<f64>() < epsilon {
            return Ok(self.rng.random_range(0..self.actions));
        }
        let v = self.values(obs)?;
        Ok(epsilon_greedy(&v, 0.0, &mut self.rng))
    }

    /// Record a transition and, on schedule, make an update (`terminated` cuts the bootstrap;
    /// a time-limit truncation does not).
    pub fn observe(
        &mut self,
        obs: &[f32],
        action: usize,
        reward: f32,
        next: &[f32],
        terminated: bool,
    ) -> Result<(), BaselineError> {
        let t = Transition {
            obs: obs.to_vec(),
            action: action as u32,
            reward,
            next: next.to_vec(),
            terminated,
        };
        if self.replay.len() < self.config.buffer {
            self.replay.push(t);
        } else {
            self.replay[self.next_slot] = t;
        }
        self.next_slot = (self.next_slot + 1) % self.config.buffer.max(1);
        self.steps += 1;
        if self.steps >= self.config.learning_starts && self.steps.is_multiple_of(self.config.train_every.max(1)) {
            self.train_step()?;
        }
        if self.steps.is_multiple_of(self.config.target_every.max(1)) {
            self.target.load_from(&self.q)?;
        }
        Ok(())
    }

    fn train_step(&mut self) -> Result<(), BaselineError> {
        let n = self.replay.len();
        if n == 0 {
            return Ok(());
        }
        let b = self.config.batch;
        let mut obs = Vec::with_capacity(b * self.inputs);
        let mut next = Vec::with_capacity(b * self.inputs);
        let mut actions = Vec::with_capacity(b);
        let mut rewards = Vec::with_capacity(b);
        let mut live = Vec::with_capacity(b);
        for _ in 0..b {
            let t = &self.replay[self.rng.random_range(0..n)];
            obs.extend_from_slice(&t.obs);
            next.extend_from_slice(&t.next);
            actions.push(t.action);
            rewards.push(t.reward);
            live.push(if t.terminated { 0.0f32 } else { 1.0 });
        }
        let dev = Device::Cpu;
        let obs = Tensor::from_vec(obs, (b, self.inputs), &dev)?;
        let next = Tensor::from_vec(next, (b, self.inputs), &dev)?;
        let actions = Tensor::from_vec(actions, (b, 1), &dev)?;
        let rewards = Tensor::from_vec(rewards, b, &dev)?;
        let live = Tensor::from_vec(live, b, &dev)?;
        let next_max = self.target.forward(&next)?.max(1)?.detach();
        let y = (rewards + (next_max * live)?.affine(f64::from(self.config.gamma), 0.0)?)?;
        let q = self.q.forward(&obs)?.gather(&actions, 1)?.squeeze(1)?;
        let loss = (q - y)?.sqr()?.mean_all()?;
        self.opt.backward_step(&loss)?;
        self.updates += 1;
        debug_assert_eq!(loss.dtype(), DType::F32);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_values_and_fork_is_independent() {
        let a = Dqn::new(DqnConfig::default(), 3, 2, 7).unwrap();
        let b = Dqn::new(DqnConfig::default(), 3, 2, 7).unwrap();
        assert_eq!(a.values(&[0.1, 0.2, 0.3]).unwrap(), b.values(&[0.1, 0.2, 0.3]).unwrap());
        assert_eq!(a.parameters(), 3 * 64 + 64 + 64 * 64 + 64 + 64 * 2 + 2);
        let mut c = a.fork(1).unwrap();
        let config = DqnConfig {
            learning_starts: 1,
            train_every: 1,
            ..DqnConfig::default()
        };
        c.config = config;
        for _ in 0..50 {
            c.observe(&[0.1, 0.2, 0.3], 0, 1.0, &[0.0, 0.0, 0.0], true).unwrap();
        }
        assert!(c.updates() > 0);
        // The fork learned toward Q(s, 0) = 1; the original did not move.
        let (va, vc) = (a.values(&[0.1, 0.2, 0.3]).unwrap(), c.values(&[0.1, 0.2, 0.3]).unwrap());
        assert_ne!(va, vc);
        assert!((vc[0] - 1.0).abs() < (va[0] - 1.0).abs());
    }
}
