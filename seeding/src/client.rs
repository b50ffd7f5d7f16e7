//! FM clients behind one trait ([`FmClient`]): each answers a curriculum [`Query`] with
//! triples. Implemented by the OpenAI-compatible HTTP client ([`crate::openai`]) and the local
//! zero-shot source ([`ZeroShot`]); the file source ([`crate::triple::read_triple_file`])
//! supplies triples without queries.

use crate::curriculum::ActionWords;
use crate::curriculum::{Curriculum, Query};
use crate::embed::{TextEmbedder, cosine};
use crate::error::FmError;
use crate::slots::{Reach, reach};
use crate::triple::Triple;
use xmmm_core::world::MotorAction;

/// Counters a client keeps: what was asked and what became of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ClientStats {
    /// Queries asked.
    pub queries: u64,
    /// Queries answered with valid triples.
    pub answered: u64,
    /// HTTP attempts made (including retries).
    pub attempts: u64,
    /// Retries after a timeout, transport error, 429 or 5xx.
    pub retries: u64,
    /// Queries that failed by timeout.
    pub timeouts: u64,
    /// Queries that failed on transport or HTTP status.
    pub http_errors: u64,
    /// Responses rejected as invalid JSON.
    pub invalid_json: u64,
    /// Responses rejected as truncated.
    pub truncated: u64,
    /// Responses rejected as not matching the schema.
    pub wrong_schema: u64,
    /// Triples received.
    pub triples: u64,
}

impl ClientStats {
    /// Count a query's result.
    pub fn count(&mut self, result: &Result<Vec<Triple>, FmError>) {
        self.queries += 1;
        match result {
            Ok(t) => {
                self.answered += 1;
                self.triples += t.len() as u64;
            }
            Err(FmError::Timeout { .. }) => self.timeouts += 1,
            Err(FmError::Transport { .. } | FmError::Http { .. }) => self.http_errors += 1,
            Err(FmError::InvalidJson { .. } | FmError::TooLarge { .. }) => self.invalid_json += 1,
            Err(FmError::Truncated { .. }) => self.truncated += 1,
            Err(FmError::WrongSchema { .. }) => self.wrong_schema += 1,
            Err(FmError::Config(_) | FmError::Model(_)) => {}
        }
    }
}

/// A foundation-model client: one required method.
pub trait FmClient {
    /// The triples the model gives for one query (all or nothing).
    fn ask(&mut self, query: &Query, curriculum: &Curriculum) -> Result<Vec<Triple>, FmError>;

    /// The source's name for provenance (`openai:http://…`, `minilm`).
    fn source(&self) -> String;

    /// The counters so far.
    fn stats(&self) -> ClientStats {
        ClientStats::default()
    }
}

/// What querying a curriculum produced.
#[derive(Debug, Default)]
pub struct Collected {
    /// Triples with the id of the query that produced them.
    pub triples: Vec<(String, Triple)>,
    /// Failed queries with their errors.
    pub failures: Vec<(String, FmError)>,
}

/// Ask every query of `curriculum`; `progress(done, total)` after each.
pub fn collect(
    client: &mut dyn FmClient,
    curriculum: &Curriculum,
    progress: &mut dyn FnMut(usize, usize),
) -> Collected {
    let queries: Vec<&Query> = curriculum.queries().collect();
    let mut out = Collected::default();
    for (i, q) in queries.iter().enumerate() {
        match client.ask(q, curriculum) {
            Ok(ts) => out.triples.extend(ts.into_iter().map(|t| (q.id.clone(), t))),
            Err(e) => out.failures.push((q.id.clone(), e)),
        }
        progress(i + 1, queries.len());
    }
    out
}

/// The zero-shot source: for each query, rank the world's actions by the embedding similarity
/// of their words and of their effect to the query's described outcome (its goal, read in its
/// context), and answer with the best one. An action's score is the sum of two cosines (the
/// embedding alone): the best of its description and its examples (as the grounder scores
/// an action's words) and its effect ([`ActionWords::effect`](crate::curriculum::ActionWords::effect)).
/// Confidence is 0.3 + 2.5 × the margin over the runner-up, at most 0.9 (the least, 0.3, for
/// a means step below).
///
/// One step of means-ends reasoning follows the scores: when the best action needs contact
/// ([`needs`]: pressing eats or drinks only what touches the front) and the context puts the
/// thing at a distance ([`reach`]), the best action that brings contact ([`brings`]:
/// approach) is answered instead, as the step towards the goal. A goal is nearest the act
/// that consumes, so without this step "hungry, food spotted across the room" is answered
/// with press (docs/seeding.md, rounds 6–8).
pub struct ZeroShot {
    embedder: Box<dyn TextEmbedder>,
    /// The action words last ranked, with the embeddings of each action's words and effect.
    cache: Option<(Vec<ActionWords>, Vec<ActionVectors>)>,
    stats: ClientStats,
}

/// One action's embedded words (description, then examples) and effect.
struct ActionVectors {
    words: Vec<Vec<f32>>,
    effect: Vec<f32>,
}

impl ZeroShot {
    /// Over an embedder (MiniLM).
    pub fn new(embedder: Box<dyn TextEmbedder>) -> Self {
        Self {
            embedder,
            cache: None,
            stats: ClientStats::default(),
        }
    }

    /// The embeddings of `actions`, computed once for a set of action words.
    fn vectors(&mut self, actions: &[ActionWords]) -> Result<&[ActionVectors], FmError> {
        if self.cache.as_ref().is_none_or(|(a, _)| a.as_slice() != actions) {
            // One batch of every action's words and one of the effects.
            let words: Vec<&str> = actions
                .iter()
                .flat_map(|a| std::iter::once(&a.description).chain(&a.examples))
                .map(String::as_str)
                .collect();
            let effects: Vec<&str> = actions
                .iter()
                .map(|a| if a.effect.is_empty() { &a.description } else { &a.effect }.as_str())
                .collect();
            let mut words = self.embedder.embed(&words)?.into_iter();
            let effects = self.embedder.embed(&effects)?;
            let vectors = actions
                .iter()
                .zip(effects)
                .map(|(a, effect)| ActionVectors {
                    words: words.by_ref().take(1 + a.examples.len()).collect(),
                    effect,
                })
                .collect();
            self.cache = Some((actions.to_vec(), vectors));
        }
        Ok(self.cache.as_ref().map(|(_, v)| v.as_slice()).unwrap_or_default())
    }

    /// Every action with its score for a query, best first.
    pub fn rank(&mut self, query: &Query, curriculum: &Curriculum) -> Result<Vec<(MotorAction, f32)>, FmError> {
        // "What would relieve this?" read as the goal in its context.
        let goal = format!("to get {}, when {}", query.goal, query.context);
        let g = self.embedder.embed(&[goal.as_str()])?.remove(0);
        let vectors = self.vectors(&curriculum.actions)?;
        let mut ranked: Vec<_> = curriculum
            .actions
            .iter()
            .zip(vectors)
            .map(|(aw, v)| {
                let words = v.words.iter().map(|w| cosine(&g, w)).fold(f32::NEG_INFINITY, f32::max);
                (aw.action, words + cosine(&g, &v.effect))
            })
            .collect();
        ranked.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        if let Some(need) = needs(ranked[0].0)
            && reach(&query.context).is_some_and(|r| r != need)
            && let Some(step) = ranked.iter().position(|&(a, _)| brings(a) == Some(need))
        {
            let s = ranked.remove(step);
            ranked.insert(0, s);
        }
        Ok(ranked)
    }
}

/// What an action needs of the thing it acts on (the zero-shot source's knowledge).
pub fn needs(action: MotorAction) -> Option<Reach> {
    match action {
        MotorAction::Press => Some(Reach::Contact),
        _ => None,
    }
}

/// What an action brings about with the thing in view (the zero-shot source's knowledge).
pub fn brings(action: MotorAction) -> Option<Reach> {
    match action {
        MotorAction::Approach => Some(Reach::Contact),
        _ => None,
    }
}

impl FmClient for ZeroShot {
    fn ask(&mut self, query: &Query, curriculum: &Curriculum) -> Result<Vec<Triple>, FmError> {
        let r = self.rank(query, curriculum).map(|ranked| {
            let (best, s0) = ranked[0];
            let s1 = ranked.get(1).map_or(0.0, |r| r.1);
            let desc = curriculum
                .actions
                .iter()
                .find(|a| a.action == best)
                .map_or(best.description().to_string(), |a| a.description.clone());
            vec![Triple {
                context: query.context.clone(),
                action: desc,
                outcome: query.goal.clone(),
                confidence: (0.3 + 2.5 * (s0 - s1)).clamp(0.3, 0.9),
                valence: Some(1.0),
                percepts: query.percepts.clone(),
            }]
        });
        self.stats.count(&r);
        r
    }

    fn source(&self) -> String {
        format!("{}-zero-shot", self.embedder.name())
    }

    fn stats(&self) -> ClientStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curriculum::action_words;
    use crate::error::ModelError;

    /// Texts as unit vectors over three features: says eating, says resting, and a small
    /// constant so that no vector is zero.
    struct Features;

    impl TextEmbedder for Features {
        fn embed(&mut self, texts: &[&str]) -> Result<Vec<Vec<f32>>, ModelError> {
            Ok(texts
                .iter()
                .map(|t| {
                    let has = |w: &str| if t.contains(w) { 1.0 } else { 0.0 };
                    let v = [has("eat"), has("rest"), 0.01];
                    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
                    v.iter().map(|x| x / n).collect()
                })
                .collect())
        }
    }

    fn query(context: &str, goal: &str) -> Query {
        Query {
            id: "hunger/test".into(),
            drive: "hunger".into(),
            context: context.into(),
            goal: goal.into(),
            percepts: vec![],
        }
    }

    fn curriculum() -> Curriculum {
        Curriculum {
            world: "test".into(),
            drives: vec![],
            actions: action_words(),
            domains: vec![],
        }
    }

    #[test]
    fn the_act_that_needs_contact_gives_way_to_the_step_that_brings_it() {
        let mut zs = ZeroShot::new(Box::new(Features));
        let c = curriculum();
        let top = |zs: &mut ZeroShot, context: &str| zs.rank(&query(context, "food eaten"), &c).expect("rank")[0].0;
        assert_eq!(top(&mut zs, "hungry; food touching the front"), MotorAction::Press);
        assert_eq!(top(&mut zs, "hungry"), MotorAction::Press, "no reach said: no step");
        assert_eq!(
            top(&mut zs, "hungry; food spotted across the room"),
            MotorAction::Approach
        );
        assert_eq!(top(&mut zs, "hungry; food ahead, not touching"), MotorAction::Approach);
        // An act that needs nothing is answered as scored, wherever the thing is.
        let rest = zs
            .rank(&query("tired; a bed seen far away", "rested"), &c)
            .expect("rank");
        assert_eq!(rest[0].0, MotorAction::Stop);
        // A means step is answered with the least confidence.
        let t = zs
            .ask(&query("hungry; food spotted across the room", "food eaten"), &c)
            .expect("ask");
        assert_eq!(t[0].action, MotorAction::Approach.description());
        assert_eq!(t[0].confidence, 0.3);
        let t = zs
            .ask(&query("hungry; food touching the front", "food eaten"), &c)
            .expect("ask");
        assert!(
            t[0].confidence > 0.3,
            "a scored answer's confidence grows with its margin"
        );
        assert_eq!(zs.stats().answered, 2);
    }
}
