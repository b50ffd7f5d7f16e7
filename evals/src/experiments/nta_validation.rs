//! `nta-validation` — S4 Step 3: the Neural Threading Accelerator against serial threading on
//! the navigation and problem-solving tasks, at the same database size.
//!
//! S4 Step 3: "validate that the top-ranked returned association (Eq. H2.6) matches or improves
//! on the serial threading result under benchmark tasks (navigation to reward source, …).
//! Success criterion: threading-based task completion rate … equal to or better than serial
//! XMMM at equivalent database size, with ≥ 10× reduction in threading latency."
//!
//! Per seed, one trained state, two arms that differ only in the threading seam:
//!
//! - **serial**: the serial agent (no plane on any seam);
//! - **nta**: the same state with `threading = "nta"` (the scenario's default NTA: USearch, f32,
//!   K = 100 threads of m = 10), every other seam serial.
//!
//! Tasks, tutor off, learning on:
//!
//! 1. **navigation, changed starts**: trained on the matched navigation protocol of
//!    [`crate::navigation`] (as `lesion`), tested from start poses never used in training
//!    ([`super::lesion::CHANGED_STARTS`]), where S1 §5.5 finds threading needed;
//! 2. **navigation, familiar starts**: the training poses;
//! 3. **problem solving**: trained on the rewarding red button of `problem-solving`, the reward
//!    moved to blue without cues, one search trial.
//!
//! Threading latency is measured inside the nta arm: every call through the `Threading` seam
//! runs the NTA and then, on the same seeds, query and database, the core's serial step
//! ([`SerialScan`]'s one-association threading), whose answer is discarded; both are timed.
//! Each run's first NTA call builds its index over the database so far; it is reported apart.
//! The serial agent itself runs no threading step beside its exact retrieval (the exact top-k
//! already holds whatever a step would add), so this shadow step is its threading latency at
//! the same database size.
//!
//! Criteria: for each task, the 95% CI of the per-seed completion difference (nta − serial)
//! does not lie below 0; and the per-seed ratio of the median serial step to the median NTA
//! call has its 95% CI above 10.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::Serialize;
use xmmm_core::agent::Planes;
use xmmm_core::association::AssociationId;
use xmmm_core::seams::{AssociationView, ContextQuery, SerialScan, Threading};
use xmmm_sim::Colour;

use super::figures::{self, Axes, Series};
use super::lesion::{ArmTest, CHANGED_STARTS, copy_into, test_protocol, test_run, train};
use super::problem_solving::{Search, layout_without_food, search};
use super::{Config, ExperimentInfo, Report, fmt_ci, over_seeds};
use crate::error::EvalError;
use crate::navigation::{Protocol, navigation_trials};
use crate::planes::{PlanesSection, ThreadingArm, build_planes};
use crate::run::Run;
use crate::stats;

/// One threading call's times, ns: (the plane, the serial step on the same input), and |A|.
type CallTimes = (u64, u64, usize);

/// What a shadowed plane recorded: every call but the first, and the first calls (each builds
/// the plane's index over the database so far), ns.
#[derive(Debug, Default)]
struct Recorded {
    calls: Vec<CallTimes>,
    first_calls: Vec<u64>,
}

/// A threading plane timed beside the serial step it stands in for (see the module doc).
struct Shadowed {
    plane: Box<dyn Threading + Send>,
    serial: SerialScan,
    first: bool,
    times: Arc<Mutex<Recorded>>,
}

impl Threading for Shadowed {
    fn thread(
        &mut self,
        view: &AssociationView<'_>,
        seeds: &[AssociationId],
        query: &ContextQuery<'_>,
        out: &mut Vec<AssociationId>,
    ) {
        let t = Instant::now();
        self.plane.thread(view, seeds, query, out);
        let plane_ns = t.elapsed().as_nanos() as u64;
        let mut discarded = Vec::new();
        let t = Instant::now();
        self.serial.thread(view, seeds, query, &mut discarded);
        let serial_ns = t.elapsed().as_nanos() as u64;
        if let Ok(mut times) = self.times.lock() {
            if std::mem::take(&mut self.first) {
                times.first_calls.push(plane_ns);
            } else {
                times.calls.push((plane_ns, serial_ns, view.len()));
            }
        }
    }

    fn name(&self) -> &'static str {
        self.plane.name()
    }
}

/// The nta arm's planes: the scenario's default NTA on the threading seam, shadowed.
fn nta_planes(times: &Arc<Mutex<Recorded>>) -> Planes {
    let section = PlanesSection {
        threading: ThreadingArm::Nta,
        ..PlanesSection::default()
    };
    let built = build_planes(&section);
    Planes {
        threading: built.threading.map(|plane| {
            Box::new(Shadowed {
                plane,
                serial: SerialScan::new(),
                first: true,
                times: Arc::clone(times),
            }) as Box<dyn Threading + Send>
        }),
        ..Planes::default()
    }
}

/// The protocol.
#[derive(Clone, Debug, Serialize)]
pub struct NtaProtocol {
    /// Navigation training (tutor after its delay).
    pub training: Protocol,
    /// Navigation test trials per condition and arm (tutor off).
    pub test_trials: usize,
    /// Problem-solving training trials (red rewarding).
    pub button_training_trials: usize,
    /// The problem-solving search limit, cycles.
    pub search_cycles: u64,
}

/// One arm's results.
#[derive(Clone, Debug, Serialize)]
pub struct ArmResult {
    /// Navigation from changed starts.
    pub changed: ArmTest,
    /// Navigation from the training starts.
    pub familiar: ArmTest,
    /// The problem-solving search.
    pub search: Search,
}

/// One seed's result.
#[derive(Clone, Debug, Serialize)]
pub struct SeedResult {
    /// Associations after navigation training.
    pub associations: usize,
    /// The serial arm.
    pub serial: ArmResult,
    /// The nta arm.
    pub nta: ArmResult,
    /// Threading calls of the nta arm but each run's first (which builds the NTA's index):
    /// median NTA ns, median serial-step ns, calls, mean |A|.
    pub latency: (f64, f64, usize, f64),
    /// The median of each run's first NTA call (the index build), ns.
    pub first_call_ns: f64,
    /// Up to 200 of those calls, evenly spaced: (|A|, NTA µs, serial step µs).
    pub calls: Vec<(usize, f64, f64)>,
    /// Whether the two arms' trials were identical (same outcome and cycles in every trial).
    pub identical: bool,
}

fn median_u64(v: impl Iterator<Item = u64>) -> f64 {
    let v: Vec<f64> = v.map(|x| x as f64).collect();
    stats::median(&v).unwrap_or(f64::NAN)
}

fn run_seed(config: &Config, seed: u64, p: &NtaProtocol) -> Result<SeedResult, EvalError> {
    let times = Arc::new(Mutex::new(Recorded::default()));
    // Navigation.
    let (resolved, _, run) = train(config, seed, &p.training)?;
    let trained = run.agent();
    let params = trained.params().clone();
    let changed = test_protocol(&p.training, p.test_trials, CHANGED_STARTS.to_vec());
    let familiar = test_protocol(&p.training, p.test_trials, p.training.starts.clone());
    let nav = |planes: &dyn Fn() -> Planes| -> Result<(ArmTest, ArmTest), EvalError> {
        Ok((
            test_run(&mut copy_into(&resolved, trained, params.clone(), planes())?, &changed)?,
            test_run(&mut copy_into(&resolved, trained, params.clone(), planes())?, &familiar)?,
        ))
    };
    let serial_nav = nav(&Planes::default)?;
    let nta_nav = nav(&|| nta_planes(&times))?;
    // Problem solving: trained on red, searched for blue.
    let layout = layout_without_food(config, seed)?;
    let mut button_run = Run::new(&layout)?;
    navigation_trials(
        &mut button_run,
        &Protocol {
            trials: p.button_training_trials,
            ..Protocol::default()
        },
    )?;
    let start = Protocol::default().starts[0];
    let searched = |planes: Planes| -> Result<Search, EvalError> {
        let trained = button_run.agent();
        let mut run = copy_into(&layout, trained, trained.params().clone(), planes)?;
        run.world_mut()
            .set_rewarding_button(Some(Colour::Blue))
            .map_err(|source| EvalError::Sim {
                context: "switching the rewarding button".into(),
                source,
            })?;
        search(&mut run, start, p.search_cycles)
    };
    let serial_search = searched(Planes::default())?;
    let nta_search = searched(nta_planes(&times))?;
    let (times, first_calls) = times
        .lock()
        .map(|t| (t.calls.clone(), t.first_calls.clone()))
        .unwrap_or_default();
    let first_call_ns = median_u64(first_calls.into_iter());
    let latency = (
        median_u64(times.iter().map(|t| t.0)),
        median_u64(times.iter().map(|t| t.1)),
        times.len(),
        times.iter().map(|t| t.2 as f64).sum::<f64>() / times.len().max(1) as f64,
    );
    let every = times.len().div_ceil(200).max(1);
    let calls = times
        .iter()
        .step_by(every)
        .map(|&(plane, step, n)| (n, plane as f64 / 1e3, step as f64 / 1e3))
        .collect();
    let same = |a: &ArmTest, b: &ArmTest| {
        a.trials.len() == b.trials.len()
            && a.trials
                .iter()
                .zip(&b.trials)
                .all(|(x, y)| x.success == y.success && x.cycles == y.cycles)
    };
    let identical = same(&serial_nav.0, &nta_nav.0)
        && same(&serial_nav.1, &nta_nav.1)
        && serial_search.success == nta_search.success
        && serial_search.cycles == nta_search.cycles;
    Ok(SeedResult {
        associations: trained.associations().len(),
        serial: ArmResult {
            changed: serial_nav.0,
            familiar: serial_nav.1,
            search: serial_search,
        },
        nta: ArmResult {
            changed: nta_nav.0,
            familiar: nta_nav.1,
            search: nta_search,
        },
        latency,
        first_call_ns,
        calls,
        identical,
    })
}

/// Run the experiment.
pub fn run(info: &ExperimentInfo, config: &Config) -> Result<Report, EvalError> {
    let p = NtaProtocol {
        training: Protocol {
            trials: config.pick(15, 6),
            ..Protocol::default()
        },
        test_trials: config.pick(6, 3),
        button_training_trials: config.pick(12, 6),
        search_cycles: config.pick(3000, 1500),
    };
    let results = over_seeds(config, |s| run_seed(config, s, &p))?;
    let mut report = Report::new(info, config, serde_json::to_value(&p).unwrap_or_default());
    let b = &config.bootstrap;
    let per = |f: &dyn Fn(&SeedResult) -> f64| -> Vec<f64> { results.iter().map(|(_, r)| f(r)).collect() };
    report.metric("associations after training", "", &per(&|r| r.associations as f64), b);
    type Pick = fn(&ArmResult) -> f64;
    let tasks: [(&str, Pick); 3] = [
        ("navigation, changed starts", |a| a.changed.success()),
        ("navigation, familiar starts", |a| a.familiar.success()),
        ("problem solving", |a| f64::from(u8::from(a.search.success))),
    ];
    for (task, pick) in tasks {
        report.metric(&format!("{task}: serial completion"), "", &per(&|r| pick(&r.serial)), b);
        report.metric(&format!("{task}: nta completion"), "", &per(&|r| pick(&r.nta)), b);
        let diff = b.ci(&per(&|r| pick(&r.nta) - pick(&r.serial)), stats::mean);
        report.criterion(
            format!(
                "{task}: the NTA's task completion is at least the serial agent's (the 95% CI of the per-seed \
                 difference, nta − serial, does not lie below 0)"
            ),
            format!("completion difference {}", fmt_ci(&diff)),
            diff.is_some_and(|i| i.high >= 0.0),
        );
    }
    report.metric("nta: threading calls per seed", "", &per(&|r| r.latency.2 as f64), b);
    report.metric("nta: mean |A| at a threading call", "", &per(&|r| r.latency.3), b);
    report.metric("nta: median NTA call", "µs", &per(&|r| r.latency.0 / 1e3), b);
    report.metric(
        "nta: median serial step, same input",
        "µs",
        &per(&|r| r.latency.1 / 1e3),
        b,
    );
    report.metric(
        "nta: first call of a run (builds the index)",
        "ms",
        &per(&|r| r.first_call_ns / 1e6),
        b,
    );
    let ratio = per(&|r| r.latency.1 / r.latency.0);
    report.metric("threading latency ratio, serial step / NTA", "×", &ratio, b);
    let ratio_ci = b.ci(&ratio, stats::mean);
    report.criterion(
        "≥ 10× reduction in threading latency at the same database size (the 95% CI of the per-seed ratio, \
         median serial step / median NTA call, lies above 10)",
        format!("ratio {}", fmt_ci(&ratio_ci)),
        ratio_ci.is_some_and(|i| i.low > 10.0),
    );
    report.metric(
        "seeds whose two arms ran identical trials",
        "",
        &per(&|r| f64::from(u8::from(r.identical))),
        b,
    );
    report.notes.push(
        "The nta arm's NTA can add candidates, never choose one: the Linking Algorithm re-scores everything it \
         returns beside the exact top-k of the serial retrieval, so its decisions equal the serial agent's \
         unless a thread reaches a better-scoring association that the exact top-k lacks, which cannot happen \
         (the exact top-k holds the best by the same score). Equal completion is therefore expected; the \
         latency criterion is the one the database size decides."
            .into(),
    );
    report.set_per_seed(&results);
    if let (Some(out), true) = (&config.out, config.plots) {
        let scatter = |name: &str, pick: fn(&(usize, f64, f64)) -> f64| Series {
            name: name.into(),
            points: results
                .iter()
                .flat_map(|(_, r)| r.calls.iter().map(|c| (c.0 as f64, pick(c).max(1e-3).log10())))
                .collect(),
            markers_only: true,
            ..Series::default()
        };
        figures::lines(
            &out.join("threading_latency.png"),
            &Axes {
                title: "S4 Step 3: one threading call against |A| (up to 200 per seed; first calls, which build the index, left out)".into(),
                x: "|A| at the call".into(),
                y: "log₁₀ of µs per call".into(),
                y_zero: false,
            },
            &[
                scatter("NTA, K = 100, m = 10", |c| c.1),
                scatter("serial step, same input", |c| c.2),
            ],
        )?;
    }
    Ok(report)
}
