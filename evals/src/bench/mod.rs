//! Benchmarks: `xmmm bench retrieval`, `xmmm bench loop` and `xmmm scale` (issue 6).
//!
//! | module | what |
//! |---|---|
//! | [`data`] | databases from recorded agent experience plus a generator fitted to it; intrinsic dimension |
//! | [`stats`] | percentiles, recall@k and decision agreement (tie-aware), growth exponents |
//! | [`machine`] | resident memory and a streaming-read memory-bandwidth kernel |
//! | [`retrieval`] | per size × arm: latency, QPS, recall, certificates, agreement, build and insert rates, bytes |
//! | [`peers`] | hnswlib and FAISS through Python on the same vectors (`--peers`) |
//! | [`cycle`] | the full logic-loop cycle against \|A\| for the serial and the hybrid agent |
//! | [`scale`] | one agent growing to many associations in the simulator |
//! | [`report`] | CSV, JSON, markdown and log-log PNG plots |
//! | [`cli`] | arguments and the files each command writes |
//!
//! Speed figures are reported, never asserted: the tests check the tables' shape and that the
//! quality measures are computed correctly.

pub mod cli;
pub mod cycle;
pub mod data;
pub mod machine;
pub mod peers;
pub mod report;
pub mod retrieval;
pub mod scale;
pub mod stats;

/// Which retrieval arms exist in this build, by name, and the arms the issue asks for that do
/// not (reported as "not available", never faked). The NGA and the NTA are not retrieval
/// arms: each has its own table (`RetrievalReport::gut_feel`: GF error and sign agreement
/// against the serial sum; `RetrievalReport::threading`: latency and associations scored per
/// second against the serial step).
pub fn arm_availability() -> (Vec<&'static str>, Vec<(&'static str, &'static str)>) {
    let have = vec![
        "serial",
        "exact-scan",
        "nai-flat",
        "nai-hnsw",
        "nai-graph",
        "nai-graph-i8-m8",
        "nai-usearch",
        "nai-usearch-f32",
        "nai-usearch-i8-m8",
        "nai-trained",
    ];
    (have, Vec::new())
}
