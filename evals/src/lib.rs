//! # xmmm-evals — runs, experiments and the `xmmm` command line
//!
//! The library part of the `xmmm` binary, so that tests and experiments reuse it:
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | scenario TOML: world, layout, body plan, `[params]`, tutor, cycles, seed |
//! | [`run`] | the run loop: world + agent + tutor, with per-cycle [`run::Observer`]s |
//! | [`trace`] | the per-cycle JSON-lines trace (plain or zstd) |
//! | [`metrics`] | trials (time-to-reward, tutor time), satiation counts, throughput |
//! | [`plots`] | PNG plots: path, drives, trials |
//! | [`output`] | the run directory and the `xmmm run` job |
//! | [`planes`] | the scenario's `[planes]` table: serial or accelerator plane per seam |
//! | [`replay`] | a readable per-cycle account from a trace |
//! | [`checkpoint`] | save, load and inspect a complete agent |
//! | [`seed`] | `xmmm seed` and `xmmm run --seeds`: FM seeding (S4 Plane 4) |
//! | [`bench`] | `xmmm bench retrieval`, `xmmm bench loop`, `xmmm scale` |
//! | [`stats`] | mean, IQM, bootstrap CIs, trend slopes, probability of improvement |
//! | [`experiments`] | the paper's experiments (`xmmm experiment`) |
//! | [`generalisation`] | `xmmm eval generalisation`: the four-way eval of S4 Step 5 |
//! | [`baselines`] | tabular Q and DQN baselines, the door-and-key sanity gridworld |
//! | [`fuzzing`] | fuzz target bodies (the `fuzz/` targets and the bounded test run) |
//!
//! Architecture invariant: `evals` is the only crate that prints, draws, or reads the command
//! line; it never changes an Impact Factor or chooses an action (only `core` does).

pub mod baselines;
pub mod bench;
pub mod checkpoint;
pub mod error;
pub mod experiments;
pub mod fuzzing;
pub mod generalisation;
pub mod metrics;
pub mod navigation;
pub mod output;
pub mod planes;
pub mod plots;
pub mod replay;
pub mod run;
pub mod scenario;
pub mod seed;
pub mod stats;
pub mod trace;

pub use error::EvalError;
pub use metrics::{Metrics, Summary, Trial};
pub use output::{RunOptions, RunOutcome, execute};
pub use run::{CycleView, Observer, Run};
pub use scenario::{ResolvedScenario, Scenario};
