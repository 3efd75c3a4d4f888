//! An OpenAI-compatible chat-completions backend (vLLM, SGLang, Ollama,
//! llama.cpp server), over plain HTTP with a small blocking client (`ureq`).
//!
//! One `POST {base_url}/chat/completions` per request: a system message,
//! then one user message whose content is the images (base64 `data:` URLs,
//! in order, each after a `View i:` text part when there are several) and the
//! user text. Attempts that time out, fail to connect, or get 408, 429 or a
//! 5xx status are retried with exponential back-off; other statuses and
//! malformed bodies are not.
//!
//! The API key is read from an environment variable when the backend is
//! built. It is kept in a [`Secret`] whose `Debug` prints `***`, is sent only
//! in the `Authorization` header, and is scrubbed from every error message
//! (a server that echoes it back does not leak it into logs).

use std::time::Duration;

use base64::Engine as _;
use serde_json::{Value, json};

use super::{Backend, BackendError, Completion, Request};

/// A secret string: never printed.
#[derive(Clone, PartialEq, Eq)]
pub struct Secret(String);

impl Secret {
    /// Wraps a secret.
    pub fn new(s: impl Into<String>) -> Secret {
        Secret(s.into())
    }

    fn expose(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("***")
    }
}

/// Settings of the backend.
#[derive(Debug, Clone)]
pub struct OpenAiConfig {
    /// Base URL, e.g. `http://127.0.0.1:8000/v1` (`/chat/completions` is appended
    /// unless the URL already ends with it).
    pub base_url: String,
    /// The served model name.
    pub model: String,
    /// Sampling temperature.
    pub temperature: f64,
    /// Most tokens to generate.
    pub max_tokens: u32,
    /// Limit for one attempt (connect, send, the whole answer).
    pub timeout: Duration,
    /// Attempts after the first.
    pub retries: u32,
    /// Wait before the first retry; doubled after each, at most 30 s.
    pub backoff: Duration,
    /// The API key, if the server needs one.
    pub api_key: Option<Secret>,
    /// Largest response body read (bytes).
    pub max_response_bytes: u64,
}

impl OpenAiConfig {
    /// Defaults for a server at `base_url` serving `model`: temperature 0,
    /// 2048 tokens, 120 s per attempt, 2 retries from 1 s, no key.
    pub fn new(base_url: impl Into<String>, model: impl Into<String>) -> OpenAiConfig {
        OpenAiConfig {
            base_url: base_url.into(),
            model: model.into(),
            temperature: 0.0,
            max_tokens: 2048,
            timeout: Duration::from_secs(120),
            retries: 2,
            backoff: Duration::from_secs(1),
            api_key: None,
            max_response_bytes: 16 * 1024 * 1024,
        }
    }

    /// Reads the API key from the environment variable `var`; unset or
    /// empty means no key (local servers need none).
    pub fn with_key_from_env(mut self, var: &str) -> OpenAiConfig {
        self.api_key = std::env::var(var)
            .ok()
            .filter(|k| !k.trim().is_empty())
            .map(|k| Secret::new(k.trim()));
        self
    }
}

/// The backend.
#[derive(Debug)]
pub struct OpenAi {
    cfg: OpenAiConfig,
    url: String,
    agent: ureq::Agent,
}

/// Whether a URL's host is the loopback interface.
fn is_loopback(url: &str) -> bool {
    let rest = url.split_once("://").map_or(url, |(_, r)| r);
    let host = rest.split(['/', '?']).next().unwrap_or("");
    let host = host.rsplit_once('@').map_or(host, |(_, h)| h);
    host.starts_with("127.") || host.starts_with("localhost") || host.starts_with("[::1]")
}

impl OpenAi {
    /// Builds the backend; checks the URL.
    pub fn new(cfg: OpenAiConfig) -> Result<OpenAi, BackendError> {
        let base = cfg.base_url.trim().trim_end_matches('/');
        if base.starts_with("https://") {
            return Err(BackendError::Config(format!(
                "{base}: this build speaks plain HTTP only (no TLS); use an http:// URL \
                 (a local server) or a TLS-terminating proxy"
            )));
        }
        if !base.starts_with("http://") {
            return Err(BackendError::Config(format!(
                "base URL '{base}' must start with http://"
            )));
        }
        if cfg.model.trim().is_empty() {
            return Err(BackendError::Config("no model name given".into()));
        }
        let url = if base.ends_with("/chat/completions") {
            base.to_string()
        } else {
            format!("{base}/chat/completions")
        };
        let mut builder = ureq::Agent::config_builder()
            .timeout_global(Some(cfg.timeout))
            .http_status_as_error(false);
        if is_loopback(&url) {
            // A proxy from the environment must not capture loopback traffic.
            builder = builder.proxy(None);
        }
        Ok(OpenAi {
            agent: builder.build().into(),
            url,
            cfg,
        })
    }

    /// The endpoint requests go to.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The JSON body of a request.
    pub fn body(&self, req: &Request) -> Value {
        let mut content = Vec::with_capacity(2 * req.images.len() + 1);
        let several = req.images.len() > 1;
        for (i, img) in req.images.iter().enumerate() {
            if several {
                content.push(json!({"type": "text", "text": format!("View {}:", i + 1)}));
            }
            let data = base64::engine::general_purpose::STANDARD.encode(&img.bytes);
            content.push(json!({"type": "image_url",
                "image_url": {"url": format!("data:{};base64,{data}", img.mime)}}));
        }
        content.push(json!({"type": "text", "text": req.user}));
        json!({
            "model": self.cfg.model,
            "messages": [
                {"role": "system", "content": req.system},
                {"role": "user", "content": content},
            ],
            "temperature": self.cfg.temperature,
            "max_tokens": self.cfg.max_tokens,
            "stream": false,
        })
    }

    /// Removes the API key from a message.
    fn scrub(&self, s: &str) -> String {
        match &self.cfg.api_key {
            Some(k) if !k.expose().is_empty() => s.replace(k.expose(), "***"),
            _ => s.to_string(),
        }
    }

    fn snippet(&self, body: &str) -> String {
        let mut s: String = body.chars().take(300).collect();
        if body.chars().count() > 300 {
            s.push_str("...");
        }
        self.scrub(&s)
    }

    /// One attempt: `Ok` with the body of a 2xx, or the error and whether to retry.
    fn attempt(&self, body: &[u8]) -> Result<String, (Attempt, bool)> {
        let mut r = self
            .agent
            .post(&self.url)
            .header("Content-Type", "application/json");
        if let Some(k) = &self.cfg.api_key {
            r = r.header("Authorization", format!("Bearer {}", k.expose()));
        }
        let mut resp = match r.send(body) {
            Ok(resp) => resp,
            Err(e) => return Err(classify(e)),
        };
        let status = resp.status().as_u16();
        let text = resp
            .body_mut()
            .with_config()
            .limit(self.cfg.max_response_bytes)
            .read_to_string();
        let text = match text {
            Ok(t) => t,
            Err(e) => return Err(classify(e)),
        };
        if (200..300).contains(&status) {
            Ok(text)
        } else {
            let retry = status == 408 || status == 429 || status >= 500;
            Err((Attempt::Status(status, text), retry))
        }
    }

    fn parse(&self, text: &str) -> Result<Completion, BackendError> {
        let malformed = |m: String| BackendError::Malformed {
            url: self.url.clone(),
            message: self.scrub(&m),
        };
        let v: Value = serde_json::from_str(text)
            .map_err(|e| malformed(format!("{e}; body: {}", self.snippet(text))))?;
        let choice = v
            .get("choices")
            .and_then(|c| c.get(0))
            .ok_or_else(|| malformed(format!("no choices; body: {}", self.snippet(text))))?;
        let content = choice.get("message").and_then(|m| m.get("content"));
        let text_out = match content {
            Some(Value::String(s)) => s.clone(),
            // Some servers send content as a list of parts.
            Some(Value::Array(parts)) => parts
                .iter()
                .filter_map(|p| p.get("text").and_then(Value::as_str))
                .collect::<Vec<_>>()
                .join(""),
            _ => {
                return Err(malformed(format!(
                    "choices[0].message.content is not text; body: {}",
                    self.snippet(text)
                )));
            }
        };
        Ok(Completion {
            text: text_out,
            finish_reason: choice
                .get("finish_reason")
                .and_then(Value::as_str)
                .map(str::to_string),
            completion_tokens: v
                .get("usage")
                .and_then(|u| u.get("completion_tokens"))
                .and_then(Value::as_u64),
        })
    }
}

/// How an attempt failed.
#[derive(Debug)]
enum Attempt {
    Timeout,
    Transport(String),
    Status(u16, String),
}

fn classify(e: ureq::Error) -> (Attempt, bool) {
    match e {
        ureq::Error::Timeout(_) => (Attempt::Timeout, true),
        ureq::Error::Io(io) if io.kind() == std::io::ErrorKind::TimedOut => {
            (Attempt::Timeout, true)
        }
        ureq::Error::Io(io) => (Attempt::Transport(io.to_string()), true),
        ureq::Error::ConnectionFailed | ureq::Error::HostNotFound => {
            (Attempt::Transport(e.to_string()), true)
        }
        other => (Attempt::Transport(other.to_string()), false),
    }
}

impl Backend for OpenAi {
    fn name(&self) -> String {
        format!("openai:{}", self.cfg.model)
    }

    fn complete(&self, request: &Request) -> Result<Completion, BackendError> {
        let body = serde_json::to_vec(&self.body(request))
            .map_err(|e| BackendError::Config(format!("cannot encode the request: {e}")))?;
        let mut wait = self.cfg.backoff;
        let mut attempts = 0;
        loop {
            attempts += 1;
            match self.attempt(&body) {
                Ok(text) => return self.parse(&text),
                Err((failure, retry)) => {
                    if !retry || attempts > self.cfg.retries {
                        return Err(match failure {
                            Attempt::Timeout => BackendError::Timeout {
                                url: self.url.clone(),
                                seconds: self.cfg.timeout.as_secs_f64(),
                                attempts,
                            },
                            Attempt::Transport(m) => BackendError::Transport {
                                url: self.url.clone(),
                                attempts,
                                message: self.scrub(&m),
                            },
                            Attempt::Status(status, body) => BackendError::Status {
                                url: self.url.clone(),
                                status,
                                attempts,
                                body: self.snippet(&body),
                            },
                        });
                    }
                    std::thread::sleep(wait);
                    wait = (wait * 2).min(Duration::from_secs(30));
                }
            }
        }
    }
}
