//! Where the cycles of the matched navigation trials go (the protocol of
//! `evals/tests/learning.rs`): by third of the trials, the prime drive, the action's source
//! under each prime drive, and the satiation events and RBP runs by drive, summed over seeds.
//! Meals are left out (from hunger's satiation event to the next trial's start).
//!
//! ```sh
//! cargo run --release -p xmmm-evals --example nav_probe -- 21,22,23,24,25,26,27,28 [--trial N] [--set KEY=VALUE ...]
//! ```
//!
//! `--trial N` also prints every cycle of trial N (0-based) of each seed: pose, prime drive
//! and its D, hunger's ES and D, the BSOR override in force, threading mode, the action's
//! source and the action, and the world's events.

use std::collections::BTreeMap;

use xmmm_core::ParamSetting;
use xmmm_core::motion::ActionSource;
use xmmm_evals::Scenario;
use xmmm_evals::navigation::{Protocol, navigation_trials_observed};
use xmmm_evals::run::{CycleView, Run};

type Tally = BTreeMap<(usize, String), u64>;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let seeds: Vec<u64> = args
        .next()
        .unwrap_or_else(|| "21,22,23,24".into())
        .split(',')
        .map(str::parse)
        .collect::<Result<_, _>>()?;
    let (mut show, mut settings) = (None, Vec::<ParamSetting>::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--trial" => show = Some(args.next().unwrap_or_default().parse::<usize>()?),
            "--set" => settings.push(args.next().unwrap_or_default().parse()?),
            other => anyhow::bail!("unknown argument {other:?} (SEEDS [--trial N] [--set KEY=VALUE ...])"),
        }
    }
    let protocol = Protocol::default();
    let (mut pd, mut source, mut satiation, mut rbp) = (Tally::new(), Tally::new(), Tally::new(), Tally::new());
    for &seed in &seeds {
        let mut s = Scenario::default_scenario()?;
        s.seed = seed;
        s.params = s.params.with_settings(&settings)?;
        let mut run = Run::new(&s.resolve("default")?)?;
        let names: Vec<String> = run.agent().spec().drives.iter().map(|d| d.name.clone()).collect();
        let hunger = run.agent().drive_index("hunger").expect("Troopy has hunger");
        let (mut trial, mut in_meal, mut prev_es) = (0usize, false, protocol.fasted_level);
        let mut observe = |v: &CycleView<'_>| {
            let rec = v.record;
            let es = rec.drives[hunger].es;
            // A trial starts where the protocol sets hunger back to the fasted level.
            if prev_es < protocol.fasted_level - 0.05 && es >= protocol.fasted_level - 0.01 {
                in_meal = false;
                trial += 1;
            }
            prev_es = es;
            in_meal |= rec.satiation_events.contains(&hunger);
            if in_meal {
                return Ok(());
            }
            let third = (trial * 3 / protocol.trials).min(2);
            let prime = names[rec.prime_drive].clone();
            let from = match &rec.source {
                ActionSource::Reflex { name } => format!("reflex {name}"),
                other => other.label().to_string(),
            };
            if show == Some(trial) {
                let p = v.step.info.pose;
                let detail = match &rec.source {
                    ActionSource::Learned { association, score } => format!("#{} IF·sim {score:.2}", association.0),
                    _ => String::new(),
                };
                let bsor = match rec.bsor.in_force {
                    Some((m, sign)) => format!(" BSOR {sign:?} {m:.2}"),
                    None => String::new(),
                };
                println!(
                    "seed {seed} trial {trial} cycle {}: ({:+.2}, {:+.2}, {:+4.0}°) PD {prime} D {:+.2} (hunger ES {:.3} D {:+.3}){bsor} {:?}; {from} {detail} → {:?} {:?}",
                    rec.cycle,
                    p.x,
                    p.y,
                    p.heading.to_degrees(),
                    rec.drives[rec.prime_drive].d,
                    es,
                    rec.drives[hunger].d,
                    rec.mode,
                    rec.action,
                    v.step.info.events
                );
            }
            *source.entry((third, format!("{from} / {prime}"))).or_default() += 1;
            *pd.entry((third, prime)).or_default() += 1;
            for &d in &rec.satiation_events {
                *satiation.entry((third, names[d].clone())).or_default() += 1;
            }
            if let Some(e) = &rec.rbp {
                *rbp.entry((third, names[e.drive].clone())).or_default() += 1;
            }
            Ok(())
        };
        navigation_trials_observed(&mut run, &protocol, &mut observe)?;
    }
    let set: Vec<String> = settings.iter().map(ToString::to_string).collect();
    println!(
        "seeds {seeds:?}, settings [{}]; cycles by third of the trials, meals left out",
        set.join(", ")
    );
    for (title, tally) in [
        ("prime drive", &pd),
        ("source / prime drive", &source),
        ("satiation events", &satiation),
        ("RBP runs", &rbp),
    ] {
        println!("{title}:");
        for third in 0..3 {
            let mut rows: Vec<(&String, u64)> = tally
                .iter()
                .filter(|((t, _), _)| *t == third)
                .map(|((_, k), n)| (k, *n))
                .collect();
            rows.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
            let total: u64 = rows.iter().map(|r| r.1).sum();
            let shown: Vec<String> = rows.iter().take(12).map(|(k, n)| format!("{k} {n}")).collect();
            println!("  third {} ({total}): {}", third + 1, shown.join(", "));
        }
    }
    Ok(())
}
