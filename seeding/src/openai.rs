//! The OpenAI-compatible chat-completions client (the API that Ollama, llama.cpp's server,
//! vLLM and hosted providers speak), over blocking reqwest with rustls.
//!
//! Each query is one `POST {base}/chat/completions` asking for JSON that matches
//! [`triple_schema`] (`response_format: json_schema`, temperature 0). Timeouts, transport
//! errors, 429 and 5xx are retried a bounded number of times with exponential backoff; any
//! other status fails at once. A response is accepted only whole: the body must be JSON, the
//! first choice must have finished (`finish_reason` "length" is truncation), and its content
//! must be JSON matching the schema exactly, every triple valid. Otherwise the query fails
//! with a typed [`FmError`] and is counted in [`ClientStats`]; nothing of it is kept.
//!
//! Configuration from the environment: `XMMM_FM_BASE_URL` (or the `openai:URL` source),
//! `XMMM_FM_MODEL`, `XMMM_FM_API_KEY` (else `OPENAI_API_KEY`), `XMMM_FM_TIMEOUT_S`,
//! `XMMM_FM_RETRIES`.

use std::io::Read;
use std::time::Duration;

use serde_json::{Value, json};

use crate::client::{ClientStats, FmClient};
use crate::curriculum::{Curriculum, Query};
use crate::error::FmError;
use crate::triple::Triple;

/// Most triples accepted from one response.
pub const MAX_TRIPLES_PER_RESPONSE: usize = 16;

/// How the client talks to the server.
#[derive(Clone, Debug, PartialEq)]
pub struct OpenAiConfig {
    /// Base URL, for example `http://localhost:11434/v1`.
    pub base_url: String,
    /// Model name.
    pub model: String,
    /// Bearer token, if the server wants one.
    pub api_key: Option<String>,
    /// Per-request timeout (connect and read).
    pub timeout: Duration,
    /// Retries after the first attempt.
    pub max_retries: u32,
    /// Backoff before the first retry; doubled each time.
    pub backoff: Duration,
    /// `max_tokens` asked for.
    pub max_tokens: u32,
    /// Largest response body accepted, bytes.
    pub max_body_bytes: usize,
    /// Triples asked for per query.
    pub triples_per_query: usize,
}

impl OpenAiConfig {
    /// Defaults for a base URL and model.
    pub fn new(base_url: &str, model: &str) -> Self {
        Self {
            base_url: base_url.trim_end_matches('/').to_string(),
            model: model.to_string(),
            api_key: None,
            timeout: Duration::from_secs(60),
            max_retries: 3,
            backoff: Duration::from_millis(500),
            max_tokens: 1024,
            max_body_bytes: 1 << 20,
            triples_per_query: 3,
        }
    }

    /// From the environment; `base_url` (the `openai:URL` source) wins over `XMMM_FM_BASE_URL`.
    pub fn from_env(base_url: Option<&str>) -> Result<Self, FmError> {
        let var = |k: &str| std::env::var(k).ok().filter(|v| !v.trim().is_empty());
        let base = base_url
            .map(str::to_string)
            .or_else(|| var("XMMM_FM_BASE_URL"))
            .ok_or_else(|| FmError::Config("no base URL: give openai:URL or set XMMM_FM_BASE_URL".into()))?;
        if !(base.starts_with("http://") || base.starts_with("https://")) {
            return Err(FmError::Config(format!("base URL `{base}` is not http(s)")));
        }
        let model =
            var("XMMM_FM_MODEL").ok_or_else(|| FmError::Config("set XMMM_FM_MODEL to the model's name".into()))?;
        let mut c = Self::new(&base, &model);
        c.api_key = var("XMMM_FM_API_KEY").or_else(|| var("OPENAI_API_KEY"));
        if let Some(t) = var("XMMM_FM_TIMEOUT_S") {
            let s: f64 = t
                .parse()
                .map_err(|_| FmError::Config(format!("XMMM_FM_TIMEOUT_S = `{t}` is not a number")))?;
            if !(s.is_finite() && s > 0.0) {
                return Err(FmError::Config(format!("XMMM_FM_TIMEOUT_S = {s} must be positive")));
            }
            c.timeout = Duration::from_secs_f64(s);
        }
        if let Some(r) = var("XMMM_FM_RETRIES") {
            c.max_retries = r
                .parse()
                .map_err(|_| FmError::Config(format!("XMMM_FM_RETRIES = `{r}` is not a count")))?;
        }
        Ok(c)
    }
}

/// The JSON schema asked for: `{"triples": [{context, action, outcome, confidence, valence}]}`.
pub fn triple_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "triples": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "context": {"type": "string"},
                        "action": {"type": "string"},
                        "outcome": {"type": "string"},
                        "confidence": {"type": "number", "minimum": 0, "maximum": 1},
                        "valence": {"type": "number", "minimum": -1, "maximum": 1}
                    },
                    "required": ["context", "action", "outcome", "confidence", "valence"],
                    "additionalProperties": false
                }
            }
        },
        "required": ["triples"],
        "additionalProperties": false
    })
}

const SYSTEM: &str = "You advise a simple robot body. It can only perceive and do what is listed. \
Answer with JSON only, matching the schema: a list of (context, action, outcome) triples, where \
`action` is one of the listed actions, `outcome` what doing it leads to, `confidence` in [0, 1] \
how sure you are, and `valence` in [-1, 1] how good the outcome is for the robot.";

/// The user message for a query.
pub fn prompt(query: &Query, curriculum: &Curriculum, n: usize) -> String {
    let actions: Vec<String> = curriculum
        .actions
        .iter()
        .map(|a| format!("- {}: {}", a.action.name(), a.description))
        .collect();
    format!(
        "Situation: {}.\nGoal: {}.\nActions available:\n{}\nGive up to {n} triples for this situation: \
         which action, in this situation, leads to the goal, and what happens.",
        query.context,
        query.goal,
        actions.join("\n")
    )
}

/// Parse a chat-completions response body into triples, all or nothing.
pub fn parse_response(body: &[u8]) -> Result<Vec<Triple>, FmError> {
    let c = content_json(body)?;
    let schema = |m: &str| FmError::WrongSchema { message: m.to_string() };
    let obj = c.as_object().ok_or_else(|| schema("content is not a JSON object"))?;
    triples_of(obj)
}

/// The JSON of a chat-completions response's first choice, accepted only whole: the body is
/// JSON, the choice finished (`finish_reason` "length" is truncation), and its content is JSON.
pub fn content_json(body: &[u8]) -> Result<Value, FmError> {
    let v: Value = serde_json::from_slice(body).map_err(|e| FmError::InvalidJson {
        part: "body",
        message: e.to_string(),
    })?;
    let schema = |m: &str| FmError::WrongSchema { message: m.to_string() };
    let choice = v
        .get("choices")
        .and_then(Value::as_array)
        .and_then(|c| c.first())
        .ok_or_else(|| schema("no choices[0] in the response"))?;
    match choice.get("finish_reason").and_then(Value::as_str) {
        None | Some("stop") => {}
        Some(other) if other == "length" => {
            return Err(FmError::Truncated {
                finish_reason: other.to_string(),
            });
        }
        Some(other) => return Err(schema(&format!("finish_reason `{other}`"))),
    }
    let content = choice
        .get("message")
        .and_then(|m| m.get("content"))
        .and_then(Value::as_str)
        .ok_or_else(|| schema("choices[0].message.content is not a string"))?;
    serde_json::from_str(content).map_err(|e| FmError::InvalidJson {
        part: "content",
        message: e.to_string(),
    })
}

/// The triples of a response's content object (`{"triples": [...]}`), all or nothing.
fn triples_of(obj: &serde_json::Map<String, Value>) -> Result<Vec<Triple>, FmError> {
    let schema = |m: &str| FmError::WrongSchema { message: m.to_string() };
    if let Some(k) = obj.keys().find(|k| k.as_str() != "triples") {
        return Err(schema(&format!("unexpected key `{k}`")));
    }
    let arr = obj
        .get("triples")
        .and_then(Value::as_array)
        .ok_or_else(|| schema("`triples` is missing or not an array"))?;
    if arr.len() > MAX_TRIPLES_PER_RESPONSE {
        return Err(schema(&format!(
            "{} triples, more than {MAX_TRIPLES_PER_RESPONSE}",
            arr.len()
        )));
    }
    arr.iter()
        .enumerate()
        .map(|(i, t)| {
            if t.get("percepts").is_some() {
                return Err(schema(&format!("triples[{i}]: unexpected key `percepts`")));
            }
            Triple::from_value(t, None).map_err(|e| schema(&format!("triples[{i}]: {e}")))
        })
        .collect()
}

/// The client.
pub struct OpenAiClient {
    config: OpenAiConfig,
    http: reqwest::blocking::Client,
    stats: ClientStats,
}

impl std::fmt::Debug for OpenAiClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenAiClient")
            .field("base_url", &self.config.base_url)
            .field("model", &self.config.model)
            .finish_non_exhaustive()
    }
}

enum Attempt {
    Done(Vec<u8>),
    Retry(FmError),
    Fail(FmError),
}

impl OpenAiClient {
    /// A client for `config`.
    pub fn new(config: OpenAiConfig) -> Result<Self, FmError> {
        let http = reqwest::blocking::Client::builder()
            .timeout(config.timeout)
            .connect_timeout(config.timeout)
            .build()
            .map_err(|e| FmError::Config(e.to_string()))?;
        Ok(Self {
            config,
            http,
            stats: ClientStats::default(),
        })
    }

    fn url(&self) -> String {
        format!("{}/chat/completions", self.config.base_url)
    }

    fn attempt(&self, body: &Value, attempts: u32) -> Attempt {
        let url = self.url();
        let mut req = self.http.post(&url).json(body);
        if let Some(k) = &self.config.api_key {
            req = req.bearer_auth(k);
        }
        let resp = match req.send() {
            Ok(r) => r,
            Err(e) if e.is_timeout() => return Attempt::Retry(FmError::Timeout { url, attempts }),
            Err(e) => {
                return Attempt::Retry(FmError::Transport {
                    url,
                    attempts,
                    message: e.to_string(),
                });
            }
        };
        let status = resp.status();
        let limit = self.config.max_body_bytes;
        let mut buf = Vec::new();
        let read = resp.take(limit as u64 + 1).read_to_end(&mut buf);
        if let Err(e) = read {
            let timeout = e
                .get_ref()
                .and_then(|i| i.downcast_ref::<reqwest::Error>())
                .is_some_and(reqwest::Error::is_timeout)
                || e.kind() == std::io::ErrorKind::TimedOut;
            return Attempt::Retry(if timeout {
                FmError::Timeout { url, attempts }
            } else {
                FmError::Transport {
                    url,
                    attempts,
                    message: e.to_string(),
                }
            });
        }
        if !status.is_success() {
            let err = FmError::Http {
                url,
                status: status.as_u16(),
                attempts,
                body: String::from_utf8_lossy(&buf[..buf.len().min(200)]).into_owned(),
            };
            return if status.as_u16() == 429 || status.is_server_error() {
                Attempt::Retry(err)
            } else {
                Attempt::Fail(err)
            };
        }
        if buf.len() > limit {
            return Attempt::Fail(FmError::TooLarge { limit });
        }
        Attempt::Done(buf)
    }

    /// One chat completion at temperature 0 that asks for JSON matching `schema` (the strict
    /// `json_schema` response format), with this client's timeouts and retries: the response
    /// body, to be read with [`content_json`]. Not counted in [`ClientStats`] (the caller
    /// knows whether the content is valid).
    pub fn chat(&mut self, system: &str, user: &str, schema_name: &str, schema: Value) -> Result<Vec<u8>, FmError> {
        let body = json!({
            "model": self.config.model,
            "temperature": 0,
            "max_tokens": self.config.max_tokens,
            "messages": [
                {"role": "system", "content": system},
                {"role": "user", "content": user}
            ],
            "response_format": {
                "type": "json_schema",
                "json_schema": {"name": schema_name, "strict": true, "schema": schema}
            }
        });
        self.request(&body)
    }

    fn request(&mut self, body: &Value) -> Result<Vec<u8>, FmError> {
        let mut wait = self.config.backoff;
        let mut attempts = 0;
        loop {
            attempts += 1;
            self.stats.attempts += 1;
            match self.attempt(body, attempts) {
                Attempt::Done(b) => return Ok(b),
                Attempt::Fail(e) => return Err(e),
                Attempt::Retry(e) if attempts > self.config.max_retries => return Err(e),
                Attempt::Retry(_) => {
                    self.stats.retries += 1;
                    std::thread::sleep(wait);
                    wait = wait.saturating_mul(2);
                }
            }
        }
    }
}

impl FmClient for OpenAiClient {
    fn ask(&mut self, query: &Query, curriculum: &Curriculum) -> Result<Vec<Triple>, FmError> {
        let user = prompt(query, curriculum, self.config.triples_per_query);
        let r = self
            .chat(SYSTEM, &user, "seed_triples", triple_schema())
            .and_then(|b| parse_response(&b));
        self.stats.count(&r);
        r
    }

    fn source(&self) -> String {
        format!("openai:{} ({})", self.config.base_url, self.config.model)
    }

    fn stats(&self) -> ClientStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wrap(content: &str, finish: &str) -> Vec<u8> {
        serde_json::to_vec(
            &json!({"choices":[{"message":{"role":"assistant","content":content},"finish_reason":finish}]}),
        )
        .unwrap()
    }

    #[test]
    fn responses_are_accepted_only_whole() {
        let ok =
            r#"{"triples":[{"context":"hungry","action":"press","outcome":"fed","confidence":0.7,"valence":0.8}]}"#;
        assert_eq!(parse_response(&wrap(ok, "stop")).unwrap().len(), 1);
        assert!(matches!(
            parse_response(b"{oops"),
            Err(FmError::InvalidJson { part: "body", .. })
        ));
        assert!(matches!(
            parse_response(&wrap(r#"{"triples":[{"context":"hun"#, "length")),
            Err(FmError::Truncated { .. })
        ));
        assert!(matches!(
            parse_response(&wrap("not json", "stop")),
            Err(FmError::InvalidJson { part: "content", .. })
        ));
        // One bad triple rejects the whole response.
        let half = r#"{"triples":[{"context":"a","action":"b","outcome":"c","confidence":0.5,"valence":0},{"context":"a","action":"b"}]}"#;
        assert!(matches!(
            parse_response(&wrap(half, "stop")),
            Err(FmError::WrongSchema { .. })
        ));
        assert!(matches!(
            parse_response(&wrap(r#"{"answer":"press"}"#, "stop")),
            Err(FmError::WrongSchema { .. })
        ));
    }
}
