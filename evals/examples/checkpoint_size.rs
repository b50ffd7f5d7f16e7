//! Checkpoint save and load time and file size at 10⁵ and 10⁶ associations (reported, not
//! asserted). The agent is `xmmm_core::synthetic::clustered_agent` (44 sensory channels, 20
//! drives), the one `core/benches/cycle.rs` uses, its database filled directly.
//!
//! Run with `cargo run --release -p xmmm-evals --example checkpoint_size [DIR]` (DIR defaults
//! to the system temporary directory; the files are removed afterwards).

use std::time::Instant;

use xmmm_core::synthetic::clustered_agent;
use xmmm_evals::checkpoint;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(std::env::temp_dir, std::path::PathBuf::from);
    println!("|A|        file MB   save s   load s   (44 sensory channels, 20 drives; anchor width 64)");
    for n in [100_000usize, 1_000_000] {
        let (agent, _) = clustered_agent(n, 44, 20, 7);
        let path = dir.join(format!("xmmm-checkpoint-size-{n}.ckpt"));
        let t = Instant::now();
        let bytes = checkpoint::save(&path, &agent, "checkpoint_size", 7)?;
        let save = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let ck = checkpoint::load(&path)?;
        let load = t.elapsed().as_secs_f64();
        assert!(ck.state == *agent.state(), "round trip differs");
        println!("{n:<10} {:>8.1} {save:>8.3} {load:>8.3}", bytes as f64 / 1e6);
        std::fs::remove_file(&path)?;
    }
    Ok(())
}
