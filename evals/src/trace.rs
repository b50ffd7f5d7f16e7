//! The per-cycle trace: one JSON object per line, `trace.jsonl` or zstd-compressed
//! `trace.jsonl.zst`.
//!
//! Each line holds the world's side of the cycle (`pose` and `events` at the end of the
//! cycle) and every field of the agent's [`CycleRecord`] flattened beside them (its stage
//! timings are not serialised: they differ between runs, and the trace must not). A trace is
//! enough to replay a run (`xmmm replay`).

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use xmmm_core::CycleRecord;
use xmmm_sim::{Pose, WorldEvent};

use crate::error::EvalError;
use crate::run::{CycleView, Observer};

/// File name of an uncompressed trace.
pub const TRACE_PLAIN: &str = "trace.jsonl";
/// File name of a compressed trace.
pub const TRACE_ZSTD: &str = "trace.jsonl.zst";

/// One trace line, borrowed for writing.
#[derive(Serialize)]
struct TraceLineRef<'a> {
    pose: Pose,
    events: &'a [WorldEvent],
    #[serde(flatten)]
    record: &'a CycleRecord,
}

/// One trace line, owned, as read back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TraceLine {
    /// The robot's pose at the end of the cycle.
    pub pose: Pose,
    /// What happened in the world this cycle.
    pub events: Vec<WorldEvent>,
    /// What the agent felt and did.
    #[serde(flatten)]
    pub record: CycleRecord,
}

enum Sink {
    Plain(BufWriter<File>),
    Zstd(zstd::Encoder<'static, BufWriter<File>>),
}

/// Writes a trace to a temporary file beside its final name; [`TraceWriter::finish`] renames
/// it into place, and dropping an unfinished writer removes it, so no half-written trace is
/// ever left under the final name.
pub struct TraceWriter {
    sink: Option<Sink>,
    tmp: PathBuf,
    path: PathBuf,
    line: Vec<u8>,
    lines: u64,
}

impl std::fmt::Debug for TraceWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceWriter")
            .field("path", &self.path)
            .field("lines", &self.lines)
            .finish_non_exhaustive()
    }
}

impl TraceWriter {
    /// A writer for `dir/trace.jsonl[.zst]`.
    pub fn create(dir: &Path, compress: bool) -> Result<Self, EvalError> {
        let path = dir.join(if compress { TRACE_ZSTD } else { TRACE_PLAIN });
        let tmp = dir.join(format!(".{}.tmp", if compress { TRACE_ZSTD } else { TRACE_PLAIN }));
        let werr = |source| EvalError::Write {
            path: tmp.clone(),
            source,
        };
        let file = BufWriter::with_capacity(1 << 20, File::create(&tmp).map_err(werr)?);
        let sink = if compress {
            Sink::Zstd(zstd::Encoder::new(file, 3).map_err(|source| EvalError::Write {
                path: tmp.clone(),
                source,
            })?)
        } else {
            Sink::Plain(file)
        };
        Ok(Self {
            sink: Some(sink),
            tmp,
            path,
            line: Vec::with_capacity(4096),
            lines: 0,
        })
    }

    /// The final path of the trace.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Lines written so far.
    pub fn lines(&self) -> u64 {
        self.lines
    }

    /// Append one cycle.
    pub fn write(&mut self, pose: Pose, events: &[WorldEvent], record: &CycleRecord) -> Result<(), EvalError> {
        self.line.clear();
        serde_json::to_writer(&mut self.line, &TraceLineRef { pose, events, record }).map_err(|e| {
            EvalError::Write {
                path: self.tmp.clone(),
                source: std::io::Error::other(e),
            }
        })?;
        self.line.push(b'\n');
        let result = match &mut self.sink {
            Some(Sink::Plain(w)) => w.write_all(&self.line),
            Some(Sink::Zstd(w)) => w.write_all(&self.line),
            None => Ok(()),
        };
        result.map_err(|source| EvalError::Write {
            path: self.tmp.clone(),
            source,
        })?;
        self.lines += 1;
        Ok(())
    }

    /// Flush, close and rename the trace into place; returns its path.
    pub fn finish(mut self) -> Result<PathBuf, EvalError> {
        let werr = |source| EvalError::Write {
            path: self.tmp.clone(),
            source,
        };
        match self.sink.take() {
            Some(Sink::Plain(mut w)) => w.flush().map_err(werr)?,
            Some(Sink::Zstd(w)) => w.finish().map_err(werr)?.flush().map_err(werr)?,
            None => {}
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|source| EvalError::Write {
            path: self.path.clone(),
            source,
        })?;
        Ok(self.path.clone())
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        if self.sink.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl Observer for TraceWriter {
    fn on_cycle(&mut self, view: &CycleView<'_>) -> Result<(), EvalError> {
        self.write(view.step.info.pose, &view.step.info.events, view.record)
    }
}

/// The trace file in a run directory (compressed or not), if there is one.
pub fn find_trace(dir: &Path) -> Option<PathBuf> {
    [TRACE_ZSTD, TRACE_PLAIN]
        .into_iter()
        .map(|n| dir.join(n))
        .find(|p| p.is_file())
}

/// Read a trace line by line (zstd when the name ends in `.zst`), calling `f` on each line;
/// `f` returns `false` to stop early.
pub fn read_trace(path: &Path, mut f: impl FnMut(TraceLine) -> bool) -> Result<u64, EvalError> {
    let file = File::open(path).map_err(|source| EvalError::Read {
        file: path.display().to_string(),
        source,
    })?;
    let reader: Box<dyn Read> = if path.extension().is_some_and(|e| e == "zst") {
        Box::new(zstd::Decoder::new(file).map_err(|source| EvalError::Read {
            file: path.display().to_string(),
            source,
        })?)
    } else {
        Box::new(file)
    };
    let mut n = 0;
    for (i, line) in BufReader::new(reader).lines().enumerate() {
        let line = line.map_err(|source| EvalError::Read {
            file: path.display().to_string(),
            source,
        })?;
        if line.trim().is_empty() {
            continue;
        }
        let parsed: TraceLine = serde_json::from_str(&line).map_err(|e| EvalError::Trace {
            path: path.to_path_buf(),
            line: i + 1,
            message: e.to_string(),
        })?;
        n += 1;
        if !f(parsed) {
            break;
        }
    }
    Ok(n)
}
