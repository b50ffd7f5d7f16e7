//! Write the seed corpus for the `cargo fuzz` targets of `fuzz/`: a checkpoint of an agent
//! that has lived 400 cycles (raw and in the framed form), the default scenario, and a
//! parameter table.
//!
//! ```text
//! cargo run --release -p xmmm-evals --example fuzz_corpus      # writes fuzz/corpus/*/seed-*
//! ```

use std::path::Path;

use anyhow::Result;
use xmmm_evals::{CycleView, Run, Scenario, checkpoint, fuzzing};

fn main() -> Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus");
    let mut s = Scenario::default_scenario()?;
    s.cycles = 400;
    s.seed = 3;
    let resolved = s.resolve("fuzz-seed")?;
    let mut run = Run::new(&resolved)?;
    run.run(400, &mut |_: &CycleView<'_>| Ok(()))?;
    let tmp = std::env::temp_dir().join(format!("xmmm-fuzz-seed-{}.ckpt", std::process::id()));
    checkpoint::save(&tmp, run.agent(), "fuzz-seed", 3)?;
    let file = std::fs::read(&tmp)?;
    std::fs::remove_file(&tmp)?;
    let seeds: [(&str, Vec<u8>); 4] = [
        ("checkpoint_bytes", file.clone()),
        ("checkpoint_framed", fuzzing::framed_input(&file)),
        ("scenario_text", include_bytes!("../scenarios/default.toml").to_vec()),
        ("params_text", b"alpha = 0.9\nk_tc = 5\nif_init = 0.01\n".to_vec()),
    ];
    for (target, bytes) in seeds {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("seed-0"), &bytes)?;
        println!("{}: {} bytes", dir.display(), bytes.len());
    }
    Ok(())
}
