//! The evaluation switch `Agent::set_learning_frozen` (generalisation eval, frozen regime):
//! while frozen, a trained agent's Association Database is bit-for-bit unchanged by cycles
//! that would otherwise store, merge, reinforce and backpropagate; unfrozen, the same cycles
//! change it.

mod common;

use common::{LineWorld, agent, run};
use xmmm_core::Params;

#[test]
fn frozen_agent_stores_and_updates_nothing_while_unfrozen_one_learns() {
    let mut world = LineWorld::new(8, 2, Some(5), Some(0));
    let mut a = agent(Params::default(), &world, 0.8, 0.0, 1);
    run(&mut a, &mut world, 40, true);
    let trained = a.state().db.clone();
    assert!(!trained.is_empty());

    // Frozen: the same kind of episode (tutor on, hunger satiated) leaves the database unchanged.
    let mut frozen = agent(Params::default(), &world, 0.8, 0.0, 2);
    frozen.restore_state(a.state().clone()).unwrap();
    frozen.set_drive_level("hunger", 0.8);
    frozen.set_learning_frozen(true);
    assert!(frozen.learning_frozen());
    let mut w = LineWorld::new(8, 2, Some(5), Some(0));
    let recs = run(&mut frozen, &mut w, 40, true);
    assert!(
        recs.iter().any(|r| r.rbp.is_some()),
        "the satiation event is still reported"
    );
    assert!(
        recs.iter()
            .all(|r| r.if_updates.is_empty() && r.cs_updates.is_empty() && !r.stored_new)
    );
    assert_eq!(frozen.state().db, trained);

    // Unfrozen: the same episode changes it.
    let mut learner = agent(Params::default(), &world, 0.8, 0.0, 2);
    learner.restore_state(a.state().clone()).unwrap();
    learner.set_drive_level("hunger", 0.8);
    let mut w = LineWorld::new(8, 2, Some(5), Some(0));
    run(&mut learner, &mut w, 40, true);
    assert_ne!(learner.state().db, trained);
}
