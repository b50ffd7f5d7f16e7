//! [`SimWorld`]: the rapier2d world behind both Troopy and Simmy.
//!
//! One cycle is a flat list of stages, in this order:
//!
//! 1. **motor**: the [`MotorCommand`] becomes two wheel speeds (Approach and Withdraw read the
//!    previous cycle's camera);
//! 2. **physics**: `substeps` rapier steps with the robot's velocity set from the wheels;
//! 3. **contacts**: which solids touch the robot and where (front/rear);
//! 4. **floor**: which sensor zones lie under the centre, front and rear of the body;
//! 5. **camera**: the ray fan through rapier's query pipeline;
//! 6. **body**: intake, nociception, temperature, exertion, rest, toxin, contact;
//! 7. **events and percept**.
//!
//! Architecture invariant: the world knows nothing about drives or associations; it produces
//! percepts and obeys motor commands. All randomness comes from the seed given to `reset`.

use std::f32::consts::PI;
use std::sync::{Arc, Mutex};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::Pose as Iso;
use rapier2d::prelude::*;
use serde::{Deserialize, Serialize};
use xmmm_core::world::{Effector, MotorAction, MotorCommand, Percept, PerceptSpec};

use crate::channels::{SensoryIndex, build_spec, ray_angle};
use crate::colour::{CAMERA_PALETTE, Colour};
use crate::error::SimError;
use crate::generate::{GeneratorConfig, generate};
use crate::layout::{Layout, ObjectKind, WorldKind};
use crate::world::{Pose, Step, StepInfo, World, WorldEvent};

/// Collider user data of the wall.
const WALL: u128 = 0;
/// Contact margin: a solid within this distance of the body counts as touching, metres.
const CONTACT_MARGIN: f32 = 0.004;
/// Motor power of Press (a slow push), as a fraction of the commanded magnitude.
const PRESS_POWER: f32 = 0.3;

/// When an episode ends inside the world (`terminated`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminateWhen {
    /// Never: a living agent's episode only ends by truncation.
    #[default]
    Never,
    /// On the first cycle of food intake.
    AteFood,
    /// On the first cycle of water intake.
    Drank,
    /// On the first cycle on the feeder's contact floor.
    ContactFeeder,
}

/// Run-time settings of a world (the layout is the scene; this is how it is run).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Seconds per cycle.
    pub dt: f32,
    /// Physics sub-steps per cycle.
    pub substeps: u32,
    /// Truncate after this many cycles.
    pub max_cycles: Option<u64>,
    /// When to report `terminated`.
    pub terminate_when: TerminateWhen,
    /// Whether `reset(seed)` draws a random free start pose (else the layout's start pose).
    pub randomise_start: bool,
    /// Toxin level gained per cycle of eating spoiled food.
    pub toxin_uptake: f32,
    /// Factor the toxin level decays by each cycle.
    pub toxin_decay: f32,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            dt: 0.1,
            substeps: 2,
            max_cycles: None,
            terminate_when: TerminateWhen::Never,
            randomise_start: false,
            toxin_uptake: 0.1,
            toxin_decay: 0.995,
        }
    }
}

impl WorldConfig {
    fn check(&self) -> Result<(), SimError> {
        let bad = |name, value: f32, allowed| SimError::Parameter {
            name,
            value: f64::from(value),
            allowed,
        };
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 1.0) {
            return Err(bad("dt", self.dt, "0 < dt <= 1 s"));
        }
        if self.substeps == 0 || self.substeps > 100 {
            return Err(bad("substeps", self.substeps as f32, "1 to 100"));
        }
        if !(0.0..=1.0).contains(&self.toxin_uptake) {
            return Err(bad("toxin_uptake", self.toxin_uptake, "0 to 1"));
        }
        if !(0.0..=1.0).contains(&self.toxin_decay) {
            return Err(bad("toxin_decay", self.toxin_decay, "0 to 1"));
        }
        Ok(())
    }
}

/// For how many cycles after the rear last hurt a withdrawal keeps moving away from it.
const REAR_PAIN_MEMORY_CYCLES: u32 = 5;

/// A solid touching the robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Index of the object in the layout, `None` for the wall.
    pub object: Option<usize>,
    /// Bearing of the contact point relative to the heading, radians (positive = left).
    pub bearing: f32,
}

impl Contact {
    /// Whether the contact is on the front half of the body.
    pub fn is_front(&self) -> bool {
        self.bearing.cos() >= 0.0
    }
}

/// What a tutor (or an experimenter) may know of the world at the end of a cycle: the
/// robot's pose, the layout, and what it touches and stands on. Never given to the agent.
#[derive(Clone, Debug)]
pub struct WorldSnapshot {
    /// Cycles since reset.
    pub cycle: u64,
    /// The robot's pose.
    pub pose: Pose,
    /// The layout in force.
    pub layout: Arc<Layout>,
    /// Solids touching the robot.
    pub contacts: Vec<Contact>,
    /// Zones (layout indices) under the body's centre.
    pub zones: Vec<usize>,
    /// Zones under the front sample point.
    pub zones_front: Vec<usize>,
    /// Zones under the rear sample point.
    pub zones_rear: Vec<usize>,
}

/// A read handle on a world's latest [`WorldSnapshot`], updated by the world every cycle.
#[derive(Clone, Debug)]
pub struct WorldProbe(Arc<Mutex<WorldSnapshot>>);

impl WorldProbe {
    /// The latest snapshot.
    pub fn get(&self) -> WorldSnapshot {
        match self.0.lock() {
            Ok(g) => g.clone(),
            Err(poisoned) => poisoned.into_inner().clone(),
        }
    }

    /// Run `f` on the latest snapshot without cloning it.
    pub fn with<R>(&self, f: impl FnOnce(&WorldSnapshot) -> R) -> R {
        match self.0.lock() {
            Ok(g) => f(&g),
            Err(poisoned) => f(&poisoned.into_inner()),
        }
    }
}

struct Physics {
    world: PhysicsWorld,
    robot: RigidBodyHandle,
    robot_collider: ColliderHandle,
}

fn build_physics(layout: &Layout, pose: Pose, config: &WorldConfig) -> Physics {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters.dt = config.dt / config.substeps as f32;
    // The wall: a closed polyline (circle or rectangle).
    let wall: Vec<Vector> = match (layout.arena.radius, layout.arena.size) {
        (Some(r), _) => (0..=64)
            .map(|i| {
                let a = 2.0 * PI * i as f32 / 64.0;
                Vector::new(r * a.cos(), r * a.sin())
            })
            .collect(),
        (None, Some([w, h])) => {
            let (x, y) = (w / 2.0, h / 2.0);
            vec![
                Vector::new(-x, -y),
                Vector::new(x, -y),
                Vector::new(x, y),
                Vector::new(-x, y),
                Vector::new(-x, -y),
            ]
        }
        (None, None) => Vec::new(),
    };
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    if wall.len() >= 2 {
        world.insert_collider(
            ColliderBuilder::polyline(wall, None).friction(0.0).user_data(WALL),
            Some(ground),
        );
    }
    for (i, o) in layout.objects.iter().enumerate() {
        let builder = match (o.radius, o.size) {
            (Some(r), _) => ColliderBuilder::ball(r),
            (None, Some([w, h])) => ColliderBuilder::cuboid(w / 2.0, h / 2.0),
            (None, None) => continue,
        };
        world.insert_collider(
            builder
                .position(Iso::new(Vector::new(o.x, o.y), o.angle_deg.to_radians()))
                .sensor(o.kind.is_zone())
                .friction(0.0)
                .user_data(i as u128 + 1),
            Some(ground),
        );
    }
    let robot = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(Iso::new(Vector::new(pose.x, pose.y), pose.heading))
            .can_sleep(false),
    );
    let robot_collider = world.insert_collider(
        ColliderBuilder::ball(layout.robot.radius)
            .friction(0.0)
            .restitution(0.0)
            .user_data(u128::MAX),
        Some(robot),
    );
    world.detect_collisions(&(), &());
    Physics {
        world,
        robot,
        robot_collider,
    }
}

fn wrap_angle(a: f32) -> f32 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// The Troopy arena or the Simmy room, simulated with rapier2d.
pub struct SimWorld {
    layout: Arc<Layout>,
    generator: Option<GeneratorConfig>,
    config: WorldConfig,
    spec: PerceptSpec,
    idx: SensoryIndex,
    phys: Physics,
    /// (sin, cos, angle) of each camera ray relative to the heading.
    rays: Vec<(f32, f32, f32)>,
    cycle: u64,
    time: f64,
    dispense_remaining: u32,
    dispense_source: String,
    toxin: f32,
    wheels: (f32, f32),
    percept: Percept,
    contacts: Vec<Contact>,
    prev_contacts: Vec<Option<usize>>,
    /// Cycles left in which a withdrawal still moves away from pain felt at the rear only.
    rear_pain_recent: u32,
    zones: [Vec<usize>; 3],
    probe: WorldProbe,
    events: Vec<WorldEvent>,
}

impl std::fmt::Debug for SimWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimWorld")
            .field("layout", &self.layout.name)
            .field("cycle", &self.cycle)
            .field("pose", &self.pose())
            .finish_non_exhaustive()
    }
}

impl SimWorld {
    /// A world on a fixed layout (validated).
    pub fn new(layout: Layout, config: WorldConfig) -> Result<Self, SimError> {
        layout.validate()?;
        config.check()?;
        Ok(Self::build(layout, None, config))
    }

    /// A world whose every `reset(seed)` generates a fresh layout of `kind` from the seed.
    pub fn generated(kind: WorldKind, generator: GeneratorConfig, config: WorldConfig) -> Result<Self, SimError> {
        config.check()?;
        let layout = generate(kind, 0, &generator)?;
        Ok(Self::build(layout, Some(generator), config))
    }

    /// Troopy's default arena with the default configuration.
    pub fn troopy() -> Self {
        Self::build(Layout::troopy_default(), None, WorldConfig::default())
    }

    /// Simmy's default room with the default configuration.
    pub fn simmy() -> Self {
        Self::build(Layout::simmy_default(), None, WorldConfig::default())
    }

    fn build(layout: Layout, generator: Option<GeneratorConfig>, config: WorldConfig) -> Self {
        let (spec, idx) = build_spec(layout.world, &layout.camera);
        let start = Self::start_pose(&layout);
        let phys = build_physics(&layout, start, &config);
        let layout = Arc::new(layout);
        let snapshot = WorldSnapshot {
            cycle: 0,
            pose: start,
            layout: layout.clone(),
            contacts: Vec::new(),
            zones: Vec::new(),
            zones_front: Vec::new(),
            zones_rear: Vec::new(),
        };
        let mut world = Self {
            rays: Vec::new(),
            layout,
            generator,
            config,
            spec,
            idx,
            phys,
            cycle: 0,
            time: 0.0,
            dispense_remaining: 0,
            dispense_source: String::new(),
            toxin: 0.0,
            wheels: (0.0, 0.0),
            percept: Percept::default(),
            contacts: Vec::new(),
            prev_contacts: Vec::new(),
            rear_pain_recent: 0,
            zones: [Vec::new(), Vec::new(), Vec::new()],
            probe: WorldProbe(Arc::new(Mutex::new(snapshot))),
            events: Vec::new(),
        };
        world.prepare_rays();
        world.sense_and_publish();
        world
    }

    fn start_pose(layout: &Layout) -> Pose {
        Pose {
            x: layout.robot.x,
            y: layout.robot.y,
            heading: wrap_angle(layout.robot.heading_deg.to_radians()),
        }
    }

    fn prepare_rays(&mut self) {
        let cam = &self.layout.camera;
        self.rays = (0..cam.rays)
            .map(|i| {
                let a = ray_angle(cam, i);
                (a.sin(), a.cos(), a)
            })
            .collect();
    }

    /// The layout in force.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The run-time configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Which world this is.
    pub fn kind(&self) -> WorldKind {
        self.layout.world
    }

    /// The robot's pose.
    pub fn pose(&self) -> Pose {
        let body = &self.phys.world.bodies[self.phys.robot];
        let t = body.translation();
        Pose {
            x: t.x,
            y: t.y,
            heading: wrap_angle(body.rotation().angle()),
        }
    }

    /// Cycles since reset.
    pub fn cycle(&self) -> u64 {
        self.cycle
    }

    /// Solids touching the robot now.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// A handle that always reads this world's latest snapshot (what tutors use).
    pub fn probe(&self) -> WorldProbe {
        self.probe.clone()
    }

    /// The snapshot of this cycle.
    pub fn snapshot(&self) -> WorldSnapshot {
        WorldSnapshot {
            cycle: self.cycle,
            pose: self.pose(),
            layout: self.layout.clone(),
            contacts: self.contacts.clone(),
            zones: self.zones[0].clone(),
            zones_front: self.zones[1].clone(),
            zones_rear: self.zones[2].clone(),
        }
    }

    /// Value of the sensory channel called `name` in the current percept.
    pub fn sensory_value(&self, name: &str) -> Option<f32> {
        self.spec
            .sensory_index(name)
            .and_then(|i| self.percept.sensory.get(i).copied())
    }

    /// Value of the body channel called `name` in the current percept.
    pub fn body_value(&self, name: &str) -> Option<f32> {
        self.spec
            .body_index(name)
            .and_then(|i| self.percept.body.get(i).copied())
    }

    /// Teleport the robot (velocity zeroed); the percept is recomputed at once.
    pub fn place_robot(&mut self, x: f32, y: f32, heading: f32) {
        let body = &mut self.phys.world.bodies[self.phys.robot];
        body.set_position(Iso::new(Vector::new(x, y), heading), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
        self.wheels = (0.0, 0.0);
        self.prev_contacts.clear();
        self.rear_pain_recent = 0;
        self.sense_and_publish();
    }

    /// Make the `colour` button the rewarding one (or none with `None`), effective next cycle.
    pub fn set_rewarding_button(&mut self, colour: Option<Colour>) -> Result<(), SimError> {
        if let Some(c) = colour
            && self.layout.button_index(c).is_none()
        {
            return Err(SimError::NoSuchButton {
                colour: c,
                layout: self.layout.name.clone(),
            });
        }
        Arc::make_mut(&mut self.layout).buttons.rewarding = colour;
        self.publish();
        Ok(())
    }

    /// Configure the Mobile Feeder as a food source too (S1 §5.4 compound sub-test).
    pub fn set_feeder_also_food(&mut self, also_food: bool) {
        Arc::make_mut(&mut self.layout).feeder.also_food = also_food;
        self.publish();
    }

    /// Move the object called `name` to (x, y) with rotation `angle_deg` (the tutor
    /// repositioning the Mobile Feeder, an experimenter moving food). The new position must lie
    /// inside the arena.
    pub fn move_object(&mut self, name: &str, x: f32, y: f32, angle_deg: f32) -> Result<(), SimError> {
        let i = self.layout.object_index(name).ok_or_else(|| SimError::NoSuchObject {
            name: name.to_string(),
            layout: self.layout.name.clone(),
        })?;
        let mut moved = (*self.layout).clone();
        moved.objects[i].x = x;
        moved.objects[i].y = y;
        moved.objects[i].angle_deg = angle_deg;
        moved.validate()?;
        self.replace_layout(moved);
        Ok(())
    }

    /// Replace the whole layout, keeping the robot's pose (validated).
    pub fn set_layout(&mut self, layout: Layout) -> Result<(), SimError> {
        layout.validate()?;
        self.replace_layout(layout);
        Ok(())
    }

    fn replace_layout(&mut self, layout: Layout) {
        let pose = self.pose();
        let (spec, idx) = build_spec(layout.world, &layout.camera);
        self.phys = build_physics(&layout, pose, &self.config);
        self.spec = spec;
        self.idx = idx;
        self.layout = Arc::new(layout);
        self.prepare_rays();
        self.sense_and_publish();
    }

    /// A random free pose: inside the arena, off every solid and zone.
    fn random_free_pose(&self, rng: &mut ChaCha8Rng) -> Pose {
        let l = &self.layout;
        let r = l.robot.radius;
        let (hx, hy) = match (l.arena.radius, l.arena.size) {
            (Some(a), _) => (a, a),
            (None, Some([w, h])) => (w / 2.0, h / 2.0),
            _ => (0.0, 0.0),
        };
        for _ in 0..10_000 {
            let x = rng.random_range(-hx..=hx);
            let y = rng.random_range(-hy..=hy);
            if !l.arena.contains(x, y, r + 0.01) {
                continue;
            }
            let free = l.objects.iter().all(|o| {
                let d = ((o.x - x).powi(2) + (o.y - y).powi(2)).sqrt();
                d > o.extent() + r + 0.01
            });
            if free {
                let heading = rng.random_range(-PI..PI);
                return Pose { x, y, heading };
            }
        }
        Self::start_pose(l)
    }

    /// Wheel speeds in [-1, 1] (fractions of full speed) for a command.
    fn wheels_for(&self, cmd: &MotorCommand) -> (f32, f32) {
        let m = if cmd.magnitude.is_finite() {
            cmd.magnitude.clamp(0.0, 1.0)
        } else {
            0.0
        };
        if cmd.effector == Effector::None || cmd.effector == Effector::Voice {
            return (0.0, 0.0);
        }
        match cmd.action {
            MotorAction::Stop | MotorAction::Vocalise => (0.0, 0.0),
            MotorAction::Forward => (m, m),
            MotorAction::Reverse => (-m, -m),
            MotorAction::TurnLeft => (-m, m),
            MotorAction::TurnRight => (m, -m),
            MotorAction::Press => (PRESS_POWER * m, PRESS_POWER * m),
            MotorAction::RotationalSearch => {
                if cmd.direction >= 0.0 {
                    (-m, m)
                } else {
                    (m, -m)
                }
            }
            MotorAction::Approach => match self.nearest_seen() {
                Some((angle, _)) => {
                    let half = (self.layout.camera.fov_deg.to_radians() / 2.0).max(1e-3);
                    let steer = (angle / half).clamp(-1.0, 1.0);
                    (
                        (m * (1.0 - steer)).clamp(-1.0, 1.0),
                        (m * (1.0 + steer)).clamp(-1.0, 1.0),
                    )
                }
                None => (m, m),
            },
            // Away from what hurts: forward when only the rear is in pain, or was within the
            // last few cycles (a withdrawal backward would go deeper): turning on the spot away
            // from what touches the front, else turning away from the nearest thing seen.
            // Otherwise back off, turning away from the nearest thing seen.
            MotorAction::Withdraw if self.rear_pain_recent > 0 && !self.zone_at(1, ObjectKind::PainBand) => {
                match (self.contacts.iter().find(|c| c.is_front()), self.nearest_seen()) {
                    (Some(c), _) if c.bearing >= 0.0 => (m, -m),
                    (Some(_), _) => (-m, m),
                    (None, Some((angle, _))) if angle < 0.0 => (0.4 * m, m),
                    (None, Some(_)) => (m, 0.4 * m),
                    (None, None) => (0.4 * m, m),
                }
            }
            MotorAction::Withdraw => match self.nearest_seen() {
                Some((angle, _)) if angle < 0.0 => (-m, -0.4 * m),
                _ => (-0.4 * m, -m),
            },
        }
    }

    /// Bearing and closeness of the nearest non-wall object in the current camera percept.
    fn nearest_seen(&self) -> Option<(f32, f32)> {
        let n = CAMERA_PALETTE.len();
        let grey = Colour::Grey.camera_index().unwrap_or(n);
        let mut best: Option<(f32, f32)> = None;
        for (ray, &(_, _, angle)) in self.rays.iter().enumerate() {
            for c in 0..n {
                if c == grey {
                    continue;
                }
                let v = self.percept.sensory[ray * n + c];
                if v > 0.0 && best.is_none_or(|(_, b)| v > b) {
                    best = Some((angle, v));
                }
            }
        }
        best
    }

    /// Stages 3 to 5: contacts, floor zones, camera; writes the sensory half of the percept.
    fn sense(&mut self) {
        let pose = self.pose();
        let centre = Vector::new(pose.x, pose.y);
        let (hs, hc) = pose.heading.sin_cos();
        let heading = Vector::new(hc, hs);
        let r = self.layout.robot.radius;
        let pw = &self.phys.world;
        let solids = QueryFilter::default()
            .exclude_sensors()
            .exclude_collider(self.phys.robot_collider);
        // Contacts.
        self.contacts.clear();
        let probe_ball = Ball::new(r + CONTACT_MARGIN);
        for (_, co) in pw.intersect_shape(Iso::from_translation(centre), &probe_ball, solids) {
            let proj = co.shape().project_point(co.position(), centre, false);
            let mut d = proj.point - centre;
            if d.length_squared() < 1e-12 {
                d = co.translation() - centre;
            }
            let bearing = wrap_angle(d.y.atan2(d.x) - pose.heading);
            let object = if co.user_data == WALL {
                None
            } else {
                Some(co.user_data as usize - 1)
            };
            self.contacts.push(Contact { object, bearing });
        }
        // Floor zones at the centre, front and rear of the body.
        let zones_only = QueryFilter::default().exclude_solids();
        let points = [centre, centre + heading * (0.5 * r), centre - heading * (0.5 * r)];
        for (slot, p) in self.zones.iter_mut().zip(points) {
            slot.clear();
            for (_, co) in pw.intersect_point(p, zones_only) {
                slot.push(co.user_data as usize - 1);
            }
            slot.sort_unstable();
        }
        // Camera.
        let n = CAMERA_PALETTE.len();
        let range = self.layout.camera.range;
        let qp = pw.query_pipeline_with_filter(solids);
        let sensory = &mut self.percept.sensory;
        sensory.clear();
        sensory.resize(self.spec.sensory.len(), 0.0);
        for (ray, &(s, c, _)) in self.rays.iter().enumerate() {
            let dir = Vector::new(hc * c - hs * s, hs * c + hc * s);
            let origin = centre + dir * r;
            if let Some((h, toi)) = qp.cast_ray(&Ray::new(origin, dir), range, true) {
                let ud = pw.colliders[h].user_data;
                let colour = if ud == WALL {
                    Colour::Grey
                } else {
                    self.layout.objects[ud as usize - 1].colour
                };
                if let Some(ci) = colour.camera_index() {
                    sensory[ray * n + ci] = (1.0 - toi / range).clamp(0.0, 1.0);
                }
            }
        }
        // Floor colour: the last-declared zone under the centre, else the grey floor.
        let floor = self.zones[0]
            .last()
            .map(|&i| self.layout.objects[i].colour)
            .unwrap_or(Colour::Grey);
        if let Some(fi) = floor.floor_index() {
            sensory[self.idx.floor + fi] = 1.0;
        }
        let front = self.contacts.iter().any(Contact::is_front);
        let rear = self.contacts.iter().any(|c| !c.is_front());
        sensory[self.idx.bump_front] = f32::from(u8::from(front));
        sensory[self.idx.bump_rear] = f32::from(u8::from(rear));
        sensory[self.idx.left_wheel] = (self.wheels.0 + 1.0) / 2.0;
        sensory[self.idx.right_wheel] = (self.wheels.1 + 1.0) / 2.0;
        sensory[self.idx.heading_sin] = (hs + 1.0) / 2.0;
        sensory[self.idx.heading_cos] = (hc + 1.0) / 2.0;
        debug_assert_eq!(self.idx.rays * n, self.idx.floor);
    }

    fn touching(&self, pred: impl Fn(ObjectKind) -> bool) -> Option<usize> {
        self.contacts
            .iter()
            .filter_map(|c| c.object)
            .find(|&i| pred(self.layout.objects[i].kind))
    }

    fn zone_at(&self, slot: usize, kind: ObjectKind) -> bool {
        self.zones[slot].iter().any(|&i| self.layout.objects[i].kind == kind)
    }

    /// Stage 6: the body channels, plus their events.
    fn body(&mut self, pressed: Option<usize>) {
        let l = self.layout.clone();
        let mut events = std::mem::take(&mut self.events);
        // Button presses.
        if let Some(b) = pressed {
            let colour = l.objects[b].colour;
            let rewarding = l.buttons.rewarding == Some(colour);
            events.push(WorldEvent::PressedButton { colour, rewarding });
            if rewarding {
                self.dispense_remaining = l.buttons.dispense_cycles;
                self.dispense_source = l.objects[b].name.clone();
            }
        }
        // Food.
        let mut food_source = self.touching(ObjectKind::is_food).map(|i| l.objects[i].name.clone());
        if food_source.is_none() && l.feeder.also_food {
            let on_feeder =
                self.touching(|k| k == ObjectKind::FeederPanel).is_some() || self.zone_at(0, ObjectKind::ContactZone);
            if on_feeder {
                food_source = Some("feeder".to_string());
            }
        }
        if self.dispense_remaining > 0 {
            self.dispense_remaining -= 1;
            if food_source.is_none() {
                food_source = Some(self.dispense_source.clone());
            }
        }
        let food = food_source.is_some();
        if let Some(source) = food_source {
            events.push(WorldEvent::AteFood { source });
        }
        // Water.
        let water = self.touching(ObjectKind::is_water);
        if let Some(i) = water {
            events.push(WorldEvent::Drank {
                source: l.objects[i].name.clone(),
            });
        }
        // Toxin.
        self.toxin *= self.config.toxin_decay;
        if let Some(i) = self.touching(|k| k == ObjectKind::SpoiledFood) {
            self.toxin = (self.toxin + self.config.toxin_uptake).min(1.0);
            events.push(WorldEvent::Poisoned {
                source: l.objects[i].name.clone(),
            });
        }
        // Pain.
        let pain_front = self.zone_at(1, ObjectKind::PainBand);
        let pain_rear = self.zone_at(2, ObjectKind::PainBand);
        let pain_hand = self.touching(|k| k == ObjectKind::Stove).is_some();
        let pain_foot = (0..3).any(|s| self.zone_at(s, ObjectKind::SharpObject));
        for (on, region) in [
            (pain_front, "front"),
            (pain_rear, "rear"),
            (pain_hand, "hand"),
            (pain_foot, "foot"),
        ] {
            if on {
                events.push(WorldEvent::PainContact {
                    region: region.to_string(),
                });
            }
        }
        // Temperature.
        let temperature =
            if self.zone_at(0, ObjectKind::WarmZone) || self.touching(|k| k == ObjectKind::Heater).is_some() {
                0.9
            } else if self.zone_at(0, ObjectKind::ColdZone) {
                0.1
            } else {
                0.5
            };
        let bonding = self.zone_at(0, ObjectKind::ContactZone);
        if bonding {
            events.push(WorldEvent::ContactFeeder);
        }
        let person = self.touching(|k| k == ObjectKind::Person).is_some();
        if person {
            events.push(WorldEvent::ContactPerson);
        }
        let exertion = ((self.wheels.0.abs() + self.wheels.1.abs()) / 2.0).clamp(0.0, 1.0);
        let rest = exertion == 0.0;
        // Bump onsets.
        for c in &self.contacts {
            if !self.prev_contacts.contains(&c.object) {
                events.push(WorldEvent::Bumped {
                    object: c
                        .object
                        .map(|i| l.objects[i].name.clone())
                        .unwrap_or_else(|| "wall".to_string()),
                    front: c.is_front(),
                });
            }
        }
        self.prev_contacts.clear();
        self.prev_contacts.extend(self.contacts.iter().map(|c| c.object));
        let b = |on: bool| f32::from(u8::from(on));
        self.percept.body = match l.world {
            WorldKind::Troopy => vec![
                b(food),
                b(water.is_some()),
                b(pain_front),
                b(pain_rear),
                temperature,
                exertion,
                b(rest),
                self.toxin,
                b(bonding),
            ],
            WorldKind::Simmy => vec![
                b(food),
                b(water.is_some()),
                temperature,
                b(pain_hand),
                b(pain_foot),
                exertion,
                b(rest),
                self.toxin,
                b(person),
            ],
        };
        self.events = events;
    }

    fn publish(&self) {
        // NOTE: only worth the copy when someone holds a probe.
        if Arc::strong_count(&self.probe.0) <= 1 {
            return;
        }
        let snap = self.snapshot();
        match self.probe.0.lock() {
            Ok(mut g) => *g = snap,
            Err(poisoned) => *poisoned.into_inner() = snap,
        }
    }

    fn sense_and_publish(&mut self) {
        self.sense();
        self.body(None);
        self.events.clear();
        self.publish();
    }

    fn terminated(&self) -> bool {
        let any = |f: &dyn Fn(&WorldEvent) -> bool| self.events.iter().any(f);
        match self.config.terminate_when {
            TerminateWhen::Never => false,
            TerminateWhen::AteFood => any(&|e| matches!(e, WorldEvent::AteFood { .. })),
            TerminateWhen::Drank => any(&|e| matches!(e, WorldEvent::Drank { .. })),
            TerminateWhen::ContactFeeder => any(&|e| matches!(e, WorldEvent::ContactFeeder)),
        }
    }
}

impl World for SimWorld {
    fn percept_spec(&self) -> &PerceptSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> Percept {
        if let Some(generator) = &self.generator {
            // The generator was checked at construction; on failure keep the current layout.
            if let Ok(layout) = generate(self.layout.world, seed, generator) {
                self.layout = Arc::new(layout);
                let (spec, idx) = build_spec(self.layout.world, &self.layout.camera);
                self.spec = spec;
                self.idx = idx;
                self.prepare_rays();
            }
        }
        let pose = if self.config.randomise_start {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_57a7);
            self.random_free_pose(&mut rng)
        } else {
            Self::start_pose(&self.layout)
        };
        self.phys = build_physics(&self.layout, pose, &self.config);
        self.cycle = 0;
        self.time = 0.0;
        self.dispense_remaining = 0;
        self.toxin = 0.0;
        self.wheels = (0.0, 0.0);
        self.prev_contacts.clear();
        self.rear_pain_recent = 0;
        self.sense_and_publish();
        self.percept.clone()
    }

    fn observe(&self) -> Percept {
        self.percept.clone()
    }

    fn step(&mut self, cmd: &MotorCommand) -> Step {
        // 1. motor
        self.rear_pain_recent = if self.zone_at(2, ObjectKind::PainBand) && !self.zone_at(1, ObjectKind::PainBand) {
            REAR_PAIN_MEMORY_CYCLES
        } else {
            self.rear_pain_recent.saturating_sub(1)
        };
        let (vl, vr) = self.wheels_for(cmd);
        self.wheels = (vl, vr);
        let speed = self.layout.robot.max_wheel_speed;
        let track = 2.0 * self.layout.robot.radius;
        let v = 0.5 * (vl + vr) * speed;
        let w = (vr - vl) * speed / track;
        // 2. physics
        for _ in 0..self.config.substeps {
            let body = &mut self.phys.world.bodies[self.phys.robot];
            let a = body.rotation().angle();
            body.set_linvel(Vector::new(a.cos(), a.sin()) * v, true);
            body.set_angvel(w, true);
            self.phys.world.step();
        }
        {
            // Leave no residual velocity from contact impulses.
            let body = &mut self.phys.world.bodies[self.phys.robot];
            body.set_linvel(Vector::ZERO, false);
            body.set_angvel(0.0, false);
        }
        self.cycle += 1;
        self.time += f64::from(self.config.dt);
        // 3-5. contacts, floor, camera
        self.sense();
        // 6. body
        let pressed = if cmd.action == MotorAction::Press {
            self.touching(|k| k == ObjectKind::Button)
        } else {
            None
        };
        if cmd.action == MotorAction::Vocalise {
            self.events.push(WorldEvent::Vocalised);
        }
        self.body(pressed);
        // 7. events and percept
        self.publish();
        let terminated = self.terminated();
        let truncated = self.config.max_cycles.is_some_and(|m| self.cycle >= m);
        Step {
            observation: self.percept.clone(),
            terminated,
            truncated,
            info: StepInfo {
                cycle: self.cycle,
                time: self.time,
                pose: self.pose(),
                events: std::mem::take(&mut self.events),
            },
        }
    }
}

/// Draw a uniformly random locomotion command (for tests and random baselines).
pub fn random_command(rng: &mut impl Rng) -> MotorCommand {
    let i = rng.random_range(0..MotorAction::ALL.len());
    MotorAction::ALL[i].command()
}
