//! The LLM-policy baseline of arm (d): a chat model behind an OpenAI-compatible endpoint
//! chooses the robot's next action from its percepts in words.
//!
//! Every `decide_every` cycles the policy sends one chat completion (the seeding crate's
//! [`OpenAiClient`]: the same transport, timeouts and retries as the FMSI): the system message
//! states the task, the user message lists what is sensed now — each sensory channel above
//! `min_value`, strongest first, by its text description (the words the FMSI grounds, which
//! name colours and directions, never objects), each drive's level with what its deprivation
//! feels like — and the actions with their descriptions. The answer must be JSON
//! `{"action": NAME}` with NAME one of the listed actions (a strict `json_schema` response
//! format with an enum). The action is then held until the next decision.
//!
//! A response whose content is not such JSON is *invalid*: counted, and the previous action is
//! held (the robot does not stop for a malformed answer, and nothing is made up for it). A
//! transport or HTTP failure that survives the client's retries is an error of the arm: the
//! eval stops with the endpoint's URL in the message rather than report a policy that never
//! heard back.
//!
//! This is the LLM-policy arm, a zero-shot policy: it is never trained in the arena and
//! learns nothing online (its "online" regime runs the same adaptation steps with nothing
//! kept). It stands in, with the tabular Q and DQN baselines, for the paper's "RLHF-augmented
//! LLM", which cannot run here; no endpoint is reachable from this machine, so it has run only
//! against the loopback server of `tests/generalisation_llm.rs`.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use xmmm_core::world::{MotorAction, PerceptSpec};
use xmmm_seeding::FmError;
use xmmm_seeding::curriculum::drive_words;
use xmmm_seeding::openai::{OpenAiClient, OpenAiConfig, content_json};

/// `[llm_policy]` of the eval's configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LlmPolicyConfig {
    /// Base URL of the OpenAI-compatible API (`http://localhost:11434/v1`); empty: the arm does
    /// not run, unless `XMMM_FM_BASE_URL` is set.
    pub base_url: String,
    /// Model name (empty: `XMMM_FM_MODEL`).
    pub model: String,
    /// Cycles between decisions (the action is held in between).
    pub decide_every: u32,
    /// Sensory channels below this value are not mentioned.
    pub min_value: f32,
    /// Per-request timeout, seconds.
    pub timeout_s: f64,
    /// Retries after the first attempt.
    pub retries: u32,
}

impl Default for LlmPolicyConfig {
    fn default() -> Self {
        Self {
            base_url: String::new(),
            model: String::new(),
            decide_every: 10,
            min_value: 0.1,
            timeout_s: 30.0,
            retries: 3,
        }
    }
}

impl LlmPolicyConfig {
    /// The client configuration, or `None` when no endpoint is configured (neither
    /// `base_url` nor `XMMM_FM_BASE_URL`). The model and API key come from the environment
    /// (`XMMM_FM_MODEL`, `XMMM_FM_API_KEY`) where the configuration leaves them out.
    pub fn client_config(&self) -> Option<Result<OpenAiConfig, FmError>> {
        let url = if self.base_url.trim().is_empty() {
            env("XMMM_FM_BASE_URL")?
        } else {
            self.base_url.trim().to_string()
        };
        Some(self.build(&url))
    }

    fn build(&self, url: &str) -> Result<OpenAiConfig, FmError> {
        let bad = |m: String| Err(FmError::Config(m));
        if !(url.starts_with("http://") || url.starts_with("https://")) {
            return bad(format!("llm_policy.base_url `{url}` is not http(s)"));
        }
        let model = match self.model.trim() {
            "" => env("XMMM_FM_MODEL")
                .ok_or_else(|| FmError::Config("llm_policy.model is empty and XMMM_FM_MODEL is not set".into()))?,
            m => m.to_string(),
        };
        if !(self.timeout_s.is_finite() && self.timeout_s > 0.0) {
            return bad(format!("llm_policy.timeout_s = {} must be positive", self.timeout_s));
        }
        if self.decide_every == 0 {
            return bad("llm_policy.decide_every must be at least 1".into());
        }
        let mut c = OpenAiConfig::new(url, &model);
        c.api_key = env("XMMM_FM_API_KEY").or_else(|| env("OPENAI_API_KEY"));
        c.timeout = std::time::Duration::from_secs_f64(self.timeout_s);
        c.max_retries = self.retries;
        c.max_tokens = 64;
        Ok(c)
    }
}

/// A non-empty environment variable.
fn env(key: &str) -> Option<String> {
    std::env::var(key).ok().filter(|v| !v.trim().is_empty())
}

/// Requests and invalid answers, shared by every fork of one trained arm.
#[derive(Debug, Default)]
pub struct LlmCounters {
    requests: AtomicU64,
    invalid: AtomicU64,
}

impl LlmCounters {
    /// (requests, invalid answers) so far.
    pub fn get(&self) -> (u64, u64) {
        (
            self.requests.load(Ordering::Relaxed),
            self.invalid.load(Ordering::Relaxed),
        )
    }
}

const SYSTEM: &str = "You steer a small two-wheeled robot in a round arena. Each turn you are told what \
it senses now and how it feels, and you choose its next action from the list. Its need is to relieve its \
drives (for example, to eat when hungry). Answer with JSON only: {\"action\": NAME}, NAME one of the listed \
actions.";

/// The JSON schema of an answer: `{"action": one of the action names}`.
pub fn action_schema() -> Value {
    let names: Vec<&str> = MotorAction::ALL.iter().map(|a| a.name()).collect();
    json!({
        "type": "object",
        "properties": {"action": {"type": "string", "enum": names}},
        "required": ["action"],
        "additionalProperties": false
    })
}

/// What is sensed and felt now, in words, and the actions: the user message of one decision.
/// `features` are the eval's policy inputs: every sensory channel of `spec`, then every
/// drive's ES (in the order of `drives`).
pub fn describe(features: &[f32], spec: &PerceptSpec, drives: &[String], min_value: f32) -> String {
    let ns = spec.sensory.len();
    let mut seen: Vec<(f32, &str)> = spec
        .sensory
        .iter()
        .zip(features)
        .filter(|&(_, &v)| v >= min_value)
        .map(|(c, &v)| (v, c.description.as_str()))
        .collect();
    seen.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut text = String::from("Senses now (strength 0-1, strongest first):\n");
    if seen.is_empty() {
        text.push_str("- nothing\n");
    }
    for (v, d) in seen {
        text.push_str(&format!("- {d}: {v:.2}\n"));
    }
    text.push_str("Drives (0 = satisfied, 1 = extreme):\n");
    for (name, &es) in drives.iter().zip(features.get(ns..).unwrap_or(&[])) {
        text.push_str(&format!("- {name}: {es:.2} ({})\n", drive_words(name).deprived));
    }
    text.push_str("Actions:\n");
    for a in MotorAction::ALL {
        text.push_str(&format!("- {}: {}\n", a.name(), a.description()));
    }
    text.push_str("Which action now?");
    text
}

/// The action named in a response body's content, if it is exactly `{"action": NAME}`.
pub fn parse_action(body: &[u8]) -> Result<MotorAction, FmError> {
    let c = content_json(body)?;
    let wrong = |m: String| FmError::WrongSchema { message: m };
    let obj = c
        .as_object()
        .ok_or_else(|| wrong("content is not a JSON object".into()))?;
    if let Some(k) = obj.keys().find(|k| k.as_str() != "action") {
        return Err(wrong(format!("unexpected key `{k}`")));
    }
    let name = obj
        .get("action")
        .and_then(Value::as_str)
        .ok_or_else(|| wrong("`action` is missing or not a string".into()))?;
    MotorAction::from_name(name).ok_or_else(|| wrong(format!("`{name}` is not one of the actions")))
}

/// One LLM policy (one per test agent: the client is not shared across threads).
pub struct LlmPolicy {
    client: OpenAiClient,
    config: LlmPolicyConfig,
    counters: Arc<LlmCounters>,
    current: MotorAction,
    left: u32,
}

impl LlmPolicy {
    /// A policy talking to `client`, counting into `counters`.
    pub fn new(client: OpenAiConfig, config: LlmPolicyConfig, counters: Arc<LlmCounters>) -> Result<Self, FmError> {
        Ok(Self {
            client: OpenAiClient::new(client)?,
            config,
            counters,
            current: MotorAction::RotationalSearch,
            left: 0,
        })
    }

    /// The counters this policy counts into.
    pub fn counters(&self) -> Arc<LlmCounters> {
        Arc::clone(&self.counters)
    }

    /// The action for this cycle: a new decision every `decide_every` cycles, else the held one.
    pub fn act(&mut self, features: &[f32], spec: &PerceptSpec, drives: &[String]) -> Result<MotorAction, FmError> {
        if self.left > 0 {
            self.left -= 1;
            return Ok(self.current);
        }
        self.left = self.config.decide_every.max(1) - 1;
        let user = describe(features, spec, drives, self.config.min_value);
        self.counters.requests.fetch_add(1, Ordering::Relaxed);
        let body = self.client.chat(SYSTEM, &user, "robot_action", action_schema())?;
        match parse_action(&body) {
            Ok(a) => self.current = a,
            Err(_) => {
                self.counters.invalid.fetch_add(1, Ordering::Relaxed);
            }
        }
        Ok(self.current)
    }
}
