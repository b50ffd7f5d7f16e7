//! The lexical matcher: grounding without the embedding model. Texts become sets of
//! normalised content words (lower case, crude suffix stripping, stop words dropped, a small
//! synonym table folding paraphrases onto the words the world's descriptions use), and two
//! texts score the cosine of their word sets, in [0, 1].

use std::collections::BTreeSet;

const STOP: &[&str] = &[
    "a",
    "an",
    "the",
    "is",
    "are",
    "be",
    "been",
    "being",
    "am",
    "of",
    "to",
    "in",
    "on",
    "at",
    "it",
    "its",
    "and",
    "or",
    "with",
    "from",
    "by",
    "for",
    "this",
    "that",
    "there",
    "here",
    "you",
    "your",
    "i",
    "my",
    "me",
    "we",
    "our",
    "agent",
    "robot",
    "when",
    "very",
    "some",
    "so",
    "as",
    "into",
    "onto",
    "then",
    "than",
    "will",
    "would",
    "should",
    "can",
    "could",
    "just",
    "really",
    "quite",
    "bit",
    "little",
    "while",
    "if",
    "feel",
    "feels",
    "feeling",
    "get",
    "gets",
    "getting",
    "has",
    "have",
    "having",
    "was",
    "were",
    "up",
    "s",
    "right_now",
    "now",
    "body",
];

/// Synonyms folded onto one word (after suffix stripping).
const SYNONYMS: &[(&str, &str)] = &[
    ("hungry", "hunger"),
    ("starv", "hunger"),
    ("starving", "hunger"),
    ("famish", "hunger"),
    ("peckish", "hunger"),
    ("thirsty", "thirst"),
    ("parch", "thirst"),
    ("dehydrat", "thirst"),
    ("freez", "cold"),
    ("chilly", "cold"),
    ("chill", "cold"),
    ("cool", "cold"),
    ("overheat", "hot"),
    ("boil", "hot"),
    ("swelter", "hot"),
    ("tir", "tired"),
    ("exhaust", "tired"),
    ("weary", "tired"),
    ("sleepy", "tired"),
    ("fatigu", "tired"),
    ("hurt", "pain"),
    ("painful", "pain"),
    ("ache", "pain"),
    ("sore", "pain"),
    ("injur", "pain"),
    ("nause", "sick"),
    ("nauseous", "sick"),
    ("queasy", "sick"),
    ("ill", "sick"),
    ("alone", "lonely"),
    ("front", "ahead"),
    ("straight", "ahead"),
    ("infront", "ahead"),
    ("toward", "toward"),
    ("towards", "toward"),
    ("closer", "close"),
    ("nearby", "close"),
    ("near", "close"),
    ("bite", "eat"),
    ("consum", "eat"),
    ("munch", "eat"),
    ("sip", "drink"),
    ("gulp", "drink"),
    ("rest", "still"),
    ("wait", "still"),
    ("halt", "still"),
    ("stop", "still"),
    ("flee", "retreat"),
    ("escap", "retreat"),
    ("shout", "call"),
    ("scream", "call"),
    ("yell", "call"),
    ("scan", "search"),
    ("rotat", "spin"),
    ("behind", "rear"),
    ("back", "rear"),
    ("buddy", "companion"),
    ("friend", "companion"),
    ("mate", "companion"),
    ("see", "seen"),
    ("sees", "seen"),
    ("visible", "seen"),
    ("spot", "spot"),
    ("touch", "touch"),
    ("contact", "touch"),
    ("floor", "floor"),
    ("ground", "floor"),
];

fn stem(w: &str) -> String {
    let mut s = w.to_string();
    for suf in ["ing", "ed", "es", "s"] {
        if s.len() > suf.len() + 3 && s.ends_with(suf) && !s.ends_with("ss") {
            s.truncate(s.len() - suf.len());
            break;
        }
    }
    s
}

/// The normalised content words of a text.
pub fn words(text: &str) -> BTreeSet<String> {
    text.to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty() && !STOP.contains(w))
        .map(|w| {
            let fold = |x: &str| SYNONYMS.iter().find(|(k, _)| *k == x).map(|(_, v)| v.to_string());
            fold(w).or_else(|| fold(&stem(w))).unwrap_or_else(|| stem(w))
        })
        .collect()
}

/// Cosine of two word sets: |A ∩ B| / √(|A|·|B|), 0 when either is empty.
pub fn set_similarity(a: &BTreeSet<String>, b: &BTreeSet<String>) -> f32 {
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    let common = a.intersection(b).count() as f32;
    common / ((a.len() * b.len()) as f32).sqrt()
}

/// [`set_similarity`] of two texts.
pub fn similarity(a: &str, b: &str) -> f32 {
    set_similarity(&words(a), &words(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paraphrases_fold_onto_the_description_words() {
        assert!(words("I am starving").contains("hunger"));
        assert!(words("brown straight in front").contains("ahead"));
        let right = similarity("brown straight ahead", "brown seen ahead, stronger when closer");
        let wrong = similarity("brown straight ahead", "brown seen far left, stronger when closer");
        assert!(right > wrong, "{right} vs {wrong}");
        assert_eq!(similarity("", "x"), 0.0);
    }
}
