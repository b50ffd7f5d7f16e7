//! The parser and grounding of H2.7: a triple becomes a seed association.
//!
//! - **Context → anchor state.** The context is split into clauses. Each clause is scored
//!   against every drive's *deprived* words and every sensory channel's description; the
//!   drive also draws on the outcome scored against each drive's *relieved* words, when the
//!   outcome singles out one drive (a lead of `outcome_margin` over the runner-up). The best
//!   drive above `drive_threshold` becomes the prime drive, with D_PD = −`drive_level` and
//!   every other drive 0. Camera and floor channels — those whose description names one
//!   colour and one place — are lit by rule: a colour the context places the same way
//!   ([`crate::slots`]). Any other channel is lit when a clause's best channel scores above
//!   `percept_threshold` (and above the clause's best drive score). Lit channels take
//!   `percept_level`; channels named in the triple's `percepts` are lit too.
//! - **Action text → motor action**: the best action description above `action_threshold`
//!   (an exact action name scores 1).
//! - **Outcome → emotions**: a small SE for the prime drive, `emotion_scale · confidence ·
//!   valence` (S4: deliberately conservative); valence is the triple's own or is estimated
//!   from the outcome text. An outcome that predicts harm (valence < 0) is rejected: an
//!   association's action is what recall proposes, so seeding "doing X hurts" as an
//!   association with action X would propose X.
//! - **IF_seed** = 0.05 + 0.15 · confidence, inside [0.05, 0.20] (H2.8), t = 0.
//!
//! Scores come from MiniLM cosine similarities blended with the lexical matcher when the
//! model is present ([`Matcher::Embedding`]), from the lexical matcher alone otherwise. A
//! drive or action is scored against its words and each of its *examples* (other ways of
//! saying it, [`DriveWords::examples`], [`ActionWords::examples`]) and keeps the best; a
//! channel scored at all likewise against its description and variants with a direction or
//! the floor said in other words ("slightly left" → "just left of centre"). A triple that
//! does not reach a threshold is rejected with the reason, never forced onto the nearest
//! drive or action.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use xmmm_core::agent::SEED_IMPACT_RANGE;
use xmmm_core::association::Provenance;
use xmmm_core::world::{MotorAction, PerceptSpec};

use crate::curriculum::{ActionWords, DERIVED_DRIVES, DriveWords, action_words, drive_words};
use crate::embed::{TextEmbedder, cosine};
use crate::error::ModelError;
use crate::lexical;
use crate::seeds::SeedRecord;
use crate::slots::{self, Place};
use crate::triple::Triple;

/// How text is compared.
pub enum Matcher {
    /// Word-set cosine only (no model needed).
    Lexical,
    /// MiniLM (or any embedder) cosine, blended with the lexical score.
    Embedding(Box<dyn TextEmbedder>),
}

impl Matcher {
    /// `lexical` or the embedder's name.
    pub fn name(&self) -> String {
        match self {
            Matcher::Lexical => "lexical".into(),
            Matcher::Embedding(e) => e.name().to_string(),
        }
    }
}

/// Grounding thresholds and seed magnitudes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundingConfig {
    /// Least score for the prime drive.
    pub drive_threshold: f32,
    /// Least score for a percept.
    pub percept_threshold: f32,
    /// Least score for the action.
    pub action_threshold: f32,
    /// Least lead of a percept's score over the runner-up channel's.
    pub percept_margin: f32,
    /// Least lead of the outcome's best drive (against the *relieved* words) over the
    /// runner-up for the outcome to vote for a drive at all: a generic outcome ("it is
    /// relieved") that fits every drive about equally says nothing about which one.
    #[serde(default = "default_outcome_margin")]
    pub outcome_margin: f32,
    /// Weight of the lexical score in the embedding blend (0: embeddings only).
    pub lexical_weight: f32,
    /// |D_PD| of a seed's drive vector.
    pub drive_level: f32,
    /// Value of a lit sensory channel.
    pub percept_level: f32,
    /// Largest SE (and |AS|) a seed carries.
    pub emotion_scale: f32,
}

/// The default [`GroundingConfig::outcome_margin`] (embedding scores; twice this for the
/// lexical matcher).
pub const OUTCOME_MARGIN: f32 = 0.05;

fn default_outcome_margin() -> f32 {
    OUTCOME_MARGIN
}

impl GroundingConfig {
    /// The defaults for a matcher (lexical scores run lower than embedding cosines).
    pub fn for_matcher(matcher: &Matcher) -> Self {
        match matcher {
            Matcher::Lexical => Self {
                drive_threshold: 0.25,
                percept_threshold: 0.4,
                action_threshold: 0.25,
                percept_margin: 0.02,
                // Set cosines of one shared word differ by 0.05 between a 4- and a 5-word
                // entry from length alone; a lead that small singles nothing out.
                outcome_margin: 2.0 * OUTCOME_MARGIN,
                lexical_weight: 1.0,
                drive_level: 0.6,
                percept_level: 0.7,
                emotion_scale: 0.2,
            },
            // Calibrated on 25 Dec 2026 on four sets of paraphrases (one written with the
            // descriptions in view, three blind) and their off-domain texts, then held out on
            // the fifth to seventh blind sets (docs/seeding.md). With the examples, the highest
            // off-domain drive score in the calibration sets is 0.244 (a weather forecast → warm) and the lowest
            // right one above it 0.267 (only "Brrr", 0.16, is lower); for actions 0.217 and
            // 0.222. Each threshold lies between the two.
            Matcher::Embedding(_) => Self {
                drive_threshold: 0.25,
                percept_threshold: 0.5,
                action_threshold: 0.22,
                percept_margin: 0.01,
                outcome_margin: OUTCOME_MARGIN,
                lexical_weight: 0.3,
                drive_level: 0.6,
                percept_level: 0.7,
                emotion_scale: 0.2,
            },
        }
    }
}

/// Why a triple was not seeded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Rejection {
    /// No drive scores high enough.
    #[error("the context grounds to no drive (best `{best}` scored {score:.2} < {threshold:.2})")]
    NoDrive {
        /// The best drive.
        best: String,
        /// Its score.
        score: f32,
        /// The threshold.
        threshold: f32,
    },
    /// No action scores high enough.
    #[error("the action grounds to no motor action (best `{best}` scored {score:.2} < {threshold:.2})")]
    NoAction {
        /// The best action.
        best: String,
        /// Its score.
        score: f32,
        /// The threshold.
        threshold: f32,
    },
    /// The outcome predicts harm.
    #[error("the outcome predicts harm (valence {valence:.2}); harmful outcomes are not seeded as action priors")]
    Harmful {
        /// The valence.
        valence: f32,
    },
    /// A named percept is not a channel of this world.
    #[error("unknown percept `{0}`")]
    UnknownPercept(String),
    /// The embedder failed.
    #[error("the embedder failed: {0}")]
    Model(String),
}

/// How a triple was grounded, score by score.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grounding {
    /// The prime drive and its score.
    pub drive: (String, f32),
    /// The lit channels and their scores.
    pub percepts: Vec<(String, f32)>,
    /// Where each lit channel came from, in the order of `percepts`: `named` (the triple's
    /// own `percepts`), `rule` (a colour and place the context names, [`crate::slots`]) or
    /// `score` (a clause's score). Empty in seed files written before 25 Dec 2026.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub percept_sources: Vec<PerceptSource>,
    /// The action and its score.
    pub action: (MotorAction, f32),
    /// The valence used.
    pub valence: f32,
    /// Whether the valence was estimated from the outcome text.
    pub valence_estimated: bool,
    /// The matcher (`lexical`, `minilm`).
    pub matcher: String,
}

/// Where a seed's lit channel came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerceptSource {
    /// Named in the triple's `percepts`.
    Named,
    /// A colour and place the context names ([`crate::slots`]).
    Rule,
    /// A clause's score against the channel's description.
    Score,
}

/// A grounded context: the prime drive's index and score, and the lit channels' indices and
/// scores.
pub type ContextGrounding = ((usize, f32), Vec<(usize, f32)>);

/// Turns triples into seed records for one world and body plan.
pub struct Grounder {
    spec: PerceptSpec,
    /// The channel each place names (from the channels' descriptions; `slots`).
    places: Vec<(Place, usize)>,
    drive_names: Vec<String>,
    drives: Vec<DriveWords>,
    actions: Vec<ActionWords>,
    /// Per drive: its deprived words and examples; per action: its description and
    /// examples; per channel: its description and variants (the texts each is scored on).
    drive_texts: Vec<Vec<String>>,
    action_texts: Vec<Vec<String>>,
    channel_texts: Vec<Vec<String>>,
    matcher: Matcher,
    config: GroundingConfig,
    world: String,
}

/// Split a context into clauses at punctuation and conjunctions.
pub fn clauses(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for part in text.split([',', ';', '.', ':', '!', '?']) {
        let mut rest = part.to_string();
        for sep in [" and ", " while ", " but ", " with "] {
            rest = rest.replace(sep, "\u{1f}");
        }
        out.extend(
            rest.split('\u{1f}')
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(str::to_string),
        );
    }
    if out.is_empty() {
        out.push(text.trim().to_string());
    }
    out
}

/// Other ways of saying the phrases of the worlds' channel descriptions: camera directions
/// (`sim::channels::direction_words`) and the floor. A channel described "brown seen slightly
/// left" is also scored as "brown seen a little to the left", and so on, and keeps its best
/// score. Longer phrases first, so that "far left" is not read as "left"; a description takes
/// the variants of the first phrase it contains. Written, like the curriculum's examples, with
/// the paraphrase sets in view (docs/seeding.md says which).
const CHANNEL_VARIANTS: &[(&str, &[&str])] = &[
    (
        "far left",
        &[
            "far over on the left",
            "at the left edge of the view",
            "way over to the left",
        ],
    ),
    (
        "far right",
        &[
            "far over on the right",
            "at the right edge of the view",
            "way over to the right",
        ],
    ),
    (
        "slightly left",
        &["a little to the left", "just left of centre", "a bit to the left"],
    ),
    (
        "slightly right",
        &["a little to the right", "just right of centre", "a bit to the right"],
    ),
    ("left", &["to the left", "on the left side", "off to the left"]),
    ("right", &["to the right", "on the right side", "off to the right"]),
    (
        "ahead",
        &[
            "straight ahead",
            "directly in front",
            "dead centre, in the middle of the view",
            "right in front, directly in the path",
        ],
    ),
    (
        "floor underneath",
        &[
            "ground beneath the wheels or feet",
            "mat, rug or tiles being stood on",
            "surface underfoot",
        ],
    ),
];

/// A channel description and its variants with a phrase said in other words.
fn channel_texts(description: &str) -> Vec<String> {
    let mut out = vec![description.to_string()];
    let padded = format!(" {description} ");
    if let Some((phrase, others)) = CHANNEL_VARIANTS
        .iter()
        .find(|(d, _)| padded.contains(&format!(" {d} ")) || padded.contains(&format!(" {d},")))
    {
        out.extend(others.iter().map(|o| description.replacen(phrase, o, 1)));
    }
    out
}

/// Score every query text against every candidate text with `matcher`: `scores[q][c]`.
fn score(
    matcher: &mut Matcher,
    lexical_weight: f32,
    queries: &[&str],
    candidates: &[&str],
) -> Result<Vec<Vec<f32>>, ModelError> {
    let lex: Vec<Vec<f32>> = queries
        .iter()
        .map(|q| {
            let qw = lexical::words(q);
            candidates
                .iter()
                .map(|c| lexical::set_similarity(&qw, &lexical::words(c)))
                .collect()
        })
        .collect();
    match matcher {
        Matcher::Lexical => Ok(lex),
        Matcher::Embedding(e) => {
            let w = lexical_weight.clamp(0.0, 1.0);
            let qe = e.embed(queries)?;
            let ce = e.embed(candidates)?;
            Ok(qe
                .iter()
                .zip(&lex)
                .map(|(q, l)| {
                    ce.iter()
                        .zip(l)
                        .map(|(c, &l)| (1.0 - w) * cosine(q, c) + w * l)
                        .collect()
                })
                .collect())
        }
    }
}

/// Score every query against groups of texts, keeping each group's best: `scores[q][g]`
/// (a drive or action against its words and its examples, a channel against its variants).
fn score_groups(
    matcher: &mut Matcher,
    lexical_weight: f32,
    queries: &[&str],
    groups: &[Vec<String>],
) -> Result<Vec<Vec<f32>>, ModelError> {
    let flat: Vec<&str> = groups.iter().flatten().map(String::as_str).collect();
    let s = score(matcher, lexical_weight, queries, &flat)?;
    Ok(s.iter()
        .map(|row| {
            let mut at = 0;
            groups
                .iter()
                .map(|g| {
                    let best = row[at..at + g.len()].iter().copied().fold(f32::NEG_INFINITY, f32::max);
                    at += g.len();
                    best
                })
                .collect()
        })
        .collect())
}

const POSITIVE: &str = "it gets better, relieved, satisfied, comfortable, good";
const NEGATIVE: &str = "it gets worse, it hurts, harm, pain, bad, dangerous";

impl Grounder {
    /// A grounder for a world's channels and the agent's drives; the drive and action words
    /// come from `curriculum_words` when given (an edited curriculum), else the built-ins.
    pub fn new(
        world: &str,
        spec: &PerceptSpec,
        drive_names: &[String],
        curriculum_words: Option<(&[DriveWords], &[ActionWords])>,
        matcher: Matcher,
    ) -> Self {
        let (drives, actions) = match curriculum_words {
            Some((d, a)) => (d.to_vec(), a.to_vec()),
            None => (
                drive_names
                    .iter()
                    .filter(|n| !DERIVED_DRIVES.contains(&n.as_str()))
                    .map(|n| drive_words(n))
                    .collect(),
                action_words(),
            ),
        };
        let drives: Vec<DriveWords> = drives
            .into_iter()
            .filter(|d| drive_names.contains(&d.name) && !DERIVED_DRIVES.contains(&d.name.as_str()))
            .collect();
        let drive_texts = drives
            .iter()
            .map(|d| std::iter::once(&d.deprived).chain(&d.examples).cloned().collect())
            .collect();
        let action_texts = actions
            .iter()
            .map(|a| std::iter::once(&a.description).chain(&a.examples).cloned().collect())
            .collect();
        let channel_texts = spec.sensory.iter().map(|c| channel_texts(&c.description)).collect();
        let config = GroundingConfig::for_matcher(&matcher);
        let places = spec
            .sensory
            .iter()
            .enumerate()
            .filter_map(|(i, c)| match slots::places(&c.description).as_slice() {
                [p] => Some((p.clone(), i)),
                _ => None,
            })
            .collect();
        Self {
            spec: spec.clone(),
            places,
            drive_names: drive_names.to_vec(),
            drives,
            actions,
            drive_texts,
            action_texts,
            channel_texts,
            matcher,
            config,
            world: world.to_string(),
        }
    }

    /// Replace the thresholds and magnitudes.
    pub fn with_config(mut self, config: GroundingConfig) -> Self {
        self.config = config;
        self
    }

    /// The thresholds and magnitudes.
    pub fn config(&self) -> &GroundingConfig {
        &self.config
    }

    /// The matcher's name.
    pub fn matcher_name(&self) -> String {
        self.matcher.name()
    }

    /// Score every query text against every candidate text: `scores[q][c]`.
    pub fn score(&mut self, queries: &[&str], candidates: &[&str]) -> Result<Vec<Vec<f32>>, ModelError> {
        score(&mut self.matcher, self.config.lexical_weight, queries, candidates)
    }

    fn best(scores: &[f32]) -> (usize, f32) {
        scores
            .iter()
            .copied()
            .enumerate()
            .fold((0, f32::NEG_INFINITY), |b, (i, s)| if s > b.1 { (i, s) } else { b })
    }

    /// The index of the best score when it leads the runner-up by at least `margin`.
    fn singled_out(scores: &[f32], margin: f32) -> Option<usize> {
        let (i, best) = Self::best(scores);
        let second = scores
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, &s)| s)
            .fold(f32::NEG_INFINITY, f32::max);
        (best.is_finite() && best - second >= margin).then_some(i)
    }

    /// Ground the action text alone: the best action and its score (not thresholded).
    pub fn ground_action(&mut self, text: &str) -> Result<(MotorAction, f32), ModelError> {
        let t = text.trim().to_lowercase().replace(' ', "_");
        if let Some(a) = MotorAction::from_name(&t) {
            return Ok((a, 1.0));
        }
        let w = self.config.lexical_weight;
        let s = score_groups(&mut self.matcher, w, &[text], &self.action_texts)?;
        let (i, score) = Self::best(&s[0]);
        Ok((self.actions[i].action, score))
    }

    /// Ground a context (and outcome) to the prime drive with its score, and the lit channels
    /// with their scores (not thresholded for the drive; channels thresholded).
    pub fn ground_context(&mut self, context: &str, outcome: &str) -> Result<ContextGrounding, ModelError> {
        let cl = clauses(context);
        let cl_refs: Vec<&str> = cl.iter().map(String::as_str).collect();
        // The drive is also scored on the whole context: a need spread over clauses
        // ("Something rammed my tail end and it stings") is clearer whole than in parts.
        let mut whole = cl_refs.clone();
        if cl_refs.len() > 1 {
            whole.push(context.trim());
        }
        let rel: Vec<String> = self.drives.iter().map(|d| d.relieved.clone()).collect();
        let rel_r: Vec<&str> = rel.iter().map(String::as_str).collect();
        let w = self.config.lexical_weight;
        let drive_scores = score_groups(&mut self.matcher, w, &whole, &self.drive_texts)?;
        let outcome_scores = self.score(&[outcome], &rel_r)?;
        let channel_scores = score_groups(&mut self.matcher, w, &cl_refs, &self.channel_texts)?;
        // The drive: the best of any clause against the deprived words, or the outcome
        // against the relieved words (a little discounted: the outcome is evidence, not the
        // context itself). The outcome votes only when it singles out one drive (its best
        // drive leads the runner-up by `outcome_margin`); otherwise it is ignored.
        let outcome_vote = Self::singled_out(&outcome_scores[0], self.config.outcome_margin);
        let mut per_drive = vec![f32::NEG_INFINITY; self.drives.len()];
        for (d, slot) in per_drive.iter_mut().enumerate() {
            for row in &drive_scores {
                *slot = slot.max(row[d]);
            }
            if outcome_vote == Some(d) {
                *slot = slot.max(0.9 * outcome_scores[0][d]);
            }
        }
        let (di, ds) = Self::best(&per_drive);
        let mut lit: Vec<(usize, f32)> = Vec::new();
        for (ci, row) in channel_scores.iter().enumerate() {
            let (best_c, cs) = Self::best(row);
            let best_d = Self::best(&drive_scores[ci]).1;
            // A clause that matches several channels equally (only the template words they
            // share, "stronger when closer") names none of them.
            let second = row
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != best_c)
                .map(|(_, &s)| s)
                .fold(f32::NEG_INFINITY, f32::max);
            let distinct = cs - second >= self.config.percept_margin;
            if cs >= self.config.percept_threshold && distinct && cs > best_d && !lit.iter().any(|(c, _)| *c == best_c)
            {
                lit.push((best_c, cs));
            }
        }
        // The channels that a colour and a place name are read by rule (`slots`), not by
        // scores: the rule reads the colour exactly and the bearing from a closed
        // vocabulary, where the scores barely tell left from right. They score 1.
        lit.retain(|(c, _)| !self.places.iter().any(|(_, i)| i == c));
        for c in self.rule_channels(context) {
            lit.push((c, 1.0));
        }
        let drive_index = self
            .drive_names
            .iter()
            .position(|n| self.drives.get(di).is_some_and(|d| &d.name == n))
            .unwrap_or(0);
        Ok(((drive_index, ds), lit))
    }

    /// The camera and floor channels a context names by colour and place (`slots`), in the
    /// order named, each once.
    fn rule_channels(&self, context: &str) -> Vec<usize> {
        let mut out = Vec::new();
        for p in slots::places(context) {
            if let Some(&(_, c)) = self.places.iter().find(|(q, _)| *q == p)
                && !out.contains(&c)
            {
                out.push(c);
            }
        }
        out
    }

    fn valence(&mut self, t: &Triple, drive: usize) -> Result<(f32, bool), ModelError> {
        if let Some(v) = t.valence {
            return Ok((v, false));
        }
        let relieved = self
            .drives
            .iter()
            .find(|d| d.name == self.drive_names[drive])
            .map_or(POSITIVE.to_string(), |d| format!("{}; {POSITIVE}", d.relieved));
        let s = self.score(&[&t.outcome], &[&relieved, NEGATIVE])?;
        let (pos, neg) = (s[0][0], s[0][1]);
        // Positive unless the outcome reads clearly more like harm than like relief.
        let v = if neg > pos + 0.05 {
            -(neg - pos).clamp(0.05, 1.0)
        } else {
            (0.5 + pos - neg).clamp(0.1, 1.0)
        };
        Ok((v, true))
    }

    /// Ground one triple from `source` into a seed record, or say why not.
    pub fn ground(&mut self, t: &Triple, source: &str) -> Result<SeedRecord, Rejection> {
        let model = |e: ModelError| Rejection::Model(e.to_string());
        let ((drive, ds), mut lit) = self.ground_context(&t.context, &t.outcome).map_err(model)?;
        if self.drives.is_empty() || ds < self.config.drive_threshold {
            return Err(Rejection::NoDrive {
                best: self.drive_names.get(drive).cloned().unwrap_or_default(),
                score: ds,
                threshold: self.config.drive_threshold,
            });
        }
        let rule = self.rule_channels(&t.context);
        for name in &t.percepts {
            match self.spec.sensory_index(name) {
                Some(i) => {
                    lit.retain(|(c, _)| *c != i);
                    lit.push((i, 1.0));
                }
                None => return Err(Rejection::UnknownPercept(name.clone())),
            }
        }
        let (action, a_score) = self.ground_action(&t.action).map_err(model)?;
        if a_score < self.config.action_threshold {
            return Err(Rejection::NoAction {
                best: action.name().into(),
                score: a_score,
                threshold: self.config.action_threshold,
            });
        }
        let (valence, estimated) = self.valence(t, drive).map_err(model)?;
        if valence < 0.0 {
            return Err(Rejection::Harmful { valence });
        }
        let c = &self.config;
        let conf = t.confidence.clamp(0.0, 1.0);
        let (lo, hi) = SEED_IMPACT_RANGE;
        let impact = lo + (hi - lo) * conf;
        let se = (c.emotion_scale * conf * valence).clamp(0.0, c.emotion_scale);
        let drive_name = self.drive_names[drive].clone();
        let mut sensory = BTreeMap::new();
        for &(i, _) in &lit {
            sensory.insert(self.spec.sensory[i].name.clone(), c.percept_level);
        }
        let mut drives = BTreeMap::new();
        drives.insert(drive_name.clone(), -c.drive_level);
        let mut emotions = BTreeMap::new();
        emotions.insert(drive_name.clone(), [0.0, se]);
        let context_score = if lit.is_empty() {
            ds
        } else {
            (ds + lit.iter().map(|l| l.1).sum::<f32>()) / (1 + lit.len()) as f32
        };
        let grounding = Grounding {
            drive: (drive_name.clone(), ds),
            percepts: lit
                .iter()
                .map(|&(i, s)| (self.spec.sensory[i].name.clone(), s))
                .collect(),
            percept_sources: lit
                .iter()
                .map(|&(i, _)| {
                    if t.percepts.iter().any(|n| self.spec.sensory_index(n) == Some(i)) {
                        PerceptSource::Named
                    } else if rule.contains(&i) {
                        PerceptSource::Rule
                    } else {
                        PerceptSource::Score
                    }
                })
                .collect(),
            action: (action, a_score),
            valence,
            valence_estimated: estimated,
            matcher: self.matcher.name(),
        };
        Ok(SeedRecord {
            world: self.world.clone(),
            prime_drive: drive_name,
            action,
            impact,
            sensory,
            drives,
            emotions,
            autonomic: 0.5 * se,
            provenance: Provenance {
                source: source.to_string(),
                context: t.context.clone(),
                action: t.action.clone(),
                outcome: t.outcome.clone(),
                confidence: conf,
                context_score,
                action_score: a_score,
            },
            grounding,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use xmmm_core::world::{ChannelSpec, Modality};

    fn world() -> (PerceptSpec, Vec<String>) {
        let mut sensory = Vec::new();
        for (i, dir) in ["far left", "ahead", "far right"].iter().enumerate() {
            for colour in ["brown", "white"] {
                sensory.push(ChannelSpec::new(
                    format!("camera.{i}.{colour}"),
                    format!("{colour} seen {dir}, stronger when closer"),
                    Modality::Visual,
                    "eyes",
                ));
            }
        }
        sensory.push(ChannelSpec::new(
            "floor.black",
            "black floor underneath",
            Modality::Tactile,
            "underside",
        ));
        let names = ["hunger", "thirst", "pain_front", "fatigue", "autonomic_stress"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        (PerceptSpec { sensory, body: vec![] }, names)
    }

    fn triple(context: &str, action: &str, outcome: &str) -> Triple {
        Triple {
            context: context.into(),
            action: action.into(),
            outcome: outcome.into(),
            confidence: 0.8,
            valence: None,
            percepts: vec![],
        }
    }

    /// The lexical fallback grounds paraphrases without the model.
    #[test]
    fn lexical_fallback_grounds_and_rejects() {
        let (spec, names) = world();
        let mut g = Grounder::new("test", &spec, &names, None, Matcher::Lexical);
        let r = g
            .ground(
                &triple(
                    "I am starving, brown straight ahead",
                    "move toward it",
                    "hunger relieved",
                ),
                "test",
            )
            .unwrap();
        assert_eq!(r.prime_drive, "hunger");
        assert_eq!(r.action, MotorAction::Approach);
        assert_eq!(r.sensory.keys().collect::<Vec<_>>(), ["camera.1.brown"]);
        assert_eq!(r.grounding.percept_sources, [PerceptSource::Rule]);
        let mut named = triple("I am starving", "move toward it", "hunger relieved");
        named.percepts = vec!["floor.black".into()];
        let r = g.ground(&named, "test").unwrap();
        assert_eq!(r.grounding.percept_sources, [PerceptSource::Named]);
        assert!((SEED_IMPACT_RANGE.0..=SEED_IMPACT_RANGE.1).contains(&r.impact));
        assert!(r.emotions["hunger"][1] > 0.0 && r.emotions["hunger"][1] <= 0.2);
        let r = g
            .ground(&triple("exhausted", "rest and stay still", "rested"), "test")
            .unwrap();
        assert_eq!((r.prime_drive.as_str(), r.action), ("fatigue", MotorAction::Stop));
        // Not forced onto the nearest action or drive.
        assert!(matches!(
            g.ground(&triple("hungry", "file a tax return", "hunger relieved"), "t"),
            Err(Rejection::NoAction { .. })
        ));
        assert!(matches!(
            g.ground(&triple("the stock market opened", "move forward", "profit"), "t"),
            Err(Rejection::NoDrive { .. })
        ));
        assert!(matches!(
            g.ground(&triple("hungry", "move forward", "it hurts, pain, harm"), "t"),
            Err(Rejection::Harmful { .. })
        ));
        let mut t = triple("hungry", "move forward", "fed");
        t.percepts = vec!["camera.9.red".into()];
        assert!(matches!(g.ground(&t, "t"), Err(Rejection::UnknownPercept(_))));
    }

    /// A generic outcome that fits several drives equally does not pick one; an outcome that
    /// names one drive's relief does.
    #[test]
    fn a_generic_outcome_does_not_vote_for_a_drive() {
        let (spec, names) = world();
        let mut g = Grounder::new("test", &spec, &names, None, Matcher::Lexical);
        let ((_, ds), _) = g.ground_context("the stock market opened", "it is relieved").unwrap();
        assert!(ds < g.config().drive_threshold, "generic outcome ignored: {ds}");
        let ((di, ds), _) = g
            .ground_context("the stock market opened", "thirst relieved, water drunk")
            .unwrap();
        assert_eq!(names[di], "thirst");
        assert!(ds >= g.config().drive_threshold, "{ds}");
    }

    #[test]
    fn clauses_split_at_punctuation_and_conjunctions() {
        assert_eq!(
            clauses("hungry, brown ahead and white left"),
            ["hungry", "brown ahead", "white left"]
        );
    }
}
