//! The scenario's `[planes]` table: which accelerator plane serves each of the core's seams,
//! and the planes' parameters, per agent. Every seam defaults to the serial reference, so a
//! scenario without `[planes]` runs the serial agent; any mixture is allowed.
//!
//! ```toml
//! [planes]
//! retrieval = "nai"        # "serial" | "nai"          (Plane 1)
//! nai_backend = "usearch"  # "usearch" | "hnsw" | "graph" | "flat" | "trained"
//! gut_feel = "nga"         # "serial" | "nga" | "nga-device" | "smatch-index" (Plane 2; device:
//!                          # candle, CUDA; smatch-index: the serial sum, exactly, from cones)
//! threading = "nta"        # "serial" | "nta"          (Plane 3)
//!
//! [planes.nai]             # NaiConfig and HnswParams
//! segment_cap = 1024
//! ef_search = 64
//! tier_scan = 0.25         # IF-tier certificate budget (fraction of the searched part; 0: off)
//! nearest_exact_fallback = false  # store-or-update at the widening limit: true = exact scan
//! storage = "f16"          # "f16" | "f32" | "i8": the USearch index's or the graph's vectors
//! max_connections = 16     # HNSW M (8 with i8: the memory-budget configuration)
//!
//! [planes.nga]             # NgaConfig
//! gate = "sigmoid"         # "threshold" | "sigmoid" | "softmax"
//! sharpness = 500.0
//!
//! [planes.smatch]          # SMatchConfig
//! radius = 0.05            # a key joins the nearest cone axis within this angle (radians)
//! max_cones = 4096
//!
//! [planes.nta]             # NtaConfig
//! threads = 100
//! per_thread = 10
//! backend = "usearch"      # "usearch" | "hnsw" | "flat"
//! storage = "f32"          # "f32" | "f16" (USearch; `[planes.nai]` has its own, default f16)
//! ```
//!
//! A value outside the allowed set is an error naming the key and the allowed values; the
//! resolved scenario a run directory holds lists every key with the value the run used.
//! [`build_planes`] constructs the planes for one agent (see `docs/planes.md`).

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use xmmm_core::agent::Planes;
use xmmm_core::seams::{CandidateRetrieval, GutFeel, Threading};
use xmmm_planes::{
    Gate, HnswParams, Nai, NaiConfig, Nga, NgaConfig, NgaDevice, Nta, NtaConfig, SMatchConfig, SMatchIndex, Storage,
    TrainedConfig, TrainedNai, UsearchIndex, UsearchParams,
};

/// A string-valued choice whose parse error names its key and the allowed values.
macro_rules! choice {
    ($(#[$m:meta])* $name:ident, $key:literal, default $def:ident, { $($(#[$vm:meta])* $var:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $name {
            $($(#[$vm])* $var),+
        }

        impl $name {
            /// The allowed values, as written in the scenario.
            pub const ALLOWED: &'static [&'static str] = &[$($s),+];

            /// The value as written in the scenario.
            pub fn as_str(self) -> &'static str {
                match self {
                    $(Self::$var => $s),+
                }
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::$def
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let v = String::deserialize(d)?;
                match v.as_str() {
                    $($s => Ok(Self::$var),)+
                    _ => Err(D::Error::custom(format!(
                        "`{}` = {:?} is not allowed; expected one of {}",
                        $key,
                        v,
                        Self::ALLOWED.iter().map(|a| format!("\"{a}\"")).collect::<Vec<_>>().join(", ")
                    ))),
                }
            }
        }
    };
}

choice!(
    /// Candidate retrieval (S0 Eq. 16 candidates).
    RetrievalArm, "planes.retrieval", default Serial, {
        /// The core's exact scan.
        Serial = "serial",
        /// Plane 1, the Neural Association Index.
        Nai = "nai",
    }
);

choice!(
    /// The NAI's index backend (the default is the one that meets issue #5's bars: see
    /// docs/spec-notes.md §23).
    NaiBackend, "planes.nai_backend", default Usearch, {
        /// `hnsw_rs`.
        Hnsw = "hnsw",
        /// The crate's own flat-array HNSW (f32).
        Graph = "graph",
        /// The exact flat index (every certificate a proof).
        Flat = "flat",
        /// USearch, f16 storage.
        Usearch = "usearch",
        /// The trained encoder (candle) on USearch, mixed codes (certified), rounds every
        /// 1000 associations run synchronously so a run stays reproducible.
        Trained = "trained",
    }
);

choice!(
    /// Gut feel (S3.3).
    GutFeelArm, "planes.gut_feel", default Serial, {
        /// The core's S-match sum.
        Serial = "serial",
        /// Plane 2, the Neural Gut-Feel Aggregator (the fused CPU kernel).
        Nga = "nga",
        /// Plane 2 in candle, on the first CUDA device when built with the `cuda` feature,
        /// else on the CPU (threshold or sigmoid gate).
        NgaDevice = "nga-device",
        /// The S-match index: the serial sum exactly, from cones of sensory keys whose IF
        /// sums it keeps (`xmmm_planes::smatch`).
        SMatchIndex = "smatch-index",
    }
);

choice!(
    /// Threading (S0 M8.3).
    ThreadingArm, "planes.threading", default Serial, {
        /// The core's one-association step.
        Serial = "serial",
        /// Plane 3, the Neural Threading Accelerator.
        Nta = "nta",
    }
);

choice!(
    /// The NGA's attention gate (`xmmm_planes::Gate`).
    GateKind, "planes.nga.gate", default Sigmoid, {
        /// The hard S-match.
        Threshold = "threshold",
        /// A soft threshold σ(β·(c − s)).
        Sigmoid = "sigmoid",
        /// The literal softmax of H2.4.
        Softmax = "softmax",
    }
);

choice!(
    /// The NTA's index backend.
    NtaBackend, "planes.nta.backend", default Usearch, {
        /// `hnsw_rs`.
        Hnsw = "hnsw",
        /// USearch (f16 storage).
        Usearch = "usearch",
        /// The crate's own flat-array HNSW (f32).
        Graph = "graph",
        /// The exact flat index.
        Flat = "flat",
    }
);

choice!(
    /// The vector storage of the NAI's USearch index or graph (`xmmm_planes::Storage`; also
    /// the trained NAI's).
    NaiStorage, "planes.nai.storage", default F16, {
        /// Half precision.
        F16 = "f16",
        /// Single precision.
        F32 = "f32",
        /// Signed bytes (with `max_connections = 8`, the memory-budget configuration).
        I8 = "i8",
    }
);

impl NaiStorage {
    /// The plane's storage.
    pub fn storage(self) -> Storage {
        match self {
            NaiStorage::F16 => Storage::F16,
            NaiStorage::F32 => Storage::F32,
            NaiStorage::I8 => Storage::I8,
        }
    }

    /// The value named `s` as written (`f16`, `f32`, `i8`), if allowed.
    pub fn parse(s: &str) -> Option<Self> {
        [NaiStorage::F16, NaiStorage::F32, NaiStorage::I8]
            .into_iter()
            .find(|v| v.as_str() == s)
    }
}

choice!(
    /// The vector storage of the NTA's USearch index (`xmmm_planes::Storage`).
    NtaStorage, "planes.nta.storage", default F32, {
        /// Half precision.
        F16 = "f16",
        /// Single precision.
        F32 = "f32",
    }
);

/// `[planes.nai]`: the NAI's parameters (`xmmm_planes::NaiConfig`, `HnswParams`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NaiSection {
    /// The mutable segment is flushed into the index beyond this many entries.
    pub segment_cap: usize,
    /// The smallest first fetch k′.
    pub initial_fetch: usize,
    /// The first fetch is `over_fetch · k`.
    pub over_fetch: usize,
    /// The widening limit.
    pub max_fetch: usize,
    /// Fall back to the exact scan when not certified at the limit.
    pub exact_fallback: bool,
    /// Store-or-update (`nearest`) at the limit: always the exact scan (`true`), or the best
    /// match found when there is one (`false`, the default; spec-notes §32).
    pub nearest_exact_fallback: bool,
    /// Scan an index part exactly when it holds at most `scan_ratio · k′` entries (0: never).
    pub scan_ratio: usize,
    /// The IF-tier certificate reads at most this fraction of the searched part (0: never).
    pub tier_scan: f32,
    /// HNSW M.
    pub max_connections: usize,
    /// HNSW ef at construction.
    pub ef_construction: usize,
    /// HNSW ef at search.
    pub ef_search: usize,
    /// Vector storage of the USearch index or the graph (`nai_backend = "usearch" | "graph"`).
    pub storage: NaiStorage,
}

impl Default for NaiSection {
    fn default() -> Self {
        let (c, h) = (NaiConfig::default(), HnswParams::default());
        Self {
            segment_cap: c.segment_cap,
            initial_fetch: c.initial_fetch,
            over_fetch: c.over_fetch,
            max_fetch: c.max_fetch,
            exact_fallback: c.exact_fallback,
            nearest_exact_fallback: c.nearest_exact_fallback,
            scan_ratio: c.scan_ratio,
            tier_scan: c.tier_scan,
            max_connections: h.max_connections,
            ef_construction: h.ef_construction,
            ef_search: h.ef_search,
            storage: NaiStorage::default(),
        }
    }
}

impl NaiSection {
    fn hnsw(&self) -> HnswParams {
        HnswParams {
            max_connections: self.max_connections,
            ef_construction: self.ef_construction,
            ef_search: self.ef_search,
            ..HnswParams::default()
        }
    }

    /// The NAI configuration.
    pub fn config(&self) -> NaiConfig {
        NaiConfig {
            segment_cap: self.segment_cap,
            initial_fetch: self.initial_fetch,
            over_fetch: self.over_fetch,
            max_fetch: self.max_fetch,
            exact_fallback: self.exact_fallback,
            nearest_exact_fallback: self.nearest_exact_fallback,
            scan_ratio: self.scan_ratio,
            tier_scan: self.tier_scan,
            hnsw: self.hnsw(),
            usearch: self.usearch(),
            graph_storage: self.storage.storage(),
            ..NaiConfig::default()
        }
    }

    fn usearch(&self) -> UsearchParams {
        UsearchParams {
            connectivity: self.max_connections,
            expansion_add: self.ef_construction,
            expansion_search: self.ef_search,
            storage: self.storage.storage(),
            ..UsearchParams::default()
        }
    }

    /// The trained-encoder NAI's configuration (mixed codes, synchronous rounds).
    pub fn trained(&self) -> TrainedConfig {
        TrainedConfig {
            mix: Some(0.05),
            synchronous: true,
            initial_fetch: self.initial_fetch,
            over_fetch: self.over_fetch,
            max_fetch: self.max_fetch,
            exact_fallback: self.exact_fallback,
            tier_scan: self.tier_scan,
            ..TrainedConfig::default()
        }
    }
}

/// `[planes.nga]`: the NGA's parameters (`xmmm_planes::NgaConfig`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NgaSection {
    /// The attention gate.
    pub gate: GateKind,
    /// β of the sigmoid gate, per unit of cosine.
    pub sharpness: f32,
    /// T of the softmax gate.
    pub temperature: f32,
    /// ε, the sink's weight (sigmoid and softmax gates).
    pub sink: f32,
    /// Rows per rayon task.
    pub chunk_rows: usize,
}

impl Default for NgaSection {
    fn default() -> Self {
        let c = NgaConfig::default();
        let (sharpness, sink) = match c.gate {
            Gate::Sigmoid { sharpness, sink } => (sharpness, sink),
            _ => (500.0, 1e-4),
        };
        Self {
            gate: GateKind::Sigmoid,
            sharpness,
            temperature: 0.05,
            sink,
            chunk_rows: c.chunk_rows,
        }
    }
}

impl NgaSection {
    /// The NGA configuration.
    pub fn config(&self) -> NgaConfig {
        let gate = match self.gate {
            GateKind::Threshold => Gate::Threshold,
            GateKind::Sigmoid => Gate::Sigmoid {
                sharpness: self.sharpness,
                sink: self.sink,
            },
            GateKind::Softmax => Gate::Softmax {
                temperature: self.temperature,
                sink: self.sink,
            },
        };
        NgaConfig {
            gate,
            chunk_rows: self.chunk_rows,
            ..NgaConfig::default()
        }
    }
}

/// `[planes.smatch]`: the S-match index's parameters (`xmmm_planes::SMatchConfig`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SMatchSection {
    /// A new key joins the nearest cone whose axis is within this angle (radians).
    pub radius: f32,
    /// At most this many cones.
    pub max_cones: usize,
}

impl Default for SMatchSection {
    fn default() -> Self {
        let c = SMatchConfig::default();
        Self {
            radius: c.radius,
            max_cones: c.max_clusters,
        }
    }
}

impl SMatchSection {
    /// The S-match index configuration.
    pub fn config(&self) -> SMatchConfig {
        SMatchConfig {
            radius: self.radius,
            max_clusters: self.max_cones,
        }
    }
}

/// `[planes.nta]`: the NTA's parameters (`xmmm_planes::NtaConfig`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NtaSection {
    /// K: threads (ANN queries) per call.
    pub threads: usize,
    /// m: results per thread.
    pub per_thread: usize,
    /// Candidates returned (0: the Threading Cache depth).
    pub keep: usize,
    /// τ of the recency term, cycles.
    pub recency_cycles: f32,
    /// Associations searched exactly before they are indexed.
    pub segment_cap: usize,
    /// The index backend.
    pub backend: NtaBackend,
    /// ef at search of the NTA's own index (either backend; M and ef_construction from
    /// `[planes.nai]`).
    pub ef_search: usize,
    /// USearch vector storage of the NTA's own index.
    pub storage: NtaStorage,
}

impl Default for NtaSection {
    fn default() -> Self {
        let c = NtaConfig::default();
        Self {
            threads: c.threads,
            per_thread: c.per_thread,
            keep: c.keep,
            recency_cycles: c.recency_cycles,
            segment_cap: c.segment_cap,
            backend: NtaBackend::default(),
            ef_search: c.hnsw.ef_search,
            storage: NtaStorage::default(),
        }
    }
}

/// The `[planes]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanesSection {
    /// Candidate retrieval.
    pub retrieval: RetrievalArm,
    /// The NAI's backend.
    pub nai_backend: NaiBackend,
    /// Gut feel.
    pub gut_feel: GutFeelArm,
    /// Threading.
    pub threading: ThreadingArm,
    /// NAI parameters.
    pub nai: NaiSection,
    /// NGA parameters.
    pub nga: NgaSection,
    /// S-match index parameters.
    pub smatch: SMatchSection,
    /// NTA parameters.
    pub nta: NtaSection,
}

impl PlanesSection {
    /// Check the numeric parameters; on failure, the offending key (as in the file, e.g.
    /// `nta.threads`) and what is wrong.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let positive = |key: &str, v: usize| {
            if v == 0 {
                Err((key.to_string(), format!("`planes.{key}` must be at least 1")))
            } else {
                Ok(())
            }
        };
        let pos_f = |key: &str, v: f32| {
            if !(v.is_finite() && v > 0.0) {
                Err((key.to_string(), format!("`planes.{key}` = {v} must be finite and > 0")))
            } else {
                Ok(())
            }
        };
        positive("nai.segment_cap", self.nai.segment_cap)?;
        positive("nai.initial_fetch", self.nai.initial_fetch)?;
        positive("nai.over_fetch", self.nai.over_fetch)?;
        positive("nai.max_fetch", self.nai.max_fetch)?;
        positive("nai.max_connections", self.nai.max_connections)?;
        positive("nai.ef_construction", self.nai.ef_construction)?;
        positive("nai.ef_search", self.nai.ef_search)?;
        if !(self.nai.tier_scan.is_finite() && (0.0..=1.0).contains(&self.nai.tier_scan)) {
            return Err((
                "nai.tier_scan".into(),
                format!("`planes.nai.tier_scan` = {} must be in [0, 1]", self.nai.tier_scan),
            ));
        }
        pos_f("nga.sharpness", self.nga.sharpness)?;
        pos_f("nga.temperature", self.nga.temperature)?;
        if !(self.nga.sink.is_finite() && self.nga.sink >= 0.0) {
            return Err((
                "nga.sink".into(),
                format!("`planes.nga.sink` = {} must be finite and ≥ 0", self.nga.sink),
            ));
        }
        positive("nga.chunk_rows", self.nga.chunk_rows)?;
        if self.gut_feel == GutFeelArm::NgaDevice && self.nga.gate == GateKind::Softmax {
            return Err((
                "nga.gate".into(),
                "`planes.nga.gate` = \"softmax\" is not allowed with `gut_feel = \"nga-device\"`; expected \"threshold\" or \"sigmoid\"".into(),
            ));
        }
        if !(self.smatch.radius.is_finite() && self.smatch.radius > 0.0 && self.smatch.radius <= std::f32::consts::PI) {
            return Err((
                "smatch.radius".into(),
                format!(
                    "`planes.smatch.radius` = {} must be in (0, π] radians",
                    self.smatch.radius
                ),
            ));
        }
        positive("smatch.max_cones", self.smatch.max_cones)?;
        positive("nta.threads", self.nta.threads)?;
        positive("nta.per_thread", self.nta.per_thread)?;
        pos_f("nta.recency_cycles", self.nta.recency_cycles)?;
        positive("nta.segment_cap", self.nta.segment_cap)?;
        positive("nta.ef_search", self.nta.ef_search)?;
        Ok(())
    }

    /// The NTA configuration.
    pub fn nta_config(&self) -> NtaConfig {
        NtaConfig {
            threads: self.nta.threads,
            per_thread: self.nta.per_thread,
            keep: self.nta.keep,
            recency_cycles: self.nta.recency_cycles,
            segment_cap: self.nta.segment_cap,
            hnsw: HnswParams {
                ef_search: self.nta.ef_search,
                ..self.nai.hnsw()
            },
            usearch: UsearchParams {
                expansion_search: self.nta.ef_search,
                storage: match self.nta.storage {
                    NtaStorage::F16 => Storage::F16,
                    NtaStorage::F32 => Storage::F32,
                },
                ..self.nai.usearch()
            },
        }
    }

    /// A short description, e.g. `retrieval=nai(hnsw) gut_feel=nga threading=serial`.
    pub fn describe(&self) -> String {
        let retrieval = match self.retrieval {
            RetrievalArm::Serial => "serial".to_string(),
            RetrievalArm::Nai => format!("nai({})", self.nai_backend.as_str()),
        };
        format!(
            "retrieval={retrieval} gut_feel={} threading={}",
            self.gut_feel.as_str(),
            self.threading.as_str()
        )
    }
}

/// The planes of one agent, as `[planes]` says (`None` for each serial seam).
pub fn build_planes(section: &PlanesSection) -> Planes {
    let retrieval = match section.retrieval {
        RetrievalArm::Serial => None,
        RetrievalArm::Nai => Some(match section.nai_backend {
            NaiBackend::Hnsw => Box::new(Nai::hnsw(section.nai.config())) as Box<dyn CandidateRetrieval + Send>,
            NaiBackend::Flat => Box::new(Nai::flat(section.nai.config())),
            NaiBackend::Graph => Box::new(Nai::graph(section.nai.config())),
            NaiBackend::Usearch => Box::new(Nai::usearch(section.nai.config())),
            NaiBackend::Trained => Box::new(TrainedNai::new(
                section.nai.trained(),
                UsearchIndex::factory(section.nai.usearch()),
            )),
        }),
    };
    let gut_feel = match section.gut_feel {
        GutFeelArm::Serial => None,
        GutFeelArm::Nga => Some(Box::new(Nga::new(section.nga.config())) as Box<dyn GutFeel + Send>),
        // `validate` refused the softmax gate here; a device that fails to open falls back to
        // the CPU kernel, which computes the same form.
        GutFeelArm::NgaDevice => Some(match NgaDevice::best_available(section.nga.config()) {
            Ok(nga) => Box::new(nga) as Box<dyn GutFeel + Send>,
            Err(_) => Box::new(Nga::new(section.nga.config())),
        }),
        GutFeelArm::SMatchIndex => Some(Box::new(SMatchIndex::new(section.smatch.config())) as Box<dyn GutFeel + Send>),
    };
    let threading = match section.threading {
        ThreadingArm::Serial => None,
        ThreadingArm::Nta => Some(match section.nta.backend {
            NtaBackend::Hnsw => Box::new(Nta::hnsw(section.nta_config())) as Box<dyn Threading + Send>,
            NtaBackend::Usearch => Box::new(Nta::usearch(section.nta_config())),
            NtaBackend::Flat => Box::new(Nta::flat(section.nta_config())),
            NtaBackend::Graph => Box::new(Nta::graph(section.nta_config())),
        }),
    };
    Planes {
        retrieval,
        gut_feel,
        threading,
    }
}
