//! The colour palette: what the camera and the floor sensor can tell apart.
//!
//! Percepts are colours, never object identities: the camera reports "red ahead", not "the red
//! button". The camera palette is fixed (eight colours, `grey` being the wall); the floor
//! palette adds the zone colours (orange warm, cyan cold, white bed).

use serde::{Deserialize, Serialize};

/// A colour an object or a floor zone can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Colour {
    /// Red.
    Red,
    /// Green.
    Green,
    /// Blue.
    Blue,
    /// Yellow.
    Yellow,
    /// Black.
    Black,
    /// White.
    White,
    /// Brown.
    Brown,
    /// Grey (the arena wall and the normal floor).
    Grey,
    /// Orange (warm floor).
    Orange,
    /// Cyan (cold floor).
    Cyan,
}

/// The colours the camera reports, in channel order (`camera.{ray}.{colour}`).
pub const CAMERA_PALETTE: [Colour; 8] = [
    Colour::Red,
    Colour::Green,
    Colour::Blue,
    Colour::Yellow,
    Colour::Black,
    Colour::White,
    Colour::Brown,
    Colour::Grey,
];

/// The colours the floor sensor reports, in channel order (`floor.{colour}`).
pub const FLOOR_PALETTE: [Colour; 6] = [
    Colour::Grey,
    Colour::Green,
    Colour::Black,
    Colour::Orange,
    Colour::Cyan,
    Colour::White,
];

impl Colour {
    /// Every colour, in a fixed order.
    pub const ALL: [Colour; 10] = [
        Colour::Red,
        Colour::Green,
        Colour::Blue,
        Colour::Yellow,
        Colour::Black,
        Colour::White,
        Colour::Brown,
        Colour::Grey,
        Colour::Orange,
        Colour::Cyan,
    ];

    /// Stable lower-case name, as used in channel names and files.
    pub fn name(self) -> &'static str {
        match self {
            Colour::Red => "red",
            Colour::Green => "green",
            Colour::Blue => "blue",
            Colour::Yellow => "yellow",
            Colour::Black => "black",
            Colour::White => "white",
            Colour::Brown => "brown",
            Colour::Grey => "grey",
            Colour::Orange => "orange",
            Colour::Cyan => "cyan",
        }
    }

    /// The colour called `name` (see [`Colour::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Position in [`CAMERA_PALETTE`], if the camera can report this colour.
    pub fn camera_index(self) -> Option<usize> {
        CAMERA_PALETTE.iter().position(|&c| c == self)
    }

    /// Position in [`FLOOR_PALETTE`], if the floor sensor can report this colour.
    pub fn floor_index(self) -> Option<usize> {
        FLOOR_PALETTE.iter().position(|&c| c == self)
    }
}

impl std::fmt::Display for Colour {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
