//! Measures world steps per second of the default Troopy arena under random actions
//! (`cargo run -p xmmm-sim --release --example speed`).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use xmmm_sim::{SimWorld, World, random_command};

fn main() {
    for (name, mut world) in [("troopy", SimWorld::troopy()), ("simmy", SimWorld::simmy())] {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        world.reset(1);
        let steps = 200_000;
        let start = Instant::now();
        let mut food = 0u64;
        for _ in 0..steps {
            let step = world.step(&random_command(&mut rng));
            food += u64::from(step.observation.body[0] > 0.5);
        }
        let secs = start.elapsed().as_secs_f64();
        println!(
            "{name}: {steps} steps in {secs:.3} s = {:.0} steps/s ({food} food cycles)",
            steps as f64 / secs
        );
    }
}
