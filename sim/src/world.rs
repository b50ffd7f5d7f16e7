//! The Gymnasium-style world interface shared by the XMMM loop and by RL baselines.
//!
//! `reset(seed)` starts an episode, `step(command)` advances one logic-loop cycle (`dt`
//! seconds of simulated time) and returns the observation, `terminated`, `truncated` and an
//! [`StepInfo`] with the pose and this cycle's [`WorldEvent`]s. Worlds are deterministic: the
//! same seed and command sequence give the same percepts.

use serde::{Deserialize, Serialize};
use xmmm_core::world::{MotorCommand, Percept, PerceptSpec};

use crate::colour::Colour;

/// The robot's pose: position in metres, heading in radians anticlockwise from +x.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x, metres.
    pub x: f32,
    /// y, metres.
    pub y: f32,
    /// Heading, radians in (-π, π].
    pub heading: f32,
}

/// Something that happened in the world this cycle. Contact and intake events are reported
/// every cycle they hold; `Bumped` only on the cycle a contact begins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WorldEvent {
    /// Food was taken this cycle; `source` names the object (or the button that dispensed).
    AteFood {
        /// The object the food came from.
        source: String,
    },
    /// Water was taken this cycle.
    Drank {
        /// The object the water came from.
        source: String,
    },
    /// A button was pressed.
    PressedButton {
        /// Its colour.
        colour: Colour,
        /// Whether it is the rewarding one.
        rewarding: bool,
    },
    /// A body region is in pain (pain band, stove, sharp object).
    PainContact {
        /// The region: front, rear, hand or foot.
        region: String,
    },
    /// The robot is on the Mobile Feeder's contact floor.
    ContactFeeder,
    /// The robot is touching a person.
    ContactPerson,
    /// Spoiled food was taken (toxin rises).
    Poisoned {
        /// The object.
        source: String,
    },
    /// The robot vocalised.
    Vocalised,
    /// A new contact began with an object or the wall.
    Bumped {
        /// The object's name, or `wall`.
        object: String,
        /// Whether the contact is on the front half of the body.
        front: bool,
    },
}

/// What a step reports besides the observation.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Cycles since reset, counting this one (0 after reset).
    pub cycle: u64,
    /// Simulated seconds since reset.
    pub time: f64,
    /// The pose at the end of the cycle.
    pub pose: Pose,
    /// What happened this cycle.
    pub events: Vec<WorldEvent>,
}

/// One step's result.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The percept at the end of the cycle.
    pub observation: Percept,
    /// The episode ended inside the world (only where configured).
    pub terminated: bool,
    /// The episode hit its configured cycle limit.
    pub truncated: bool,
    /// Pose, time and events.
    pub info: StepInfo,
}

/// A world an agent lives in.
pub trait World {
    /// The channels this world delivers.
    fn percept_spec(&self) -> &PerceptSpec;
    /// Start an episode; the seed drives every random choice of the episode.
    fn reset(&mut self, seed: u64) -> Percept;
    /// The current percept, without advancing time.
    fn observe(&self) -> Percept;
    /// Obey `cmd` for one cycle.
    fn step(&mut self, cmd: &MotorCommand) -> Step;
}
