//! The agent/world interface: what a world must describe and deliver each cycle, and the
//! motor vocabulary the agent answers with.
//!
//! A world (the `xmmm-sim` crate, or a scripted world in a test) never sees drives or
//! associations. It describes its channels once in a [`PerceptSpec`], delivers a [`Percept`]
//! every cycle, and obeys a [`MotorCommand`]. The agent binds its drives to the world's body
//! channels by name when it is built, so a misspelt channel is an error at construction, not a
//! silent zero at run time.
//!
//! Two kinds of channel, as in S0 M1 and M3.4:
//!
//! - *sensory* (exteroceptive) channels make up the sensory state S(t) that enters anchor states
//!   and is matched during recall: camera rays, the floor sensor, bump, proprioception;
//! - *body* channels are physiological signals that only the Drive Algorithm reads (intake,
//!   nociception, temperature, exertion, toxins). The executive never reads them: this is the
//!   Epistemic Isolation Principle (S0 M3, S1 §3).

use serde::{Deserialize, Serialize};

/// The sensory modality of a channel (a Body Map column, S0 M3.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Modality {
    /// Camera colour and distance.
    Visual,
    /// Contact, bump, floor colour under the body.
    Tactile,
    /// Wheel speeds, heading.
    Proprioceptive,
    /// Sound.
    Auditory,
    /// Smell and taste.
    Chemical,
    /// Internal physiological state (body channels).
    Interoceptive,
    /// Pain.
    Nociceptive,
    /// Warmth and cold on the skin.
    Thermal,
}

/// One channel a world delivers: its name, a short text description (used by seeding to
/// ground text onto percepts), its modality, the body region it is felt at, and its detection
/// threshold (values below it are treated as absent, S0 M5.3 "above their detection
/// thresholds").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelSpec {
    /// Unique name, for example `camera.2.red` or `body.intake.food`.
    pub name: String,
    /// A short human-readable description, for example "red seen slightly left of centre".
    pub description: String,
    /// Sensory modality.
    pub modality: Modality,
    /// Body region the channel is felt at (a Body Map `region_id`).
    pub region: String,
    /// Detection threshold in channel units; values below it read as zero.
    pub threshold: f32,
}

impl ChannelSpec {
    /// A channel with the given name, description, modality and region, threshold 0.
    pub fn new(
        name: impl Into<String>,
        description: impl Into<String>,
        modality: Modality,
        region: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            description: description.into(),
            modality,
            region: region.into(),
            threshold: 0.0,
        }
    }

    /// The same channel with a detection threshold.
    pub fn with_threshold(mut self, threshold: f32) -> Self {
        self.threshold = threshold;
        self
    }
}

/// Everything a world delivers, described once.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PerceptSpec {
    /// Exteroceptive channels: the sensory state S(t). Values are in [0, 1].
    pub sensory: Vec<ChannelSpec>,
    /// Body channels read only by the Drive Algorithm. Values are in [0, 1] unless the drive
    /// that reads them says otherwise.
    pub body: Vec<ChannelSpec>,
}

impl PerceptSpec {
    /// Index of the sensory channel called `name`.
    pub fn sensory_index(&self, name: &str) -> Option<usize> {
        self.sensory.iter().position(|c| c.name == name)
    }

    /// Index of the body channel called `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.body.iter().position(|c| c.name == name)
    }
}

/// One cycle's delivery from the world, laid out as its [`PerceptSpec`] says.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Percept {
    /// One value per sensory channel, in [0, 1].
    pub sensory: Vec<f32>,
    /// One value per body channel.
    pub body: Vec<f32>,
}

/// The effector a motor command drives (S0 step 10, `effector_id`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Effector {
    /// Both wheel motors (differential drive) or the legs of a virtual body.
    Locomotion,
    /// The manipulator or bumper that presses buttons and takes food.
    Manipulator,
    /// The voice (distress vocalisation).
    Voice,
    /// No effector: the agent stays still (also what sleep produces).
    None,
}

/// The agent's motor vocabulary: the effector commands of S0 step 10 plus the motor
/// programmes the paper names. Reflexes, tutors, learned associations and seeded triples all
/// speak it, so an association's stored action is one of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotorAction {
    /// Stay still.
    Stop,
    /// Drive forward.
    Forward,
    /// Drive backward.
    Reverse,
    /// Turn left on the spot.
    TurnLeft,
    /// Turn right on the spot.
    TurnRight,
    /// Push forward against what is in front (presses a button, takes food or water).
    Press,
    /// Rotational search programme: turn on the spot, scanning (S1 §5.4, innate navigation).
    RotationalSearch,
    /// Approach programme: steer toward the most salient thing in view (anger approach,
    /// S0 M4; SB approach, S1 §5.4).
    Approach,
    /// Withdrawal programme: back away and turn from what is in front (fear, pain, S0 M4).
    Withdraw,
    /// Distress vocalisation (the crying reflex, S1.7; the hunger distress reflex, S1 §5.5).
    Vocalise,
}

impl MotorAction {
    /// Every action, in a fixed order (the order of the action index).
    pub const ALL: [MotorAction; 10] = [
        MotorAction::Stop,
        MotorAction::Forward,
        MotorAction::Reverse,
        MotorAction::TurnLeft,
        MotorAction::TurnRight,
        MotorAction::Press,
        MotorAction::RotationalSearch,
        MotorAction::Approach,
        MotorAction::Withdraw,
        MotorAction::Vocalise,
    ];

    /// The wheel-level actions that exploration samples from.
    pub const LOCOMOTION: [MotorAction; 4] = [
        MotorAction::Forward,
        MotorAction::TurnLeft,
        MotorAction::TurnRight,
        MotorAction::Reverse,
    ];

    /// Position in [`MotorAction::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The action at `index` in [`MotorAction::ALL`].
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// Stable snake-case name, as used in files.
    pub fn name(self) -> &'static str {
        match self {
            MotorAction::Stop => "stop",
            MotorAction::Forward => "forward",
            MotorAction::Reverse => "reverse",
            MotorAction::TurnLeft => "turn_left",
            MotorAction::TurnRight => "turn_right",
            MotorAction::Press => "press",
            MotorAction::RotationalSearch => "rotational_search",
            MotorAction::Approach => "approach",
            MotorAction::Withdraw => "withdraw",
            MotorAction::Vocalise => "vocalise",
        }
    }

    /// The action called `name` (see [`MotorAction::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    /// A short text description, used by seeding to ground action text.
    pub fn description(self) -> &'static str {
        match self {
            MotorAction::Stop => "stay still and do nothing",
            MotorAction::Forward => "move forward, go ahead",
            MotorAction::Reverse => "move backward, back up",
            MotorAction::TurnLeft => "turn left on the spot",
            MotorAction::TurnRight => "turn right on the spot",
            MotorAction::Press => "push or press the object in front, eat or drink from it",
            MotorAction::RotationalSearch => "spin around on the spot searching the surroundings",
            MotorAction::Approach => "approach and move toward the thing in view",
            MotorAction::Withdraw => "withdraw, retreat and move away from the thing in front",
            MotorAction::Vocalise => "cry out, call for help",
        }
    }

    /// Format this action as the motor command vector MC(t) (S0 step 10).
    pub fn command(self) -> MotorCommand {
        let (effector, direction, magnitude) = match self {
            MotorAction::Stop => (Effector::None, 0.0, 0.0),
            MotorAction::Forward => (Effector::Locomotion, 0.0, 1.0),
            MotorAction::Reverse => (Effector::Locomotion, std::f32::consts::PI, 0.6),
            MotorAction::TurnLeft => (Effector::Locomotion, std::f32::consts::FRAC_PI_2, 0.5),
            MotorAction::TurnRight => (Effector::Locomotion, -std::f32::consts::FRAC_PI_2, 0.5),
            MotorAction::Press => (Effector::Manipulator, 0.0, 1.0),
            MotorAction::RotationalSearch => (Effector::Locomotion, std::f32::consts::FRAC_PI_2, 0.4),
            MotorAction::Approach => (Effector::Locomotion, 0.0, 0.8),
            MotorAction::Withdraw => (Effector::Locomotion, std::f32::consts::PI, 0.8),
            MotorAction::Vocalise => (Effector::Voice, 0.0, 1.0),
        };
        MotorCommand {
            action: self,
            effector,
            direction,
            magnitude,
            duration_cycles: 1,
        }
    }
}

/// The motor command vector MC(t) = {effector_id, direction, magnitude, duration} (S0 step 10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorCommand {
    /// The action this command executes.
    pub action: MotorAction,
    /// Which effector it drives.
    pub effector: Effector,
    /// Direction in radians relative to the body's heading (0 = ahead, positive = left).
    pub direction: f32,
    /// Magnitude in [0, 1] (fraction of full motor power).
    pub magnitude: f32,
    /// How many cycles the command lasts.
    pub duration_cycles: u16,
}

impl MotorCommand {
    /// The command that moves nothing: what the Motion Algorithm emits during sleep.
    pub fn idle() -> Self {
        MotorAction::Stop.command()
    }
}

/// A virtual tutor (S1 §5.1): pre-coded guidance that the Motion Algorithm consults, last in
/// priority, when no reflex, phobia or learned association supplies an action.
///
/// The tutor is told which drive is prime and how urgent it is (a number the agent's
/// *behaviour* reveals, as a human tutor would read a crying infant), never the agent's raw
/// control variables or associations.
pub trait Tutor {
    /// Guidance for this cycle, or `None` to leave the agent to itself.
    fn guide(&mut self, prime_drive: &str, urgency: f32) -> Option<MotorAction>;
}

/// A tutor that never intervenes.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTutor;

impl Tutor for NoTutor {
    fn guide(&mut self, _prime_drive: &str, _urgency: f32) -> Option<MotorAction> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_index_and_name_round_trip() {
        for (i, a) in MotorAction::ALL.into_iter().enumerate() {
            assert_eq!(a.index(), i);
            assert_eq!(MotorAction::from_index(i), Some(a));
            assert_eq!(MotorAction::from_name(a.name()), Some(a));
        }
        assert_eq!(MotorAction::from_name("fly"), None);
    }

    #[test]
    fn motor_command_formats_effector_direction_magnitude_duration() {
        let mc = MotorAction::TurnLeft.command();
        assert_eq!(mc.effector, Effector::Locomotion);
        assert!(mc.direction > 0.0);
        assert!(mc.magnitude > 0.0 && mc.magnitude <= 1.0);
        assert_eq!(mc.duration_cycles, 1);
        assert_eq!(MotorCommand::idle().effector, Effector::None);
    }
}
