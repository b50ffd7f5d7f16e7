//! Agent checkpoints: save, load and inspect a complete serial agent, exactly and safely.
//!
//! # Format (version 1)
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"XMMMCKPT"
//! 8       4     format version, u32 little-endian (this build writes and reads 1)
//! 12      4     reserved, 0
//! 16      8     length of the readable part in bytes, u64 LE
//! 24      8     length of the binary part in bytes, u64 LE
//! 32      8     checksum: 64-bit FNV-1a over the readable part then the binary part
//! 40      …     readable part: UTF-8 JSON (`CheckpointMeta`): scenario name and seed,
//!               `Params`, `AgentSpec`, `PerceptSpec`, cycle, every field of `AgentState`
//!               except the Association Database (drive states, BSOR, temporal buffer,
//!               threading state, the ChaCha8 generator, exploration, sleep), the database's
//!               small fields (widths, λ_S, IF bound, seeding provenance), and a versioned
//!               `planes` section: which plane served each seam (see [`PlanesSection`])
//! 40+J    …     binary part: the database's columns, in a fixed order, each as
//!               [name length u8][name][element size u8][count u64 LE][count × element, LE]
//! ```
//!
//! Floats in the binary part are raw IEEE-754 bits, so the arrays round-trip bit for bit; the
//! JSON part round-trips the few small floats exactly too (shortest round-trip formatting,
//! checked by the resume test). The file is exactly `40 + J + B` bytes: anything shorter is
//! reported as truncated, anything longer as malformed.
//!
//! # Atomicity
//!
//! [`save`] writes to `.NAME.tmp` in the same directory, fsyncs it, renames it over `NAME` and
//! fsyncs the directory. A rename within one directory replaces the name atomically (POSIX),
//! so a reader (or a crash at any instant) sees either the previous complete checkpoint or the
//! new complete one, never a mix; the file fsync before the rename makes the new content
//! durable before its name is, and the directory fsync makes the rename itself durable. A
//! crash mid-save leaves at most a stale `.NAME.tmp`, which the next save overwrites. Two
//! processes saving to the same path at once are not supported.
//!
//! [`load`] never panics on bad input: every failure is a [`CheckpointError`] naming the file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use xmmm_core::association::{AssociationColumns, AssociationId, DecayTable, Origin, Provenance};
use xmmm_core::bsor::BsorState;
use xmmm_core::drive::DriveState;
use xmmm_core::rbp::TemporalBuffer;
use xmmm_core::threading::ThreadingState;
use xmmm_core::world::{MotorAction, PerceptSpec};
use xmmm_core::{Agent, AgentSpec, AgentState, AssociationDb, Params, SpecError};

/// The file's first eight bytes.
pub const MAGIC: [u8; 8] = *b"XMMMCKPT";
/// The format version this build writes and the newest it reads.
pub const FORMAT_VERSION: u32 = 1;
/// The version of the `planes` section this build writes and the newest it reads (1: always
/// empty; 2: one [`PlaneRecord`] per seam a plane served).
pub const PLANES_VERSION: u32 = 2;
/// Header length in bytes.
pub const HEADER_LEN: usize = 40;

/// Everything that can go wrong saving, loading or inspecting a checkpoint. Every variant
/// names the file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing failed.
    #[error("checkpoint {}: {what}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the checkpoint magic bytes.
    #[error("{} is not an xmmm checkpoint (magic bytes {found:02x?}, expected {MAGIC:02x?})", path.display())]
    Magic {
        /// The file.
        path: PathBuf,
        /// The first bytes found.
        found: Vec<u8>,
    },
    /// The file was written by a newer format version.
    #[error(
        "checkpoint {} has format version {found}; this build reads versions up to {supported}",
        path.display()
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// The file's version.
        found: u32,
        /// The newest version this build reads.
        supported: u32,
    },
    /// The file is shorter than its header says.
    #[error("checkpoint {} is truncated: {actual} bytes, the header promises {expected}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes the header promises (at least the header length).
        expected: u64,
        /// Bytes present.
        actual: u64,
    },
    /// The payload does not match its checksum.
    #[error(
        "checkpoint {} is corrupt: checksum {computed:016x} does not match the stored {stored:016x}",
        path.display()
    )]
    Checksum {
        /// The file.
        path: PathBuf,
        /// The checksum in the header.
        stored: u64,
        /// The checksum of the payload.
        computed: u64,
    },
    /// The checksum matched but the content is inconsistent (or could not be encoded).
    #[error("checkpoint {}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The saved agent does not fit (its spec or the world's channels differ).
    #[error("checkpoint {}: {message}", path.display())]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What differs.
        message: String,
    },
    /// The saved body plan or state was rejected by the core.
    #[error("checkpoint {}: {source}", path.display())]
    Agent {
        /// The file.
        path: PathBuf,
        /// The core's error.
        #[source]
        source: SpecError,
    },
}

/// The `planes` section: which accelerator plane served each of the core's seams when the
/// agent was saved.
///
/// No plane holds state of its own that a decision depends on: NAI and NTA indexes and the
/// NGA's key matrix are functions of the Association Database, which the checkpoint holds in
/// full, so a loaded agent's planes are built fresh from the database (the indexes on their
/// first query) rather than dumped and reloaded. Which planes a loaded agent gets is the
/// running scenario's `[planes]` table: a plane is how the agent is served, not part of what
/// it has learned, so the same trained agent can be tested serial and hybrid. The records
/// here say what it ran with before.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanesSection {
    /// Version of this section's layout.
    pub version: u32,
    /// One record per seam a plane served (seams the serial reference served are absent).
    pub planes: Vec<PlaneRecord>,
}

/// One seam's plane in a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneRecord {
    /// The seam: `retrieval`, `gut_feel` or `threading`.
    pub seam: String,
    /// The plane's name (its `name()`).
    pub plane: String,
    /// How its state comes back on load: `rebuilt from the database`.
    pub state: String,
}

impl PlanesSection {
    /// The section for `agent`'s current planes.
    pub fn of(agent: &Agent) -> Self {
        let planes = agent
            .plane_names()
            .into_iter()
            .filter_map(|(seam, name)| {
                name.map(|plane| PlaneRecord {
                    seam: seam.to_string(),
                    plane: plane.to_string(),
                    state: "rebuilt from the database".to_string(),
                })
            })
            .collect();
        Self {
            version: PLANES_VERSION,
            planes,
        }
    }
}

impl Default for PlanesSection {
    fn default() -> Self {
        Self {
            version: PLANES_VERSION,
            planes: Vec::new(),
        }
    }
}

/// The agent state minus the Association Database.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateMeta {
    /// Cycles completed.
    pub cycle: u64,
    /// Per-drive state.
    pub drives: Vec<DriveState>,
    /// Body Map values of the previous cycle.
    pub previous_values: Vec<f32>,
    /// Prime drive of the previous cycle.
    pub previous_prime: Option<usize>,
    /// BSOR.
    pub bsor: BsorState,
    /// Temporal buffer.
    pub temporal_buffer: TemporalBuffer,
    /// Threading Cache, ECB and outcome bookkeeping.
    pub threading: ThreadingState,
    /// The random-number generator.
    pub rng: ChaCha8Rng,
    /// Exploration action and cycles left.
    pub exploration: (MotorAction, u32),
    /// Asleep.
    pub asleep: bool,
}

/// The database's small fields (its columns are in the binary part).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DbMeta {
    /// Associations.
    pub len: usize,
    /// Sensory channels per anchor.
    pub sensory_width: usize,
    /// Drives per anchor.
    pub drive_count: usize,
    /// λ_S.
    pub sensory_weight: f32,
    /// IF upper bound.
    pub impact_bound: f32,
    /// Seeding provenance by id.
    pub provenance: BTreeMap<u32, Provenance>,
}

/// The readable part of a checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckpointMeta {
    /// The scenario the agent was running.
    pub scenario: String,
    /// The scenario's seed.
    pub seed: u64,
    /// Cycles completed (same as `state.cycle`).
    pub cycle: u64,
    /// The agent's parameters.
    pub params: Params,
    /// The agent's body plan.
    pub agent_spec: AgentSpec,
    /// The world's channels the agent was built for.
    pub percept_spec: PerceptSpec,
    /// The state outside the database.
    pub state: StateMeta,
    /// The database's small fields.
    pub db: DbMeta,
    /// Plane state (versioned, empty).
    pub planes: PlanesSection,
}

/// A loaded checkpoint.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The readable part.
    pub meta: CheckpointMeta,
    /// The complete agent state.
    pub state: AgentState,
    /// Where it was read from.
    pub path: PathBuf,
    /// File size in bytes.
    pub bytes: u64,
}

impl Checkpoint {
    /// A fresh agent with the saved parameters, body plan and channels, and the saved state.
    pub fn into_agent(self) -> Result<Agent, CheckpointError> {
        let path = self.path;
        let m = self.meta;
        let mut agent =
            Agent::new(m.params, m.agent_spec, m.percept_spec, m.seed).map_err(|source| CheckpointError::Agent {
                path: path.clone(),
                source,
            })?;
        check_references(agent.state(), &self.state).map_err(|message| CheckpointError::Malformed {
            path: path.clone(),
            message,
        })?;
        agent
            .restore_state(self.state)
            .map_err(|source| CheckpointError::Agent { path, source })?;
        Ok(agent)
    }

    /// Check that the saved agent was built for a world with exactly these channels; the
    /// error names the first channel that differs.
    pub fn check_percept_spec(&self, world: &PerceptSpec) -> Result<(), CheckpointError> {
        let saved = &self.meta.percept_spec;
        if saved == world {
            return Ok(());
        }
        let mut message = String::from("the saved agent's channels differ from the world's: ");
        for (kind, a, b) in [
            ("sensory", &saved.sensory, &world.sensory),
            ("body", &saved.body, &world.body),
        ] {
            if a.len() != b.len() {
                message.push_str(&format!("{kind} channels: {} saved, {} in the world", a.len(), b.len()));
                break;
            }
            if let Some((i, (x, y))) = a.iter().zip(b).enumerate().find(|(_, (x, y))| x != y) {
                message.push_str(&format!("{kind} channel {i}: saved {:?}, world {:?}", x.name, y.name));
                if x.name == y.name {
                    message.push_str(" (description, modality, region or threshold differ)");
                }
                break;
            }
        }
        Err(CheckpointError::Mismatch {
            path: self.path.clone(),
            message,
        })
    }
}

/// Check that a loaded state has the shapes of a fresh agent's (`fresh`) and refers only to
/// associations that exist, so that a file that passed its checksum but was edited (or
/// written by a buggy build) is refused here rather than failing inside a later cycle.
fn check_references(fresh: &AgentState, s: &AgentState) -> Result<(), String> {
    let (n, nd, width) = (s.db.len(), fresh.drives.len(), s.db.width());
    if s.drives.len() != nd {
        return Err(format!("{} drive states for {nd} drives", s.drives.len()));
    }
    for (i, (a, b)) in s.drives.iter().zip(&fresh.drives).enumerate() {
        if a.cv.len() != b.cv.len() {
            return Err(format!(
                "drive {i}: {} control variables, expected {}",
                a.cv.len(),
                b.cv.len()
            ));
        }
    }
    if s.previous_values.len() != nd {
        return Err(format!(
            "{} previous Body Map values for {nd} drives",
            s.previous_values.len()
        ));
    }
    if s.previous_prime.is_some_and(|p| p >= nd) {
        return Err(format!("previous prime drive {:?} of {nd} drives", s.previous_prime));
    }
    let t = &s.threading;
    let ids = s
        .temporal_buffer
        .entries()
        .map(|(id, _)| ("temporal buffer", id))
        .chain(t.cache.iter().map(|c| ("Threading Cache", c.0)))
        .chain(t.pending.iter().map(|p| ("pending outcome", p.id)))
        .chain(t.rejected.iter().map(|r| ("rejection", r.0)))
        .chain(match t.ecb {
            xmmm_core::threading::EcbContent::Recalled(id) => Some(("ECB", id)),
            xmmm_core::threading::EcbContent::Incoming => None,
        });
    for (what, id) in ids {
        if id.index() >= n {
            return Err(format!("{what} refers to association {} of {n}", id.0));
        }
    }
    let anchors = t
        .pending
        .iter()
        .map(|p| p.anchor.len())
        .chain(t.rejected.iter().map(|r| r.1.len()));
    if let Some(len) = anchors.into_iter().find(|&l| l != width) {
        return Err(format!("a threading anchor of width {len}, expected {width}"));
    }
    Ok(())
}

/// 64-bit FNV-1a.
#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Feed bytes.
    pub fn update(&mut self, bytes: &[u8]) {
        let mut h = self.0;
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        self.0 = h;
    }

    /// The hash so far.
    pub fn finish(self) -> u64 {
        self.0
    }
}

/// A writer that hashes and counts what passes through it.
struct HashWriter<W> {
    inner: W,
    hash: Fnv1a,
    len: u64,
}

impl<W: Write> Write for HashWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hash.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// A fixed-size little-endian element of a binary column.
trait Le: Sized + Copy {
    const SIZE: usize;
    fn put(self, out: &mut Vec<u8>);
    fn get(bytes: &[u8]) -> Self;
}

macro_rules! le {
    ($t:ty, $n:expr) => {
        impl Le for $t {
            const SIZE: usize = $n;
            fn put(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
            fn get(bytes: &[u8]) -> Self {
                let mut a = [0u8; $n];
                a.copy_from_slice(bytes);
                <$t>::from_le_bytes(a)
            }
        }
    };
}
le!(f32, 4);
le!(u32, 4);
le!(u64, 8);
le!(u8, 1);

const CHUNK: usize = 1 << 14;

fn put_column<T: Le>(w: &mut impl Write, name: &str, xs: &[T]) -> std::io::Result<()> {
    let mut head = Vec::with_capacity(32);
    head.push(name.len() as u8);
    head.extend_from_slice(name.as_bytes());
    head.push(T::SIZE as u8);
    head.extend_from_slice(&(xs.len() as u64).to_le_bytes());
    w.write_all(&head)?;
    let mut buf = Vec::with_capacity(CHUNK * T::SIZE);
    for chunk in xs.chunks(CHUNK) {
        buf.clear();
        for &x in chunk {
            x.put(&mut buf);
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

fn origin_code(o: Origin) -> u8 {
    match o {
        Origin::Experience => 0,
        Origin::Seed => 1,
        Origin::Phobia => 2,
    }
}

fn origin_from(code: u8) -> Option<Origin> {
    match code {
        0 => Some(Origin::Experience),
        1 => Some(Origin::Seed),
        2 => Some(Origin::Phobia),
        _ => None,
    }
}

fn state_meta(s: &AgentState) -> StateMeta {
    StateMeta {
        cycle: s.cycle,
        drives: s.drives.clone(),
        previous_values: s.previous_values.clone(),
        previous_prime: s.previous_prime,
        bsor: s.bsor.clone(),
        temporal_buffer: s.temporal_buffer.clone(),
        threading: s.threading.clone(),
        rng: s.rng.clone(),
        exploration: s.exploration,
        asleep: s.asleep,
    }
}

/// The temporary file a save of `path` writes first.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "checkpoint".into());
    path.with_file_name(format!(".{name}.tmp"))
}

/// Save `agent` to `path` atomically (see the module docs); `scenario` and `seed` name the
/// run it came from. Returns the file size in bytes.
pub fn save(path: &Path, agent: &Agent, scenario: &str, seed: u64) -> Result<u64, CheckpointError> {
    let io = |what: &'static str| {
        let path = path.to_path_buf();
        move |source| CheckpointError::Io { path, what, source }
    };
    let state = agent.state();
    let c = state.db.columns();
    let meta = CheckpointMeta {
        scenario: scenario.to_string(),
        seed,
        cycle: state.cycle,
        params: agent.params().clone(),
        agent_spec: agent.spec().clone(),
        percept_spec: agent.percept_spec().clone(),
        state: state_meta(state),
        db: DbMeta {
            len: state.db.len(),
            sensory_width: c.sensory_width,
            drive_count: c.drive_count,
            sensory_weight: c.sensory_weight,
            impact_bound: c.impact_bound,
            provenance: c.provenance.clone(),
        },
        planes: PlanesSection::of(agent),
    };
    let json = serde_json::to_vec_pretty(&meta).map_err(|e| CheckpointError::Malformed {
        path: path.to_path_buf(),
        message: format!("cannot encode the readable part: {e}"),
    })?;
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp).map_err(io("creating the temporary file"))?;
        let mut w = HashWriter {
            inner: BufWriter::with_capacity(1 << 20, file),
            hash: Fnv1a::default(),
            len: 0,
        };
        // The header is written last, once the lengths and checksum are known.
        w.inner.write_all(&[0u8; HEADER_LEN]).map_err(io("writing"))?;
        w.write_all(&json).map_err(io("writing"))?;
        let json_len = w.len;
        let modifiable: Vec<u8> = c.modifiable.iter().map(|&m| u8::from(m)).collect();
        let origin: Vec<u8> = c.origin.iter().map(|&o| origin_code(o)).collect();
        (|| -> std::io::Result<()> {
            put_column(&mut w, "anchors", c.anchors)?;
            put_column(&mut w, "impact", c.impact)?;
            put_column(&mut w, "written_period", c.written_period)?;
            put_column(&mut w, "cs", c.cs)?;
            put_column(&mut w, "cycle", c.cycle)?;
            put_column(&mut w, "created", c.created)?;
            put_column(&mut w, "action", c.action)?;
            put_column(&mut w, "prime_drive", c.prime_drive)?;
            put_column(&mut w, "autonomic", c.autonomic)?;
            put_column(&mut w, "emotions", c.emotions)?;
            put_column(&mut w, "modifiable", &modifiable)?;
            put_column(&mut w, "origin", &origin)
        })()
        .map_err(io("writing"))?;
        let bin_len = w.len - json_len;
        let checksum = w.hash.finish();
        let mut header = Vec::with_capacity(HEADER_LEN);
        header.extend_from_slice(&MAGIC);
        header.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        header.extend_from_slice(&0u32.to_le_bytes());
        header.extend_from_slice(&json_len.to_le_bytes());
        header.extend_from_slice(&bin_len.to_le_bytes());
        header.extend_from_slice(&checksum.to_le_bytes());
        let mut file = w.inner.into_inner().map_err(|e| CheckpointError::Io {
            path: tmp.clone(),
            what: "writing",
            source: e.into_error(),
        })?;
        file.seek(SeekFrom::Start(0)).map_err(io("writing the header"))?;
        file.write_all(&header).map_err(io("writing the header"))?;
        file.sync_all().map_err(io("syncing the temporary file"))?;
        Ok(HEADER_LEN as u64 + json_len + bin_len)
    })();
    let size = match result {
        Ok(n) => n,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    if let Err(e) = std::fs::rename(&tmp, path) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io("renaming the temporary file into place")(e));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Make the rename durable. Directories cannot be opened for syncing on every platform;
    // where opening fails the rename has still happened.
    if let Ok(d) = File::open(&dir) {
        d.sync_all().map_err(io("syncing the directory"))?;
    }
    Ok(size)
}

/// Bounds-checked reading of the binary part.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    path: &'a Path,
}

impl Reader<'_> {
    fn bad(&self, message: String) -> CheckpointError {
        CheckpointError::Malformed {
            path: self.path.to_path_buf(),
            message,
        }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], CheckpointError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| self.bad(format!("binary part ends inside {what}")))?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn column<T: Le>(&mut self, name: &str, count: usize) -> Result<Vec<T>, CheckpointError> {
        let n = self.take(1, name)?[0] as usize;
        let found = self.take(n, name)?.to_vec();
        if found != name.as_bytes() {
            return Err(self.bad(format!(
                "expected column {name:?}, found {:?}",
                String::from_utf8_lossy(&found)
            )));
        }
        let size = self.take(1, name)?[0] as usize;
        if size != T::SIZE {
            return Err(self.bad(format!("column {name}: element size {size}, expected {}", T::SIZE)));
        }
        let mut c = [0u8; 8];
        c.copy_from_slice(self.take(8, name)?);
        let got = u64::from_le_bytes(c);
        if got != count as u64 {
            return Err(self.bad(format!("column {name}: {got} values, expected {count}")));
        }
        let bytes = self.take(count.saturating_mul(T::SIZE), name)?;
        Ok(bytes.chunks_exact(T::SIZE).map(T::get).collect())
    }
}

fn u64_at(bytes: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&bytes[at..at + 8]);
    u64::from_le_bytes(a)
}

/// Load and verify a checkpoint: magic, version, length, checksum, then content.
pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        what: "reading",
        source,
    })?;
    decode(&bytes, path)
}

/// A complete checkpoint file around a readable part `json` and a binary part `bin`: the
/// header with both lengths and the checksum, then the two parts. [`save`] streams the same
/// layout to disk; this in-memory form serves tests and the fuzz targets, which need files
/// whose checksum holds so that mutations reach the parsers behind it.
pub fn frame(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut h = Fnv1a::default();
    h.update(json);
    h.update(bin);
    let mut out = Vec::with_capacity(HEADER_LEN + json.len() + bin.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&(bin.len() as u64).to_le_bytes());
    out.extend_from_slice(&h.finish().to_le_bytes());
    out.extend_from_slice(json);
    out.extend_from_slice(bin);
    out
}

/// Verify and decode checkpoint `bytes` read from `path` (named in errors): magic, version,
/// length, checksum, then content. Never panics.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint, CheckpointError> {
    let p = || path.to_path_buf();
    let actual = bytes.len() as u64;
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        if MAGIC.starts_with(bytes) && !bytes.is_empty() {
            return Err(CheckpointError::Truncated {
                path: p(),
                expected: HEADER_LEN as u64,
                actual,
            });
        }
        return Err(CheckpointError::Magic {
            path: p(),
            found: bytes[..bytes.len().min(MAGIC.len())].to_vec(),
        });
    }
    if bytes.len() < HEADER_LEN {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected: HEADER_LEN as u64,
            actual,
        });
    }
    let mut v = [0u8; 4];
    v.copy_from_slice(&bytes[8..12]);
    let version = u32::from_le_bytes(v);
    if version > FORMAT_VERSION || version == 0 {
        return Err(CheckpointError::Version {
            path: p(),
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let (json_len, bin_len, stored) = (u64_at(bytes, 16), u64_at(bytes, 24), u64_at(bytes, 32));
    let expected = (HEADER_LEN as u64).saturating_add(json_len).saturating_add(bin_len);
    if actual < expected {
        return Err(CheckpointError::Truncated {
            path: p(),
            expected,
            actual,
        });
    }
    if actual > expected {
        return Err(CheckpointError::Malformed {
            path: p(),
            message: format!("{actual} bytes, {} more than the header describes", actual - expected),
        });
    }
    let payload = &bytes[HEADER_LEN..];
    let mut h = Fnv1a::default();
    h.update(payload);
    let computed = h.finish();
    if computed != stored {
        return Err(CheckpointError::Checksum {
            path: p(),
            stored,
            computed,
        });
    }
    let (json, bin) = payload.split_at(json_len as usize);
    let meta: CheckpointMeta = serde_json::from_slice(json).map_err(|e| CheckpointError::Malformed {
        path: p(),
        message: format!("readable part: {e}"),
    })?;
    if meta.planes.version > PLANES_VERSION {
        return Err(CheckpointError::Version {
            path: p(),
            found: meta.planes.version,
            supported: PLANES_VERSION,
        });
    }
    let d = &meta.db;
    let n = d.len;
    let (w, e) = (
        d.sensory_width.saturating_add(d.drive_count),
        d.drive_count.saturating_mul(2),
    );
    let mut r = Reader {
        bytes: bin,
        pos: 0,
        path,
    };
    let anchors = r.column::<f32>("anchors", n.saturating_mul(w))?;
    let impact = r.column::<f32>("impact", n)?;
    let written_period = r.column::<u32>("written_period", n)?;
    let cs = r.column::<f32>("cs", n)?;
    let cycle = r.column::<u64>("cycle", n)?;
    let created = r.column::<u64>("created", n)?;
    let action = r.column::<u8>("action", n)?;
    let prime_drive = r.column::<u8>("prime_drive", n)?;
    let autonomic = r.column::<f32>("autonomic", n)?;
    let emotions = r.column::<f32>("emotions", n.saturating_mul(e))?;
    let modifiable_raw = r.column::<u8>("modifiable", n)?;
    let origin_raw = r.column::<u8>("origin", n)?;
    if r.pos != bin.len() {
        return Err(r.bad(format!("{} unexpected bytes after the last column", bin.len() - r.pos)));
    }
    let modifiable = modifiable_raw
        .iter()
        .enumerate()
        .map(|(i, &b)| match b {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(r.bad(format!("association {i}: modifiable flag {b}"))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let origin = origin_raw
        .iter()
        .enumerate()
        .map(|(i, &b)| origin_from(b).ok_or_else(|| r.bad(format!("association {i}: origin code {b}"))))
        .collect::<Result<Vec<_>, _>>()?;
    let db = AssociationDb::from_columns(AssociationColumns {
        sensory_width: d.sensory_width,
        drive_count: d.drive_count,
        sensory_weight: d.sensory_weight,
        anchors,
        impact,
        written_period,
        cs,
        cycle,
        created,
        action,
        prime_drive,
        autonomic,
        emotions,
        modifiable,
        origin,
        provenance: d.provenance.clone(),
        impact_bound: d.impact_bound,
    })
    .map_err(|e| CheckpointError::Malformed {
        path: p(),
        message: e.to_string(),
    })?;
    if meta.cycle != meta.state.cycle {
        return Err(CheckpointError::Malformed {
            path: p(),
            message: format!("cycle {} but state cycle {}", meta.cycle, meta.state.cycle),
        });
    }
    let s = meta.state.clone();
    let state = AgentState {
        cycle: s.cycle,
        drives: s.drives,
        previous_values: s.previous_values,
        previous_prime: s.previous_prime,
        bsor: s.bsor,
        temporal_buffer: s.temporal_buffer,
        threading: s.threading,
        db,
        rng: s.rng,
        exploration: s.exploration,
        asleep: s.asleep,
    };
    Ok(Checkpoint {
        meta,
        state,
        path: p(),
        bytes: actual,
    })
}

fn quantile(sorted: &[f32], q: f64) -> f32 {
    if sorted.is_empty() {
        return f32::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

/// Print a readable account of a checkpoint: what it holds, associations by prime drive and
/// by origin, the IF distribution (decayed to the saved cycle), and the ten strongest
/// associations with their prime drive, action and most active sensory channels.
pub fn inspect(path: &Path, out: &mut dyn Write) -> Result<(), CheckpointError> {
    let ck = load(path)?;
    write_inspection(&ck, out).map_err(|source| CheckpointError::Io {
        path: path.to_path_buf(),
        what: "printing",
        source,
    })
}

fn write_inspection(ck: &Checkpoint, out: &mut dyn Write) -> std::io::Result<()> {
    let m = &ck.meta;
    let db = &ck.state.db;
    let names: Vec<&str> = m.agent_spec.drives.iter().map(|d| d.name.as_str()).collect();
    let drive_name = |i: usize| names.get(i).copied().unwrap_or("?");
    writeln!(out, "checkpoint {}", ck.path.display())?;
    writeln!(
        out,
        "  format version {FORMAT_VERSION}, {} bytes; scenario {:?}, seed {}, cycle {} ({:.1} simulated s)",
        ck.bytes,
        m.scenario,
        m.seed,
        m.cycle,
        m.cycle as f64 * f64::from(m.params.cycle_seconds)
    )?;
    writeln!(
        out,
        "  {} drives, {} sensory and {} body channels, {} associations; asleep {}",
        names.len(),
        m.percept_spec.sensory.len(),
        m.percept_spec.body.len(),
        db.len(),
        m.state.asleep
    )?;
    if m.planes.planes.is_empty() {
        writeln!(out, "  planes: none (serial on every seam)")?;
    }
    for r in &m.planes.planes {
        writeln!(out, "  plane: {} served by {} (state {})", r.seam, r.plane, r.state)?;
    }
    writeln!(out)?;
    writeln!(out, "associations by prime drive:")?;
    let mut by_pd = vec![0usize; names.len().max(1)];
    for &p in db.prime_drives_raw() {
        if let Some(c) = by_pd.get_mut(p as usize) {
            *c += 1;
        }
    }
    for (i, &c) in by_pd.iter().enumerate() {
        if c > 0 {
            writeln!(out, "  {:<20} {c}", drive_name(i))?;
        }
    }
    writeln!(out)?;
    writeln!(out, "associations by origin:")?;
    for o in [Origin::Experience, Origin::Seed, Origin::Phobia] {
        let n = (0..db.len())
            .filter(|&i| db.origin(AssociationId(i as u32)) == o)
            .count();
        writeln!(out, "  {:<20} {n}", format!("{o:?}").to_lowercase())?;
    }
    writeln!(out)?;
    let decay = DecayTable::new(&m.params);
    let period = (m.cycle / u64::from(m.params.decay_period_cycles.max(1))).min(u64::from(u32::MAX)) as u32;
    let impacts: Vec<(AssociationId, f32)> = (0..db.len())
        .map(|i| {
            let id = AssociationId(i as u32);
            (id, db.impact_at(id, &decay, period))
        })
        .collect();
    let mut sorted: Vec<f32> = impacts.iter().map(|x| x.1).collect();
    sorted.sort_by(f32::total_cmp);
    writeln!(out, "impact factor (IF at cycle {}, after passive decay):", m.cycle)?;
    if sorted.is_empty() {
        writeln!(out, "  (no associations)")?;
    } else {
        let qs = [
            ("min", 0.0),
            ("p10", 0.1),
            ("p25", 0.25),
            ("median", 0.5),
            ("p75", 0.75),
            ("p90", 0.9),
            ("p99", 0.99),
            ("max", 1.0),
        ];
        let line: Vec<String> = qs
            .iter()
            .map(|(n, q)| format!("{n} {:.4}", quantile(&sorted, *q)))
            .collect();
        writeln!(out, "  {}", line.join("  "))?;
    }
    writeln!(out)?;
    let mut top = impacts;
    top.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    top.truncate(10);
    writeln!(out, "strongest associations:")?;
    let ws = db.sensory_width();
    for (id, impact) in top {
        let anchor = db.anchor(id);
        let mut channels: Vec<(usize, f32)> = anchor[..ws]
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, v)| *v > 0.0)
            .collect();
        channels.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let ch: Vec<String> = channels
            .iter()
            .take(3)
            .map(|&(i, v)| {
                let name = m.percept_spec.sensory.get(i).map_or("?", |c| c.name.as_str());
                format!("{name} {v:.2}")
            })
            .collect();
        writeln!(
            out,
            "  #{:<8} IF {impact:.4}  PD {:<16} action {:<17} senses: {}",
            id.0,
            drive_name(db.prime_drive(id) as usize),
            db.action(id).name(),
            if ch.is_empty() {
                "none".to_string()
            } else {
                ch.join(", ")
            }
        )?;
    }
    Ok(())
}
