//! # xmmm-sim — rapier2d worlds for XMMM agents
//!
//! Two worlds behind one Gymnasium-style [`World`] trait:
//!
//! - the **Troopy arena** (S1 §3, §5.4): a circular confine of about 1 m² with a food source,
//!   a water source, a four-button colour panel, the Mobile Feeder, a pain band and warm and
//!   cold zones;
//! - the **Simmy room**: a rectangular room with furniture and props that act on the body.
//!
//! Both are [`SimWorld`]s built from a [`Layout`] (TOML data, generated procedurally by
//! [`generate_troopy`] / [`generate_simmy`]). The robot is a differential-drive rapier body
//! with a ray-cast colour camera, a floor-colour sensor, bump sensors and proprioception
//! (sensory channels), and a set of physiological body channels the core's drives read.
//! [`TroopyTutor`] and [`SimmyTutor`] implement the core's virtual-tutor trait.
//!
//! Architecture invariant: `sim` knows nothing about associations or drives; it produces
//! percepts and obeys motor commands. It never prints.

pub mod channels;
pub mod colour;
pub mod error;
pub mod generate;
pub mod layout;
pub mod sim;
pub mod tutor;
pub mod world;

pub use channels::{body_channel_names, direction_words, ray_angle};
pub use colour::{CAMERA_PALETTE, Colour, FLOOR_PALETTE};
pub use error::{LayoutProblem, SimError};
pub use generate::{GeneratorConfig, generate, generate_simmy, generate_troopy};
pub use layout::{
    ArenaSpec, ButtonConfig, CameraSpec, FeederConfig, Layout, ObjectKind, ObjectSpec, RobotSpec, WorldKind,
};
pub use sim::{Contact, SimWorld, TerminateWhen, WorldConfig, WorldProbe, WorldSnapshot, random_command};
pub use tutor::{SimmyTutor, TroopyTutor, TutorConfig, TutorTarget, target_for};
pub use world::{Pose, Step, StepInfo, World, WorldEvent};
