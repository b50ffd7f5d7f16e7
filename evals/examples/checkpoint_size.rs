//! Checkpoint save and load time and file size at 10⁵ and 10⁶ associations (reported, not
//! asserted). The agent is core's benchmark agent (44 sensory channels, 20 drives), its
//! database filled directly with synthetic associations as `core/benches/cycle.rs` does.
//!
//! Run with `cargo run --release -p xmmm-evals --example checkpoint_size [DIR]` (DIR defaults
//! to the system temporary directory; the files are removed afterwards).

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use xmmm_core::agent::AgentSpec;
use xmmm_core::association::{AssociationDb, Origin, Snapshot};
use xmmm_core::drive::{ControlLaw, DriveClass, DriveSpec};
use xmmm_core::world::{ChannelSpec, Modality, MotorAction, PerceptSpec};
use xmmm_core::{Agent, Params};
use xmmm_evals::checkpoint;

const SENSORY: usize = 44;
const DRIVES: usize = 20;

fn spec() -> (AgentSpec, PerceptSpec) {
    let sensory = (0..SENSORY)
        .map(|i| ChannelSpec::new(format!("s.{i}"), "", Modality::Visual, "eyes"))
        .collect();
    let body = (0..DRIVES)
        .map(|i| ChannelSpec::new(format!("b.{i}"), "", Modality::Interoceptive, "gut"))
        .collect();
    let mut drives: Vec<DriveSpec> = (0..DRIVES - 3)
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
        drives.push(DriveSpec {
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
            drives,
            couplings: vec![],
            reflexes: vec![],
        },
        PerceptSpec { sensory, body },
    )
}

fn agent_with(n: usize) -> Agent {
    let (aspec, pspec) = spec();
    let params = Params::default();
    let mut agent = Agent::new(params.clone(), aspec, pspec, 7).expect("benchmark agent");
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let mut db = AssociationDb::new(SENSORY, DRIVES, params.sensory_weight);
    db.reserve(n);
    let mut anchor = Vec::new();
    let mut emotions = vec![0.0; 2 * DRIVES];
    for j in 0..n {
        let s: Vec<f32> = (0..SENSORY)
            .map(|_| if rng.random::<f32>() < 0.3 { rng.random() } else { 0.0 })
            .collect();
        let d: Vec<f32> = (0..DRIVES).map(|_| -rng.random::<f32>() * 0.5).collect();
        for e in &mut emotions {
            *e = rng.random();
        }
        db.build_anchor(&s, &d, &mut anchor);
        let snap = Snapshot {
            anchor: &anchor,
            action: MotorAction::ALL[j % 5],
            prime_drive: (j % 17) as u8,
            autonomic: rng.random::<f32>() - 0.5,
            emotions: &emotions,
        };
        db.insert(&snap, rng.random::<f32>().powi(4), 0.1, j as u64, 0, Origin::Experience);
    }
    let mut state = agent.state().clone();
    state.db = db;
    agent.restore_state(state).expect("shapes match");
    agent
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(std::env::temp_dir, std::path::PathBuf::from);
    println!("|A|        file MB   save s   load s   (44 sensory channels, 20 drives; anchor width 64)");
    for n in [100_000usize, 1_000_000] {
        let agent = agent_with(n);
        let path = dir.join(format!("xmmm-checkpoint-size-{n}.ckpt"));
        let t = Instant::now();
        let bytes = checkpoint::save(&path, &agent, "checkpoint_size", 7)?;
        let save = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let ck = checkpoint::load(&path)?;
        let load = t.elapsed().as_secs_f64();
        assert!(ck.state == *agent.state(), "round trip differs");
        println!("{n:<10} {:>8.1} {save:>8.3} {load:>8.3}", bytes as f64 / 1e6);
        std::fs::remove_file(&path)?;
    }
    Ok(())
}
