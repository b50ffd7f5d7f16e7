//! Seed records: grounded triples as a JSON-lines seed file (`xmmm seed --out SEEDS.jsonl`),
//! and the core's [`SeedSource`] over them (`xmmm run --seeds SEEDS.jsonl`).
//!
//! A record names channels and drives by name, not position, so a seed file is readable, can
//! be edited by hand, and is checked against the agent it is applied to: a name the agent
//! does not have is an error that names the record, never a silent shift.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use xmmm_core::agent::{SEED_IMPACT_RANGE, SeedAssociation, SeedContext, SeedSource};
use xmmm_core::association::Provenance;
use xmmm_core::world::{MotorAction, PerceptSpec};

use crate::error::SeedingError;
use crate::ground::Grounding;

/// One grounded seed association (S4 H2.7) in file form.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRecord {
    /// The world it was grounded for.
    pub world: String,
    /// The prime drive (the drive it relieves).
    pub prime_drive: String,
    /// EM_j.
    pub action: MotorAction,
    /// IF_seed (H2.8; clamped into [0.05, 0.20] by the core).
    pub impact: f32,
    /// Lit sensory channels by name (the rest are 0).
    pub sensory: BTreeMap<String, f32>,
    /// Signed drive values by name (the rest are 0).
    pub drives: BTreeMap<String, f32>,
    /// [DE, SE] by drive name (the rest are 0).
    pub emotions: BTreeMap<String, [f32; 2]>,
    /// AS_j.
    pub autonomic: f32,
    /// Source, original text, grounding scores (stored in the Association Database).
    pub provenance: Provenance,
    /// Every grounding score, for the researcher (not stored in the database).
    pub grounding: Grounding,
}

impl SeedRecord {
    /// The core's seed association for an agent with these channels and drives.
    pub fn to_association(&self, spec: &PerceptSpec, drive_names: &[String]) -> Result<SeedAssociation, String> {
        let drive = |name: &str| {
            drive_names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| format!("the agent has no drive `{name}`"))
        };
        let finite = |what: &str, v: f32| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what} is not finite"))
            }
        };
        let mut sensory = vec![0.0; spec.sensory.len()];
        for (name, &v) in &self.sensory {
            let i = spec
                .sensory_index(name)
                .ok_or_else(|| format!("the world has no sensory channel `{name}`"))?;
            sensory[i] = finite(name, v)?.clamp(0.0, 1.0);
        }
        let mut drives = vec![0.0; drive_names.len()];
        for (name, &v) in &self.drives {
            drives[drive(name)?] = finite(name, v)?.clamp(-1.0, 1.0);
        }
        let mut emotions = vec![0.0; 2 * drive_names.len()];
        for (name, &[de, se]) in &self.emotions {
            let i = drive(name)?;
            emotions[2 * i] = finite(name, de)?.clamp(0.0, 1.0);
            emotions[2 * i + 1] = finite(name, se)?.clamp(0.0, 1.0);
        }
        let impact = finite("impact", self.impact)?;
        if !(SEED_IMPACT_RANGE.0..=SEED_IMPACT_RANGE.1).contains(&impact) {
            return Err(format!(
                "impact {impact} is outside the seed range [{}, {}] (H2.8)",
                SEED_IMPACT_RANGE.0, SEED_IMPACT_RANGE.1
            ));
        }
        Ok(SeedAssociation {
            sensory,
            drives,
            action: self.action,
            prime_drive: drive(&self.prime_drive)?,
            autonomic: finite("autonomic", self.autonomic)?.clamp(-1.0, 1.0),
            emotions,
            impact,
            provenance: Some(self.provenance.clone()),
        })
    }
}

/// Write seed records as JSON lines.
pub fn write_seed_file(path: &Path, records: &[SeedRecord]) -> std::io::Result<()> {
    let tmp = path.with_extension("jsonl.tmp");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        for r in records {
            serde_json::to_writer(&mut f, r).map_err(std::io::Error::other)?;
            f.write_all(b"\n")?;
        }
        f.flush()?;
    }
    std::fs::rename(&tmp, path)
}

/// Read a seed file; any bad record is an error naming its line.
pub fn read_seed_file(path: &Path) -> Result<Vec<SeedRecord>, SeedingError> {
    let text = std::fs::read_to_string(path).map_err(|source| SeedingError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|e| SeedingError::Parse {
                path: path.display().to_string(),
                line: i + 1,
                message: e.to_string(),
            })
        })
        .collect()
}

/// The core's seed source over a set of records, checked against the agent first.
#[derive(Clone, Debug, Default)]
pub struct SeedSet {
    records: Vec<SeedRecord>,
}

impl SeedSet {
    /// Over these records.
    pub fn new(records: Vec<SeedRecord>) -> Self {
        Self { records }
    }

    /// The records.
    pub fn records(&self) -> &[SeedRecord] {
        &self.records
    }

    /// Check every record against an agent's channels and drives; the first misfit is an
    /// error naming its (1-based) record.
    pub fn check(&self, spec: &PerceptSpec, drive_names: &[String]) -> Result<(), SeedingError> {
        for (i, r) in self.records.iter().enumerate() {
            r.to_association(spec, drive_names)
                .map_err(|message| SeedingError::Mismatch { line: i + 1, message })?;
        }
        Ok(())
    }
}

impl SeedSource for SeedSet {
    fn seeds(&mut self, context: &SeedContext<'_>) -> Vec<SeedAssociation> {
        self.records
            .iter()
            .filter_map(|r| r.to_association(context.percept_spec, context.drive_names).ok())
            .collect()
    }
}
