//! The OpenAI-compatible client against a loopback HTTP server started by the test, which
//! speaks the chat-completions protocol and returns recorded responses: valid, malformed,
//! truncated, wrong-schema, slow (→ timeout) and error (500 then success, for the retry).
//! Each is handled as specified, and nothing malformed reaches the Association Database.

mod common;

use std::net::TcpListener;
use std::thread::JoinHandle;
use std::time::Duration;

use xmmm_core::association::Origin;
use xmmm_evals::seed::{ground_all, world_agent};
use xmmm_seeding::FmError;
use xmmm_seeding::client::{FmClient, collect};
use xmmm_seeding::curriculum::Curriculum;
use xmmm_seeding::ground::{Grounder, Matcher};
use xmmm_seeding::openai::{OpenAiClient, OpenAiConfig};
use xmmm_seeding::seeds::SeedSet;
use xmmm_sim::WorldKind;

/// A recorded response: status, body, and how long the server waits before answering.
#[derive(Clone)]
struct Canned {
    status: u16,
    body: String,
    delay: Duration,
}

fn canned(status: u16, body: String) -> Canned {
    Canned {
        status,
        body,
        delay: Duration::ZERO,
    }
}

fn chat(content: &str, finish: &str) -> String {
    common::chat_completion(content, finish)
}

const VALID: &str = r#"{"triples":[{"context":"hungry, brown seen ahead","action":"approach and move toward the thing in view","outcome":"hunger relieved, food eaten","confidence":0.8,"valence":0.9}]}"#;

/// Serve `script` one connection per response, in order; returns the base URL and a handle
/// whose result is the request bodies received.
fn serve(script: Vec<Canned>) -> (String, JoinHandle<Vec<serde_json::Value>>) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind loopback");
    let url = format!("http://{}/v1", listener.local_addr().expect("addr"));
    let handle = std::thread::spawn(move || {
        let mut bodies = Vec::new();
        for c in script {
            let Ok((stream, _)) = listener.accept() else { break };
            let (path, body) = common::read_request(&stream).unwrap_or_default();
            assert_eq!(path, "/v1/chat/completions", "the client posts to the chat endpoint");
            bodies.push(serde_json::from_slice(&body).unwrap_or(serde_json::Value::Null));
            std::thread::sleep(c.delay);
            common::write_response(&stream, c.status, &c.body);
        }
        bodies
    });
    (url, handle)
}

fn client(url: &str, retries: u32, timeout_ms: u64) -> OpenAiClient {
    let mut c = OpenAiConfig::new(url, "test-model");
    c.max_retries = retries;
    c.timeout = Duration::from_millis(timeout_ms);
    c.backoff = Duration::from_millis(5);
    OpenAiClient::new(c).expect("client")
}

fn curriculum() -> Curriculum {
    let agent = world_agent(WorldKind::Troopy).expect("troopy");
    let mut c = Curriculum::generate("troopy", agent.percept_spec(), agent.drive_names());
    c.restrict(&["hunger".to_string()], Some(1));
    c
}

/// Ask one query against one scripted server; then seed an agent with whatever came back.
fn run(script: Vec<Canned>, retries: u32, timeout_ms: u64) -> (Result<usize, FmError>, Vec<serde_json::Value>, usize) {
    let (url, handle) = serve(script);
    let mut c = client(&url, retries, timeout_ms);
    let cur = curriculum();
    let got = collect(&mut c, &cur, &mut |_, _| {});
    let bodies = handle.join().expect("server thread");
    let mut agent = world_agent(WorldKind::Troopy).expect("troopy");
    let mut g = Grounder::new(
        "troopy",
        agent.percept_spec(),
        agent.drive_names(),
        None,
        Matcher::Lexical,
    );
    let (records, _) = ground_all(&mut g, &got.triples, &c.source());
    let seeded = agent.seed(&mut SeedSet::new(records));
    let db = agent.associations();
    assert!((0..db.len()).all(|i| db.origin(xmmm_core::association::AssociationId(i as u32)) == Origin::Seed));
    let result = match got.failures.into_iter().next() {
        Some((_, e)) => Err(e),
        None => Ok(got.triples.len()),
    };
    (result, bodies, seeded)
}

#[test]
fn a_valid_response_is_seeded_and_the_request_asks_for_the_schema() {
    let (r, bodies, seeded) = run(vec![canned(200, chat(VALID, "stop"))], 0, 5000);
    assert_eq!(r.expect("valid"), 1);
    assert_eq!(seeded, 1, "one grounded seed enters the database");
    let b = &bodies[0];
    assert_eq!(b["model"], "test-model");
    assert_eq!(b["response_format"]["type"], "json_schema");
    assert_eq!(b["response_format"]["json_schema"]["schema"]["required"][0], "triples");
    assert_eq!(b["messages"][0]["role"], "system");
}

#[test]
fn malformed_truncated_and_wrong_schema_responses_are_rejected_whole() {
    type Case = (&'static str, Canned, fn(&FmError) -> bool);
    let cases: Vec<Case> = vec![
        ("malformed body", canned(200, "{\"choices\": [".into()), |e| {
            matches!(e, FmError::InvalidJson { part: "body", .. })
        }),
        (
            "malformed content",
            canned(200, chat("{\"triples\": [oops", "stop")),
            |e| matches!(e, FmError::InvalidJson { part: "content", .. }),
        ),
        (
            "truncated",
            canned(200, chat(&VALID[..VALID.len() / 2], "length")),
            |e| matches!(e, FmError::Truncated { .. }),
        ),
        ("truncated but parseable", canned(200, chat(VALID, "length")), |e| {
            matches!(e, FmError::Truncated { .. })
        }),
        (
            "wrong schema",
            canned(200, chat(r#"{"answer": "press the button"}"#, "stop")),
            |e| matches!(e, FmError::WrongSchema { .. }),
        ),
        (
            "one bad triple among good",
            canned(
                200,
                chat(
                    r#"{"triples":[{"context":"hungry","action":"press","outcome":"fed","confidence":0.9,"valence":1},{"context":"hungry","action":"press","outcome":"fed","confidence":7,"valence":1}]}"#,
                    "stop",
                ),
            ),
            |e| matches!(e, FmError::WrongSchema { .. }),
        ),
        ("client error", canned(400, "{\"error\":\"bad request\"}".into()), |e| {
            matches!(
                e,
                FmError::Http {
                    status: 400,
                    attempts: 1,
                    ..
                }
            )
        }),
    ];
    for (name, c, ok) in cases {
        let (r, _, seeded) = run(vec![c], 2, 5000);
        let e = r.expect_err(name);
        assert!(ok(&e), "{name}: got {e}");
        assert_eq!(seeded, 0, "{name}: nothing reaches the database");
    }
}

#[test]
fn a_slow_server_times_out_after_bounded_retries() {
    let slow = Canned {
        status: 200,
        body: chat(VALID, "stop"),
        delay: Duration::from_millis(1500),
    };
    let (r, bodies, seeded) = run(vec![slow.clone(), slow], 1, 200);
    assert!(matches!(r, Err(FmError::Timeout { attempts: 2, .. })), "{r:?}");
    assert_eq!(bodies.len(), 2, "one retry");
    assert_eq!(seeded, 0);
}

#[test]
fn a_server_error_is_retried_and_the_retry_succeeds() {
    let (url, handle) = serve(vec![
        canned(500, "{\"error\":\"overloaded\"}".into()),
        canned(503, "busy".into()),
        canned(200, chat(VALID, "stop")),
    ]);
    let mut c = client(&url, 3, 5000);
    let got = collect(&mut c, &curriculum(), &mut |_, _| {});
    handle.join().expect("server");
    assert!(got.failures.is_empty(), "{:?}", got.failures);
    assert_eq!(got.triples.len(), 1);
    let s = c.stats();
    assert_eq!((s.attempts, s.retries, s.answered), (3, 2, 1));

    // With too few retries the same script fails with the last status, counted.
    let (url, handle) = serve(vec![canned(500, "x".into()), canned(500, "x".into())]);
    let mut c = client(&url, 1, 5000);
    let got = collect(&mut c, &curriculum(), &mut |_, _| {});
    handle.join().expect("server");
    assert!(matches!(
        got.failures[0].1,
        FmError::Http {
            status: 500,
            attempts: 2,
            ..
        }
    ));
    assert_eq!(c.stats().http_errors, 1);
}
