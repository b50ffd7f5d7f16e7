//! The machine under the benchmark: resident memory (Linux `/proc/self/statm`), a streaming
//! read kernel for memory bandwidth, and a one-line description of the CPU.

use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

/// Resident set size of this process in bytes (0 where `/proc` is unavailable).
pub fn rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<u64>().ok()))
        .map_or(0, |pages| pages * 4096)
}

/// Total physical memory in bytes (0 where unknown).
pub fn total_memory_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<u64>().ok()))
        })
        .map_or(0, |kb| kb * 1024)
}

/// The CPU model and core count, e.g. "Intel(R) Xeon(R) Processor, 2 cores".
pub fn cpu_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1).map(|m| m.trim().to_string()))
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{model}, {} cores", rayon::current_num_threads())
}

/// Measured read bandwidth.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Bandwidth {
    /// Bytes in the buffer read.
    pub buffer_bytes: u64,
    /// GB/s (10⁹ bytes) with one thread (best of the repeats).
    pub one_thread_gbs: f64,
    /// GB/s on every core (rayon; best of the repeats).
    pub all_cores_gbs: f64,
}

/// Sum with 16 independent accumulators so the loop vectorises and is bound by loads: the
/// read kernel of [`measure_bandwidth`], public so that a scan can be timed against a read of
/// its own rows.
pub fn stream_sum(x: &[f32]) -> f32 {
    let mut acc = [0.0f32; 16];
    let chunks = x.chunks_exact(16);
    let rest: f32 = chunks.remainder().iter().sum();
    for c in chunks {
        for k in 0..16 {
            acc[k] += c[k];
        }
    }
    acc.iter().sum::<f32>() + rest
}

/// Seconds to read `x` once with [`stream_sum`]: on one thread, or split over every core
/// (four chunks a thread, as the scans split).
pub fn time_read(x: &[f32], all_cores: bool) -> f64 {
    let t = Instant::now();
    let sum = if all_cores {
        let parts = rayon::current_num_threads().max(1) * 4;
        x.par_chunks(x.len().div_ceil(parts).max(1))
            .map(stream_sum)
            .sum::<f32>()
    } else {
        stream_sum(x)
    };
    std::hint::black_box(sum);
    t.elapsed().as_secs_f64()
}

/// Measure read bandwidth over a buffer of `bytes` (rounded to whole f32), `repeats` times each.
pub fn measure_bandwidth(bytes: usize, repeats: usize) -> Bandwidth {
    let n = (bytes / 4).max(16);
    let data: Vec<f32> = (0..n).map(|i| (i % 7) as f32).collect();
    let gbs = |s: f64| (n * 4) as f64 / s / 1e9;
    let (mut one, mut all) = (0.0f64, 0.0f64);
    for _ in 0..repeats.max(1) {
        one = one.max(gbs(time_read(&data, false)));
        all = all.max(gbs(time_read(&data, true)));
    }
    Bandwidth {
        buffer_bytes: (n * 4) as u64,
        one_thread_gbs: one,
        all_cores_gbs: all,
    }
}
