//! Virtual tutors (S1 §5.1): pre-coded guidance toward whatever relieves the prime drive.
//!
//! A tutor is built from a world and reads that world's [`WorldProbe`] (pose, layout, contacts,
//! zones underfoot) every time it is consulted, the way a human tutor watches the robot. It is
//! told only the prime drive's name and urgency, never the agent's internals. Steering: turn
//! toward the target when its bearing is more than `align_deg` off, else drive forward; Press
//! when touching a solid target; Stop once standing on a target zone. When the robot runs into
//! something that is not the target it backs off, turns away and drives on for a few cycles.
//!
//! Escapes within one *approach* grow (up to [`TutorConfig::max_escape_scale`]) so that a
//! manoeuvre too short to clear an obstacle is not repeated for ever; the turn grows to at most
//! twice the configured one, since turning further only points the robot back at what it left.
//! An approach is the tutor's guidance toward one target: a new one starts when the target
//! changes, when the robot gets [`PROGRESS_M`] closer to the target than it has been since the
//! approach began, or when the tutor has not been consulted for [`APPROACH_GAP_CYCLES`].

use serde::{Deserialize, Serialize};
use xmmm_core::world::{MotorAction, Tutor};

use crate::error::SimError;
use crate::layout::{ObjectKind, WorldKind};
use crate::sim::{SimWorld, WorldProbe, WorldSnapshot};

/// How a tutor behaves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TutorConfig {
    /// Whether the tutor intervenes at all.
    pub enabled: bool,
    /// Urgency below which the tutor leaves the agent alone.
    pub urgency_threshold: f32,
    /// Bearing error above which the tutor turns on the spot rather than drives, degrees.
    pub align_deg: f32,
    /// Cycles of reversing when blocked by something that is not the target.
    pub escape_reverse_cycles: u32,
    /// Cycles of turning away after reversing.
    pub escape_turn_cycles: u32,
    /// Cycles of driving forward after turning away.
    pub escape_forward_cycles: u32,
    /// Repeated escapes in one approach grow up to this many times the configured reverse and
    /// forward legs (the turn to at most twice), alternating sides from the third (1: every
    /// escape the same).
    pub max_escape_scale: u32,
}

impl Default for TutorConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            urgency_threshold: 0.3,
            align_deg: 20.0,
            escape_reverse_cycles: 3,
            escape_turn_cycles: 5,
            escape_forward_cycles: 4,
            max_escape_scale: 1,
        }
    }
}

/// What the tutor steers toward for a drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TutorTarget {
    /// Touch the solid (layout index), then Press.
    Solid(usize),
    /// Stand on the zone (layout index), then Stop.
    Zone(usize),
    /// Stay still.
    Stop,
    /// Leave whatever hurts; back away when nothing does.
    LeavePain {
        /// Whether to back away (Withdraw) when not in pain.
        withdraw_when_safe: bool,
    },
}

fn wrap(a: f32) -> f32 {
    let mut a = a % std::f32::consts::TAU;
    if a > std::f32::consts::PI {
        a -= std::f32::consts::TAU;
    } else if a <= -std::f32::consts::PI {
        a += std::f32::consts::TAU;
    }
    a
}

/// The nearest object (by centre) matching `pred`.
fn nearest(s: &WorldSnapshot, pred: impl Fn(ObjectKind) -> bool) -> Option<usize> {
    s.layout
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| pred(o.kind))
        .min_by(|(_, a), (_, b)| {
            let da = (a.x - s.pose.x).powi(2) + (a.y - s.pose.y).powi(2);
            let db = (b.x - s.pose.x).powi(2) + (b.y - s.pose.y).powi(2);
            da.total_cmp(&db)
        })
        .map(|(i, _)| i)
}

/// The target that relieves `drive` in this snapshot, if any.
pub fn target_for(kind: WorldKind, drive: &str, s: &WorldSnapshot) -> Option<TutorTarget> {
    use ObjectKind as K;
    let solid = |i: Option<usize>| i.map(TutorTarget::Solid);
    let zone = |i: Option<usize>| i.map(TutorTarget::Zone);
    match (kind, drive) {
        (WorldKind::Troopy, "hunger") => solid(nearest(s, |k| k == K::FoodSource))
            .or_else(|| {
                s.layout
                    .buttons
                    .rewarding
                    .and_then(|c| s.layout.button_index(c))
                    .map(TutorTarget::Solid)
            })
            .or_else(|| {
                if s.layout.feeder.also_food {
                    zone(nearest(s, |k| k == K::ContactZone))
                } else {
                    None
                }
            }),
        (WorldKind::Simmy, "hunger") => solid(nearest(s, |k| k == K::FoodBowl || k == K::Fruit)),
        (_, "thirst") => solid(nearest(s, ObjectKind::is_water)),
        (WorldKind::Troopy, "bonding") => zone(nearest(s, |k| k == K::ContactZone)),
        (_, "cold") => zone(nearest(s, |k| k == K::WarmZone)),
        (_, "warm") => zone(nearest(s, |k| k == K::ColdZone)),
        (WorldKind::Troopy, "pain_front" | "pain_rear") | (WorldKind::Simmy, "pain_hand" | "pain_foot") => {
            Some(TutorTarget::LeavePain {
                withdraw_when_safe: false,
            })
        }
        (_, "fear") => Some(TutorTarget::LeavePain {
            withdraw_when_safe: true,
        }),
        (WorldKind::Troopy, "fatigue") | (_, "nausea") => Some(TutorTarget::Stop),
        (WorldKind::Simmy, "fatigue") => zone(nearest(s, |k| k == K::Bed)).or(Some(TutorTarget::Stop)),
        _ => None,
    }
}

/// Getting this much closer to the target than ever before in an approach starts a new one, m.
pub const PROGRESS_M: f32 = 0.05;

/// Cycles without being consulted after which the tutor's next guidance is a new approach.
pub const APPROACH_GAP_CYCLES: u64 = 50;

/// The approach in progress: its target, the robot's closest distance to it so far, and the
/// cycle the tutor was last consulted.
#[derive(Clone, Copy, Debug)]
struct Approach {
    target: TutorTarget,
    closest: f32,
    last_cycle: u64,
}

#[derive(Clone, Copy, Debug, Default)]
struct Escape {
    reverse: u32,
    turn: u32,
    forward: u32,
    turn_left: bool,
}

/// The tutor logic shared by both worlds.
#[derive(Clone, Debug)]
struct TutorCore {
    kind: WorldKind,
    probe: WorldProbe,
    config: TutorConfig,
    escape: Escape,
    /// Escapes in this approach: each one lasts longer, so that a manoeuvre too short to
    /// clear an obstacle is not repeated for ever.
    attempts: u32,
    approach: Option<Approach>,
}

impl TutorCore {
    fn new(world: &SimWorld, expected: WorldKind, config: TutorConfig) -> Result<Self, SimError> {
        if world.kind() != expected {
            return Err(SimError::WrongWorld {
                expected,
                found: world.kind(),
            });
        }
        Ok(Self {
            kind: expected,
            probe: world.probe(),
            config,
            escape: Escape::default(),
            attempts: 0,
            approach: None,
        })
    }

    fn steer_to(&self, s: &WorldSnapshot, x: f32, y: f32) -> MotorAction {
        let bearing = wrap((y - s.pose.y).atan2(x - s.pose.x) - s.pose.heading);
        if bearing.abs() > self.config.align_deg.to_radians() {
            if bearing > 0.0 {
                MotorAction::TurnLeft
            } else {
                MotorAction::TurnRight
            }
        } else {
            MotorAction::Forward
        }
    }

    /// Leave pain zones and hot objects: away from the zone's centre, or off the contact.
    fn leave_pain(&self, s: &WorldSnapshot, withdraw_when_safe: bool) -> Option<MotorAction> {
        let hurts = |k: ObjectKind| matches!(k, ObjectKind::PainBand | ObjectKind::SharpObject);
        let o = &s.layout.objects;
        let front = s.zones_front.iter().any(|&i| hurts(o[i].kind));
        let rear = s.zones_rear.iter().any(|&i| hurts(o[i].kind));
        let centre = s.zones.iter().copied().find(|&i| hurts(o[i].kind));
        if let Some(c) = s
            .contacts
            .iter()
            .find(|c| c.object.is_some_and(|i| o[i].kind == ObjectKind::Stove))
        {
            return Some(if c.is_front() {
                MotorAction::Reverse
            } else {
                MotorAction::Forward
            });
        }
        match (front, rear) {
            (true, false) => Some(MotorAction::Reverse),
            (false, true) => Some(MotorAction::Forward),
            _ if front || centre.is_some() => {
                let i = centre.unwrap_or(0);
                let (dx, dy) = (s.pose.x - o[i].x, s.pose.y - o[i].y);
                let ahead = dx * s.pose.heading.cos() + dy * s.pose.heading.sin();
                Some(if ahead >= 0.0 {
                    MotorAction::Forward
                } else {
                    MotorAction::Reverse
                })
            }
            _ if withdraw_when_safe => Some(MotorAction::Withdraw),
            _ => None,
        }
    }

    /// Start a new approach, forgetting the escapes of the last and any still in progress, when
    /// the target changed, the robot got [`PROGRESS_M`] closer to it than ever in this
    /// approach, or the tutor was not consulted for [`APPROACH_GAP_CYCLES`].
    fn track_approach(&mut self, target: TutorTarget, distance: f32, cycle: u64) {
        let same = self.approach.is_some_and(|a| {
            a.target == target
                && distance > a.closest - PROGRESS_M
                && cycle.saturating_sub(a.last_cycle) <= APPROACH_GAP_CYCLES
        });
        match &mut self.approach {
            Some(a) if same => {
                a.closest = a.closest.min(distance);
                a.last_cycle = cycle;
            }
            _ => {
                self.attempts = 0;
                self.escape = Escape::default();
                self.approach = Some(Approach {
                    target,
                    closest: distance,
                    last_cycle: cycle,
                });
            }
        }
    }

    fn guide(&mut self, drive: &str, urgency: f32) -> Option<MotorAction> {
        if !self.config.enabled || !urgency.is_finite() || urgency < self.config.urgency_threshold {
            return None;
        }
        let s = self.probe.get();
        let target = target_for(self.kind, drive, &s)?;
        let (tx, ty, solid) = match target {
            TutorTarget::Stop => return Some(MotorAction::Stop),
            TutorTarget::LeavePain { withdraw_when_safe } => {
                self.escape = Escape::default();
                return self.leave_pain(&s, withdraw_when_safe);
            }
            TutorTarget::Solid(i) => {
                if s.contacts.iter().any(|c| c.object == Some(i)) {
                    self.escape = Escape::default();
                    self.attempts = 0;
                    return Some(MotorAction::Press);
                }
                (s.layout.objects[i].x, s.layout.objects[i].y, Some(i))
            }
            TutorTarget::Zone(i) => {
                if s.zones.contains(&i) {
                    self.escape = Escape::default();
                    self.attempts = 0;
                    return Some(MotorAction::Stop);
                }
                (s.layout.objects[i].x, s.layout.objects[i].y, None)
            }
        };
        self.track_approach(target, (tx - s.pose.x).hypot(ty - s.pose.y), s.cycle);
        // Escape manoeuvre in progress.
        let e = &mut self.escape;
        if e.reverse > 0 {
            e.reverse -= 1;
            return Some(MotorAction::Reverse);
        }
        if e.turn > 0 {
            e.turn -= 1;
            return Some(if e.turn_left {
                MotorAction::TurnLeft
            } else {
                MotorAction::TurnRight
            });
        }
        if e.forward > 0 {
            e.forward -= 1;
            return Some(MotorAction::Forward);
        }
        // Blocked in front by something that is not the target: start an escape.
        let blocker = s
            .contacts
            .iter()
            .find(|c| c.is_front() && c.object != solid && c.bearing.cos() > 0.5);
        let action = self.steer_to(&s, tx, ty);
        if let Some(b) = blocker
            && action == MotorAction::Forward
        {
            // Not clamped: the side keeps alternating once the manoeuvre has stopped growing.
            self.attempts = self.attempts.saturating_add(1);
            // The first two escapes are the configured manoeuvre; later ones grow.
            let k = self
                .attempts
                .saturating_sub(2)
                .clamp(1, self.config.max_escape_scale.max(1));
            let alternate = self.config.max_escape_scale > 1 && self.attempts >= 3 && self.attempts % 2 == 1;
            self.escape = Escape {
                reverse: (k * self.config.escape_reverse_cycles).saturating_sub(1),
                turn: k.min(2) * self.config.escape_turn_cycles,
                forward: k * self.config.escape_forward_cycles,
                // After two attempts on the same side, alternate: that side may be a dead end.
                turn_left: (b.bearing < 0.0) ^ alternate,
            };
            return Some(MotorAction::Reverse);
        }
        Some(action)
    }
}

/// The Troopy arena's virtual tutor (drives: hunger, thirst, pain_front, pain_rear, cold, warm,
/// nausea, fatigue, bonding, fear; autonomic_stress and anger have no target).
#[derive(Clone, Debug)]
pub struct TroopyTutor(TutorCore);

impl TroopyTutor {
    /// A tutor watching `world` (which must be a Troopy world).
    pub fn new(world: &SimWorld, config: TutorConfig) -> Result<Self, SimError> {
        TutorCore::new(world, WorldKind::Troopy, config).map(Self)
    }

    /// The tutor's configuration (enable or disable it mid-run).
    pub fn config_mut(&mut self) -> &mut TutorConfig {
        &mut self.0.config
    }
}

impl Tutor for TroopyTutor {
    fn guide(&mut self, prime_drive: &str, urgency: f32) -> Option<MotorAction> {
        self.0.guide(prime_drive, urgency)
    }
}

/// The Simmy room's virtual tutor (drives: hunger, thirst, cold, warm, pain_hand, pain_foot,
/// nausea, fatigue, fear; autonomic_stress and anger have no target).
#[derive(Clone, Debug)]
pub struct SimmyTutor(TutorCore);

impl SimmyTutor {
    /// A tutor watching `world` (which must be a Simmy world).
    pub fn new(world: &SimWorld, config: TutorConfig) -> Result<Self, SimError> {
        TutorCore::new(world, WorldKind::Simmy, config).map(Self)
    }

    /// The tutor's configuration (enable or disable it mid-run).
    pub fn config_mut(&mut self) -> &mut TutorConfig {
        &mut self.0.config
    }
}

impl Tutor for SimmyTutor {
    fn guide(&mut self, prime_drive: &str, urgency: f32) -> Option<MotorAction> {
        self.0.guide(prime_drive, urgency)
    }
}
