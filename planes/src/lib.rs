//! Accelerator planes for the XMMM core (S4). This crate holds Plane 1, the Neural
//! Association Index ([`nai::Nai`]): a [`xmmm_core::seams::CandidateRetrieval`] that serves
//! the Linking Algorithm's candidate sets from a vector index instead of an exact scan;
//! Plane 2, the Neural Gut-Feel Aggregator ([`nga::Nga`], a [`xmmm_core::seams::GutFeel`]: one
//! fused attention pass over f16 keys; [`nga_device::NgaDevice`], the same pass in candle
//! for a GPU); the S-match index ([`smatch::SMatchIndex`], also a `GutFeel`: the serial
//! S-match sum itself, exactly, from cones of sensory keys whose IF sums it keeps); and
//! Plane 3, the Neural Threading Accelerator ([`nta::Nta`], a
//! [`xmmm_core::seams::Threading`]: K parallel ANN threads).
//!
//! A plane is a search engine, never a decision-maker: it sees the database only through the
//! read-only `AssociationView` and returns ids; the core re-scores every id by the exact
//! IF · sim of S0 Eq. 16 under CS_eff. See `docs/planes.md` for the design, figures and gaps.

pub mod encoder;
pub mod graph;
pub mod index;
pub mod nai;
pub mod nga;
pub mod nga_device;
pub mod nta;
pub mod smatch;
pub mod synth;
pub mod trained;
pub mod usearch_index;

pub use encoder::{AnchorEncoder, Encoder};
pub use graph::GraphIndex;
pub use index::{FlatIndex, HnswIndex, HnswParams, Layered, SharedIndexFactory, VectorIndex};
pub use nai::{Nai, NaiConfig, NaiStats};
pub use nga::{Gate, Nga, NgaConfig};
pub use nga_device::{NgaDevice, NgaDeviceError};
pub use nta::{Nta, NtaConfig, NtaCounters, NtaStats};
pub use smatch::{SMatchConfig, SMatchIndex, SMatchStats};
pub use trained::{TrainedConfig, TrainedNai, TrainedStats};
pub use usearch_index::{Storage, UsearchIndex, UsearchParams};
