//! Synthetic agents for benchmarks and size measurements: a body plan of proxy drives over
//! numbered channels, and an Association Database filled directly with clustered associations
//! and skewed IF, so that building |A| = 10⁶ does not take 10⁶ cycles.
//!
//! Deterministic for a given seed. Used by `benches/cycle.rs` and by evals' measurement
//! examples; not part of the model.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::agent::{Agent, AgentSpec};
use crate::association::{AssociationDb, Origin, Snapshot};
use crate::drive::{ControlLaw, DriveClass, DriveSpec};
use crate::params::Params;
use crate::world::{ChannelSpec, Modality, MotorAction, PerceptSpec};

/// A body plan of `drives − 3` proxy drives (`d0`, `d1`, …, fed by body channels `b.i`) plus
/// autonomic stress, anger and fear, over `sensory` visual channels `s.i`.
pub fn body_plan(sensory: usize, drives: usize) -> (AgentSpec, PerceptSpec) {
    let drives = drives.max(3);
    let sensory_channels = (0..sensory)
        .map(|i| ChannelSpec::new(format!("s.{i}"), "", Modality::Visual, "eyes"))
        .collect();
    let body = (0..drives)
        .map(|i| ChannelSpec::new(format!("b.{i}"), "", Modality::Interoceptive, "gut"))
        .collect();
    let mut specs: Vec<DriveSpec> = (0..drives - 3)
        .map(|i| DriveSpec {
            name: format!("d{i}"),
            class: DriveClass::Homeostatic,
            region: "gut".into(),
            law: ControlLaw::Proxy {
                intake_channel: format!("b.{i}"),
                rise_per_s: 0.01 * (1 + i % 5) as f32,
                intake_per_s: 0.5,
                gustatory_delay_s: 2.0,
            },
            stress_weight: None,
            es_rate_max_per_s: None,
            initial_cv: 0.05 * (i % 10) as f32,
        })
        .collect();
    for (name, law) in [
        ("autonomic_stress", ControlLaw::AutonomicStress),
        ("anger", ControlLaw::Anger),
        ("fear", ControlLaw::Fear),
    ] {
        specs.push(DriveSpec {
            name: name.into(),
            class: DriveClass::Allostatic,
            region: "chest".into(),
            law,
            stress_weight: None,
            es_rate_max_per_s: None,
            initial_cv: 0.0,
        });
    }
    (
        AgentSpec {
            drives: specs,
            couplings: vec![],
            reflexes: vec![],
        },
        PerceptSpec {
            sensory: sensory_channels,
            body,
        },
    )
}

/// An agent on [`body_plan`] whose database holds `n` associations in 20 clusters of sensory
/// states (about 30% of channels active per centre, jittered), random drive vectors, actions
/// and prime drives cycling, and skewed IF (uniform⁴: most weak, a few strong). Returns the
/// agent and the cluster centres (percepts that hit the clusters).
pub fn clustered_agent(n: usize, sensory: usize, drives: usize, seed: u64) -> (Agent, Vec<Vec<f32>>) {
    clustered_agent_with(Params::default(), n, sensory, drives, seed)
}

/// [`clustered_agent`] with `params` instead of S0's defaults (panics if they are invalid).
pub fn clustered_agent_with(
    params: Params,
    n: usize,
    sensory: usize,
    drives: usize,
    seed: u64,
) -> (Agent, Vec<Vec<f32>>) {
    let (aspec, pspec) = body_plan(sensory, drives);
    let drives = aspec.drives.len();
    let mut agent = Agent::new(params.clone(), aspec, pspec, seed).expect("valid parameters and body plan");
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ n as u64);
    let centres: Vec<Vec<f32>> = (0..20)
        .map(|_| {
            (0..sensory)
                .map(|_| if rng.random::<f32>() < 0.3 { rng.random() } else { 0.0 })
                .collect()
        })
        .collect();
    let mut db = AssociationDb::new(sensory, drives, params.sensory_weight);
    db.reserve(n);
    let mut anchor = Vec::new();
    let mut emotions = vec![0.0; 2 * drives];
    let prime_drives = (drives - 3).max(1);
    for j in 0..n {
        let c = &centres[j % centres.len()];
        let s: Vec<f32> = c.iter().map(|&x| (x + 0.1 * rng.random::<f32>()).min(1.0)).collect();
        let d: Vec<f32> = (0..drives).map(|_| -rng.random::<f32>() * 0.5).collect();
        for (k, e) in emotions.iter_mut().enumerate() {
            *e = if k % 2 == 0 { -rng.random::<f32>() } else { rng.random() };
        }
        db.build_anchor(&s, &d, &mut anchor);
        let snap = Snapshot {
            anchor: &anchor,
            action: MotorAction::ALL[j % 5],
            prime_drive: (j % prime_drives) as u8,
            autonomic: -rng.random::<f32>(),
            emotions: &emotions,
        };
        db.insert(&snap, rng.random::<f32>().powi(4), 0.1, 0, 0, Origin::Experience);
    }
    let mut state = agent.state().clone();
    state.db = db;
    agent.restore_state(state).expect("shapes match the body plan");
    (agent, centres)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clustered_agent_has_the_requested_shape_and_valid_values() {
        let (agent, centres) = clustered_agent(500, 12, 8, 3);
        let db = agent.associations();
        assert_eq!(
            (db.len(), db.sensory_width(), db.drive_count(), centres.len()),
            (500, 12, 8, 20)
        );
        let view = agent.view();
        for j in 0..db.len() {
            let id = crate::AssociationId(j as u32);
            assert!((0.0..=1.0).contains(&view.impact(id)));
            assert!((-1.0..=1.0).contains(&db.autonomic(id)));
        }
        let (again, _) = clustered_agent(500, 12, 8, 3);
        assert_eq!(again.state(), agent.state(), "deterministic for a seed");
    }
}
