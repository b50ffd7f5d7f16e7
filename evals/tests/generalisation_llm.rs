//! The LLM-policy arm of the generalisation eval (arm d) end to end against a loopback server
//! that speaks the chat-completions protocol and plays a scripted policy from the prompt's
//! words (turn toward brown, go forward when it is ahead, else search), answering every
//! seventh request with content that is not JSON. The arm runs in both regimes on every test
//! set; every request the eval counts reached the server, every malformed answer is counted
//! as invalid, and the answers steer the robot (some episodes succeed). A bad endpoint in the
//! configuration is refused up front.

mod common;

use std::net::TcpListener;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use serde_json::{Value, json};
use xmmm_evals::generalisation::arms::Arm;
use xmmm_evals::generalisation::{EvalConfig, Size, run};

#[derive(Default)]
struct Served {
    requests: AtomicU64,
    invalid: AtomicU64,
    first: Mutex<Option<Value>>,
}

/// The scripted policy: the first sensed line that mentions brown decides.
fn policy(user: &str) -> &'static str {
    let senses = user.split("Drives").next().unwrap_or("");
    match senses.lines().find(|l| l.contains("brown")) {
        Some(l) if l.contains("left") => "turn_left",
        Some(l) if l.contains("right") => "turn_right",
        Some(_) => "forward",
        None => "rotational_search",
    }
}

fn serve() -> (String, Arc<Served>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind loopback");
    let url = format!("http://{}/v1", listener.local_addr().expect("addr"));
    let served = Arc::new(Served::default());
    let s = Arc::clone(&served);
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { continue };
            let Some((_, body)) = common::read_request(&stream) else {
                continue;
            };
            let req: Value = serde_json::from_slice(&body).unwrap_or(Value::Null);
            let n = s.requests.fetch_add(1, Ordering::SeqCst) + 1;
            s.first.lock().expect("lock").get_or_insert_with(|| req.clone());
            let user = req["messages"][1]["content"].as_str().unwrap_or("");
            let content = if n % 7 == 0 {
                s.invalid.fetch_add(1, Ordering::SeqCst);
                "I think the robot should go forward.".to_string()
            } else {
                json!({"action": policy(user)}).to_string()
            };
            common::write_response(&stream, 200, &common::chat_completion(&content, "stop"));
        }
    });
    (url, served)
}

fn config(url: &str) -> EvalConfig {
    let mut c = EvalConfig::preset(Size::Smoke);
    c.train_seeds = 1;
    c.llm_policy.base_url = url.to_string();
    c.llm_policy.model = "scripted".into();
    c.llm_policy.timeout_s = 10.0;
    c
}

#[test]
fn the_llm_policy_arm_runs_against_an_openai_compatible_server() {
    let (url, served) = serve();
    let config = config(&url);
    let dir = std::env::temp_dir().join(format!("xmmm-gen-llm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let results = run(&config, &[Arm::LlmPolicy], &dir, &|_, _, _| {}).expect("eval runs");
    assert_eq!(results.arms, [Arm::LlmPolicy]);
    assert!(results.unavailable.is_empty());
    let name = Arm::LlmPolicy.name();
    let test_sets: Vec<&str> = results
        .splits
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| *n != "train" && *n != "validation")
        .collect();
    for regime in ["frozen", "online"] {
        for split in &test_sets {
            let n = results
                .rows
                .iter()
                .filter(|r| r.arm == name && r.regime == regime && r.split == *split)
                .count();
            assert_eq!(n, config.test_layouts, "{regime} {split}");
        }
    }
    let c = results.compute.iter().find(|c| c.arm == name).expect("compute row");
    assert_eq!(c.train_steps, 0, "a zero-shot policy is not trained");
    let (requests, invalid) = (
        served.requests.load(Ordering::SeqCst),
        served.invalid.load(Ordering::SeqCst),
    );
    assert!(requests > 100, "{requests} requests");
    assert_eq!(c.llm_requests, requests, "every request reached the server");
    assert_eq!(c.llm_invalid, invalid, "every malformed answer is counted");
    // One decision per `decide_every` (10) cycles: never more requests than measured and
    // adaptation cycles allow, at least one per measured episode.
    let rows: Vec<_> = results.rows.iter().filter(|r| r.arm == name).collect();
    let cycles: u64 = rows.iter().map(|r| r.result.cycles + 1).sum();
    let online = rows.iter().filter(|r| r.regime == "online").count() as u64;
    let bound = cycles.div_ceil(10) + rows.len() as u64 + online * (config.online_adapt_steps.div_ceil(10) + 10);
    assert!(
        requests >= rows.len() as u64 && requests <= bound,
        "{requests} requests, bound {bound}"
    );
    // The answers steer the robot.
    let successes = results
        .rows
        .iter()
        .filter(|r| r.arm == name && r.result.success)
        .count();
    assert!(successes > 0, "the scripted policy never reached food");
    // The request: strict JSON schema over the action names; the percepts and drives in words.
    let first = served.first.lock().expect("lock").clone().expect("a request");
    let schema = &first["response_format"]["json_schema"]["schema"]["properties"]["action"]["enum"];
    assert_eq!(schema.as_array().map(Vec::len), Some(10));
    let user = first["messages"][1]["content"].as_str().expect("user message");
    assert!(user.contains("hunger") && user.contains("Actions:"), "{user}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_endpoint_is_refused_up_front() {
    let mut config = config("ftp://example.org/v1");
    config.test_layouts = 1;
    let dir = std::env::temp_dir().join(format!("xmmm-gen-llm-bad-{}", std::process::id()));
    let err = run(&config, &[Arm::LlmPolicy], &dir, &|_, _, _| {}).expect_err("refused");
    let msg = err.to_string();
    assert!(msg.contains("llm_policy") && msg.contains("ftp://"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}
