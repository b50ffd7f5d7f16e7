//! The Motion Algorithm (S0 M9): arbitration between reflex, phobia, learned association and
//! tutor inputs, in that priority order, and suppression of motor output during sleep.
//! When none of them supplies an action the agent explores (a persistent random walk drawn
//! from the agent's seeded generator), so a newborn agent with an empty database still moves.

use serde::{Deserialize, Serialize};

use crate::association::AssociationId;
use crate::world::MotorAction;

/// Where the executed action came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum ActionSource {
    /// A reflex (S0 M4).
    Reflex {
        /// Reflex name.
        name: String,
    },
    /// A phobia trigger: a recognised non-modifiable association.
    Phobia {
        /// The phobia association.
        association: AssociationId,
    },
    /// A learned association (Eq. 16).
    Learned {
        /// The association whose action was executed.
        association: AssociationId,
        /// Its exact IF · sim.
        score: f32,
    },
    /// The virtual tutor.
    Tutor,
    /// Exploration when nothing else applies.
    Exploration,
    /// Sleep: motor output suppressed.
    Sleep,
}

impl ActionSource {
    /// A short label.
    pub fn label(&self) -> &'static str {
        match self {
            ActionSource::Reflex { .. } => "reflex",
            ActionSource::Phobia { .. } => "phobia",
            ActionSource::Learned { .. } => "learned",
            ActionSource::Tutor => "tutor",
            ActionSource::Exploration => "exploration",
            ActionSource::Sleep => "sleep",
        }
    }
}

/// The inputs competing for the effectors this cycle.
#[derive(Clone, Debug, Default)]
pub struct MotionInputs<'a> {
    /// The first involuntary reflex that fired.
    pub involuntary: Option<(&'a str, MotorAction)>,
    /// The first learn-modifiable reflex that fired.
    pub modifiable: Option<(&'a str, MotorAction)>,
    /// A recognised phobia.
    pub phobia: Option<AssociationId>,
    /// The learned candidate: association, exact score, action.
    pub learned: Option<(AssociationId, f32, MotorAction)>,
}

/// S0 M9 priority: reflex > phobia > learned > tutor; a learn-modifiable reflex yields to a
/// learned association scoring at least `override_score`. Returns `None` when the tutor (and
/// then exploration) should be consulted.
pub fn arbitrate(inputs: &MotionInputs<'_>, override_score: f32) -> Option<(MotorAction, ActionSource)> {
    if let Some((name, a)) = inputs.involuntary {
        return Some((a, ActionSource::Reflex { name: name.to_string() }));
    }
    if let Some(id) = inputs.phobia {
        return Some((MotorAction::Withdraw, ActionSource::Phobia { association: id }));
    }
    if let Some((name, a)) = inputs.modifiable {
        match inputs.learned {
            Some((id, score, la)) if score >= override_score => {
                return Some((la, ActionSource::Learned { association: id, score }));
            }
            _ => return Some((a, ActionSource::Reflex { name: name.to_string() })),
        }
    }
    inputs
        .learned
        .map(|(id, score, a)| (a, ActionSource::Learned { association: id, score }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priority_reflex_phobia_learned() {
        let learned = Some((AssociationId(3), 0.5, MotorAction::Forward));
        let all = MotionInputs {
            involuntary: Some(("swallow", MotorAction::Press)),
            modifiable: None,
            phobia: Some(AssociationId(1)),
            learned,
        };
        assert_eq!(arbitrate(&all, 0.3).unwrap().0, MotorAction::Press);
        let no_reflex = MotionInputs {
            involuntary: None,
            ..all.clone()
        };
        assert_eq!(arbitrate(&no_reflex, 0.3).unwrap().1.label(), "phobia");
        let only_learned = MotionInputs {
            learned,
            ..Default::default()
        };
        assert_eq!(arbitrate(&only_learned, 0.3).unwrap().0, MotorAction::Forward);
        assert_eq!(arbitrate(&MotionInputs::default(), 0.3), None, "tutor next");
    }

    #[test]
    fn learned_overrides_learn_modifiable_reflex_only_when_strong() {
        let mut i = MotionInputs {
            modifiable: Some(("fear", MotorAction::Withdraw)),
            learned: Some((AssociationId(0), 0.2, MotorAction::Approach)),
            ..Default::default()
        };
        assert_eq!(arbitrate(&i, 0.3).unwrap().0, MotorAction::Withdraw);
        i.learned = Some((AssociationId(0), 0.4, MotorAction::Approach));
        assert_eq!(arbitrate(&i, 0.3).unwrap().0, MotorAction::Approach);
    }
}
