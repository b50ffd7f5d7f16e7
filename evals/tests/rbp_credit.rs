//! Who Reward-based Backpropagation credits (S0 Eq. 18–19, spec-notes §14), checked on every
//! cycle of the S1 §5.1 navigation protocol in the default Troopy arena.
//!
//! With `rbp_prime_drive_only` on and `secondary_reinforcement` off (the defaults), an RBP
//! pass triggered by drive i's satiation may credit only snapshots stored while i was prime.
//! The case that broke it: the robot drives forward for hunger into the arena wall, the bump
//! hurts, pain raises Autonomic Stress as much as pain (and AS wins the tie as allostatic), so
//! AS is prime; the withdrawal relieves it, and that relief used to credit the whole buffer —
//! the hunger-driven "forward" into the wall included — as if it were secondary
//! reinforcement.

use xmmm_core::agent::IfCause;
use xmmm_evals::navigation::{Protocol, navigation_trials_observed};
use xmmm_evals::run::CycleView;
use xmmm_evals::{Run, Scenario};

#[test]
fn rbp_credits_only_snapshots_of_the_satiated_drive() {
    let protocol = Protocol {
        trials: 4,
        ..Protocol::default()
    };
    for seed in [1, 2] {
        let mut s = Scenario::default_scenario().expect("default scenario");
        s.seed = seed;
        assert!(s.params.rbp_prime_drive_only && !s.params.secondary_reinforcement);
        let r = s.resolve("default").expect("resolves");
        let mut run = Run::new(&r).expect("builds");
        let (mut passes, mut credited, mut other_drive_passes) = (0, 0, 0);
        let hunger = run.agent().drive_index("hunger").expect("hunger");
        let mut check = |v: &CycleView<'_>| {
            let Some(e) = v.record.rbp else { return Ok(()) };
            passes += 1;
            other_drive_passes += usize::from(e.drive != hunger);
            let db = v.agent.associations();
            for u in v
                .record
                .if_updates
                .iter()
                .filter(|u| u.cause == IfCause::Backpropagation)
            {
                credited += 1;
                assert_eq!(
                    db.prime_drive(u.id) as usize,
                    e.drive,
                    "seed {seed}, cycle {}: the satiation of {} credited association {} stored for {}",
                    v.record.cycle,
                    v.agent.drive_names()[e.drive],
                    u.id.0,
                    v.agent.drive_names()[db.prime_drive(u.id) as usize],
                );
            }
            Ok(())
        };
        navigation_trials_observed(&mut run, &protocol, &mut check).expect("runs");
        assert!(
            passes > 0 && credited > 0 && other_drive_passes > 0,
            "seed {seed}: the check saw RBP passes of hunger and of other drives ({passes} passes, \
             {other_drive_passes} not hunger, {credited} credits)"
        );
    }
}
