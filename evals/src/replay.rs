//! `xmmm replay`: a readable per-cycle account of a run, from its trace alone.
//!
//! For each cycle in the time window: what the agent felt (the Prime Drive and the strongest
//! D_i by name), the threading mode and Focus, what it retrieved (the Threading Cache and the
//! ECB), what it did and why (the action and its source), satiation events and RBP, Impact
//! Factor changes, and what happened in the world.

use std::io::Write;
use std::path::Path;

use xmmm_core::CycleRecord;
use xmmm_core::agent::IfCause;
use xmmm_core::motion::ActionSource;
use xmmm_core::threading::EcbContent;
use xmmm_sim::WorldEvent;

use crate::error::EvalError;
use crate::metrics::Summary;
use crate::output::SUMMARY_JSON;
use crate::trace::{TraceLine, find_trace, read_trace};

/// The drive names of a run directory (from `summary.json`, else from `scenario.toml`).
pub fn drive_names(dir: &Path) -> Result<Vec<String>, EvalError> {
    let path = dir.join(SUMMARY_JSON);
    if let Ok(text) = std::fs::read_to_string(&path) {
        let summary: Summary = serde_json::from_str(&text).map_err(|e| EvalError::Trace {
            path: path.clone(),
            line: e.line(),
            message: e.to_string(),
        })?;
        return Ok(summary.drive_names);
    }
    let file = dir.join(crate::output::SCENARIO_TOML);
    let scenario = crate::scenario::Scenario::from_file(&file)?;
    Ok(scenario.resolve(&file.display().to_string())?.drive_names())
}

fn name(names: &[String], i: usize) -> String {
    names.get(i).cloned().unwrap_or_else(|| format!("drive{i}"))
}

fn event_text(e: &WorldEvent) -> String {
    match e {
        WorldEvent::AteFood { source } => format!("ate food ({source})"),
        WorldEvent::Drank { source } => format!("drank ({source})"),
        WorldEvent::PressedButton { colour, rewarding } => {
            format!(
                "pressed the {colour} button{}",
                if *rewarding { " (rewarding)" } else { "" }
            )
        }
        WorldEvent::PainContact { region } => format!("pain at {region}"),
        WorldEvent::ContactFeeder => "on the feeder's contact floor".into(),
        WorldEvent::ContactPerson => "touching a person".into(),
        WorldEvent::Poisoned { source } => format!("poisoned ({source})"),
        WorldEvent::Vocalised => "vocalised".into(),
        WorldEvent::Bumped { object, front } => format!("bumped {object} ({})", if *front { "front" } else { "rear" }),
    }
}

/// One cycle's account (a first line and indented detail lines).
pub fn describe(line: &TraceLine, names: &[String]) -> String {
    let r: &CycleRecord = &line.record;
    let pd = r.prime_drive;
    let d_pd = r.drives.get(pd).map_or(0.0, |d| d.d);
    let mut strongest: Vec<(usize, f32)> = r.drives.iter().enumerate().map(|(i, d)| (i, d.d)).collect();
    strongest.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
    let felt: Vec<String> = strongest
        .iter()
        .take(3)
        .filter(|s| s.1 != 0.0)
        .map(|&(i, v)| format!("{} {v:+.2}", name(names, i)))
        .collect();
    let why = match &r.source {
        ActionSource::Reflex { name } => format!("reflex {name}"),
        ActionSource::Phobia { association } => format!("phobia #{}", association.0),
        ActionSource::Learned { association, score } => {
            format!("learned #{} (IF·sim {score:.3})", association.0)
        }
        ActionSource::Tutor => "tutor".into(),
        ActionSource::Exploration => "exploration".into(),
        ActionSource::Sleep => "asleep".into(),
    };
    let mut out = format!(
        "t={:.1}s cycle {}: PD {} (D {d_pd:+.2}); felt {}; mode {}{} Focus {:.2} θ {:.2}; did {} ← {why}",
        r.time_s,
        r.cycle,
        name(names, pd),
        if felt.is_empty() {
            "nothing".to_string()
        } else {
            felt.join(", ")
        },
        r.mode.name(),
        if r.threading_blocked {
            " (blocked: threading off)"
        } else {
            ""
        },
        r.focus,
        r.theta,
        r.action.name(),
    );
    if !r.tc.is_empty() || matches!(r.ecb, EcbContent::Recalled(_)) {
        let tc: Vec<String> = r.tc.iter().take(5).map(|(id, s)| format!("#{} {s:.3}", id.0)).collect();
        let ecb = match r.ecb {
            EcbContent::Incoming => "incoming".to_string(),
            EcbContent::Recalled(id) => format!("#{}", id.0),
        };
        out.push_str(&format!(
            "\n    retrieved: TC [{}{}] ECB {ecb} (CS_eff {:.2})",
            tc.join(", "),
            if r.tc.len() > 5 {
                format!(", … {} in all", r.tc.len())
            } else {
                String::new()
            },
            r.cs_eff
        ));
    }
    if !r.satiation_events.is_empty() || r.rbp.is_some() {
        let ev: Vec<String> = r.satiation_events.iter().map(|&i| name(names, i)).collect();
        out.push_str(&format!(
            "\n    satiation: {}",
            if ev.is_empty() { "-".into() } else { ev.join(", ") }
        ));
        if let Some(e) = r.rbp {
            out.push_str(&format!("; RBP for {} (SE {:.2})", name(names, e.drive), e.satiation));
        }
    }
    if !r.if_updates.is_empty() {
        let ups: Vec<String> = r
            .if_updates
            .iter()
            .take(6)
            .map(|u| {
                let cause = match u.cause {
                    IfCause::Reinforcement => "Eq.14",
                    IfCause::Backpropagation => "RBP",
                };
                format!("#{} {:.3}→{:.3} ({cause})", u.id.0, u.old, u.new)
            })
            .collect();
        let more = if r.if_updates.len() > 6 {
            format!(", … {} in all", r.if_updates.len())
        } else {
            String::new()
        };
        out.push_str(&format!("\n    IF: {}{more}", ups.join(", ")));
    }
    if !line.events.is_empty() {
        let ev: Vec<String> = line.events.iter().map(event_text).collect();
        out.push_str(&format!("\n    world: {}", ev.join("; ")));
    }
    out
}

/// Print the account of the cycles of `dir` whose time lies in [`from`, `to`] seconds; returns
/// how many cycles were printed.
pub fn replay(dir: &Path, from: Option<f64>, to: Option<f64>, out: &mut dyn Write) -> Result<u64, EvalError> {
    let trace = find_trace(dir).ok_or_else(|| EvalError::Trace {
        path: dir.to_path_buf(),
        line: 0,
        message: "no trace.jsonl or trace.jsonl.zst in this directory".into(),
    })?;
    let names = drive_names(dir)?;
    let mut printed = 0;
    let mut io_error = None;
    let (from, to) = (from.unwrap_or(f64::NEG_INFINITY), to.unwrap_or(f64::INFINITY));
    read_trace(&trace, |line| {
        let t = line.record.time_s;
        // Cycle times are f32 steps summed in f64: allow a millisecond either side.
        if t > to + 1e-3 {
            return false;
        }
        if t + 1e-3 < from {
            return true;
        }
        if let Err(e) = writeln!(out, "{}", describe(&line, &names)) {
            io_error = Some(e);
            return false;
        }
        printed += 1;
        true
    })?;
    match io_error {
        // A closed pipe (`| head`) ends the account quietly.
        Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(printed),
        Some(source) => Err(EvalError::Write {
            path: "<stdout>".into(),
            source,
        }),
        None => Ok(printed),
    }
}
