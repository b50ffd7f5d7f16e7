//! Layouts: a world's arena, robot, camera and objects, as TOML data.
//!
//! A layout is plain data (`#[serde(deny_unknown_fields)]` throughout), loaded with typed errors
//! that name the file and line, validated (every object inside the arena, unique names, palette
//! colours), and hashed ([`Layout::content_hash`]) so that evals can check train/test overlap.
//! Coordinates are metres with the arena centred on the origin; angles in files are degrees.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::colour::Colour;
use crate::error::{LayoutProblem, SimError};

/// The embedded default Troopy arena.
pub const TROOPY_DEFAULT_TOML: &str = include_str!("../layouts/troopy_default.toml");
/// The embedded default Simmy room.
pub const SIMMY_DEFAULT_TOML: &str = include_str!("../layouts/simmy_default.toml");

/// Which world a layout describes (it decides the body channels).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldKind {
    /// Troopy's circular learning confine (S1 §3).
    Troopy,
    /// Simmy's room with furniture and props.
    Simmy,
}

/// What an object is, which fixes what touching it (or standing on it) does to the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    // Solid objects (collide, seen by the camera).
    /// Troopy's food source: touching it is food intake.
    FoodSource,
    /// Troopy's water source: touching it is water intake.
    WaterSource,
    /// A button of the colour panel; Press while touching it presses it.
    Button,
    /// The Mobile Feeder's colour panel (bonding stimulus; food when `feeder.also_food`).
    FeederPanel,
    /// A neutral obstacle.
    Obstacle,
    /// Furniture: a table.
    Table,
    /// Furniture: a sofa.
    Sofa,
    /// Furniture: a shelf.
    Shelf,
    /// A food bowl: touching it is food intake.
    FoodBowl,
    /// A piece of fruit: touching it is food intake.
    Fruit,
    /// A sink: touching it is water intake.
    Sink,
    /// A glass of water: touching it is water intake.
    Glass,
    /// A hot stove: touching it hurts the hand.
    Stove,
    /// Spoiled food: food intake plus toxin.
    SpoiledFood,
    /// A person: touching them is `body.contact.person`.
    Person,
    /// A heater body: touching it is warm.
    Heater,
    /// A window (neutral to touch; its draught is a cold zone).
    Window,
    /// A lamp (neutral).
    Lamp,
    /// A plant (neutral).
    Plant,
    /// A ball (neutral).
    Ball,
    /// The door (neutral).
    Door,
    // Floor zones (sensor regions, felt by the floor sensor, invisible to the camera).
    /// The black pain band: nociception where the body is over it.
    PainBand,
    /// A warm floor zone: temperature 0.9.
    WarmZone,
    /// A cold floor zone: temperature 0.1.
    ColdZone,
    /// The Mobile Feeder's green contact floor: `body.contact.bonding`.
    ContactZone,
    /// The bed (a floor zone to rest on).
    Bed,
    /// A sharp object on the floor: pain to the foot.
    SharpObject,
}

impl ObjectKind {
    /// Whether this kind is a floor zone (a sensor region) rather than a solid object.
    pub fn is_zone(self) -> bool {
        matches!(
            self,
            ObjectKind::PainBand
                | ObjectKind::WarmZone
                | ObjectKind::ColdZone
                | ObjectKind::ContactZone
                | ObjectKind::Bed
                | ObjectKind::SharpObject
        )
    }

    /// Whether touching an object of this kind is food intake (the feeder only when configured).
    pub fn is_food(self) -> bool {
        matches!(
            self,
            ObjectKind::FoodSource | ObjectKind::FoodBowl | ObjectKind::Fruit | ObjectKind::SpoiledFood
        )
    }

    /// Whether touching an object of this kind is water intake.
    pub fn is_water(self) -> bool {
        matches!(self, ObjectKind::WaterSource | ObjectKind::Sink | ObjectKind::Glass)
    }
}

/// The arena: a circle (`radius`, Troopy) or a rectangle (`size = [width, height]`, Simmy).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaSpec {
    /// Radius of a circular arena, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// Width and height of a rectangular room, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f32; 2]>,
}

impl ArenaSpec {
    /// Whether the disc at (x, y) with radius `extent` lies inside the arena.
    pub fn contains(&self, x: f32, y: f32, extent: f32) -> bool {
        match (self.radius, self.size) {
            (Some(r), None) => (x * x + y * y).sqrt() + extent <= r + 1e-5,
            (None, Some([w, h])) => x.abs() + extent <= w / 2.0 + 1e-5 && y.abs() + extent <= h / 2.0 + 1e-5,
            _ => false,
        }
    }

    /// Whether the object lies wholly inside the arena (boxes by their corners).
    pub fn contains_object(&self, o: &ObjectSpec) -> bool {
        match (o.radius, o.size) {
            (Some(r), _) => self.contains(o.x, o.y, r),
            (None, Some(_)) => o.corners().iter().all(|&(x, y)| self.contains(x, y, 0.0)),
            (None, None) => false,
        }
    }

    /// The bounds in words, for error messages.
    pub fn bounds(&self) -> String {
        match (self.radius, self.size) {
            (Some(r), None) => format!("circle of radius {r:.3} m about the origin"),
            (None, Some([w, h])) => format!(
                "x in [{:.3}, {:.3}], y in [{:.3}, {:.3}]",
                -w / 2.0,
                w / 2.0,
                -h / 2.0,
                h / 2.0
            ),
            _ => "invalid arena".to_string(),
        }
    }
}

/// The robot: start pose, body radius, top wheel speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Start x, metres.
    pub x: f32,
    /// Start y, metres.
    pub y: f32,
    /// Start heading, degrees anticlockwise from +x.
    pub heading_deg: f32,
    /// Body radius, metres.
    pub radius: f32,
    /// Wheel speed at full motor power, m/s.
    pub max_wheel_speed: f32,
}

/// The forward colour camera: a fan of ray casts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// Number of rays (ray 0 is the leftmost).
    pub rays: usize,
    /// Total field of view, degrees (rays spread over ±fov/2).
    pub fov_deg: f32,
    /// Range, metres.
    pub range: f32,
}

/// The colour panel's reward configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ButtonConfig {
    /// The colour of the button that dispenses food, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rewarding: Option<Colour>,
    /// For how many cycles a rewarding press dispenses food.
    #[serde(default = "default_dispense_cycles")]
    pub dispense_cycles: u32,
}

fn default_dispense_cycles() -> u32 {
    5
}

impl Default for ButtonConfig {
    fn default() -> Self {
        Self {
            rewarding: None,
            dispense_cycles: default_dispense_cycles(),
        }
    }
}

/// The Mobile Feeder's configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeederConfig {
    /// Whether touching the feeder (panel or contact floor) is also food intake (S1 §5.4
    /// compound sub-test).
    #[serde(default)]
    pub also_food: bool,
}

/// One object: a solid (collides, seen) or a floor zone (felt underfoot).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Unique name.
    pub name: String,
    /// What it is.
    pub kind: ObjectKind,
    /// Its colour (camera palette for solids, floor palette for zones).
    pub colour: Colour,
    /// Centre x, metres.
    pub x: f32,
    /// Centre y, metres.
    pub y: f32,
    /// Rotation, degrees anticlockwise (boxes only).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub angle_deg: f32,
    /// Radius of a disc, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f32>,
    /// Full width and height of a box, metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<[f32; 2]>,
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

impl ObjectSpec {
    /// Radius of the smallest disc about the centre that holds the object.
    pub fn extent(&self) -> f32 {
        match (self.radius, self.size) {
            (Some(r), _) => r,
            (None, Some([w, h])) => 0.5 * (w * w + h * h).sqrt(),
            (None, None) => 0.0,
        }
    }

    /// The four corners of a box (the centre four times for a disc).
    pub fn corners(&self) -> [(f32, f32); 4] {
        let [w, h] = self.size.unwrap_or([0.0, 0.0]);
        let (s, c) = self.angle_deg.to_radians().sin_cos();
        let corner = |sx: f32, sy: f32| {
            let (lx, ly) = (sx * w / 2.0, sy * h / 2.0);
            (self.x + c * lx - s * ly, self.y + s * lx + c * ly)
        };
        [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ]
    }

    /// Whether the point (px, py) lies inside the object's shape.
    pub fn contains_point(&self, px: f32, py: f32) -> bool {
        let (dx, dy) = (px - self.x, py - self.y);
        match (self.radius, self.size) {
            (Some(r), _) => dx * dx + dy * dy <= r * r,
            (None, Some([w, h])) => {
                let a = -self.angle_deg.to_radians();
                let (s, c) = a.sin_cos();
                let (lx, ly) = (c * dx - s * dy, s * dx + c * dy);
                lx.abs() <= w / 2.0 && ly.abs() <= h / 2.0
            }
            (None, None) => false,
        }
    }
}

/// A complete world description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// A name for reports.
    pub name: String,
    /// Which world this is.
    pub world: WorldKind,
    /// The arena or room.
    pub arena: ArenaSpec,
    /// The robot.
    pub robot: RobotSpec,
    /// The camera.
    pub camera: CameraSpec,
    /// The colour panel.
    #[serde(default)]
    pub buttons: ButtonConfig,
    /// The Mobile Feeder.
    #[serde(default)]
    pub feeder: FeederConfig,
    /// Objects and zones (`[[object]]` tables).
    #[serde(default, rename = "object")]
    pub objects: Vec<ObjectSpec>,
}

/// 1-based line of byte offset `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl Layout {
    /// The embedded default Troopy arena.
    pub fn troopy_default() -> Self {
        // The embedded layouts are tested to parse and validate.
        Self::from_toml_str(TROOPY_DEFAULT_TOML, "troopy_default.toml").expect("embedded troopy_default.toml is valid")
    }

    /// The embedded default Simmy room.
    pub fn simmy_default() -> Self {
        Self::from_toml_str(SIMMY_DEFAULT_TOML, "simmy_default.toml").expect("embedded simmy_default.toml is valid")
    }

    /// Parse and validate a layout from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, SimError> {
        let layout: Layout = toml::from_str(text).map_err(|e| SimError::Parse {
            file: file.to_string(),
            line: e.span().map(|s| line_of(text, s.start)).unwrap_or(0),
            message: e.message().trim().to_string(),
        })?;
        if let Err((object, problem)) = layout.check() {
            let line = object
                .and_then(|name| text.find(&format!("\"{name}\"")))
                .map(|pos| line_of(text, pos))
                .unwrap_or(0);
            return Err(SimError::Invalid {
                file: file.to_string(),
                line,
                problem,
            });
        }
        Ok(layout)
    }

    /// Read, parse and validate a layout file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_str(&text, &file)
    }

    /// The canonical TOML serialisation.
    pub fn to_toml_string(&self) -> Result<String, SimError> {
        toml::to_string(self).map_err(|e| SimError::Serialise(e.to_string()))
    }

    /// Validate a layout built in code (as [`Layout::from_toml_str`] does for files).
    pub fn validate(&self) -> Result<(), SimError> {
        self.check().map_err(|(_, problem)| SimError::Invalid {
            file: format!("<layout {}>", self.name),
            line: 0,
            problem,
        })
    }

    /// A stable 64-bit FNV-1a hash of the canonical TOML serialisation, for train/test
    /// overlap checks.
    pub fn content_hash(&self) -> u64 {
        let text = self.to_toml_string().unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        h
    }

    /// Index of the object called `name`.
    pub fn object_index(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// Index of the button of colour `colour`.
    pub fn button_index(&self, colour: Colour) -> Option<usize> {
        self.objects
            .iter()
            .position(|o| o.kind == ObjectKind::Button && o.colour == colour)
    }

    /// The problem and the object it concerns, if any.
    fn check(&self) -> Result<(), (Option<String>, LayoutProblem)> {
        let range = |field: &str, value: f32, ok: bool, allowed: &'static str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err((
                    None,
                    LayoutProblem::OutOfRange {
                        field: field.to_string(),
                        value,
                        allowed,
                    },
                ))
            }
        };
        match (self.arena.radius, self.arena.size) {
            (Some(r), None) if r.is_finite() && r > 0.0 => {}
            (None, Some([w, h])) if w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 => {}
            _ => return Err((None, LayoutProblem::BadArena)),
        }
        let r = &self.robot;
        range("robot.radius", r.radius, r.radius > 0.0, "> 0")?;
        range(
            "robot.max_wheel_speed",
            r.max_wheel_speed,
            r.max_wheel_speed > 0.0,
            "> 0",
        )?;
        range("robot.heading_deg", r.heading_deg, true, "finite")?;
        if !r.x.is_finite() || !r.y.is_finite() || !self.arena.contains(r.x, r.y, r.radius) {
            return Err((
                None,
                LayoutProblem::RobotOutside {
                    x: r.x,
                    y: r.y,
                    bounds: self.arena.bounds(),
                },
            ));
        }
        let c = &self.camera;
        range("camera.rays", c.rays as f32, c.rays >= 1 && c.rays <= 64, "1 to 64")?;
        range(
            "camera.fov_deg",
            c.fov_deg,
            c.fov_deg >= 0.0 && c.fov_deg < 360.0,
            "0 to 360",
        )?;
        range("camera.range", c.range, c.range > 0.0, "> 0")?;
        let mut names = std::collections::HashSet::new();
        let mut buttons = std::collections::HashSet::new();
        for o in &self.objects {
            let named = |p| Err((Some(o.name.clone()), p));
            if !names.insert(o.name.as_str()) {
                return named(LayoutProblem::DuplicateName(o.name.clone()));
            }
            let shape_ok = match (o.radius, o.size) {
                (Some(r), None) => r.is_finite() && r > 0.0,
                (None, Some([w, h])) => w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0,
                _ => false,
            };
            if !shape_ok || !o.angle_deg.is_finite() {
                return named(LayoutProblem::BadShape(o.name.clone()));
            }
            let (palette_ok, sensor) = if o.kind.is_zone() {
                (o.colour.floor_index().is_some(), "floor sensor")
            } else {
                (o.colour.camera_index().is_some(), "camera")
            };
            if !palette_ok {
                return named(LayoutProblem::BadColour {
                    name: o.name.clone(),
                    colour: o.colour,
                    sensor,
                });
            }
            if !o.x.is_finite() || !o.y.is_finite() || !self.arena.contains_object(o) {
                return named(LayoutProblem::OutsideArena {
                    name: o.name.clone(),
                    x: o.x,
                    y: o.y,
                    extent: o.extent(),
                    bounds: self.arena.bounds(),
                });
            }
            if o.kind == ObjectKind::Button && !buttons.insert(o.colour) {
                return named(LayoutProblem::DuplicateButton(o.colour));
            }
        }
        if let Some(colour) = self.buttons.rewarding
            && !buttons.contains(&colour)
        {
            return Err((None, LayoutProblem::NoRewardingButton(colour)));
        }
        Ok(())
    }
}
