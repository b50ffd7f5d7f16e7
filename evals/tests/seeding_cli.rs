//! `xmmm seed` and `xmmm run --seeds` end to end, and bad input: a triple file with invalid
//! JSON lines, missing fields, huge strings, control characters and unknown percepts is
//! processed line by line with a per-line report, exits non-zero only when nothing valid
//! remains, and seeds nothing invalid.

mod common;

use std::process::Command;

use common::temp_dir;
use xmmm_evals::seed::{apply_seed_file, world_agent};
use xmmm_seeding::seeds::read_seed_file;
use xmmm_sim::WorldKind;

fn xmmm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_xmmm"))
}

const GOOD: [&str; 2] = [
    r#"{"context":"hungry; brown seen ahead, stronger when closer","action":"approach and move toward it","outcome":"hunger relieved","confidence":0.9}"#,
    r#"{"context":"tired and exhausted","action":"stay still and rest","outcome":"rested","confidence":0.6,"percepts":["floor.white"]}"#,
];

#[test]
fn a_bad_triple_file_is_reported_line_by_line_and_only_valid_triples_are_seeded() {
    let dir = temp_dir("seed-bad");
    let huge = "x".repeat(100_000);
    let lines = [
        GOOD[0].to_string(),
        "{this is not json".to_string(),
        r#"{"context":"hungry","action":"approach"}"#.to_string(),
        format!(r#"{{"context":"{huge}","action":"a","outcome":"b","confidence":0.5}}"#),
        "{\"context\":\"hungry\\u0000\",\"action\":\"approach\",\"outcome\":\"fed\",\"confidence\":0.5}".to_string(),
        r#"{"context":"hungry","action":"approach","outcome":"fed","confidence":0.5,"percepts":["camera.99.plaid"]}"#
            .to_string(),
        r#"{"context":"the tax office is closed","action":"approach","outcome":"fed","confidence":0.5}"#.to_string(),
        GOOD[1].to_string(),
    ];
    let triples = dir.join("triples.jsonl");
    std::fs::write(&triples, lines.join("\n") + "\n").unwrap();
    let seeds = dir.join("seeds.jsonl");
    let out = xmmm()
        .args([
            "seed",
            "--world",
            "troopy",
            "--matcher",
            "lexical",
            "--quiet",
            "--source",
        ])
        .arg(format!("file:{}", triples.display()))
        .arg("--out")
        .arg(&seeds)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stderr}");
    for (line, what) in [
        (2, "invalid JSON"),
        (3, "missing or mistyped field `outcome`"),
        (4, "more than"),
        (5, "control character"),
        (6, "unknown percept"),
    ] {
        assert!(
            stderr.contains(&format!("triples.jsonl:{line}: "))
                && stderr
                    .lines()
                    .any(|l| l.contains(&format!(":{line}: ")) && l.contains(what)),
            "line {line} reported as {what:?}\n{stderr}"
        );
    }
    assert!(
        stderr.contains("line 7") && stderr.contains("grounds to no drive"),
        "{stderr}"
    );
    assert!(stdout.contains("2 seeds written"), "{stdout}");
    let records = read_seed_file(&seeds).unwrap();
    assert_eq!(records.len(), 2);
    assert_eq!(records[0].prime_drive, "hunger");
    assert_eq!(
        records[0].provenance.context,
        "hungry; brown seen ahead, stronger when closer"
    );
    assert!(records[0].provenance.source.starts_with("file:"));
    assert_eq!(records[1].sensory.keys().collect::<Vec<_>>(), ["floor.white"]);

    // The seed file starts an agent: exactly the two seeds enter, with provenance.
    let mut agent = world_agent(WorldKind::Troopy).unwrap();
    assert_eq!(apply_seed_file(&mut agent, &seeds).unwrap(), 2);
    assert_eq!(agent.associations().len(), 2);
    let run_dir = dir.join("run");
    let ok = xmmm()
        .args(["run", "--cycles", "30", "--quiet", "--no-plots", "--seeds"])
        .arg(&seeds)
        .arg("--out")
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));

    // Nothing valid: non-zero exit, no seed file.
    let all_bad = dir.join("bad.jsonl");
    std::fs::write(&all_bad, lines[1..6].join("\n")).unwrap();
    let none = dir.join("none.jsonl");
    let out = xmmm()
        .args([
            "seed",
            "--world",
            "simmy",
            "--matcher",
            "lexical",
            "--quiet",
            "--source",
        ])
        .arg(format!("file:{}", all_bad.display()))
        .arg("--out")
        .arg(&none)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no seed could be made"));
    assert!(!none.exists());

    // A seed file that does not fit the agent is an input error naming the record.
    let mut text = std::fs::read_to_string(&seeds).unwrap();
    text = text.replace("\"hunger\"", "\"appetite\"");
    let misfit = dir.join("misfit.jsonl");
    std::fs::write(&misfit, text).unwrap();
    let out = xmmm()
        .args(["run", "--cycles", "5", "--quiet", "--no-plots", "--seeds"])
        .arg(&misfit)
        .arg("--out")
        .arg(dir.join("run2"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("appetite"));
}

#[test]
fn the_curriculum_is_written_edited_and_read_back() {
    let dir = temp_dir("seed-curriculum");
    let triples = dir.join("t.jsonl");
    std::fs::write(&triples, GOOD.join("\n")).unwrap();
    let cur = dir.join("curriculum.json");
    let out = xmmm()
        .args([
            "seed",
            "--world",
            "simmy",
            "--matcher",
            "lexical",
            "--quiet",
            "--source",
        ])
        .arg(format!("file:{}", triples.display()))
        .arg("--out")
        .arg(dir.join("s.jsonl"))
        .arg("--write-curriculum")
        .arg(&cur)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c = xmmm_seeding::curriculum::Curriculum::load(&cur).unwrap();
    assert_eq!(c.world, "simmy");
    let domains: Vec<&str> = c.domains.iter().map(|d| d.name.as_str()).collect();
    for d in [
        "homeostasis",
        "spatial navigation",
        "physical manipulation",
        "causal reasoning",
    ] {
        assert!(domains.contains(&d), "{domains:?}");
    }
    assert!(c.queries().any(|q| q.id == "hunger/camera.3.yellow"));
}
