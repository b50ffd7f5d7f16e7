//! Percept slots read by rule: the colours a text names, each with where it is — on the floor
//! or at a bearing (side and how far to that side).
//!
//! MiniLM scores "a yellow banana sits on the table directly in front of her" under the
//! percept threshold against "yellow seen ahead, stronger when closer", and barely tells left
//! from right (docs/seeding.md), yet colour words are exact and bearings are said with a small
//! closed vocabulary. So the grounder also reads *places* by rule from each sentence of a
//! context and from each channel's description, with the same reader, and a context's place
//! lights the channel whose description has that place. A description that names no colour,
//! or more than one place (the bumps, the body channels), is left to the scores.
//!
//! The same reasoning gives [`reach`]: whether a text says the thing is in contact or at a
//! distance, which MiniLM hardly tells apart ("food visible a few metres ahead, not
//! touching" is as near "touching" as "in contact"); the zero-shot source reads it to answer
//! the step before an act that needs contact ([`crate::client::ZeroShot`]).

/// Which side of the heading.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// To the left.
    Left,
    /// Straight ahead.
    Ahead,
    /// To the right.
    Right,
}

/// How far to the side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Degree {
    /// A little ("slightly left", "just left of centre").
    Slight,
    /// Plainly ("left", "off to the left"); also every bearing straight ahead.
    Plain,
    /// At the edge ("far left", "the leftmost edge of the view").
    Far,
}

/// Where a coloured thing is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Where {
    /// Underneath: the floor.
    Floor,
    /// In view at a bearing.
    Bearing(Side, Degree),
}

/// A colour and where it is.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Place {
    /// The colour word (`grey` for "gray" too).
    pub colour: &'static str,
    /// Where.
    pub at: Where,
}

const COLOURS: &[&str] = &[
    "red", "green", "blue", "yellow", "black", "white", "brown", "grey", "orange", "cyan", "purple", "pink",
];

const FLOOR_NOUNS: &[&str] = &[
    "floor",
    "flooring",
    "floorboards",
    "ground",
    "tile",
    "tiles",
    "tiled",
    "rug",
    "carpet",
    "mat",
    "concrete",
    "surface",
    "underfoot",
    "underneath",
    "beneath",
    "lino",
    "linoleum",
    "boards",
    "paving",
];

/// Words after which "left" / "right" is a side ("to the right", "on its left").
const BEFORE_SIDE: &[&str] = &[
    "to", "the", "its", "her", "his", "my", "your", "their", "our", "on", "far", "extreme", "very", "slightly", "over",
    "off", "just", "little", "bit", "touch", "smidge", "tad", "way", "somewhat", "seen",
];

/// Words before which "left" / "right" is a side ("left of centre", "right side").
const AFTER_SIDE: &[&str] = &["of", "side", "hand", "edge", "corner", "flank"];

const AHEAD: &[&str] = &[
    "ahead", "front", "centre", "center", "middle", "straight", "directly", "path", "before",
];

const FAR: &[&str] = &[
    "far",
    "extreme",
    "extremely",
    "edge",
    "leftmost",
    "rightmost",
    "outermost",
    "periphery",
    "peripheral",
    "corner",
    "forty-five",
    "45",
];

const SLIGHT: &[&str] = &[
    "slightly",
    "little",
    "bit",
    "touch",
    "smidge",
    "tad",
    "somewhat",
    "fifteen",
    "15",
    "marginally",
];

fn colour_of(token: &str) -> Option<&'static str> {
    let t = token.strip_suffix("ish").unwrap_or(token);
    let t = if t == "gray" { "grey" } else { t };
    COLOURS.iter().copied().find(|c| *c == t)
}

fn tokens(sentence: &str) -> Vec<String> {
    sentence
        .to_lowercase()
        .split(|c: char| !(c.is_alphanumeric() || c == '-'))
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect()
}

/// The side a run of words names, if any: a "left"/"right" word used as a side wins over
/// the words of straight ahead.
fn side(words: &[String]) -> Option<Side> {
    let mut ahead = false;
    for (i, w) in words.iter().enumerate() {
        let before = i.checked_sub(1).map(|j| words[j].as_str());
        let after = words.get(i + 1).map(String::as_str);
        let used_as_side =
            before.is_some_and(|b| BEFORE_SIDE.contains(&b)) || after.is_some_and(|a| AFTER_SIDE.contains(&a));
        let s = match w.as_str() {
            "leftmost" | "leftward" | "leftwards" | "left-hand" => Some(Side::Left),
            "rightmost" | "rightward" | "rightwards" | "right-hand" => Some(Side::Right),
            "left" if used_as_side => Some(Side::Left),
            "right" if used_as_side => Some(Side::Right),
            _ => None,
        };
        if s.is_some() {
            return s;
        }
        ahead |= AHEAD.contains(&w.as_str());
    }
    ahead.then_some(Side::Ahead)
}

fn degree(words: &[String]) -> Degree {
    let has = |list: &[&str]| words.iter().any(|w| list.contains(&w.as_str()));
    if has(FAR) {
        Degree::Far
    } else if has(SLIGHT)
        || words
            .windows(2)
            .any(|w| w[0] == "of" && (w[1] == "centre" || w[1] == "center"))
    {
        Degree::Slight
    } else if has(&["way", "very"]) {
        Degree::Far
    } else if has(&["just"]) {
        Degree::Slight
    } else {
        Degree::Plain
    }
}

fn bearing(words: &[String]) -> Option<Where> {
    side(words).map(|s| match s {
        Side::Ahead => Where::Bearing(Side::Ahead, Degree::Plain),
        s => Where::Bearing(s, degree(words)),
    })
}

/// The places a text names, sentence by sentence. Each colour word is on the floor when a
/// floor word follows within three words ("cyan tiles", "a green patch of floor"); else at
/// the bearing said between it and the next colour word; else on the floor when a floor word
/// comes in the five words before it ("the ground under its wheels is cyan"); else at the
/// bearing said between the previous colour word and it; else nowhere (not a place).
pub fn places(text: &str) -> Vec<Place> {
    let mut out = Vec::new();
    for sentence in text.split(['.', '!', '?', ';']) {
        let words = tokens(sentence);
        let at: Vec<(usize, &'static str)> = words
            .iter()
            .enumerate()
            .filter_map(|(i, w)| colour_of(w).map(|c| (i, c)))
            .collect();
        for (k, &(i, colour)) in at.iter().enumerate() {
            let before = &words[k.checked_sub(1).map_or(0, |j| at[j].0 + 1)..i];
            let after = &words[i + 1..at.get(k + 1).map_or(words.len(), |n| n.0)];
            let is_floor = |ws: &[String]| ws.iter().any(|w| FLOOR_NOUNS.contains(&w.as_str()));
            let floor_next = is_floor(&after[..after.len().min(3)]);
            let floor_before = is_floor(&before[before.len().saturating_sub(5)..]);
            let place = if floor_next {
                Some(Where::Floor)
            } else if let Some(b) = bearing(after) {
                Some(b)
            } else if floor_before {
                Some(Where::Floor)
            } else {
                bearing(before)
            };
            if let Some(at) = place {
                let p = Place { colour, at };
                if !out.contains(&p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// How near a thing a text says the agent is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reach {
    /// In contact, within reach ("touching its front", "at her fingertips").
    Contact,
    /// Seen, or said to be away ("spotted across the room", "a few metres ahead").
    Distance,
}

/// Words that put the thing in contact.
const CONTACT: &[&str] = &[
    "touching",
    "touches",
    "touch",
    "touched",
    "against",
    "contact",
    "flush",
    "pressed",
    "pressing",
    "reach",
    "reachable",
    "reached",
    "fingertips",
    "bump",
    "bumped",
    "bumping",
    "bumps",
    "grasp",
];

/// Words that put the thing away from the agent.
const DISTANCE: &[&str] = &[
    "far", "across", "distance", "distant", "away", "seen", "sees", "see", "spots", "spotted", "spot", "visible",
    "view", "sight", "glimpse", "glimpsed", "opposite", "yonder", "metres", "meters", "metre", "meter", "yards",
    "feet",
];

/// Words that turn a contact word round ("not touching", "out of reach", "isn't reached").
const NEGATION: &[&str] = &["not", "no", "never", "without", "out", "isn", "aren", "t", "yet"];

/// Whether `text` says the thing is in contact or at a distance: in contact when it has a
/// contact word not turned round by a negation among the three words before it; else at a
/// distance when it has a distance word, a negated contact word or "over there"; else `None`
/// (it does not say).
pub fn reach(text: &str) -> Option<Reach> {
    let words = tokens(text);
    let mut distance = false;
    for (i, w) in words.iter().enumerate() {
        if CONTACT.contains(&w.as_str()) {
            let negated = words[i.saturating_sub(3)..i]
                .iter()
                .any(|b| NEGATION.contains(&b.as_str()));
            if !negated {
                return Some(Reach::Contact);
            }
            distance = true;
        }
        distance |= DISTANCE.contains(&w.as_str())
            || (w == "over" && words.get(i + 1).is_some_and(|n| n == "there" || n == "by"));
    }
    distance.then_some(Reach::Distance)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &str) -> Option<(&'static str, Where)> {
        match places(text).as_slice() {
            [p] => Some((p.colour, p.at)),
            _ => None,
        }
    }

    #[test]
    fn channel_descriptions_read_as_their_places() {
        use Degree::*;
        use Side::*;
        assert_eq!(
            one("brown seen slightly left, stronger when closer"),
            Some(("brown", Where::Bearing(Left, Slight)))
        );
        assert_eq!(
            one("red seen far right, stronger when closer"),
            Some(("red", Where::Bearing(Right, Far)))
        );
        assert_eq!(
            one("white seen right, stronger when closer"),
            Some(("white", Where::Bearing(Right, Plain)))
        );
        assert_eq!(
            one("grey seen ahead, stronger when closer"),
            Some(("grey", Where::Bearing(Ahead, Plain)))
        );
        assert_eq!(
            one("grey floor underneath, the ordinary floor"),
            Some(("grey", Where::Floor))
        );
        assert_eq!(one("cyan floor underneath"), Some(("cyan", Where::Floor)));
        assert_eq!(places("something touching the front, bumped into ahead"), []);
    }

    #[test]
    fn paraphrases_read_as_places() {
        use Degree::*;
        use Side::*;
        let b = |s, d| Where::Bearing(s, d);
        assert_eq!(
            one("a brownish lump just left of centre"),
            Some(("brown", b(Left, Slight)))
        );
        assert_eq!(
            one("a yellow banana directly in front of her"),
            Some(("yellow", b(Ahead, Plain)))
        );
        assert_eq!(
            one("a red blanket at the very leftmost edge"),
            Some(("red", b(Left, Far)))
        );
        assert_eq!(
            one("a blue cup stands on the counter to her right"),
            Some(("blue", b(Right, Plain)))
        );
        assert_eq!(one("the ground under its wheels is cyan"), Some(("cyan", Where::Floor)));
        assert_eq!(one("drooping on a green patch of floor"), Some(("green", Where::Floor)));
        // "right" that is not a side, and a colour said nowhere.
        assert_eq!(
            one("a white pool right in front of it"),
            Some(("white", b(Ahead, Plain)))
        );
        assert_eq!(places("my yellow friend is nearby"), []);
        assert_eq!(places("no energy left, and the brown one is gone"), []);
        assert_eq!(
            places("a white pool directly in its path, and the ground under its wheels is cyan"),
            [
                Place {
                    colour: "white",
                    at: b(Ahead, Plain)
                },
                Place {
                    colour: "cyan",
                    at: Where::Floor
                }
            ]
        );
        // Two places in one sentence.
        assert_eq!(
            places("a brown lump dead ahead, and I'm parked on grey flooring"),
            [
                Place {
                    colour: "brown",
                    at: b(Ahead, Plain)
                },
                Place {
                    colour: "grey",
                    at: Where::Floor
                }
            ]
        );
    }

    #[test]
    fn reach_reads_contact_and_distance() {
        assert_eq!(reach("hungry; food touching the front"), Some(Reach::Contact));
        assert_eq!(reach("a plate within arm's reach"), Some(Reach::Contact));
        assert_eq!(
            reach("brown seen straight ahead, stronger when closer"),
            Some(Reach::Distance)
        );
        assert_eq!(reach("food a few metres ahead, not touching"), Some(Reach::Distance));
        assert_eq!(reach("the cup is out of reach"), Some(Reach::Distance));
        assert_eq!(reach("water over there by the wall"), Some(Reach::Distance));
        assert_eq!(reach("tired, exhausted, needs rest"), None);
    }
}
