//! Train/validation/test splits of procedurally generated Troopy arenas, with explicit
//! factors, disjoint seed ranges, a content hash of every layout and the overlap report.
//!
//! Every layout is fully determined by (generator version, split, index): the split's first
//! seed plus the index is the *layout seed*; the sim generator (`xmmm_sim::generate`) is tried
//! with generator seeds `256 · layout seed + k` (k < 256, so the ranges of different splits
//! never meet) until the layout satisfies the split's factor constraints; then the split's
//! own factors are applied (rewarding button colour, the novel prop). The hash of a layout is
//! FNV-1a of its canonical TOML with the name blanked (the name carries the seed, so hashing
//! it would make every layout trivially unique).

use std::collections::BTreeSet;

use rand::seq::IndexedRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use xmmm_sim::{Colour, GeneratorConfig, Layout, ObjectKind, ObjectSpec, WorldKind, generate};

use crate::error::EvalError;

/// The version of this split definition (bump when any factor or range changes).
pub const SPLIT_VERSION: u32 = 1;

/// A half of the arena, for placing the food source or the pain band.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Half {
    /// Anywhere.
    Any,
    /// y > 0.
    North,
    /// y < 0.
    South,
    /// x > 0.
    East,
    /// x < 0.
    West,
}

impl Half {
    fn contains(self, x: f32, y: f32) -> bool {
        match self {
            Half::Any => true,
            Half::North => y > 0.0,
            Half::South => y < 0.0,
            Half::East => x > 0.0,
            Half::West => x < 0.0,
        }
    }
}

/// The factors of one split.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factors {
    /// Arena radius range [min, max], metres.
    pub arena_radius: [f32; 2],
    /// Where the food source lies.
    pub food: Half,
    /// Where the pain band's centre lies.
    pub pain: Half,
    /// Colours the rewarding (food-dispensing) button may have.
    pub rewarding: Vec<Colour>,
    /// Add a black box obstacle (a prop never present in training; black is never seen by
    /// the camera on any solid in training).
    pub novel_prop: bool,
}

impl Factors {
    /// The training distribution.
    pub fn training() -> Self {
        Self {
            arena_radius: [0.50, 0.60],
            food: Half::North,
            pain: Half::East,
            rewarding: vec![Colour::Red, Colour::Green],
            novel_prop: false,
        }
    }
}

/// One split: a name, a first layout seed, a size and factors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitSpec {
    /// Name, e.g. `test_iid`.
    pub name: String,
    /// What it holds out, in words.
    pub description: String,
    /// First layout seed.
    pub first_seed: u64,
    /// The factors.
    pub factors: Factors,
    /// Used only by `--size full` (never while developing or tuning).
    pub sealed: bool,
}

/// The pre-registered splits: train, validation, the IID test set, five held-out-factor
/// sets and the sealed combined-shift set.
pub fn standard_splits() -> Vec<SplitSpec> {
    let t = Factors::training;
    let spec = |name: &str, description: &str, first_seed: u64, factors: Factors, sealed: bool| SplitSpec {
        name: name.into(),
        description: description.into(),
        first_seed,
        factors,
        sealed,
    };
    vec![
        spec("train", "training distribution", 0, t(), false),
        spec(
            "validation",
            "training distribution, disjoint seeds (tuning only)",
            100_000,
            t(),
            false,
        ),
        spec(
            "test_iid",
            "training distribution, disjoint seeds",
            1_000_000,
            t(),
            false,
        ),
        spec(
            "ood_food_relocated",
            "food source in the southern half (north in training)",
            2_000_000,
            Factors {
                food: Half::South,
                ..t()
            },
            false,
        ),
        spec(
            "ood_pain_relocated",
            "pain band in the western half (east in training)",
            2_100_000,
            Factors {
                pain: Half::West,
                ..t()
            },
            false,
        ),
        spec(
            "ood_larger_arena",
            "arena radius 0.70-0.80 m (0.50-0.60 in training)",
            2_200_000,
            Factors {
                arena_radius: [0.70, 0.80],
                ..t()
            },
            false,
        ),
        spec(
            "ood_unseen_reward_colour",
            "rewarding button blue or yellow (red or green in training)",
            2_300_000,
            Factors {
                rewarding: vec![Colour::Blue, Colour::Yellow],
                ..t()
            },
            false,
        ),
        spec(
            "ood_novel_prop",
            "a black box obstacle, a prop never present in training",
            2_400_000,
            Factors {
                novel_prop: true,
                ..t()
            },
            false,
        ),
        spec(
            "sealed_all_shifts",
            "every held-out factor at once (sealed: --size full only)",
            9_000_000,
            Factors {
                arena_radius: [0.70, 0.80],
                food: Half::South,
                pain: Half::West,
                rewarding: vec![Colour::Blue, Colour::Yellow],
                novel_prop: true,
            },
            true,
        ),
    ]
}

/// One generated layout with its seed and hash.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitLayout {
    /// The layout seed (split's first seed + index).
    pub seed: u64,
    /// The generator seed that produced it.
    pub generator_seed: u64,
    /// The layout.
    pub layout: Layout,
    /// [`layout_hash`].
    pub hash: u64,
}

/// A split's layouts.
#[derive(Clone, Debug, PartialEq)]
pub struct Split {
    /// Its definition.
    pub spec: SplitSpec,
    /// Its layouts, in index order.
    pub layouts: Vec<SplitLayout>,
}

/// FNV-1a of the canonical TOML with the name blanked.
pub fn layout_hash(layout: &Layout) -> u64 {
    let mut l = layout.clone();
    l.name.clear();
    l.content_hash()
}

fn object(layout: &Layout, kind: ObjectKind) -> Option<&ObjectSpec> {
    layout.objects.iter().find(|o| o.kind == kind)
}

/// Place a black box obstacle clear of every object and the robot (deterministic in `rng`).
fn add_prop(layout: &mut Layout, rng: &mut ChaCha8Rng) -> bool {
    let r = layout.arena.radius.unwrap_or(0.5);
    let size = 0.08;
    for _ in 0..2000 {
        let rho = (r - 0.08) * rng.random::<f32>().sqrt();
        let a = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let (x, y) = (rho * a.cos(), rho * a.sin());
        let extent = size * std::f32::consts::FRAC_1_SQRT_2;
        let clear = layout.objects.iter().all(|o| {
            let d = ((o.x - x).powi(2) + (o.y - y).powi(2)).sqrt();
            d > o.extent() + extent + 0.05
        }) && ((layout.robot.x - x).powi(2) + (layout.robot.y - y).powi(2)).sqrt()
            > layout.robot.radius + extent + 0.08;
        if clear {
            layout.objects.push(ObjectSpec {
                name: "novel_prop".into(),
                kind: ObjectKind::Obstacle,
                colour: Colour::Black,
                x,
                y,
                angle_deg: 0.0,
                radius: None,
                size: Some([size, size]),
            });
            if layout.validate().is_ok() {
                return true;
            }
            layout.objects.pop();
        }
    }
    false
}

/// Generate layout `index` of `spec`.
pub fn generate_layout(spec: &SplitSpec, index: u64) -> Result<SplitLayout, EvalError> {
    let seed = spec.first_seed + index;
    let f = &spec.factors;
    let config = GeneratorConfig {
        arena_radius: f.arena_radius,
        ..GeneratorConfig::default()
    };
    for k in 0..256u64 {
        let generator_seed = 256 * seed + k;
        let mut layout = generate(WorldKind::Troopy, generator_seed, &config).map_err(|source| EvalError::Sim {
            context: format!("split {} layout {index}", spec.name),
            source,
        })?;
        let food_ok = object(&layout, ObjectKind::FoodSource).is_some_and(|o| f.food.contains(o.x, o.y));
        let pain_ok = object(&layout, ObjectKind::PainBand).is_some_and(|o| f.pain.contains(o.x, o.y));
        if !(food_ok && pain_ok) {
            continue;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(generator_seed ^ 0x5eed_f00d);
        if let Some(&c) = f.rewarding.choose(&mut rng) {
            layout.buttons.rewarding = Some(c);
        }
        if f.novel_prop && !add_prop(&mut layout, &mut rng) {
            continue;
        }
        layout.name = format!("{}_{index}", spec.name);
        layout.validate().map_err(|source| EvalError::Sim {
            context: format!("split {} layout {index}", spec.name),
            source,
        })?;
        let hash = layout_hash(&layout);
        return Ok(SplitLayout {
            seed,
            generator_seed,
            layout,
            hash,
        });
    }
    Err(EvalError::Protocol(format!(
        "split {}: no generator seed in 256 tries satisfies the factors of layout {index}",
        spec.name
    )))
}

/// Generate `count` layouts of `spec`.
pub fn generate_split(spec: &SplitSpec, count: usize) -> Result<Split, EvalError> {
    let layouts = (0..count as u64)
        .map(|i| generate_layout(spec, i))
        .collect::<Result<_, _>>()?;
    Ok(Split {
        spec: spec.clone(),
        layouts,
    })
}

/// Hash overlap between two splits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Overlap {
    /// First split.
    pub a: String,
    /// Second split.
    pub b: String,
    /// Layout hashes in both.
    pub shared_hashes: usize,
    /// Layout seeds in both (0 by construction of the ranges).
    pub shared_seeds: usize,
}

/// The overlap of `a` and `b` (hashes and seeds).
pub fn overlap(a: &Split, b: &Split) -> Overlap {
    let ha: BTreeSet<u64> = a.layouts.iter().map(|l| l.hash).collect();
    let sa: BTreeSet<u64> = a.layouts.iter().map(|l| l.generator_seed).collect();
    Overlap {
        a: a.spec.name.clone(),
        b: b.spec.name.clone(),
        shared_hashes: b.layouts.iter().filter(|l| ha.contains(&l.hash)).count(),
        shared_seeds: b.layouts.iter().filter(|l| sa.contains(&l.generator_seed)).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_honour_their_factors_and_are_disjoint() {
        let splits = standard_splits();
        let gen_all: Vec<Split> = splits.iter().map(|s| generate_split(s, 4).unwrap()).collect();
        for s in &gen_all {
            for l in &s.layouts {
                let f = &s.spec.factors;
                let food = object(&l.layout, ObjectKind::FoodSource).unwrap();
                assert!(f.food.contains(food.x, food.y), "{}", s.spec.name);
                let r = l.layout.arena.radius.unwrap();
                assert!(r >= f.arena_radius[0] && r <= f.arena_radius[1]);
                assert!(f.rewarding.contains(&l.layout.buttons.rewarding.unwrap()));
                assert_eq!(l.layout.object_index("novel_prop").is_some(), f.novel_prop);
                assert_eq!(layout_hash(&l.layout), l.hash);
            }
        }
        for (i, a) in gen_all.iter().enumerate() {
            for b in &gen_all[i + 1..] {
                let o = overlap(a, b);
                assert_eq!((o.shared_hashes, o.shared_seeds), (0, 0), "{} vs {}", o.a, o.b);
            }
        }
        // Same split, same index: same layout (deterministic); the hash ignores the name.
        let again = generate_layout(&splits[0], 2).unwrap();
        assert_eq!(again, gen_all[0].layouts[2]);
        let mut renamed = again.layout.clone();
        renamed.name = "other".into();
        assert_eq!(layout_hash(&renamed), again.hash);
        assert_eq!(overlap(&gen_all[0], &gen_all[0]).shared_hashes, 4);
    }
}
