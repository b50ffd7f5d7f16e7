//! Channel layout and text descriptions: which sensory and body channels a world delivers,
//! in which order, and what each means in words (seeding grounds text onto them).
//!
//! Descriptions name colours and directions, never objects: "red seen far left, brighter when
//! closer", not "the red button".

use xmmm_core::world::{ChannelSpec, Modality, PerceptSpec};

use crate::colour::{CAMERA_PALETTE, FLOOR_PALETTE};
use crate::layout::{CameraSpec, WorldKind};

/// Bearing of camera ray `i` of `n`, radians relative to the heading (positive = left; ray 0
/// is the leftmost).
pub fn ray_angle(camera: &CameraSpec, i: usize) -> f32 {
    let half = camera.fov_deg.to_radians() / 2.0;
    if camera.rays <= 1 {
        0.0
    } else {
        half - 2.0 * half * i as f32 / (camera.rays - 1) as f32
    }
}

/// A direction in words for a bearing (radians, positive = left).
pub fn direction_words(angle: f32) -> &'static str {
    let deg = angle.to_degrees();
    match deg {
        d if d > 37.5 => "far left",
        d if d > 22.5 => "left",
        d if d > 7.5 => "slightly left",
        d if d >= -7.5 => "ahead",
        d if d >= -22.5 => "slightly right",
        d if d >= -37.5 => "right",
        _ => "far right",
    }
}

/// Sensory channel indices, for the world's own bookkeeping.
#[derive(Clone, Debug)]
pub(crate) struct SensoryIndex {
    pub rays: usize,
    pub floor: usize,
    pub bump_front: usize,
    pub bump_rear: usize,
    pub left_wheel: usize,
    pub right_wheel: usize,
    pub heading_sin: usize,
    pub heading_cos: usize,
}

/// The body channels of each world, in order (the core binds drives to these names).
pub fn body_channel_names(world: WorldKind) -> &'static [&'static str] {
    match world {
        WorldKind::Troopy => &[
            "body.intake.food",
            "body.intake.water",
            "body.nociception.front",
            "body.nociception.rear",
            "body.temperature",
            "body.exertion",
            "body.rest",
            "body.toxin",
            "body.contact.bonding",
        ],
        WorldKind::Simmy => &[
            "body.intake.food",
            "body.intake.water",
            "body.temperature",
            "body.nociception.hand",
            "body.nociception.foot",
            "body.exertion",
            "body.rest",
            "body.toxin",
            "body.contact.person",
        ],
    }
}

fn body_channel(name: &str) -> ChannelSpec {
    let (desc, modality, region) = match name {
        "body.intake.food" => ("food being taken in, eating", Modality::Chemical, "mouth"),
        "body.intake.water" => ("water being taken in, drinking", Modality::Chemical, "mouth"),
        "body.nociception.front" => ("pain at the front of the body", Modality::Nociceptive, "front"),
        "body.nociception.rear" => ("pain at the rear of the body", Modality::Nociceptive, "rear"),
        "body.nociception.hand" => ("pain in the hand, a burn", Modality::Nociceptive, "hand"),
        "body.nociception.foot" => ("pain in the foot, a cut", Modality::Nociceptive, "foot"),
        "body.temperature" => (
            "skin temperature: 0.5 comfortable, high hot, low cold",
            Modality::Thermal,
            "skin",
        ),
        "body.exertion" => ("effort of the muscles this moment", Modality::Interoceptive, "muscles"),
        "body.rest" => ("the body is still and resting", Modality::Interoceptive, "muscles"),
        "body.toxin" => ("toxin in the gut, feeling sick", Modality::Interoceptive, "gut"),
        "body.contact.bonding" => ("touching the companion, close contact", Modality::Tactile, "underside"),
        "body.contact.person" => ("touching a person, close contact", Modality::Tactile, "skin"),
        _ => ("body signal", Modality::Interoceptive, "body"),
    };
    ChannelSpec::new(name, desc, modality, region)
}

/// Build the percept spec for a world kind and camera, with the sensory index table.
pub(crate) fn build_spec(world: WorldKind, camera: &CameraSpec) -> (PerceptSpec, SensoryIndex) {
    let mut sensory = Vec::new();
    for ray in 0..camera.rays {
        let dir = direction_words(ray_angle(camera, ray));
        for colour in CAMERA_PALETTE {
            sensory.push(
                ChannelSpec::new(
                    format!("camera.{ray}.{colour}"),
                    format!("{colour} seen {dir}, stronger when closer"),
                    Modality::Visual,
                    "eyes",
                )
                .with_threshold(0.01),
            );
        }
    }
    let floor = sensory.len();
    for colour in FLOOR_PALETTE {
        let desc = if colour == crate::colour::Colour::Grey {
            "grey floor underneath, the ordinary floor".to_string()
        } else {
            format!("{colour} floor underneath")
        };
        sensory.push(ChannelSpec::new(
            format!("floor.{colour}"),
            desc,
            Modality::Tactile,
            "underside",
        ));
    }
    let bump_front = sensory.len();
    sensory.push(ChannelSpec::new(
        "bump.front",
        "something touching the front, bumped into ahead",
        Modality::Tactile,
        "front",
    ));
    let bump_rear = sensory.len();
    sensory.push(ChannelSpec::new(
        "bump.rear",
        "something touching the back, bumped from behind",
        Modality::Tactile,
        "rear",
    ));
    let left_wheel = sensory.len();
    sensory.push(ChannelSpec::new(
        "proprio.left_wheel",
        "left wheel speed: low backward, middle still, high forward",
        Modality::Proprioceptive,
        "left_wheel",
    ));
    let right_wheel = sensory.len();
    sensory.push(ChannelSpec::new(
        "proprio.right_wheel",
        "right wheel speed: low backward, middle still, high forward",
        Modality::Proprioceptive,
        "right_wheel",
    ));
    let heading_sin = sensory.len();
    sensory.push(ChannelSpec::new(
        "proprio.heading_sin",
        "facing direction, north-south component",
        Modality::Proprioceptive,
        "body",
    ));
    let heading_cos = sensory.len();
    sensory.push(ChannelSpec::new(
        "proprio.heading_cos",
        "facing direction, east-west component",
        Modality::Proprioceptive,
        "body",
    ));
    let body = body_channel_names(world).iter().map(|n| body_channel(n)).collect();
    (
        PerceptSpec { sensory, body },
        SensoryIndex {
            rays: camera.rays,
            floor,
            bump_front,
            bump_rear,
            left_wheel,
            right_wheel,
            heading_sin,
            heading_cos,
        },
    )
}
