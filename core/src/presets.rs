//! Body plans of the paper's two agents, bound by channel name to the worlds of `xmmm-sim`:
//! Troopy's twelve drives (S1 §3) and Simmy's eleven (S1 §2), with their couplings and
//! reflexes, and the two Social Bonding configurations of S1 §5.4.
//!
//! Rates are the paper's where it gives them (hunger reaches its maximum in about four
//! minutes, S1 §3; ES_SB reaches 1.0 within 5 s or 0.30 over 3 min, S1 §5.4) and otherwise
//! chosen so that each drive matters on the timescale of a simulated run (see spec-notes).

use crate::agent::AgentSpec;
use crate::drive::{Component, ControlLaw, Coupling, DriveClass, DriveSpec, Side};
use crate::reflex::{ReflexKind, ReflexSpec, Response, Trigger};
use crate::world::MotorAction;

/// Camera value at which the dominant configuration's innate search reflex counts the bonding
/// panel as recognised: in view at all (within the camera's range).
pub const BONDING_SIGHT: f32 = 0.01;

/// Which Social Bonding configuration of S1 §5.4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bonding {
    /// Test Case 1: high dominance, innate navigation reflex.
    Dominant,
    /// Test Case 2: naturalistic, subordinate, no innate navigation.
    Naturalistic,
}

fn drive(name: &str, class: DriveClass, region: &str, law: ControlLaw) -> DriveSpec {
    DriveSpec {
        name: name.into(),
        class,
        region: region.into(),
        law,
        stress_weight: None,
        es_rate_max_per_s: None,
        initial_cv: 0.0,
    }
}

fn level(channel: &str, set_point: f32, cv_max: f32, side: Side) -> ControlLaw {
    ControlLaw::Level {
        channel: channel.into(),
        set_point,
        cv_max,
        side,
    }
}

fn reflex(name: &str, kind: ReflexKind, drive: &str, threshold: f32, action: MotorAction) -> ReflexSpec {
    ReflexSpec {
        name: name.into(),
        kind,
        trigger: Trigger::Drive {
            drive: drive.into(),
            threshold,
        },
        response: Response::Action { action },
        only_when_prime: false,
    }
}

/// A distress call (learn-modifiable deprivation reflex) that fires only while its drive is prime.
fn distress(name: &str, drive: &str, threshold: f32) -> ReflexSpec {
    ReflexSpec {
        only_when_prime: true,
        ..reflex(
            name,
            ReflexKind::LearnModifiableDeprivation,
            drive,
            threshold,
            MotorAction::Vocalise,
        )
    }
}

fn hunger() -> DriveSpec {
    DriveSpec {
        initial_cv: 0.3,
        ..drive(
            "hunger",
            DriveClass::Homeostatic,
            "gut",
            // S1 §3: CV rises to its maximum in ≈ 4 minutes; S2 §1.1.1 gustatory delay.
            ControlLaw::Proxy {
                intake_channel: "body.intake.food".into(),
                rise_per_s: 1.0 / 240.0,
                intake_per_s: 0.25,
                gustatory_delay_s: 20.0,
            },
        )
    }
}

fn thirst() -> DriveSpec {
    DriveSpec {
        initial_cv: 0.1,
        ..drive(
            "thirst",
            DriveClass::Homeostatic,
            "throat",
            // S0 Eq. 2 / S2.1: osmolality, blood volume and angiotensin II.
            ControlLaw::MultiVariable {
                intake_channel: "body.intake.water".into(),
                components: vec![
                    Component {
                        name: "osmolality".into(),
                        weight: 0.5,
                        rise_per_s: 1.0 / 300.0,
                        intake_per_s: 0.3,
                    },
                    Component {
                        name: "volume".into(),
                        weight: 0.3,
                        rise_per_s: 1.0 / 400.0,
                        intake_per_s: 0.3,
                    },
                    Component {
                        name: "angiotensin".into(),
                        weight: 0.2,
                        rise_per_s: 1.0 / 600.0,
                        intake_per_s: 0.2,
                    },
                ],
                gustatory_delay_s: 20.0,
            },
        )
    }
}

/// Cold: skin temperature below the set-point 0.5.
fn cold() -> DriveSpec {
    drive(
        "cold",
        DriveClass::Homeostatic,
        "skin",
        level("body.temperature", 0.5, 0.5, Side::Below),
    )
}

/// Warm: skin temperature above the set-point 0.5.
fn warm() -> DriveSpec {
    drive(
        "warm",
        DriveClass::Homeostatic,
        "skin",
        level("body.temperature", 0.5, 0.5, Side::Above),
    )
}

/// Nausea: integrates the toxin channel and decays at 0.02/s.
fn nausea() -> DriveSpec {
    drive(
        "nausea",
        DriveClass::Allostatic,
        "gut",
        ControlLaw::Integrator {
            input_channel: "body.toxin".into(),
            input_per_s: 0.5,
            recovery_channel: None,
            recovery_per_s: 0.0,
            decay_per_s: 0.02,
        },
    )
}

/// Fatigue: rises over 15 minutes of full exertion, recovers over 2 minutes of rest.
fn fatigue(region: &str) -> DriveSpec {
    drive(
        "fatigue",
        DriveClass::Homeostatic,
        region,
        ControlLaw::Integrator {
            input_channel: "body.exertion".into(),
            input_per_s: 1.0 / 900.0,
            recovery_channel: Some("body.rest".into()),
            recovery_per_s: 1.0 / 120.0,
            decay_per_s: 0.0,
        },
    )
}

fn pain(name: &str, channel: &str, region: &str) -> DriveSpec {
    DriveSpec {
        stress_weight: Some(1.0),
        ..drive(
            name,
            DriveClass::Homeostatic,
            region,
            level(channel, 0.0, 1.0, Side::Above),
        )
    }
}

fn derived() -> [DriveSpec; 3] {
    [
        DriveSpec {
            es_rate_max_per_s: Some(10.0),
            ..drive(
                "autonomic_stress",
                DriveClass::Allostatic,
                "chest",
                ControlLaw::AutonomicStress,
            )
        },
        drive("anger", DriveClass::Allostatic, "head", ControlLaw::Anger),
        drive("fear", DriveClass::Allostatic, "chest", ControlLaw::Fear),
    ]
}

fn common_reflexes(pains: &[(&str, MotorAction)]) -> Vec<ReflexSpec> {
    use ReflexKind::*;
    let mut r = vec![
        // (3) Involuntary satiation reflexes: keep taking food or water while it relieves.
        reflex("swallow_food", InvoluntarySatiation, "hunger", 0.05, MotorAction::Press),
        reflex(
            "swallow_water",
            InvoluntarySatiation,
            "thirst",
            0.05,
            MotorAction::Press,
        ),
    ];
    // (2) Learn-modifiable deprivation reflexes: pain withdrawal, fear withdrawal, anger approach.
    for (drive, action) in pains {
        r.push(reflex(
            &format!("{drive}_withdrawal"),
            LearnModifiableDeprivation,
            drive,
            0.5,
            *action,
        ));
    }
    r.push(reflex(
        "fear_withdrawal",
        LearnModifiableDeprivation,
        "fear",
        0.5,
        MotorAction::Withdraw,
    ));
    r.push(reflex(
        "anger_approach",
        LearnModifiableDeprivation,
        "anger",
        0.9,
        MotorAction::Approach,
    ));
    r
}

/// Troopy's twelve drives (S1 §3): hunger (time-based proxy, the "battery" homeostat),
/// thirst, pain at two body locations, cold, warm, nausea, fatigue, social bonding,
/// autonomic stress, anger and acute fear.
pub fn troopy(bonding: Bonding) -> AgentSpec {
    let (k_dep, max_es, theta_cry) = match bonding {
        Bonding::Dominant => (0.2, 1.0, 0.3),
        Bonding::Naturalistic => (0.30 / 180.0, 0.30, 0.2),
    };
    let mut drives = vec![
        hunger(),
        thirst(),
        pain("pain_front", "body.nociception.front", "front"),
        pain("pain_rear", "body.nociception.rear", "rear"),
        cold(),
        warm(),
        nausea(),
        fatigue("wheels"),
        drive(
            "bonding",
            DriveClass::Allostatic,
            "chest",
            ControlLaw::SocialBonding {
                recognition_channels: "camera.*.blue".into(),
                theta_cs: 0.9,
                contact_channel: "floor.green".into(),
                k_dep_per_s: k_dep,
                max_es,
                k_sat_per_s: 0.5,
            },
        ),
    ];
    drives.extend(derived());
    let mut reflexes = Vec::new();
    if bonding == Bonding::Dominant {
        // S1 §5.4 Test Case 1: innate rotational search until the bonding stimulus is
        // recognised, then approach. S1.1's CS_SB ≥ 0.90 is the fidelity of the panel's
        // recognition at any distance; this camera's channel value is proximity (1 − d/range),
        // which reaches 0.90 only within 8 cm, so the search ends at first sight of the panel
        // (the drive's satiation test keeps 0.90, met on the contact floor; spec-notes).
        reflexes.push(ReflexSpec {
            name: "bonding_navigation".into(),
            kind: ReflexKind::LearnModifiableDeprivation,
            trigger: Trigger::Drive {
                drive: "bonding".into(),
                threshold: 0.1,
            },
            response: Response::SearchThenApproach {
                channels: "camera.*.blue".into(),
                threshold: BONDING_SIGHT,
            },
            only_when_prime: false,
        });
    }
    reflexes.push(reflex(
        "bonding_contact",
        ReflexKind::InvoluntarySatiation,
        "bonding",
        0.05,
        MotorAction::Stop,
    ));
    reflexes.extend(common_reflexes(&[
        ("pain_front", MotorAction::Withdraw),
        ("pain_rear", MotorAction::Withdraw),
    ]));
    // S1.7 crying; S1 §5.5 hunger distress reflex.
    reflexes.push(distress("cry", "bonding", theta_cry));
    reflexes.push(distress("hunger_distress", "hunger", 0.85));
    AgentSpec {
        drives,
        couplings: vec![Coupling {
            from: "thirst".into(),
            to: "hunger".into(),
            alpha: 0.10,
        }],
        reflexes,
    }
}

/// Simmy's eleven drives (S1 §2): hunger, thirst, cold, warm, pain at two body locations,
/// stress, nausea, fatigue, acute fear and anger.
pub fn simmy() -> AgentSpec {
    let mut drives = vec![
        hunger(),
        thirst(),
        cold(),
        warm(),
        pain("pain_hand", "body.nociception.hand", "hand"),
        pain("pain_foot", "body.nociception.foot", "foot"),
        nausea(),
        fatigue("legs"),
    ];
    let [stress, anger, fear] = derived();
    drives.insert(6, stress);
    drives.push(fear);
    drives.push(anger);
    let mut reflexes = common_reflexes(&[
        ("pain_hand", MotorAction::Withdraw),
        ("pain_foot", MotorAction::Withdraw),
    ]);
    reflexes.push(distress("hunger_distress", "hunger", 0.85));
    AgentSpec {
        drives,
        couplings: vec![Coupling {
            from: "thirst".into(),
            to: "hunger".into(),
            alpha: 0.10,
        }],
        reflexes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drive_counts_match_the_paper() {
        assert_eq!(troopy(Bonding::Naturalistic).drives.len(), 12, "S1 §3: N = 12");
        assert_eq!(simmy().drives.len(), 11, "S1 §2: N = 11");
        let names: Vec<_> = simmy().drives.iter().map(|d| d.name.clone()).collect();
        assert_eq!(
            names,
            [
                "hunger",
                "thirst",
                "cold",
                "warm",
                "pain_hand",
                "pain_foot",
                "autonomic_stress",
                "nausea",
                "fatigue",
                "fear",
                "anger"
            ]
        );
    }
}
