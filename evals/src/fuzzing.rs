//! Fuzz target bodies, shared by the `cargo fuzz` targets in `fuzz/` and by the bounded
//! test-sized run in `evals/tests/fuzz.rs`.
//!
//! Each function takes arbitrary bytes and must return without panicking, whatever the input:
//! the loaders they drive promise a typed error for every bad input. A target also checks the
//! loader's own promises where it can (a checkpoint that decodes re-encodes to a file that
//! decodes to the same agent state), so a silent corruption is a crash too.
//!
//! | target | drives |
//! |---|---|
//! | [`checkpoint_bytes`] | [`checkpoint::decode`] on the raw bytes (header, lengths, checksum) |
//! | [`checkpoint_framed`] | the same behind a valid header and checksum, so mutations reach the JSON and column parsers and [`checkpoint::Checkpoint::into_agent`] |
//! | [`scenario_text`] | [`Scenario::from_toml_str`] and [`Scenario::resolve`] (layout, body plan, parameters, tutor) |
//! | [`params_text`] | [`Params::from_toml_str`] |
//! | [`triple_lines`] | the seeding triple-file parser ([`xmmm_seeding::triple::read_triples`]) and the lexical grounding of every triple it accepts |

use std::path::Path;
use std::sync::OnceLock;

use xmmm_core::Params;
use xmmm_core::world::PerceptSpec;
use xmmm_seeding::ground::{Grounder, Matcher};
use xmmm_seeding::triple::{check_text, read_triples};
use xmmm_sim::WorldKind;

use crate::checkpoint;
use crate::scenario::Scenario;

/// Decode arbitrary bytes as a checkpoint file.
pub fn checkpoint_bytes(data: &[u8]) {
    if let Ok(ck) = checkpoint::decode(data, Path::new("fuzz.ckpt")) {
        let _ = ck.into_agent();
    }
}

/// Split `data` into a readable and a binary part at the offset its first four bytes give
/// (little-endian; see [`framed_input`]), frame them with a valid header and checksum, and
/// decode the result.
pub fn checkpoint_framed(data: &[u8]) {
    if data.len() < 4 {
        return;
    }
    let at = (u32::from_le_bytes([data[0], data[1], data[2], data[3]]) as usize).min(data.len() - 4);
    let (json, bin) = data[4..].split_at(at);
    let file = checkpoint::frame(json, bin);
    if let Ok(ck) = checkpoint::decode(&file, Path::new("fuzz.ckpt")) {
        let state = ck.state.clone();
        if let Ok(agent) = ck.into_agent() {
            assert_eq!(
                agent.state(),
                &state,
                "a decoded checkpoint must build the agent it describes"
            );
        }
    }
}

/// The [`checkpoint_framed`] input that frames the checkpoint file `file` (a seed for the
/// fuzzer): its readable part's length, then both parts without the header.
pub fn framed_input(file: &[u8]) -> Vec<u8> {
    let payload = file.get(checkpoint::HEADER_LEN..).unwrap_or_default();
    let json_len = file
        .get(16..24)
        .map_or(0, |b| u64::from_le_bytes(b.try_into().expect("eight bytes")) as usize)
        .min(payload.len());
    let mut out = (json_len as u32).to_le_bytes().to_vec();
    out.extend_from_slice(payload);
    out
}

/// Parse arbitrary bytes as a scenario file and resolve it.
pub fn scenario_text(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text, "fuzz.toml") {
        let _ = s.resolve("fuzz.toml");
    }
}

/// Parse arbitrary bytes as a parameter table.
pub fn params_text(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = Params::from_toml_str(text, "fuzz.toml") {
        // What parses must survive its own round trip.
        let again = toml::to_string(&p).expect("parameters serialise");
        assert_eq!(Params::from_toml_str(&again, "again.toml").ok(), Some(p));
    }
}

/// Troopy's channels and drive names, built once (a world is too slow to build per input).
fn troopy() -> &'static (PerceptSpec, Vec<String>) {
    static WORLD: OnceLock<(PerceptSpec, Vec<String>)> = OnceLock::new();
    WORLD.get_or_init(|| {
        let agent = crate::seed::world_agent(WorldKind::Troopy).expect("the default Troopy world builds");
        (agent.percept_spec().clone(), agent.drive_names().to_vec())
    })
}

/// Parse arbitrary bytes as a JSON-lines triple file against Troopy's channels, then ground
/// every accepted triple with the lexical matcher. Checks the parser's promises: every line
/// is accounted for exactly once (accepted, rejected with its line number, or skipped), and
/// nothing it accepts carries a control character or an unknown percept.
pub fn triple_lines(data: &[u8]) {
    let (spec, drives) = troopy();
    let got = read_triples(data, Some(spec)).expect("reading from memory cannot fail");
    let newlines = data.iter().filter(|&&b| b == b'\n').count();
    let lines = newlines + usize::from(!data.is_empty() && !data.ends_with(b"\n"));
    let mut seen: Vec<usize> = got
        .triples
        .iter()
        .map(|t| t.0)
        .chain(got.rejected.iter().map(|r| r.line))
        .collect();
    seen.sort_unstable();
    let distinct = seen.len();
    seen.dedup();
    assert_eq!(distinct, seen.len(), "a line reported twice");
    assert_eq!(
        seen.len() + got.skipped,
        lines,
        "every line is accepted, rejected or skipped, once"
    );
    assert!(seen.last().is_none_or(|&l| l <= lines), "a report past the last line");
    let mut grounder = Grounder::new("troopy", spec, drives, None, Matcher::Lexical);
    for (line, t) in &got.triples {
        for (field, text) in [("context", &t.context), ("action", &t.action), ("outcome", &t.outcome)] {
            assert!(check_text(field, text).is_ok(), "line {line}: accepted a bad {field}");
        }
        assert!(
            t.percepts.iter().all(|p| spec.sensory_index(p).is_some()),
            "line {line}: accepted an unknown percept"
        );
        let _ = grounder.ground(t, "fuzz");
    }
}
