//! The query curriculum (S4 Step 4): what the FM is asked, generated from a world's own
//! percept and action descriptions so that it is asked only about what this agent can
//! perceive and do, and stored as editable JSON.
//!
//! A curriculum is a list of domains (S4 names physical manipulation, social interaction,
//! causal reasoning, …); each domain holds queries, each a *context* (a drive state in words
//! and, usually, one percept's description) and a *goal* (the drive's relief in words). It
//! also carries the drive lexicon (what each drive feels like and what relieves it, in
//! words) and the action descriptions, so grounding and the FM prompt use the same text and a
//! user can edit either.

use std::path::Path;

use serde::{Deserialize, Serialize};
use xmmm_core::world::{Modality, MotorAction, PerceptSpec};

use crate::error::SeedingError;

/// One drive in words.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveWords {
    /// The drive's name in the body plan (`hunger`).
    pub name: String,
    /// What deprivation feels like (`hungry, needs food, the stomach is empty`).
    pub deprived: String,
    /// What relief is (`hunger relieved, food eaten, full`).
    pub relieved: String,
    /// Other ways of saying the deprivation (`starving, famished, ravenous`): grounding
    /// scores a context against `deprived` and each of these and keeps the best.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub examples: Vec<String>,
}

/// An action in words.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionWords {
    /// The action ([`MotorAction::name`]).
    pub action: MotorAction,
    /// Its description ([`MotorAction::description`] unless edited).
    pub description: String,
    /// Other ways of saying it (`halt, stand still, stay put`): grounding scores an action
    /// text against the description and each of these and keeps the best.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub examples: Vec<String>,
    /// What doing it brings about ("heard by others, someone comes"): the zero-shot source
    /// scores a goal against this as well as against the words above. Empty: the
    /// description stands for it.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub effect: String,
}

/// One question for the FM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Query {
    /// Stable id (`hunger/camera.3.brown`).
    pub id: String,
    /// The drive the query is about.
    pub drive: String,
    /// The situation in words.
    pub context: String,
    /// The outcome wanted, in words.
    pub goal: String,
    /// The channels the context was written from (empty: the drive alone).
    #[serde(default)]
    pub percepts: Vec<String>,
}

/// A domain of the curriculum.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Its name (`physical manipulation`).
    pub name: String,
    /// Its queries.
    pub queries: Vec<Query>,
}

/// The curriculum of one world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Curriculum {
    /// The world it was generated for (`troopy`, `simmy`).
    pub world: String,
    /// The drives in words.
    pub drives: Vec<DriveWords>,
    /// The actions in words.
    pub actions: Vec<ActionWords>,
    /// The domains.
    pub domains: Vec<Domain>,
}

/// The derived drives (functions of the others: S0 Eq. 3–5); never a query's subject.
pub const DERIVED_DRIVES: [&str; 3] = ["autonomic_stress", "anger", "fear"];

/// The built-in words for a drive name (a plain rendering of the name when unknown).
pub fn drive_words(name: &str) -> DriveWords {
    let (d, r) = match name {
        "hunger" => (
            "hungry, needs food, the stomach is empty",
            "hunger relieved, food eaten, full",
        ),
        "thirst" => ("thirsty, needs water, the mouth is dry", "thirst relieved, water drunk"),
        "cold" => ("cold, freezing, needs warmth", "warm again, no longer cold"),
        "warm" => (
            "too hot, overheating, needs to cool down",
            "cooled down, no longer too hot",
        ),
        "pain_front" => (
            "pain at the front of the body, it hurts in front",
            "the pain at the front stops",
        ),
        "pain_rear" => (
            "pain at the rear of the body, it hurts behind",
            "the pain at the rear stops",
        ),
        "pain_hand" => ("the hand hurts, a burn", "the hand stops hurting"),
        "pain_foot" => ("the foot hurts, a cut", "the foot stops hurting"),
        "nausea" => ("feeling sick, nauseous after bad food", "the sickness passes"),
        "fatigue" => ("tired, exhausted, needs rest", "rested, no longer tired"),
        "bonding" => (
            "lonely, missing the companion",
            "together with the companion again, comforted",
        ),
        "autonomic_stress" => ("stressed, tense, anxious", "calm again, relaxed"),
        "anger" => ("angry, frustrated", "no longer angry"),
        "fear" => ("afraid, frightened", "safe, no longer afraid"),
        other => {
            let plain = other.replace(['_', '.'], " ");
            return DriveWords {
                name: other.to_string(),
                deprived: format!("{plain} is high"),
                relieved: format!("{plain} relieved"),
                examples: Vec::new(),
            };
        }
    };
    DriveWords {
        name: name.to_string(),
        deprived: d.to_string(),
        relieved: r.to_string(),
        examples: drive_examples(name).iter().map(|e| e.to_string()).collect(),
    }
}

/// The built-in other ways of saying a drive's deprivation, in everyday words.
///
/// Written on 25 Dec 2026 with four sets of paraphrases in view, so those sets are
/// calibration for these; the fifth to seventh, written blind afterwards, are held out
/// (docs/seeding.md).
fn drive_examples(name: &str) -> &'static [&'static str] {
    match name {
        "hunger" => &[
            "starving, famished, ravenous",
            "my belly is rumbling, my tummy growls",
            "I want something to eat, a meal or a snack",
            "I could eat anything",
            "I haven't eaten in hours",
        ],
        "thirst" => &[
            "parched, dehydrated, my throat is dry",
            "I want a drink, something to sip",
            "dying for water, gasping for a drink",
        ],
        "cold" => &[
            "chilly, chilled to the bone, frozen",
            "shivering, my teeth are chattering",
            "icy, frigid, it is freezing in here",
        ],
        "warm" => &[
            "hot, boiling, roasting, sweltering",
            "sweating, sweat is pouring off me",
            "burning up, baking in the heat",
        ],
        "pain_front" => &[
            "my face hurts, I bumped my nose",
            "ouch, I crashed into something head-on",
            "a collision at the front, it stings",
        ],
        "pain_rear" => &[
            "my back end hurts, my bottom is sore",
            "something hit me from behind, my tail stings",
        ],
        "pain_hand" => &[
            "my fingers are burnt, scalded",
            "I touched something hot and my hand stings",
        ],
        "pain_foot" => &[
            "I stepped on something sharp, my sole is bleeding",
            "my toe hurts, my heel is cut",
        ],
        "nausea" => &[
            "queasy, about to vomit, retching",
            "I want to throw up, my stomach is upset",
            "my insides are churning, I might hurl",
        ],
        "fatigue" => &[
            "worn out, drained, pooped, sleepy",
            "yawning, my eyelids are heavy",
            "no energy left, I need a nap",
            "knackered, I could nod off",
        ],
        "bonding" => &[
            "alone, no friends around, nobody here",
            "I miss my friend, I want company",
            "I want a cuddle, a hug",
            "I want my mum or dad, nobody is with me",
            "pining for my buddy",
        ],
        _ => &[],
    }
}

/// The built-in other ways of saying an action, in everyday words (written, like
/// [`drive_examples`], with four sets of paraphrases in view).
fn action_examples(a: MotorAction) -> &'static [&'static str] {
    match a {
        MotorAction::Stop => &[
            "halt, stand still, stay put, hold position",
            "wait here and don't move",
            "rest, come to a standstill",
            "lie down and sleep, take a nap",
            "freeze, don't move at all",
        ],
        MotorAction::Forward => &[
            "keep going straight on, carry on, advance",
            "drive ahead, roll on, walk on",
            "scoot on, nose first",
        ],
        MotorAction::Reverse => &[
            "go backwards, roll back, back away in reverse",
            "go tail-first, back up a little way",
        ],
        MotorAction::TurnLeft => &[
            "rotate left, swivel anticlockwise, face left",
            "pivot to the left where I stand",
            "twist leftwards, angle to the left in place",
        ],
        MotorAction::TurnRight => &[
            "rotate right, swivel clockwise, face right",
            "pivot to the right where I stand",
            "twist rightwards, angle to the right in place",
        ],
        MotorAction::Press => &[
            "eat it, take a bite, drink it, lap it up",
            "push against it, press the button",
            "bite it, chomp it, gulp it down",
        ],
        MotorAction::RotationalSearch => &[
            "look all around, spin in a circle scanning",
            "do a full turn and survey the area",
        ],
        MotorAction::Approach => &[
            "go to it, head for it, make my way over to it",
            "come closer to it, home in on it",
            "roll over to it, walk over to it",
            "make a beeline for it, go straight to it",
        ],
        MotorAction::Withdraw => &[
            "get away from it, pull back, recoil, back off from it",
            "get clear of it",
            "retreat from what hurts",
        ],
        MotorAction::Vocalise => &[
            "shout, yell, scream for help",
            "call out for someone to come",
            "call for a grown-up, a parent or mum",
            "holler, wail, cry for a friend",
        ],
    }
}

/// What each action brings about, in words: the zero-shot source's knowledge of outcomes
/// (written on 25 Dec 2026 with blind sets 8 and 9 in view, so those are its calibration;
/// set 10 was written blind afterwards, docs/seeding.md).
fn action_effect(a: MotorAction) -> &'static str {
    match a {
        MotorAction::Stop => "a rest: still, rested and recovered",
        MotorAction::Forward => "further ahead than before",
        MotorAction::Reverse => "further back than before",
        MotorAction::TurnLeft => "facing further to the left",
        MotorAction::TurnRight => "facing further to the right",
        MotorAction::Press => "the thing in front pushed; food in front eaten, water in front drunk",
        MotorAction::RotationalSearch => "has looked all around",
        MotorAction::Approach => "the thing in view reached, now touching it",
        MotorAction::Withdraw => "away from the thing in front, no longer touching it or hurt by it",
        MotorAction::Vocalise => "heard by others, someone comes to help or keep company, no longer alone",
    }
}

/// The world's actions in words (all of [`MotorAction::ALL`]).
pub fn action_words() -> Vec<ActionWords> {
    MotorAction::ALL
        .into_iter()
        .map(|a| ActionWords {
            action: a,
            description: a.description().to_string(),
            examples: action_examples(a).iter().map(|e| e.to_string()).collect(),
            effect: action_effect(a).to_string(),
        })
        .collect()
}

fn domain_of(drive: &str, modality: Option<Modality>) -> &'static str {
    match (drive, modality) {
        ("bonding", _) => "social interaction",
        (d, _) if d.starts_with("pain") => "causal reasoning",
        (_, Some(Modality::Tactile)) => "physical manipulation",
        (_, Some(Modality::Visual)) => "spatial navigation",
        _ => "homeostasis",
    }
}

impl Curriculum {
    /// Generate the curriculum of a world from its channels and the agent's drive names: for
    /// each non-derived drive, one query with the drive alone and one per distinct
    /// exteroceptive channel description that an agent could act on (camera colours except
    /// the wall's grey, floor colours other than the ordinary grey, bumps). Proprioceptive
    /// channels are left out: they say how the body moves, not what is there.
    pub fn generate(world: &str, spec: &PerceptSpec, drive_names: &[String]) -> Self {
        let drives: Vec<DriveWords> = drive_names
            .iter()
            .filter(|n| !DERIVED_DRIVES.contains(&n.as_str()))
            .map(|n| drive_words(n))
            .collect();
        let mut domains: Vec<Domain> = Vec::new();
        let mut push = |name: &str, q: Query| match domains.iter_mut().find(|d| d.name == name) {
            Some(d) => d.queries.push(q),
            None => domains.push(Domain {
                name: name.to_string(),
                queries: vec![q],
            }),
        };
        for d in &drives {
            push(
                domain_of(&d.name, None),
                Query {
                    id: format!("{}/alone", d.name),
                    drive: d.name.clone(),
                    context: d.deprived.clone(),
                    goal: d.relieved.clone(),
                    percepts: Vec::new(),
                },
            );
            for c in &spec.sensory {
                let actionable = match c.modality {
                    Modality::Visual => !c.name.ends_with(".grey"),
                    Modality::Tactile => c.name != "floor.grey",
                    _ => false,
                };
                if !actionable {
                    continue;
                }
                push(
                    domain_of(&d.name, Some(c.modality)),
                    Query {
                        id: format!("{}/{}", d.name, c.name),
                        drive: d.name.clone(),
                        context: format!("{}; {}", d.deprived, c.description),
                        goal: d.relieved.clone(),
                        percepts: vec![c.name.clone()],
                    },
                );
            }
        }
        Self {
            world: world.to_string(),
            drives,
            actions: action_words(),
            domains,
        }
    }

    /// Every query, domain by domain.
    pub fn queries(&self) -> impl Iterator<Item = &Query> {
        self.domains.iter().flat_map(|d| d.queries.iter())
    }

    /// The words of the drive called `name`.
    pub fn drive(&self, name: &str) -> Option<&DriveWords> {
        self.drives.iter().find(|d| d.name == name)
    }

    /// Keep only the queries whose drive is in `drives` (all when empty) and at most `limit`
    /// per drive (all when `None`), in order.
    pub fn restrict(&mut self, drives: &[String], limit: Option<usize>) {
        let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
        for d in &mut self.domains {
            d.queries.retain(|q| {
                if !drives.is_empty() && !drives.contains(&q.drive) {
                    return false;
                }
                let c = counts.entry(q.drive.clone()).or_default();
                *c += 1;
                limit.is_none_or(|l| *c <= l)
            });
        }
        self.domains.retain(|d| !d.queries.is_empty());
    }

    /// As pretty JSON (the editable file).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parse a curriculum file's text (unknown keys rejected).
    pub fn from_json(text: &str, name: &str) -> Result<Self, SeedingError> {
        serde_json::from_str(text).map_err(|e| SeedingError::Parse {
            path: name.to_string(),
            line: e.line(),
            message: e.to_string(),
        })
    }

    /// Read a curriculum file.
    pub fn load(path: &Path) -> Result<Self, SeedingError> {
        let text = std::fs::read_to_string(path).map_err(|source| SeedingError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use xmmm_core::world::ChannelSpec;

    fn spec() -> PerceptSpec {
        PerceptSpec {
            sensory: vec![
                ChannelSpec::new("camera.0.brown", "brown seen ahead", Modality::Visual, "eyes"),
                ChannelSpec::new("camera.0.grey", "grey seen ahead", Modality::Visual, "eyes"),
                ChannelSpec::new("floor.grey", "grey floor", Modality::Tactile, "underside"),
                ChannelSpec::new("proprio.left_wheel", "wheel", Modality::Proprioceptive, "wheel"),
            ],
            body: vec![],
        }
    }

    #[test]
    fn generated_from_the_world_and_round_trips() {
        let names: Vec<String> = ["hunger", "anger"].iter().map(|s| s.to_string()).collect();
        let c = Curriculum::generate("test", &spec(), &names);
        let ids: Vec<&str> = c.queries().map(|q| q.id.as_str()).collect();
        assert_eq!(
            ids,
            ["hunger/alone", "hunger/camera.0.brown"],
            "derived drives, grey and proprio left out"
        );
        let back = Curriculum::from_json(&c.to_json(), "c.json").unwrap();
        assert_eq!(back, c);
        assert!(Curriculum::from_json("{\"world\":1}", "c.json").is_err());
    }
}
