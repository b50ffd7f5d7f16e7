//! Synthetic clustered Association Databases for the NAI's tests and benchmarks.
//!
//! Sensory states are drawn around a few cluster centres (sparse, non-negative, like the
//! worlds' percepts), drives are signed and random; the anchors are built by the core
//! (`AssociationDb::build_anchor`), so they have the core's layout and norms.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_core::association::{AssociationDb, Origin, Snapshot};
use xmmm_core::world::MotorAction;

/// Shape of a synthetic database.
#[derive(Debug, Clone, Copy)]
pub struct SynthSpec {
    /// Sensory channels.
    pub sensory: usize,
    /// Drives.
    pub drives: usize,
    /// λ_S.
    pub sensory_weight: f32,
    /// Cluster centres.
    pub clusters: usize,
    /// Noise around a centre.
    pub spread: f32,
    /// Prime drives used (ids 0..prime_drives).
    pub prime_drives: u8,
}

impl Default for SynthSpec {
    fn default() -> Self {
        Self {
            sensory: 48,
            drives: 12,
            sensory_weight: 0.7,
            clusters: 50,
            spread: 0.15,
            prime_drives: 4,
        }
    }
}

/// A generator of clustered anchors.
#[derive(Debug, Clone)]
pub struct Synth {
    spec: SynthSpec,
    centres: Vec<Vec<f32>>,
    rng: ChaCha8Rng,
}

impl Synth {
    /// A generator seeded with `seed`.
    pub fn new(spec: SynthSpec, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let centres = (0..spec.clusters.max(1))
            .map(|_| {
                (0..spec.sensory)
                    .map(|_| if rng.random::<f32>() < 0.3 { rng.random() } else { 0.0 })
                    .collect()
            })
            .collect();
        Self { spec, centres, rng }
    }

    /// An empty database of this shape.
    pub fn empty_db(&self) -> AssociationDb {
        AssociationDb::new(self.spec.sensory, self.spec.drives, self.spec.sensory_weight)
    }

    /// A (sensory, drives) pair near a random centre.
    pub fn state(&mut self) -> (Vec<f32>, Vec<f32>) {
        let c = self.rng.random_range(0..self.centres.len());
        let spread = self.spec.spread;
        let s = self.centres[c]
            .iter()
            .map(|&x| (x + spread * (self.rng.random::<f32>() * 2.0 - 1.0)).max(0.0))
            .collect();
        let d = (0..self.spec.drives)
            .map(|_| self.rng.random::<f32>() * 2.0 - 1.0)
            .collect();
        (s, d)
    }

    /// An anchor for `db` near a random centre.
    pub fn anchor(&mut self, db: &AssociationDb) -> Vec<f32> {
        let (s, d) = self.state();
        let mut a = Vec::new();
        db.build_anchor(&s, &d, &mut a);
        a
    }

    /// Add `n` associations with random IF, CS, action and prime drive.
    pub fn fill(&mut self, db: &mut AssociationDb, n: usize) {
        let emotions = vec![0.0; 2 * self.spec.drives];
        db.reserve(n);
        for _ in 0..n {
            let a = self.anchor(db);
            let snap = Snapshot {
                anchor: &a,
                action: MotorAction::ALL[self.rng.random_range(0..MotorAction::ALL.len())],
                prime_drive: self.rng.random_range(0..self.spec.prime_drives.max(1)),
                autonomic: self.rng.random::<f32>() * 2.0 - 1.0,
                emotions: &emotions,
            };
            let (f, cs) = (self.rng.random::<f32>(), self.rng.random::<f32>() * 0.5);
            db.insert(&snap, f, cs, 0, 0, Origin::Experience);
        }
    }
}
