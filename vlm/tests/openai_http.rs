//! The OpenAI-compatible backend against a real HTTP server on 127.0.0.1,
//! started by each test in a thread (std `TcpListener`, scripted answers).
//! Every test is bounded in time: short per-attempt limits and back-offs.

#![cfg(feature = "http")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use momagraph_vlm::backend::openai::{OpenAi, OpenAiConfig, Secret};
use momagraph_vlm::backend::{Backend, BackendError, Image, Request};
use serde_json::Value;

const KEY: &str = "sk-test-SECRET-0123456789";

/// What the server does with one connection.
#[derive(Clone)]
enum Script {
    /// Answer at once with this status and body.
    Respond(u16, String),
    /// Send the headers, then the body in pieces with a pause before each.
    Slow(String, usize, Duration),
    /// Read the request and say nothing for this long.
    Hang(Duration),
}

/// A request as the server saw it.
struct Seen {
    head: String,
    body: Value,
}

fn read_request(s: &mut TcpStream) -> Option<Seen> {
    let mut buf = Vec::new();
    let mut tmp = [0u8; 8192];
    let head_end = loop {
        let n = s.read(&mut tmp).ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&tmp[..n]);
        if let Some(p) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break p + 4;
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_string();
    let len: usize = head
        .lines()
        .find_map(|l| {
            let (k, v) = l.split_once(':')?;
            k.eq_ignore_ascii_case("content-length")
                .then(|| v.trim().parse().ok())?
        })
        .unwrap_or(0);
    while buf.len() < head_end + len {
        let n = s.read(&mut tmp).ok()?;
        if n == 0 {
            break;
        }
        buf.extend_from_slice(&tmp[..n]);
    }
    let body = serde_json::from_slice(&buf[head_end..]).unwrap_or(Value::Null);
    Some(Seen { head, body })
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        401 => "Unauthorized",
        500 => "Internal Server Error",
        _ => "Status",
    }
}

/// Starts a server that plays `scripts` on successive connections; returns
/// the base URL and a receiver of the requests it saw.
fn serve(scripts: Vec<Script>) -> (String, mpsc::Receiver<Seen>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}/v1", listener.local_addr().unwrap());
    let (tx, rx) = mpsc::channel();
    thread::spawn(move || {
        for script in scripts {
            let Ok((mut s, _)) = listener.accept() else {
                return;
            };
            // Each connection in its own thread, so a hanging one does not
            // hold up the next attempt.
            let tx = tx.clone();
            thread::spawn(move || {
                let Some(seen) = read_request(&mut s) else {
                    return;
                };
                let _ = tx.send(seen);
                match script {
                    Script::Respond(status, body) => {
                        let _ = write!(
                            s,
                            "HTTP/1.1 {status} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
                            reason(status),
                            body.len()
                        );
                    }
                    Script::Slow(body, pieces, pause) => {
                        let _ = write!(
                            s,
                            "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                            body.len()
                        );
                        let step = body.len().div_ceil(pieces.max(1));
                        for chunk in body.as_bytes().chunks(step.max(1)) {
                            thread::sleep(pause);
                            if s.write_all(chunk).and_then(|_| s.flush()).is_err() {
                                break;
                            }
                        }
                    }
                    Script::Hang(d) => thread::sleep(d),
                }
            });
        }
    });
    (url, rx)
}

fn completion(text: &str) -> String {
    serde_json::json!({
        "id": "cmpl-1", "object": "chat.completion",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 10, "completion_tokens": 7, "total_tokens": 17}
    })
    .to_string()
}

fn backend(url: &str, timeout_ms: u64, retries: u32) -> OpenAi {
    let mut cfg = OpenAiConfig::new(url, "momagraph-r1");
    cfg.timeout = Duration::from_millis(timeout_ms);
    cfg.retries = retries;
    cfg.backoff = Duration::from_millis(20);
    cfg.api_key = Some(Secret::new(KEY));
    OpenAi::new(cfg).unwrap()
}

fn request(images: usize) -> Request {
    Request {
        id: Some("1".into()),
        system: "system prompt".into(),
        user: "Task instruction: Power on the toaster.".into(),
        images: (0..images)
            .map(|i| Image {
                mime: "image/png".into(),
                bytes: vec![i as u8; 5],
            })
            .collect(),
    }
}

#[test]
fn success_with_several_images() {
    let (url, seen) = serve(vec![Script::Respond(200, completion("Answer: {}"))]);
    let b = backend(&url, 5000, 0);
    let c = b.complete(&request(3)).unwrap();
    assert_eq!(c.text, "Answer: {}");
    assert_eq!(c.finish_reason.as_deref(), Some("stop"));
    assert_eq!(c.completion_tokens, Some(7));
    let req = seen.recv_timeout(Duration::from_secs(5)).unwrap();
    assert!(
        req.head.starts_with("POST /v1/chat/completions "),
        "{}",
        req.head
    );
    assert!(req.head.contains(&format!("Bearer {KEY}")));
    assert_eq!(req.body["model"], "momagraph-r1");
    assert_eq!(req.body["max_tokens"], 2048);
    assert_eq!(req.body["temperature"], 0.0);
    assert_eq!(req.body["messages"][0]["content"], "system prompt");
    let content = req.body["messages"][1]["content"].as_array().unwrap();
    // View 1:, image, View 2:, image, View 3:, image, text.
    assert_eq!(content.len(), 7);
    assert_eq!(content[0]["text"], "View 1:");
    // base64 of [1, 1, 1, 1, 1] is AQEBAQE=.
    assert_eq!(
        content[3]["image_url"]["url"],
        "data:image/png;base64,AQEBAQE="
    );
    assert_eq!(
        content[6]["text"],
        "Task instruction: Power on the toaster."
    );
}

#[test]
fn one_image_has_no_view_labels() {
    let (url, seen) = serve(vec![Script::Respond(200, completion("ok"))]);
    backend(&url, 5000, 0).complete(&request(1)).unwrap();
    let req = seen.recv_timeout(Duration::from_secs(5)).unwrap();
    let content = req.body["messages"][1]["content"].as_array().unwrap();
    assert_eq!(content.len(), 2);
    assert_eq!(content[0]["type"], "image_url");
}

#[test]
fn a_500_then_success_is_retried() {
    let (url, seen) = serve(vec![
        Script::Respond(500, "{\"error\": \"overloaded\"}".into()),
        Script::Respond(200, completion("second time")),
    ]);
    let c = backend(&url, 5000, 2).complete(&request(0)).unwrap();
    assert_eq!(c.text, "second time");
    assert_eq!(seen.try_iter().count(), 2);
}

#[test]
fn persistent_500_reports_status_and_attempts() {
    let body = format!("{{\"error\": \"bad key {KEY}\"}}");
    let (url, _seen) = serve(vec![Script::Respond(500, body.clone()); 3]);
    let e = backend(&url, 5000, 2).complete(&request(0)).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(
            e,
            BackendError::Status {
                status: 500,
                attempts: 3,
                ..
            }
        ),
        "{e:?}"
    );
    // The server echoed the key: it is scrubbed.
    assert!(
        !msg.contains(KEY) && !format!("{e:?}").contains(KEY),
        "{msg}"
    );
    assert!(msg.contains("bad key ***"), "{msg}");
}

#[test]
fn a_401_is_not_retried() {
    let (url, seen) = serve(vec![
        Script::Respond(401, "{\"error\": \"unauthorized\"}".into()),
        Script::Respond(200, completion("never")),
    ]);
    let e = backend(&url, 5000, 3).complete(&request(0)).unwrap_err();
    assert!(
        matches!(
            e,
            BackendError::Status {
                status: 401,
                attempts: 1,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(seen.try_iter().count(), 1);
}

#[test]
fn a_time_out_is_retried_then_reported() {
    let (url, seen) = serve(vec![
        Script::Hang(Duration::from_millis(1500)),
        Script::Hang(Duration::from_millis(1500)),
    ]);
    let t = Instant::now();
    let e = backend(&url, 300, 1).complete(&request(0)).unwrap_err();
    assert!(
        matches!(e, BackendError::Timeout { attempts: 2, .. }),
        "{e:?}"
    );
    assert!(t.elapsed() < Duration::from_secs(3), "{:?}", t.elapsed());
    assert!(!e.to_string().contains(KEY));
    assert_eq!(seen.try_iter().count(), 2);
}

#[test]
fn a_time_out_then_success() {
    let (url, _seen) = serve(vec![
        Script::Hang(Duration::from_millis(1000)),
        Script::Respond(200, completion("after the time-out")),
    ]);
    let c = backend(&url, 300, 1).complete(&request(0)).unwrap();
    assert_eq!(c.text, "after the time-out");
}

#[test]
fn a_slow_answer_within_the_limit_arrives_whole() {
    let body = completion("Answer: {\"nodes\": [\"toaster\"]}");
    let (url, _seen) = serve(vec![Script::Slow(body, 5, Duration::from_millis(60))]);
    let c = backend(&url, 3000, 0).complete(&request(0)).unwrap();
    assert_eq!(c.text, "Answer: {\"nodes\": [\"toaster\"]}");
}

#[test]
fn a_stream_slower_than_the_limit_times_out() {
    let body = completion("too slow");
    let (url, _seen) = serve(vec![Script::Slow(body, 10, Duration::from_millis(150))]);
    let t = Instant::now();
    let e = backend(&url, 400, 0).complete(&request(0)).unwrap_err();
    assert!(matches!(e, BackendError::Timeout { .. }), "{e:?}");
    assert!(t.elapsed() < Duration::from_secs(3));
}

#[test]
fn a_malformed_body_is_an_error_not_retried() {
    let (url, seen) = serve(vec![
        Script::Respond(
            200,
            "{\"choices\": [{\"message\": {\"content\": 5}}]}".into(),
        ),
        Script::Respond(200, "this is not json".into()),
        Script::Respond(200, "{\"object\": \"list\"}".into()),
    ]);
    let b = backend(&url, 5000, 3);
    for want in ["content is not text", "expected", "no choices"] {
        let e = b.complete(&request(0)).unwrap_err();
        assert!(matches!(e, BackendError::Malformed { .. }), "{e:?}");
        assert!(e.to_string().contains(want), "{e}");
    }
    assert_eq!(seen.try_iter().count(), 3);
}

#[test]
fn connection_refused_is_a_transport_error() {
    // Bind then drop: nothing listens on this port any more.
    let port = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let e = backend(&format!("http://127.0.0.1:{port}/v1"), 1000, 1)
        .complete(&request(0))
        .unwrap_err();
    assert!(
        matches!(e, BackendError::Transport { attempts: 2, .. }),
        "{e:?}"
    );
}

#[test]
fn the_key_never_appears_in_debug_output() {
    let b = backend("http://127.0.0.1:9/v1", 100, 0);
    let dbg = format!("{b:?}");
    assert!(!dbg.contains(KEY), "{dbg}");
    assert!(dbg.contains("***"));
}

#[test]
fn urls_are_checked() {
    let bad = |u: &str| {
        OpenAi::new(OpenAiConfig::new(u, "m"))
            .unwrap_err()
            .to_string()
    };
    assert!(bad("https://api.example.com/v1").contains("plain HTTP only"));
    assert!(bad("ftp://x").contains("must start with http://"));
    let ok = OpenAi::new(OpenAiConfig::new("http://127.0.0.1:8000/v1/", "m")).unwrap();
    assert_eq!(ok.url(), "http://127.0.0.1:8000/v1/chat/completions");
}
