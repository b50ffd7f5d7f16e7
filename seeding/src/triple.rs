//! (context, action, outcome) triples: the FMSI's interchange format (S4 Plane 4), their
//! validation, and the JSON-lines file source.
//!
//! One triple per line:
//!
//! ```json
//! {"context": "hungry, brown seen ahead", "action": "move toward it", "outcome": "hunger relieved", "confidence": 0.8}
//! ```
//!
//! Optional fields: `valence` in [−1, 1] (the FM's affect; estimated from the outcome text
//! when absent), `percepts` (channel names the context refers to explicitly; each must be a
//! channel of the world). Unknown fields, empty or over-long texts, control characters and
//! out-of-range numbers are rejected per line; nothing of a rejected line is kept.

use std::io::BufRead;
use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::Value;
use xmmm_core::world::PerceptSpec;

use crate::error::{SeedingError, TripleError};

/// Longest accepted text field, in characters.
pub const MAX_TEXT_CHARS: usize = 400;
/// Longest accepted line of a triple file, in bytes.
pub const MAX_LINE_BYTES: usize = 16 * 1024;
/// Most explicit percepts a triple may name.
pub const MAX_PERCEPTS: usize = 16;

/// One (context, action, predicted outcome) triple (S4 Plane 4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Triple {
    /// The situation, in words.
    pub context: String,
    /// What to do, in words.
    pub action: String,
    /// What doing it leads to, in words.
    pub outcome: String,
    /// The source's confidence in [0, 1].
    pub confidence: f32,
    /// The outcome's valence in [−1, 1] (positive = relief), when the source gave one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valence: Option<f32>,
    /// Channel names the context refers to explicitly.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub percepts: Vec<String>,
}

const FIELDS: [&str; 6] = ["context", "action", "outcome", "confidence", "valence", "percepts"];

fn text(obj: &serde_json::Map<String, Value>, field: &'static str) -> Result<String, TripleError> {
    let s = obj
        .get(field)
        .and_then(Value::as_str)
        .ok_or(TripleError::MissingField { field })?;
    check_text(field, s)?;
    Ok(s.trim().to_string())
}

/// Check a text field: not empty, not too long, no control characters.
pub fn check_text(field: &'static str, s: &str) -> Result<(), TripleError> {
    if s.trim().is_empty() {
        return Err(TripleError::Empty { field });
    }
    let len = s.chars().count();
    if len > MAX_TEXT_CHARS {
        return Err(TripleError::TooLong {
            field,
            len,
            max: MAX_TEXT_CHARS,
        });
    }
    if let Some((at, c)) = s.chars().enumerate().find(|(_, c)| c.is_control()) {
        return Err(TripleError::ControlCharacter {
            field,
            code: c as u32,
            at,
        });
    }
    Ok(())
}

fn number(
    obj: &serde_json::Map<String, Value>,
    field: &'static str,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<Option<f32>, TripleError> {
    match obj.get(field) {
        None | Some(Value::Null) => Ok(None),
        Some(v) => {
            let x = v.as_f64().ok_or(TripleError::MissingField { field })?;
            if !(lo..=hi).contains(&x) {
                return Err(TripleError::OutOfRange {
                    field,
                    value: x,
                    allowed,
                });
            }
            Ok(Some(x as f32))
        }
    }
}

impl Triple {
    /// Parse and validate one JSON object; `spec` (when given) checks explicit percepts.
    pub fn from_value(v: &Value, spec: Option<&PerceptSpec>) -> Result<Self, TripleError> {
        let obj = v.as_object().ok_or(TripleError::MissingField { field: "context" })?;
        if let Some(k) = obj.keys().find(|k| !FIELDS.contains(&k.as_str())) {
            return Err(TripleError::UnknownField(k.clone()));
        }
        let context = text(obj, "context")?;
        let action = text(obj, "action")?;
        let outcome = text(obj, "outcome")?;
        let confidence =
            number(obj, "confidence", 0.0, 1.0, "[0, 1]")?.ok_or(TripleError::MissingField { field: "confidence" })?;
        let valence = number(obj, "valence", -1.0, 1.0, "[-1, 1]")?;
        let mut percepts = Vec::new();
        if let Some(p) = obj.get("percepts") {
            let arr = p.as_array().ok_or(TripleError::MissingField { field: "percepts" })?;
            if arr.len() > MAX_PERCEPTS {
                return Err(TripleError::OutOfRange {
                    field: "percepts",
                    value: arr.len() as f64,
                    allowed: "at most 16 names",
                });
            }
            for name in arr {
                let name = name.as_str().ok_or(TripleError::MissingField { field: "percepts" })?;
                check_text("percepts", name)?;
                if let Some(spec) = spec
                    && spec.sensory_index(name).is_none()
                {
                    return Err(TripleError::UnknownPercept(name.to_string()));
                }
                percepts.push(name.to_string());
            }
        }
        Ok(Self {
            context,
            action,
            outcome,
            confidence,
            valence,
            percepts,
        })
    }

    /// Parse one line of a triple file.
    pub fn parse_line(line: &str, spec: Option<&PerceptSpec>) -> Result<Self, TripleError> {
        if line.len() > MAX_LINE_BYTES {
            return Err(TripleError::LineTooLong {
                len: line.len(),
                max: MAX_LINE_BYTES,
            });
        }
        let v: Value = serde_json::from_str(line).map_err(|e| TripleError::InvalidJson(e.to_string()))?;
        Self::from_value(&v, spec)
    }
}

/// A rejected line of a triple file.
#[derive(Clone, Debug, PartialEq)]
pub struct LineReport {
    /// 1-based line number.
    pub line: usize,
    /// Why it was rejected.
    pub error: TripleError,
}

/// What a triple file held.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FileTriples {
    /// Accepted triples with their 1-based line numbers.
    pub triples: Vec<(usize, Triple)>,
    /// Rejected lines.
    pub rejected: Vec<LineReport>,
    /// Blank and `#` comment lines skipped.
    pub skipped: usize,
}

/// Read a triple file line by line. A bad line is reported and skipped; only an unreadable file
/// is an error. Lines that are not UTF-8 are reported as invalid JSON.
pub fn read_triple_file(path: &Path, spec: Option<&PerceptSpec>) -> Result<FileTriples, SeedingError> {
    let file = std::fs::File::open(path).map_err(|source| SeedingError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    read_triples(std::io::BufReader::new(file), spec).map_err(|source| SeedingError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// [`read_triple_file`] over any reader.
pub fn read_triples(mut reader: impl BufRead, spec: Option<&PerceptSpec>) -> std::io::Result<FileTriples> {
    let mut out = FileTriples::default();
    let mut buf = Vec::new();
    let mut line = 0;
    loop {
        buf.clear();
        // Bounded read: a line longer than the limit is consumed and reported, never held whole.
        let mut len = 0usize;
        let mut over = false;
        loop {
            let chunk = reader.fill_buf()?;
            if chunk.is_empty() {
                break;
            }
            let (take, done) = match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (chunk.len(), false),
            };
            len += take;
            if !over && buf.len() + take <= MAX_LINE_BYTES + 1 {
                buf.extend_from_slice(&chunk[..take]);
            } else {
                over = true;
            }
            reader.consume(take);
            if done {
                break;
            }
        }
        if len == 0 {
            break;
        }
        line += 1;
        if over {
            out.rejected.push(LineReport {
                line,
                error: TripleError::LineTooLong {
                    len,
                    max: MAX_LINE_BYTES,
                },
            });
            continue;
        }
        let Ok(s) = std::str::from_utf8(&buf) else {
            out.rejected.push(LineReport {
                line,
                error: TripleError::InvalidJson("the line is not UTF-8".into()),
            });
            continue;
        };
        let s = s.trim_end_matches(['\n', '\r']);
        if s.trim().is_empty() || s.trim_start().starts_with('#') {
            out.skipped += 1;
            continue;
        }
        match Triple::parse_line(s, spec) {
            Ok(t) => out.triples.push((line, t)),
            Err(error) => out.rejected.push(LineReport { line, error }),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(s: &str) -> Result<Triple, TripleError> {
        Triple::parse_line(s, None)
    }

    #[test]
    fn a_valid_line_parses() {
        let t = one(r#"{"context":"hungry","action":"eat","outcome":"fed","confidence":0.5}"#).unwrap();
        assert_eq!(t.context, "hungry");
        assert_eq!(t.confidence, 0.5);
        assert_eq!(t.valence, None);
    }

    #[test]
    fn each_bad_line_gets_its_reason() {
        assert!(matches!(one("{not json"), Err(TripleError::InvalidJson(_))));
        assert!(matches!(
            one(r#"{"context":"a","action":"b","confidence":0.5}"#),
            Err(TripleError::MissingField { field: "outcome" })
        ));
        assert!(matches!(
            one(r#"{"context":"a","action":"b","outcome":"c","confidence":1.5}"#),
            Err(TripleError::OutOfRange {
                field: "confidence",
                ..
            })
        ));
        assert!(matches!(
            one(r#"{"context":"a\u0007","action":"b","outcome":"c","confidence":0.5}"#),
            Err(TripleError::ControlCharacter { code: 7, .. })
        ));
        assert!(matches!(
            one(r#"{"context":"  ","action":"b","outcome":"c","confidence":0.5}"#),
            Err(TripleError::Empty { field: "context" })
        ));
        assert!(matches!(
            one(r#"{"context":"a","action":"b","outcome":"c","confidence":0.5,"extra":1}"#),
            Err(TripleError::UnknownField(_))
        ));
        let long = "x".repeat(MAX_TEXT_CHARS + 1);
        assert!(matches!(
            one(&format!(
                r#"{{"context":"{long}","action":"b","outcome":"c","confidence":0.5}}"#
            )),
            Err(TripleError::TooLong { field: "context", .. })
        ));
    }

    #[test]
    fn a_huge_line_is_consumed_and_reported() {
        let mut text = format!("{{\"context\":\"{}\"}}\n", "y".repeat(3 * MAX_LINE_BYTES));
        text.push_str(r#"{"context":"a","action":"b","outcome":"c","confidence":0.5}"#);
        text.push('\n');
        let r = read_triples(std::io::Cursor::new(text), None).unwrap();
        assert_eq!(r.triples.len(), 1);
        assert_eq!(r.triples[0].0, 2);
        assert!(matches!(r.rejected[0].error, TripleError::LineTooLong { .. }));
    }
}
