//! Procedural layouts: [`generate_troopy`] and [`generate_simmy`] randomise object positions
//! (non-overlapping, inside the arena), which button rewards, and the colour order of the
//! button panel, each factor switchable in [`GeneratorConfig`] so that evals can train on some
//! layouts and hold others out (compare [`Layout::content_hash`]).
//!
//! Objects are placed in groups that keep their internal arrangement: the four buttons of the
//! panel, and the Mobile Feeder's panel with its contact floor in front. A group faces the
//! arena centre (its local +y points away from the centre).

use std::f32::consts::PI;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::layout::{Layout, ObjectKind, WorldKind};

/// Which factors of a layout vary, and over what ranges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorConfig {
    /// Troopy arena radius range [min, max], metres.
    pub arena_radius: [f32; 2],
    /// Simmy room width range [min, max], metres.
    pub room_width: [f32; 2],
    /// Simmy room height range [min, max], metres.
    pub room_height: [f32; 2],
    /// Randomise object positions (else the template's positions are kept).
    pub vary_positions: bool,
    /// Randomise which button rewards.
    pub vary_rewarding_button: bool,
    /// Randomise the colour order of the button panel.
    pub vary_button_colours: bool,
    /// Randomise the robot's start pose.
    pub vary_robot_start: bool,
    /// Minimum gap between object groups, in robot diameters.
    pub clearance_diameters: f32,
}

impl Default for GeneratorConfig {
    fn default() -> Self {
        Self {
            arena_radius: [0.56, 0.56],
            room_width: [4.0, 4.0],
            room_height: [3.0, 3.0],
            vary_positions: true,
            vary_rewarding_button: true,
            vary_button_colours: true,
            vary_robot_start: true,
            clearance_diameters: 0.8,
        }
    }
}

/// A generated Troopy arena (template: the default layout).
pub fn generate_troopy(seed: u64, config: &GeneratorConfig) -> Result<Layout, SimError> {
    generate(WorldKind::Troopy, seed, config)
}

/// A generated Simmy room (template: the default layout).
pub fn generate_simmy(seed: u64, config: &GeneratorConfig) -> Result<Layout, SimError> {
    generate(WorldKind::Simmy, seed, config)
}

fn range(rng: &mut ChaCha8Rng, [lo, hi]: [f32; 2], name: &'static str) -> Result<f32, SimError> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        return Err(SimError::Parameter {
            name,
            value: f64::from(lo),
            allowed: "0 < min <= max",
        });
    }
    Ok(if lo == hi { lo } else { rng.random_range(lo..=hi) })
}

/// A group of objects placed together: member indices and their offsets in the group frame.
struct Group {
    members: Vec<usize>,
    /// (dx, dy, dangle) of each member in the group frame.
    offsets: Vec<(f32, f32, f32)>,
    bound: f32,
}

fn rotate((x, y): (f32, f32), a: f32) -> (f32, f32) {
    let (s, c) = a.sin_cos();
    (c * x - s * y, s * x + c * y)
}

/// Generate a layout of `kind` from `seed`.
pub fn generate(kind: WorldKind, seed: u64, config: &GeneratorConfig) -> Result<Layout, SimError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut layout = match kind {
        WorldKind::Troopy => Layout::troopy_default(),
        WorldKind::Simmy => Layout::simmy_default(),
    };
    layout.name = format!(
        "{}_gen_{seed}",
        match kind {
            WorldKind::Troopy => "troopy",
            WorldKind::Simmy => "simmy",
        }
    );
    match kind {
        WorldKind::Troopy => {
            layout.arena.radius = Some(range(&mut rng, config.arena_radius, "arena_radius")?);
            layout.arena.size = None;
        }
        WorldKind::Simmy => {
            let w = range(&mut rng, config.room_width, "room_width")?;
            let h = range(&mut rng, config.room_height, "room_height")?;
            layout.arena.size = Some([w, h]);
            layout.arena.radius = None;
        }
    }
    // Button panel colours and the rewarding button.
    let buttons: Vec<usize> = (0..layout.objects.len())
        .filter(|&i| layout.objects[i].kind == ObjectKind::Button)
        .collect();
    if config.vary_button_colours {
        let mut colours: Vec<_> = buttons.iter().map(|&i| layout.objects[i].colour).collect();
        colours.shuffle(&mut rng);
        for (&i, c) in buttons.iter().zip(colours) {
            layout.objects[i].colour = c;
            layout.objects[i].name = format!("button_{c}");
        }
    }
    if config.vary_rewarding_button && !buttons.is_empty() {
        let i = buttons[rng.random_range(0..buttons.len())];
        layout.buttons.rewarding = Some(layout.objects[i].colour);
    }
    let clearance = config.clearance_diameters.max(0.0) * 2.0 * layout.robot.radius;
    if config.vary_positions {
        place_groups(&mut layout, &mut rng, clearance)?;
    }
    if config.vary_robot_start {
        place_robot(&mut layout, &mut rng, clearance)?;
    }
    layout.validate()?;
    Ok(layout)
}

fn groups(layout: &Layout) -> Vec<Group> {
    let mut assigned = vec![false; layout.objects.len()];
    let mut member_sets: Vec<Vec<usize>> = Vec::new();
    let of_kind = |k: ObjectKind| -> Vec<usize> {
        (0..layout.objects.len())
            .filter(|&i| layout.objects[i].kind == k)
            .collect()
    };
    let panel = of_kind(ObjectKind::Button);
    if !panel.is_empty() {
        member_sets.push(panel);
    }
    let mut feeder = of_kind(ObjectKind::FeederPanel);
    feeder.extend(of_kind(ObjectKind::ContactZone));
    if !feeder.is_empty() {
        member_sets.push(feeder);
    }
    for set in &member_sets {
        for &i in set {
            assigned[i] = true;
        }
    }
    for (i, &a) in assigned.iter().enumerate() {
        if !a {
            member_sets.push(vec![i]);
        }
    }
    let circular = layout.arena.radius.is_some();
    member_sets
        .into_iter()
        .map(|members| {
            let n = members.len() as f32;
            let cx = members.iter().map(|&i| layout.objects[i].x).sum::<f32>() / n;
            let cy = members.iter().map(|&i| layout.objects[i].y).sum::<f32>() / n;
            // Group frame: +y away from the arena centre (circular arenas), else the world frame.
            let frame = if circular && members.len() > 1 && (cx != 0.0 || cy != 0.0) {
                cy.atan2(cx) - PI / 2.0
            } else {
                0.0
            };
            let offsets: Vec<(f32, f32, f32)> = members
                .iter()
                .map(|&i| {
                    let o = &layout.objects[i];
                    let (dx, dy) = rotate((o.x - cx, o.y - cy), -frame);
                    (dx, dy, o.angle_deg.to_radians() - frame)
                })
                .collect();
            let bound = members
                .iter()
                .zip(&offsets)
                .map(|(&i, &(dx, dy, _))| (dx * dx + dy * dy).sqrt() + layout.objects[i].extent())
                .fold(0.0, f32::max);
            Group {
                members,
                offsets,
                bound,
            }
        })
        .collect()
}

/// A uniform point where a disc of radius `bound` fits inside the arena.
fn sample_point(layout: &Layout, rng: &mut ChaCha8Rng, bound: f32) -> Option<(f32, f32)> {
    match (layout.arena.radius, layout.arena.size) {
        (Some(r), _) => {
            let reach = r - bound - 0.005;
            if reach < 0.0 {
                return None;
            }
            let rho = reach * rng.random::<f32>().sqrt();
            let a = rng.random_range(-PI..PI);
            Some((rho * a.cos(), rho * a.sin()))
        }
        (None, Some([w, h])) => {
            let (hx, hy) = (w / 2.0 - bound - 0.005, h / 2.0 - bound - 0.005);
            if hx < 0.0 || hy < 0.0 {
                return None;
            }
            Some((rng.random_range(-hx..=hx), rng.random_range(-hy..=hy)))
        }
        _ => None,
    }
}

const ATTEMPTS: usize = 500;
const RESTARTS: usize = 20;

/// Axis-aligned footprint [x0, y0, x1, y1] of object `i` placed at (x, y) with angle `a`.
fn footprint(layout: &Layout, i: usize, x: f32, y: f32, a: f32) -> [f32; 4] {
    let o = &layout.objects[i];
    match (o.radius, o.size) {
        (Some(r), _) => [x - r, y - r, x + r, y + r],
        (None, Some([w, h])) => {
            let (s, c) = a.sin_cos();
            let ex = 0.5 * (w * c.abs() + h * s.abs());
            let ey = 0.5 * (w * s.abs() + h * c.abs());
            [x - ex, y - ey, x + ex, y + ey]
        }
        (None, None) => [x, y, x, y],
    }
}

fn overlaps(a: &[f32; 4], b: &[f32; 4], gap: f32) -> bool {
    a[0] < b[2] + gap && b[0] < a[2] + gap && a[1] < b[3] + gap && b[1] < a[3] + gap
}

/// Placed member positions (x, y, angle) of a group at (x, y) with frame angle `frame`.
fn members_at(g: &Group, x: f32, y: f32, frame: f32) -> Vec<(usize, f32, f32, f32)> {
    g.members
        .iter()
        .zip(&g.offsets)
        .map(|(&i, &(dx, dy, da))| {
            let (ox, oy) = rotate((dx, dy), frame);
            (i, x + ox, y + oy, da + frame)
        })
        .collect()
}

/// Place every group without overlap (footprints at least `clearance` apart). When the arena
/// is too crowded for that, the clearance is relaxed step by step (never below zero: objects
/// never overlap).
fn place_groups(layout: &mut Layout, rng: &mut ChaCha8Rng, clearance: f32) -> Result<(), SimError> {
    let mut groups = groups(layout);
    // Largest first packs best.
    groups.sort_by(|a, b| b.bound.total_cmp(&a.bound));
    let circular = layout.arena.radius.is_some();
    let mut failed = String::new();
    for restart in 0..RESTARTS {
        let gap = clearance * (1.0 - restart as f32 / (RESTARTS - 1) as f32);
        let mut placed: Vec<[f32; 4]> = Vec::new();
        let mut result = Vec::new();
        let mut ok = true;
        for g in &groups {
            let mut spot = None;
            for _ in 0..ATTEMPTS {
                let Some((x, y)) = sample_point(layout, rng, g.bound) else {
                    break;
                };
                let frame = if circular && g.members.len() > 1 {
                    y.atan2(x) - PI / 2.0
                } else {
                    0.0
                };
                let members = members_at(g, x, y, frame);
                let prints: Vec<[f32; 4]> = members
                    .iter()
                    .map(|&(i, mx, my, ma)| footprint(layout, i, mx, my, ma))
                    .collect();
                if prints.iter().all(|p| placed.iter().all(|q| !overlaps(p, q, gap))) {
                    spot = Some((members, prints));
                    break;
                }
            }
            let Some((members, prints)) = spot else {
                failed = layout.objects[g.members[0]].name.clone();
                ok = false;
                break;
            };
            placed.extend(prints);
            result.extend(members);
        }
        if !ok {
            continue;
        }
        for (i, x, y, a) in result {
            let o = &mut layout.objects[i];
            o.x = x;
            o.y = y;
            o.angle_deg = a.to_degrees();
        }
        return Ok(());
    }
    Err(SimError::Generation {
        object: failed,
        attempts: ATTEMPTS * RESTARTS,
    })
}

fn place_robot(layout: &mut Layout, rng: &mut ChaCha8Rng, clearance: f32) -> Result<(), SimError> {
    let r = layout.robot.radius;
    for _ in 0..ATTEMPTS * 10 {
        let Some((x, y)) = sample_point(layout, rng, r + clearance / 2.0) else {
            break;
        };
        let me = [x - r, y - r, x + r, y + r];
        let free = (0..layout.objects.len()).all(|i| {
            let o = &layout.objects[i];
            !overlaps(
                &me,
                &footprint(layout, i, o.x, o.y, o.angle_deg.to_radians()),
                clearance / 2.0,
            )
        });
        if free {
            layout.robot.x = x;
            layout.robot.y = y;
            layout.robot.heading_deg = rng.random_range(-180.0..180.0);
            return Ok(());
        }
    }
    Err(SimError::Generation {
        object: "robot".to_string(),
        attempts: ATTEMPTS * 10,
    })
}
