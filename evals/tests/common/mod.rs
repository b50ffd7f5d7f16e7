//! Helpers shared by the evals integration tests: temporary directories and short scenarios.

#![allow(dead_code)]

use std::path::PathBuf;

use xmmm_evals::Scenario;
use xmmm_evals::experiments::{Config, Report, Size, find};

/// A fresh, empty temporary directory unique to `name` (removed first if it exists).
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("xmmm-evals-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// The default scenario shortened to `cycles`, with seed `seed` and the given compression.
pub fn short(cycles: u64, seed: u64, compress: bool) -> Scenario {
    let mut s = Scenario::default_scenario().expect("default scenario parses");
    s.cycles = cycles;
    s.seed = seed;
    s.trace.compress = compress;
    s
}

/// Run experiment `name` at reduced size (`Size::Quick`) over `seeds` seeds, writing into a
/// temporary directory, and check its outputs: summary.json/csv, criteria.csv, one JSON per
/// seed, plots that exist, criteria and metrics. Prints the rendered report.
pub fn quick_experiment(name: &str, seeds: usize) -> Report {
    let info = find(name).unwrap_or_else(|| panic!("{name} is registered"));
    assert!(info.implemented(), "{name} is implemented");
    let dir = temp_dir(&format!("experiment-{name}"));
    let mut config = Config::new(seeds, Size::Quick);
    config.out = Some(dir.clone());
    let report = info.execute(&config).unwrap_or_else(|e| panic!("{name} runs: {e}"));
    for f in ["summary.json", "summary.csv", "criteria.csv"] {
        assert!(dir.join(f).is_file(), "{name} wrote {f}");
    }
    assert_eq!(
        std::fs::read_dir(dir.join("seeds")).map(|d| d.count()).unwrap_or(0),
        seeds,
        "{name}: one JSON per seed"
    );
    assert!(!report.plots.is_empty(), "{name} drew plots");
    for p in &report.plots {
        assert!(dir.join(p).is_file(), "{name}: {p} exists");
    }
    assert!(!report.criteria.is_empty(), "{name} has criteria");
    assert!(
        !report.metrics.is_empty() && report.metrics.iter().all(|m| m.n > 0),
        "{name}: metrics"
    );
    let _ = std::fs::remove_dir_all(&dir);
    println!("{}", xmmm_evals::experiments::render(&report));
    report
}

/// Assert each criterion's verdict (by position) and that `passed` follows from them.
pub fn pin(report: &Report, verdicts: &[bool]) {
    let got: Vec<bool> = report.criteria.iter().map(|c| c.held).collect();
    assert_eq!(
        got,
        verdicts,
        "{}: verdicts changed — update the pins and docs/experiments.md\n{}",
        report.experiment,
        xmmm_evals::experiments::render(report)
    );
    assert_eq!(report.passed, verdicts.iter().all(|v| *v));
}

/// One HTTP/1.1 request read from a loopback test server's connection: the request path and
/// the body (`Content-Length` bytes). `None` when the connection ends before the body does.
pub fn read_request(stream: &std::net::TcpStream) -> Option<(String, Vec<u8>)> {
    use std::io::{BufRead, BufReader, Read};
    let mut reader = BufReader::new(stream.try_clone().ok()?);
    let (mut len, mut line, mut path) = (0usize, String::new(), None);
    loop {
        line.clear();
        if reader.read_line(&mut line).ok()? == 0 {
            break;
        }
        if path.is_none() {
            path = Some(line.split_whitespace().nth(1).unwrap_or("").to_string());
        }
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if let Some(v) = l.to_ascii_lowercase().strip_prefix("content-length:") {
            len = v.trim().parse().unwrap_or(0);
        }
    }
    let mut body = vec![0u8; len];
    reader.read_exact(&mut body).ok()?;
    Some((path.unwrap_or_default(), body))
}

/// Write a JSON response with `status` and close the exchange (`Connection: close`).
pub fn write_response(mut stream: &std::net::TcpStream, status: u16, body: &str) {
    use std::io::Write;
    let reason = if status == 200 { "OK" } else { "Error" };
    let _ = write!(
        stream,
        "HTTP/1.1 {status} {reason}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = stream.flush();
}

/// An OpenAI chat-completions response whose assistant message is `content`.
pub fn chat_completion(content: &str, finish_reason: &str) -> String {
    serde_json::json!({
        "id": "cmpl-1", "object": "chat.completion", "model": "test",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": finish_reason}]
    })
    .to_string()
}
