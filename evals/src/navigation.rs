//! The controlled navigation protocol (S1 §5.1 and the matched-start study of S1 §6.1):
//! episodic trials in which the agent starts fasted at a fixed pose and must reach food.
//!
//! Each trial: the robot is placed at the next start pose of a fixed list; hunger is set to
//! the fasted level and the other appetitive drives to zero (the experimenter's manipulation);
//! the loop runs until hunger's satiation event or the time limit; then the meal is allowed to
//! finish. Time-to-reward, tutor time and path length are recorded per trial. The agent keeps
//! its Association Database across trials: that is what is being measured.

use serde::Serialize;
use xmmm_core::motion::ActionSource;

use crate::error::EvalError;
use crate::run::{CycleView, Observer, Run};

/// How the trials are run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Protocol {
    /// Number of trials.
    pub trials: usize,
    /// Start poses (x, y, heading in radians), used in turn.
    pub starts: Vec<(f32, f32, f32)>,
    /// Hunger CV at the start of each trial.
    pub fasted_level: f32,
    /// Cycles before a trial is given up.
    pub timeout_cycles: u64,
    /// Cycles allowed to finish the meal after the satiation event.
    pub meal_cycles: u64,
    /// Drives set to zero at each trial start (so that hunger is the prime drive).
    pub quiet_drives: Vec<String>,
    /// Cycles the agent is left to itself at the start of a trial before the tutor may
    /// intervene (the tutor guides an agent that has not found its way, S1 §5.1).
    pub tutor_delay_cycles: u64,
}

impl Default for Protocol {
    fn default() -> Self {
        Self {
            trials: 15,
            starts: vec![(0.25, -0.25, -1.0), (0.3, 0.0, 0.0), (0.1, -0.4, std::f32::consts::PI)],
            fasted_level: 0.8,
            timeout_cycles: 1500,
            meal_cycles: 150,
            quiet_drives: vec!["thirst".into(), "fatigue".into(), "nausea".into()],
            tutor_delay_cycles: 150,
        }
    }
}

/// One trial's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NavTrial {
    /// Cycles from the start to hunger's satiation event (the time limit if it failed).
    pub cycles: u64,
    /// Cycles in which the tutor supplied the action.
    pub tutor_cycles: u64,
    /// Cycles in which a learned association supplied the action.
    pub learned_cycles: u64,
    /// Metres travelled.
    pub path_length: f64,
    /// Whether hunger was satiated within the limit.
    pub success: bool,
}

/// Run the protocol on `run` (which keeps its agent and world between trials).
pub fn navigation_trials(run: &mut Run, protocol: &Protocol) -> Result<Vec<NavTrial>, EvalError> {
    navigation_trials_observed(run, protocol, &mut |_: &CycleView<'_>| Ok(()))
}

/// [`navigation_trials`], with `extra` seeing every cycle of the trials and meals (an
/// experiment's own measurements).
pub fn navigation_trials_observed(
    run: &mut Run,
    protocol: &Protocol,
    extra: &mut dyn Observer,
) -> Result<Vec<NavTrial>, EvalError> {
    let hunger = run
        .agent()
        .drive_index("hunger")
        .ok_or_else(|| EvalError::Protocol("the agent has no hunger drive".into()))?;
    let mut out = Vec::with_capacity(protocol.trials);
    for t in 0..protocol.trials {
        let (x, y, h) = protocol.starts[t % protocol.starts.len().max(1)];
        run.world_mut().place_robot(x, y, h);
        run.refresh_percept();
        let agent = run.agent_mut();
        agent.set_drive_level("hunger", protocol.fasted_level);
        for d in &protocol.quiet_drives {
            agent.set_drive_level(d, 0.0);
        }
        let mut trial = NavTrial {
            cycles: 0,
            tutor_cycles: 0,
            learned_cycles: 0,
            path_length: 0.0,
            success: false,
        };
        let mut last = run.world().pose();
        let mut done = false;
        while !done && trial.cycles < protocol.timeout_cycles {
            run.tutor_mut().set_enabled(trial.cycles >= protocol.tutor_delay_cycles);
            run.step(&mut |v: &CycleView<'_>| {
                trial.cycles += 1;
                match v.record.source {
                    ActionSource::Tutor => trial.tutor_cycles += 1,
                    ActionSource::Learned { .. } => trial.learned_cycles += 1,
                    _ => {}
                }
                let p = v.step.info.pose;
                trial.path_length += f64::from(((p.x - last.x).powi(2) + (p.y - last.y).powi(2)).sqrt());
                last = p;
                if v.record.rbp.is_some_and(|e| e.drive == hunger) || v.record.drives[hunger].satiation_event {
                    done = true;
                }
                extra.on_cycle(v)
            })?;
        }
        run.tutor_mut().set_enabled(true);
        trial.success = done;
        if done {
            run.run(protocol.meal_cycles, extra)?;
        }
        out.push(trial);
    }
    Ok(out)
}
