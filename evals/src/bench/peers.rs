//! Peers for the retrieval benchmark (`--peers`): hnswlib and FAISS (HNSW and flat) through
//! their Python packages, on exactly the vectors, queries and ground truth of our index-level
//! sweep, exported as `.npy`.
//!
//! [`setup`] makes a virtual environment under `~/.cache/xmmm-peers` and installs `hnswlib`,
//! `faiss-cpu` and `numpy` into it with pip (once). The script is `evals/peers/peers.py`,
//! embedded in the binary and written next to the exported data.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::Serialize;

use super::retrieval::AnnRow;
use crate::error::EvalError;

/// The peers' script.
pub const SCRIPT: &str = include_str!("../../peers/peers.py");

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// The virtual environment's directory.
pub fn venv_dir() -> PathBuf {
    let home = std::env::var_os("HOME").map_or_else(|| PathBuf::from("."), PathBuf::from);
    home.join(".cache").join("xmmm-peers")
}

/// Make the environment and install the peers if they are not importable yet; returns its
/// Python.
pub fn setup() -> Result<PathBuf, EvalError> {
    let dir = venv_dir();
    let py = dir.join("bin").join("python");
    let importable = |py: &Path| {
        Command::new(py)
            .args(["-c", "import hnswlib, faiss, numpy"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if py.exists() && importable(&py) {
        return Ok(py);
    }
    let fail = |what: &str| EvalError::Protocol(format!("peers setup: {what}"));
    if !py.exists() {
        let ok = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&dir)
            .status()
            .map_err(io_err(&dir))?
            .success();
        if !ok {
            return Err(fail("python3 -m venv failed"));
        }
    }
    let ok = Command::new(&py)
        .args(["-m", "pip", "install", "-q", "hnswlib", "faiss-cpu", "numpy"])
        .status()
        .map_err(io_err(&py))?
        .success();
    if !ok || !importable(&py) {
        return Err(fail("pip install hnswlib faiss-cpu numpy failed"));
    }
    Ok(py)
}

fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    // Magic (6) + version (2) + length (2) + dict + '\n', padded to a multiple of 64.
    let total = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat(total.next_multiple_of(64) - total));
    dict.push('\n');
    let mut h = b"\x93NUMPY\x01\x00".to_vec();
    h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h
}

/// Write rows of f32 as an `n × d` `.npy` file.
pub fn write_npy_f32(path: &Path, rows: &[Vec<f32>]) -> Result<(), EvalError> {
    let d = rows.first().map_or(0, Vec::len);
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io_err(path))?);
    f.write_all(&npy_header("<f4", &format!("({}, {d})", rows.len())))
        .map_err(io_err(path))?;
    for r in rows {
        for v in r {
            f.write_all(&v.to_le_bytes()).map_err(io_err(path))?;
        }
    }
    f.flush().map_err(io_err(path))
}

/// Write rows of i64 as an `n × d` `.npy` file (or a vector when `d` is None).
pub fn write_npy_i64(path: &Path, rows: &[Vec<i64>], vector: bool) -> Result<(), EvalError> {
    let d = rows.first().map_or(0, Vec::len);
    let shape = if vector {
        format!("({},)", rows.len())
    } else {
        format!("({}, {d})", rows.len())
    };
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io_err(path))?);
    f.write_all(&npy_header("<i8", &shape)).map_err(io_err(path))?;
    for r in rows {
        for v in r {
            f.write_all(&v.to_le_bytes()).map_err(io_err(path))?;
        }
    }
    f.flush().map_err(io_err(path))
}

/// Export one sweep's data into `dir` and run the peers on it.
#[allow(clippy::too_many_arguments)]
pub fn run_peers(
    python: &Path,
    dir: &Path,
    base: &[Vec<f32>],
    queries: &[Vec<f32>],
    truth: &[Vec<(u32, f32)>],
    probes: &[u32],
    efs: &[usize],
    m: usize,
    ef_construction: usize,
) -> Result<Vec<AnnRow>, EvalError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    write_npy_f32(&dir.join("base.npy"), base)?;
    write_npy_f32(&dir.join("queries.npy"), queries)?;
    let pad = |t: &Vec<(u32, f32)>| -> Vec<(u32, f32)> {
        let mut t = t.clone();
        let last = t.last().copied().unwrap_or((0, 0.0));
        t.resize(10, (u32::MAX, last.1));
        t
    };
    let ids: Vec<Vec<i64>> = truth
        .iter()
        .map(|t| {
            pad(t)
                .iter()
                .map(|e| if e.0 == u32::MAX { -1 } else { i64::from(e.0) })
                .collect()
        })
        .collect();
    let sims: Vec<Vec<f32>> = truth.iter().map(|t| pad(t).iter().map(|e| e.1).collect()).collect();
    write_npy_i64(&dir.join("truth_ids.npy"), &ids, false)?;
    write_npy_f32(&dir.join("truth_sims.npy"), &sims)?;
    let p: Vec<Vec<i64>> = probes.iter().map(|&j| vec![i64::from(j)]).collect();
    write_npy_i64(&dir.join("probes.npy"), &p, true)?;
    let script = dir.join("peers.py");
    std::fs::write(&script, SCRIPT).map_err(io_err(&script))?;
    let efs: Vec<String> = efs.iter().map(usize::to_string).collect();
    let status = Command::new(python)
        .arg(&script)
        .arg(dir)
        .arg(efs.join(","))
        .arg(m.to_string())
        .arg(ef_construction.to_string())
        .status()
        .map_err(io_err(&script))?;
    if !status.success() {
        return Err(EvalError::Protocol(format!("peers script failed: {status}")));
    }
    let out = dir.join("peers.json");
    let text = std::fs::read_to_string(&out).map_err(io_err(&out))?;
    serde_json::from_str(&text).map_err(|e| EvalError::Protocol(format!("{}: {e}", out.display())))
}

/// Our latency against a peer's at equal recall.
#[derive(Debug, Clone, Serialize)]
pub struct PeerRatio {
    /// Points indexed.
    pub size: usize,
    /// Our library (one of [`super::retrieval::OUR_LIBS`]).
    pub ours: String,
    /// The peer.
    pub peer: String,
    /// Recall@10 reached (at least).
    pub recall: f64,
    /// Our fastest p50 µs reaching it (None: never reached).
    pub ours_p50_us: Option<f64>,
    /// The peer's fastest p50 µs reaching it.
    pub peer_p50_us: Option<f64>,
    /// ours / peer.
    pub ratio: Option<f64>,
}

/// For each size, peer and target recall: the fastest p50 of each side whose recall reaches
/// the target, and their ratio.
pub fn ratios(ann: &[AnnRow], targets: &[f64]) -> Vec<PeerRatio> {
    let fastest = |size: usize, lib: &str, r: f64| {
        ann.iter()
            .filter(|a| a.size == size && a.lib == lib && a.recall10 >= r)
            .map(|a| a.p50_us)
            .min_by(f64::total_cmp)
    };
    let mut sizes: Vec<usize> = ann.iter().map(|a| a.size).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let mut out = Vec::new();
    for &s in &sizes {
        let mut peers: Vec<String> = ann
            .iter()
            .filter(|a| a.size == s && !a.lib.starts_with("xmmm "))
            .map(|a| a.lib.clone())
            .collect();
        peers.dedup();
        for ours in super::retrieval::OUR_LIBS {
            if !ann.iter().any(|a| a.size == s && a.lib == ours) {
                continue;
            }
            for p in &peers {
                for &r in targets {
                    let (o, q) = (fastest(s, ours, r), fastest(s, p, r));
                    out.push(PeerRatio {
                        size: s,
                        ours: ours.to_string(),
                        peer: p.clone(),
                        recall: r,
                        ours_p50_us: o,
                        peer_p50_us: q,
                        ratio: o.zip(q).map(|(a, b)| a / b),
                    });
                }
            }
        }
    }
    out
}
