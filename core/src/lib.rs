//! # xmmm-core — the symbolic Xzistor Mathematical Model of Mind
//!
//! The serial reference implementation of the XMMM as specified in Document S0 of the paper:
//! five algorithms (Sensing, Drive, Reflex, Association, Motion) integrated by the Linking
//! Algorithm, run as one logic-loop cycle per [`Agent::step`]. This crate is the sole
//! authority over every decision an agent makes: drives, emotions, Prime Drive, threading,
//! action choice and Impact Factor updates. Accelerator planes plug into the traits of
//! [`seams`] and can only return ids or a scalar.
//!
//! Modules follow the paper's decomposition:
//!
//! | module | paper |
//! |---|---|
//! | [`world`] | the agent/world interface, MC(t) (S0 step 10) |
//! | [`drive`] | Drive Algorithm, Eq. 1–5, M2.5-i, S1.2–S1.3, S2 §1.1.1 |
//! | [`emotion`] | DE, SE, D, satiation events, Body Map, Eq. 6–8, 28 |
//! | [`reflex`] | Reflex Algorithm, Eq. 11–12 |
//! | [`association`] | Association Database, Eq. 13–16, M5.4-i |
//! | [`rbp`] | temporal buffer and RBP, Eq. 17–19 |
//! | [`bsor`] | Body State Override Reflex, Eq. 20–25 |
//! | [`threading`] | Threading Cache, ECB |
//! | [`linking`] | Prime Drive, Focus, modes, Eq. 26–27, 35–36 |
//! | [`motion`] | Motion Algorithm arbitration |
//! | [`seams`] | the authority seam and its serial reference |
//! | [`agent`] | one logic-loop cycle |
//! | [`params`] | every parameter, default, range and source |
//! | [`presets`] | Troopy's and Simmy's body plans |
//! | [`synthetic`] | synthetic agents for benchmarks (not the model) |
//!
//! The core does no IO and depends on nothing heavier than serde, toml, rand and thiserror.

pub mod agent;
pub mod association;
pub mod bsor;
pub mod drive;
pub mod emotion;
pub mod error;
pub mod linking;
pub mod motion;
pub mod params;
pub mod presets;
pub mod rbp;
pub mod reflex;
pub mod seams;
pub mod synthetic;
pub mod threading;
pub mod world;

pub use agent::{Agent, AgentSpec, AgentState, CycleRecord, Planes};
pub use association::{AssociationDb, AssociationId};
pub use error::{SpecError, StepError};
pub use params::{ParamSetting, Params};
pub use world::{MotorAction, MotorCommand, Percept, PerceptSpec, Tutor};
