//! Trials and run metrics (S1 §5.1: time-to-reward and tutor time fall as the agent learns).
//!
//! A **trial** of a drive starts on the first cycle that drive is the Prime Drive in
//! deprivation (D < 0) in a directed threading mode (anything but undirected: the agent is
//! pursuing it; a drive prime in satiation is being consumed, not pursued) and ends at
//! that drive's next satiation event (S0 Eq. 28, `DriveRecord::satiation_event`, or an RBP
//! pass triggered by it). Per trial: time-to-reward in cycles and seconds, the path length
//! driven (sum of pose displacements), the cycles the tutor supplied the action, and the
//! cycles a learned association did.
//!
//! [`Metrics`] is an [`Observer`]: it also keeps what the plots need (the path coloured by
//! Prime Drive, every D_i, satiation events), decimated to at most a few thousand points, and
//! wall-clock throughput windows with the core's stage timings as |𝒜| grows.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use xmmm_core::CycleRecord;
use xmmm_core::linking::ThreadingMode;
use xmmm_core::motion::ActionSource;
use xmmm_sim::Pose;

use crate::error::EvalError;
use crate::run::{CycleView, Observer};

/// One completed trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Cycle the pursuit began.
    pub start_cycle: u64,
    /// Cycle of the satiation event.
    pub end_cycle: u64,
    /// Time-to-reward, cycles (end − start).
    pub cycles: u64,
    /// Time-to-reward, simulated seconds.
    pub seconds: f64,
    /// Distance driven during the trial, metres.
    pub path_length: f64,
    /// Cycles whose action came from the tutor.
    pub tutor_cycles: u64,
    /// Cycles whose action came from a learned association.
    pub learned_cycles: u64,
}

#[derive(Clone, Debug)]
struct OpenTrial {
    start_cycle: u64,
    path_length: f64,
    tutor_cycles: u64,
    learned_cycles: u64,
}

/// Core stage timings, mean nanoseconds per cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageMeans {
    /// Sensing and drives.
    pub drives_ns: f64,
    /// Gut feel.
    pub gut_feel_ns: f64,
    /// AS, emotions, BSOR, Body Map, Linking.
    pub emotion_ns: f64,
    /// Contextual recall and threading.
    pub retrieval_ns: f64,
    /// Motion, satiation/RBP, store.
    pub learning_ns: f64,
    /// Everything per cycle outside the agent (physics, tutor, observers).
    pub other_ns: f64,
}

/// Throughput over one window of cycles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThroughputWindow {
    /// Last cycle of the window.
    pub cycle: u64,
    /// |𝒜| at the end of the window.
    pub associations: usize,
    /// Cycles per wall-clock second over the window (physics + agent + observers).
    pub cycles_per_second: f64,
    /// Mean stage timings over the window.
    pub stages: StageMeans,
}

/// The plot data of one kept cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Simulated seconds.
    pub time_s: f64,
    /// The pose.
    pub pose: Pose,
    /// The Prime Drive.
    pub prime_drive: usize,
    /// Every D_i.
    pub d: Vec<f32>,
}

/// The run's summary (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// The seed.
    pub seed: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Simulated seconds.
    pub simulated_seconds: f64,
    /// Wall-clock seconds of the loop.
    pub wall_seconds: f64,
    /// Cycles per wall-clock second over the whole run.
    pub cycles_per_second: f64,
    /// Drive names, in order (trace lines index drives by position in this list).
    pub drive_names: Vec<String>,
    /// Satiation events per drive, by name.
    pub satiation_events: BTreeMap<String, u64>,
    /// The drive whose trials are measured.
    pub trial_drive: String,
    /// Completed trials, in order.
    pub trials: Vec<Trial>,
    /// Cycles of the trial still open when the run ended, if any.
    pub open_trial_cycles: Option<u64>,
    /// Cycles whose action came from the tutor.
    pub tutor_cycles: u64,
    /// Cycles whose action came from a learned association.
    pub learned_cycles: u64,
    /// Cycles by action source.
    pub action_sources: BTreeMap<String, u64>,
    /// Cycles by threading mode.
    pub modes: BTreeMap<String, u64>,
    /// |𝒜| at the end.
    pub associations: usize,
    /// Throughput windows as |𝒜| grows.
    pub throughput: Vec<ThroughputWindow>,
    /// Mean stage timings over the whole run.
    pub stages: StageMeans,
    /// The plane serving each of the core's seams (`retrieval`, `gut_feel`, `threading`):
    /// the plane's name, or `serial` where the core's own scan serves it. Filled by the run
    /// (the metrics do not see the agent); empty in a summary written before it existed.
    #[serde(default)]
    pub planes: BTreeMap<String, String>,
}

/// Collects trials, counts, plot samples and throughput while a run goes.
#[derive(Debug)]
pub struct Metrics {
    names: Vec<String>,
    trial_drive: usize,
    cycle_seconds: f64,
    stride: u64,
    window: u64,
    satiation: Vec<u64>,
    /// Satiation events: (simulated seconds, drive).
    pub events: Vec<(f64, usize)>,
    trials: Vec<Trial>,
    open: Option<OpenTrial>,
    tutor_cycles: u64,
    learned_cycles: u64,
    sources: BTreeMap<String, u64>,
    modes: BTreeMap<String, u64>,
    /// Kept cycles for the plots.
    pub samples: Vec<Sample>,
    last_pose: Option<Pose>,
    cycles: u64,
    associations: usize,
    started: Option<Instant>,
    window_start: Option<(Instant, u64)>,
    window_stage: [u64; 5],
    total_stage: [u64; 5],
    throughput: Vec<ThroughputWindow>,
    wall_seconds: f64,
}

fn means(sum: [u64; 5], cycles: u64, wall_ns: f64) -> StageMeans {
    let n = cycles.max(1) as f64;
    let agent: u64 = sum.iter().sum();
    StageMeans {
        drives_ns: sum[0] as f64 / n,
        gut_feel_ns: sum[1] as f64 / n,
        emotion_ns: sum[2] as f64 / n,
        retrieval_ns: sum[3] as f64 / n,
        learning_ns: sum[4] as f64 / n,
        other_ns: ((wall_ns - agent as f64) / n).max(0.0),
    }
}

impl Metrics {
    /// Metrics for an agent with drives `names`, measuring trials of `trial_drive`, over a run
    /// of about `expected_cycles` cycles (which sets the plot decimation).
    pub fn new(names: Vec<String>, trial_drive: usize, cycle_seconds: f64, expected_cycles: u64) -> Self {
        let n = names.len();
        Self {
            names,
            trial_drive,
            cycle_seconds,
            stride: expected_cycles.div_ceil(20_000).max(1),
            window: (expected_cycles / 20).clamp(100, 50_000),
            satiation: vec![0; n],
            events: Vec::new(),
            trials: Vec::new(),
            open: None,
            tutor_cycles: 0,
            learned_cycles: 0,
            sources: BTreeMap::new(),
            modes: BTreeMap::new(),
            samples: Vec::new(),
            last_pose: None,
            cycles: 0,
            associations: 0,
            started: None,
            window_start: None,
            window_stage: [0; 5],
            total_stage: [0; 5],
            throughput: Vec::new(),
            wall_seconds: 0.0,
        }
    }

    /// The drive names.
    pub fn drive_names(&self) -> &[String] {
        &self.names
    }

    /// Index of the trial drive.
    pub fn trial_drive(&self) -> usize {
        self.trial_drive
    }

    /// Completed trials so far.
    pub fn trials(&self) -> &[Trial] {
        &self.trials
    }

    /// Satiation events per drive so far.
    pub fn satiation_counts(&self) -> &[u64] {
        &self.satiation
    }

    /// Throughput windows so far.
    pub fn throughput(&self) -> &[ThroughputWindow] {
        &self.throughput
    }

    /// Feed one cycle (what [`Observer::on_cycle`] does).
    pub fn record(&mut self, rec: &CycleRecord, pose: Pose) {
        let now = Instant::now();
        self.started.get_or_insert(now);
        let (w0, c0) = *self.window_start.get_or_insert((now, rec.cycle));
        let t = &rec.timings;
        let stage = [t.drives_ns, t.gut_feel_ns, t.emotion_ns, t.retrieval_ns, t.learning_ns];
        for (i, v) in stage.into_iter().enumerate() {
            self.window_stage[i] += v;
            self.total_stage[i] += v;
        }
        let step = self.last_pose.map_or(0.0, |p| {
            f64::from(((pose.x - p.x).powi(2) + (pose.y - p.y).powi(2)).sqrt())
        });
        self.last_pose = Some(pose);
        for (i, d) in rec.drives.iter().enumerate() {
            if d.satiation_event || rec.rbp.is_some_and(|e| e.drive == i) {
                self.satiation[i] += 1;
                self.events.push((rec.time_s, i));
            }
        }
        let tutor = rec.source == ActionSource::Tutor;
        let learned = matches!(rec.source, ActionSource::Learned { .. });
        self.tutor_cycles += u64::from(tutor);
        self.learned_cycles += u64::from(learned);
        *self.sources.entry(rec.source.label().to_string()).or_default() += 1;
        *self.modes.entry(rec.mode.name().to_string()).or_default() += 1;
        // Trials of the trial drive.
        let k = self.trial_drive;
        let pursued = rec.prime_drive == k
            && rec.mode != ThreadingMode::Undirected
            && rec.drives.get(k).is_some_and(|d| d.d < 0.0);
        if self.open.is_none() && pursued {
            self.open = Some(OpenTrial {
                start_cycle: rec.cycle,
                path_length: 0.0,
                tutor_cycles: 0,
                learned_cycles: 0,
            });
        }
        if let Some(o) = &mut self.open {
            if rec.cycle > o.start_cycle {
                o.path_length += step;
            }
            o.tutor_cycles += u64::from(tutor);
            o.learned_cycles += u64::from(learned);
            let satiated =
                rec.drives.get(k).is_some_and(|d| d.satiation_event) || rec.rbp.is_some_and(|e| e.drive == k);
            if satiated {
                let cycles = rec.cycle - o.start_cycle;
                self.trials.push(Trial {
                    start_cycle: o.start_cycle,
                    end_cycle: rec.cycle,
                    cycles,
                    seconds: cycles as f64 * self.cycle_seconds,
                    path_length: o.path_length,
                    tutor_cycles: o.tutor_cycles,
                    learned_cycles: o.learned_cycles,
                });
                self.open = None;
            }
        }
        if rec.cycle.is_multiple_of(self.stride) {
            self.samples.push(Sample {
                time_s: rec.time_s,
                pose,
                prime_drive: rec.prime_drive,
                d: rec.drives.iter().map(|d| d.d).collect(),
            });
        }
        self.cycles += 1;
        self.associations = rec.associations;
        let in_window = rec.cycle + 1 - c0;
        if in_window >= self.window {
            let wall = now.duration_since(w0).as_secs_f64();
            // The window's first cycle began before `w0`; count the cycles between stamps.
            let n = in_window - 1;
            self.throughput.push(ThroughputWindow {
                cycle: rec.cycle,
                associations: rec.associations,
                cycles_per_second: if wall > 0.0 { n as f64 / wall } else { 0.0 },
                stages: means(
                    self.window_stage,
                    in_window,
                    wall * 1e9 * in_window as f64 / n.max(1) as f64,
                ),
            });
            self.window_stage = [0; 5];
            self.window_start = Some((now, rec.cycle + 1));
        }
        if let Some(s) = self.started {
            self.wall_seconds = now.duration_since(s).as_secs_f64();
        }
    }

    /// The summary of the run so far.
    pub fn summary(&self, scenario: &str, seed: u64) -> Summary {
        let cps = if self.wall_seconds > 0.0 {
            self.cycles.saturating_sub(1) as f64 / self.wall_seconds
        } else {
            0.0
        };
        let wall_ns = self.wall_seconds * 1e9 * self.cycles as f64 / self.cycles.saturating_sub(1).max(1) as f64;
        Summary {
            scenario: scenario.to_string(),
            seed,
            cycles: self.cycles,
            simulated_seconds: self.cycles as f64 * self.cycle_seconds,
            wall_seconds: self.wall_seconds,
            cycles_per_second: cps,
            drive_names: self.names.clone(),
            satiation_events: self.names.iter().cloned().zip(self.satiation.iter().copied()).collect(),
            trial_drive: self.names.get(self.trial_drive).cloned().unwrap_or_default(),
            trials: self.trials.clone(),
            open_trial_cycles: self.open.as_ref().map(|o| self.cycles.saturating_sub(o.start_cycle)),
            tutor_cycles: self.tutor_cycles,
            learned_cycles: self.learned_cycles,
            action_sources: self.sources.clone(),
            modes: self.modes.clone(),
            associations: self.associations,
            throughput: self.throughput.clone(),
            stages: means(self.total_stage, self.cycles, wall_ns),
            planes: BTreeMap::new(),
        }
    }
}

impl Observer for Metrics {
    fn on_cycle(&mut self, view: &CycleView<'_>) -> Result<(), EvalError> {
        self.record(view.record, view.step.info.pose);
        Ok(())
    }
}

/// Least-squares slope of `ys` against their index (0 when fewer than two points):
/// [`crate::stats::index_slope`].
pub fn slope(ys: &[f64]) -> f64 {
    crate::stats::index_slope(ys).unwrap_or(0.0)
}

/// Mean of the first and of the last third of `ys` (each at least one value).
pub fn thirds(ys: &[f64]) -> Option<(f64, f64)> {
    if ys.len() < 3 {
        return None;
    }
    let k = ys.len() / 3;
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    Some((mean(&ys[..k]), mean(&ys[ys.len() - k..])))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_and_thirds() {
        assert!((slope(&[3.0, 2.0, 1.0]) + 1.0).abs() < 1e-12);
        assert_eq!(slope(&[1.0]), 0.0);
        assert_eq!(thirds(&[6.0, 5.0, 4.0, 3.0, 2.0, 1.0]), Some((5.5, 1.5)));
        assert_eq!(thirds(&[1.0, 2.0]), None);
    }
}
