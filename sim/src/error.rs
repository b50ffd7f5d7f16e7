//! Typed errors of the sim crate: layout loading and validation, world construction, layout
//! generation. Each variant carries the offending data (file, line, object, value, bounds).

use crate::colour::Colour;
use crate::layout::WorldKind;

/// Everything that can go wrong building a world or a layout.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The layout file could not be read.
    #[error("cannot read layout file {file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML did not parse or did not match the layout schema (unknown key, wrong type).
    #[error("{file}:{line}: {message}")]
    Parse {
        /// The file (or `<string>` / the embedded layout's name).
        file: String,
        /// 1-based line of the problem (0 when toml gave no position).
        line: usize,
        /// toml's description of the problem.
        message: String,
    },
    /// The layout parsed but is not a valid world.
    #[error("{file}:{line}: {problem}")]
    Invalid {
        /// The file.
        file: String,
        /// 1-based line where the offending object is declared (0 when unknown).
        line: usize,
        /// What is wrong.
        problem: LayoutProblem,
    },
    /// The layout could not be written as TOML.
    #[error("cannot serialise layout: {0}")]
    Serialise(String),
    /// A name given at run time matches no object in the layout.
    #[error("no object called {name:?} in layout {layout:?}")]
    NoSuchObject {
        /// The name asked for.
        name: String,
        /// The layout's name.
        layout: String,
    },
    /// A colour given at run time matches no button of the panel.
    #[error("no {colour} button in layout {layout:?}")]
    NoSuchButton {
        /// The colour asked for.
        colour: Colour,
        /// The layout's name.
        layout: String,
    },
    /// A tutor was built for the wrong kind of world.
    #[error("a {expected:?} tutor cannot guide a {found:?} world")]
    WrongWorld {
        /// The world the tutor is for.
        expected: WorldKind,
        /// The world it was given.
        found: WorldKind,
    },
    /// The generator could not place every object without overlap.
    #[error(
        "layout generator could not place {object:?} without overlap after {attempts} attempts \
         (arena too small for the objects and clearance?)"
    )]
    Generation {
        /// The object that did not fit.
        object: String,
        /// How many placements were tried.
        attempts: usize,
    },
    /// A world or generator parameter is out of range.
    #[error("parameter {name} = {value} is out of range ({allowed})")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
}

/// What is wrong with a layout that parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutProblem {
    /// An object lies (partly) outside the arena or room.
    #[error("object {name:?} at ({x:.3}, {y:.3}) with extent {extent:.3} m lies outside the arena ({bounds})")]
    OutsideArena {
        /// Object name.
        name: String,
        /// Object centre x.
        x: f32,
        /// Object centre y.
        y: f32,
        /// Object bounding radius.
        extent: f32,
        /// The arena bounds, in words.
        bounds: String,
    },
    /// The robot's start pose lies outside the arena.
    #[error("robot start ({x:.3}, {y:.3}) lies outside the arena ({bounds})")]
    RobotOutside {
        /// Start x.
        x: f32,
        /// Start y.
        y: f32,
        /// The arena bounds, in words.
        bounds: String,
    },
    /// Two objects share a name.
    #[error("two objects are called {0:?}")]
    DuplicateName(String),
    /// An object has neither or both of `radius` and `size`, or a non-positive one.
    #[error("object {0:?} needs exactly one of `radius` (> 0) or `size` (both > 0)")]
    BadShape(String),
    /// The arena needs exactly one of `radius` or `size`.
    #[error("the arena needs exactly one of `radius` (> 0) or `size` (both > 0)")]
    BadArena,
    /// A number is not finite or out of its range.
    #[error("{field} = {value} is out of range ({allowed})")]
    OutOfRange {
        /// Field name.
        field: String,
        /// The value.
        value: f32,
        /// Allowed range, in words.
        allowed: &'static str,
    },
    /// A solid object's colour is not one the camera can report, or a zone's colour not one
    /// the floor sensor can report.
    #[error("object {name:?} has colour {colour}, which the {sensor} cannot report")]
    BadColour {
        /// Object name.
        name: String,
        /// Its colour.
        colour: Colour,
        /// "camera" or "floor sensor".
        sensor: &'static str,
    },
    /// Two buttons share a colour.
    #[error("two buttons are {0}")]
    DuplicateButton(Colour),
    /// The rewarding button colour names no button.
    #[error("rewarding button {0} is not on the panel")]
    NoRewardingButton(Colour),
}
