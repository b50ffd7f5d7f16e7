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

use std::path::Path;

use xmmm_core::Params;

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
