//! A tiny scripted world for behavioural tests of the core (no physics): a corridor of
//! `len` places with graded place channels, food and water at configurable places, and a
//! scripted tutor that walks to the relief and presses.

#![allow(dead_code)]

use xmmm_core::agent::AgentSpec;
use xmmm_core::drive::{ControlLaw, DriveClass, DriveSpec};
use xmmm_core::reflex::{ReflexKind, ReflexSpec, Response, Trigger};
use xmmm_core::world::{ChannelSpec, Modality, MotorAction, Percept, PerceptSpec, Tutor};
use xmmm_core::{Agent, Params};

pub struct LineWorld {
    pub len: usize,
    pub pos: usize,
    pub food: Option<usize>,
    pub water: Option<usize>,
    eating: (f32, f32),
}

impl LineWorld {
    pub fn new(len: usize, pos: usize, food: Option<usize>, water: Option<usize>) -> Self {
        Self {
            len,
            pos,
            food,
            water,
            eating: (0.0, 0.0),
        }
    }

    pub fn spec(&self) -> PerceptSpec {
        PerceptSpec {
            sensory: (0..self.len)
                .map(|k| {
                    ChannelSpec::new(format!("place.{k}"), format!("at place {k}"), Modality::Visual, "eyes")
                        .with_threshold(0.05)
                })
                .collect(),
            body: vec![
                ChannelSpec::new("body.intake.food", "eating", Modality::Interoceptive, "gut"),
                ChannelSpec::new("body.intake.water", "drinking", Modality::Interoceptive, "throat"),
            ],
        }
    }

    pub fn percept(&self) -> Percept {
        // Graded place code: neighbouring places overlap, so a nearby place is a partial match.
        let sensory = (0..self.len)
            .map(|k| (1.0 - (k as f32 - self.pos as f32).abs() / 2.0).max(0.0))
            .collect();
        Percept {
            sensory,
            body: vec![self.eating.0, self.eating.1],
        }
    }

    pub fn act(&mut self, a: MotorAction) {
        self.eating = (0.0, 0.0);
        match a {
            MotorAction::Forward if self.pos + 1 < self.len => self.pos += 1,
            MotorAction::Reverse if self.pos > 0 => self.pos -= 1,
            MotorAction::Press => {
                if self.food == Some(self.pos) {
                    self.eating.0 = 1.0;
                }
                if self.water == Some(self.pos) {
                    self.eating.1 = 1.0;
                }
            }
            _ => {}
        }
    }
}

/// Walks toward the place that relieves the prime drive and presses there.
pub struct LineTutor {
    pub pos: usize,
    pub food: Option<usize>,
    pub water: Option<usize>,
    pub enabled: bool,
}

impl Tutor for LineTutor {
    fn guide(&mut self, prime_drive: &str, urgency: f32) -> Option<MotorAction> {
        if !self.enabled || urgency < 0.2 {
            return None;
        }
        let target = match prime_drive {
            "hunger" => self.food?,
            "thirst" => self.water?,
            _ => return None,
        };
        Some(if self.pos < target {
            MotorAction::Forward
        } else if self.pos > target {
            MotorAction::Reverse
        } else {
            MotorAction::Press
        })
    }
}

fn proxy(name: &str, region: &str, channel: &str, initial: f32) -> DriveSpec {
    DriveSpec {
        name: name.into(),
        class: DriveClass::Homeostatic,
        region: region.into(),
        law: ControlLaw::Proxy {
            intake_channel: channel.into(),
            rise_per_s: 0.02,
            intake_per_s: 1.0,
            gustatory_delay_s: 3.0,
        },
        stress_weight: None,
        es_rate_max_per_s: None,
        initial_cv: initial,
    }
}

/// Hunger, thirst, autonomic stress, anger and fear; swallow reflexes; a hunger distress reflex.
pub fn spec(hunger: f32, thirst: f32) -> AgentSpec {
    let derived = |name: &str, law| DriveSpec {
        name: name.into(),
        class: DriveClass::Allostatic,
        region: "chest".into(),
        law,
        stress_weight: None,
        es_rate_max_per_s: None,
        initial_cv: 0.0,
    };
    let reflex = |name: &str, kind, drive: &str, threshold, action| ReflexSpec {
        name: name.into(),
        kind,
        trigger: Trigger::Drive {
            drive: drive.into(),
            threshold,
        },
        response: Response::Action { action },
        only_when_prime: name == "hunger_distress",
    };
    AgentSpec {
        drives: vec![
            proxy("hunger", "gut", "body.intake.food", hunger),
            proxy("thirst", "throat", "body.intake.water", thirst),
            derived("autonomic_stress", ControlLaw::AutonomicStress),
            derived("anger", ControlLaw::Anger),
            derived("fear", ControlLaw::Fear),
        ],
        couplings: vec![],
        reflexes: vec![
            reflex(
                "swallow_food",
                ReflexKind::InvoluntarySatiation,
                "hunger",
                0.05,
                MotorAction::Press,
            ),
            reflex(
                "swallow_water",
                ReflexKind::InvoluntarySatiation,
                "thirst",
                0.05,
                MotorAction::Press,
            ),
            reflex(
                "hunger_distress",
                ReflexKind::LearnModifiableDeprivation,
                "hunger",
                0.9,
                MotorAction::Vocalise,
            ),
        ],
    }
}

pub fn agent(params: Params, world: &LineWorld, hunger: f32, thirst: f32, seed: u64) -> Agent {
    Agent::new(params, spec(hunger, thirst), world.spec(), seed).expect("valid spec")
}

/// Run `cycles` cycles, the tutor following the world; returns the actions taken.
pub fn run(agent: &mut Agent, world: &mut LineWorld, cycles: usize, tutor_on: bool) -> Vec<xmmm_core::CycleRecord> {
    let mut out = Vec::new();
    for _ in 0..cycles {
        let percept = world.percept();
        let mut tutor = LineTutor {
            pos: world.pos,
            food: world.food,
            water: world.water,
            enabled: tutor_on,
        };
        let rec = agent.step(&percept, &mut tutor).expect("valid percept").clone();
        world.act(rec.action);
        out.push(rec);
    }
    out
}
