//! Replay: model outputs recorded in files, for evaluation without a model.
//!
//! Three layouts (see `vlm/README.md`):
//!
//! * a **directory** with one file per item, named by the item's id with any
//!   extension (`12.txt`, `toaster.md`); the whole file is the output;
//! * a **JSONL file** (`.jsonl`): one object a line, `{"id": ..., "output":
//!   "..."}` (`id` a string or number; `response` or `text` are accepted for
//!   `output`);
//! * **any other file**: its whole text is the one output.
//!
//! A request with an id gets the output recorded for that id. A request
//! without one gets the only output when there is one, else the outputs in
//! file order, one per request.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use indexmap::IndexMap;
use serde_json::Value;

use super::{Backend, BackendError, Completion, Request};

/// Recorded outputs.
#[derive(Debug)]
pub struct Replay {
    source: PathBuf,
    outputs: IndexMap<String, String>,
    next: Mutex<usize>,
}

fn replay_error(path: &Path, message: impl Into<String>) -> BackendError {
    BackendError::Replay {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl Replay {
    /// Outputs given in memory, by id, in order.
    pub fn from_outputs(outputs: impl IntoIterator<Item = (String, String)>) -> Replay {
        Replay {
            source: PathBuf::from("<memory>"),
            outputs: outputs.into_iter().collect(),
            next: Mutex::new(0),
        }
    }

    /// Reads a directory, a JSONL file or a single output file.
    pub fn load(path: &Path) -> Result<Replay, BackendError> {
        let meta = std::fs::metadata(path).map_err(|e| replay_error(path, e.to_string()))?;
        let outputs = if meta.is_dir() {
            Self::read_dir(path)?
        } else if path.extension().is_some_and(|e| e == "jsonl") {
            Self::read_jsonl(path)?
        } else {
            let text =
                std::fs::read_to_string(path).map_err(|e| replay_error(path, e.to_string()))?;
            IndexMap::from([(String::new(), text)])
        };
        Ok(Replay {
            source: path.to_path_buf(),
            outputs,
            next: Mutex::new(0),
        })
    }

    fn read_dir(path: &Path) -> Result<IndexMap<String, String>, BackendError> {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(path).map_err(|e| replay_error(path, e.to_string()))? {
            let entry = entry.map_err(|e| replay_error(path, e.to_string()))?;
            let p = entry.path();
            if p.is_file() {
                if let Some(stem) = p.file_stem().and_then(|s| s.to_str()) {
                    files.push((stem.to_string(), p));
                }
            }
        }
        // Directory order is not stable: sort by name.
        files.sort();
        let mut out = IndexMap::new();
        for (stem, p) in files {
            let text = std::fs::read_to_string(&p).map_err(|e| replay_error(&p, e.to_string()))?;
            if out.insert(stem.clone(), text).is_some() {
                return Err(replay_error(&p, format!("two files for the item '{stem}'")));
            }
        }
        Ok(out)
    }

    fn read_jsonl(path: &Path) -> Result<IndexMap<String, String>, BackendError> {
        let text = std::fs::read_to_string(path).map_err(|e| replay_error(path, e.to_string()))?;
        let mut out = IndexMap::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let at = |m: String| replay_error(path, format!("line {}: {m}", i + 1));
            let v: Value = serde_json::from_str(line).map_err(|e| at(e.to_string()))?;
            let id = match v.get("id").or_else(|| v.get("idx")) {
                Some(Value::String(s)) => s.clone(),
                Some(Value::Number(n)) => n.to_string(),
                None => (out.len()).to_string(),
                Some(_) => return Err(at("'id' must be a string or a number".into())),
            };
            let output = ["output", "response", "text"]
                .iter()
                .find_map(|k| v.get(*k).and_then(Value::as_str))
                .ok_or_else(|| at("no 'output' string".into()))?;
            if out.insert(id.clone(), output.to_string()).is_some() {
                return Err(at(format!("a second output for the item '{id}'")));
            }
        }
        Ok(out)
    }

    /// How many outputs are recorded.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    /// Whether no output is recorded.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }
}

impl Backend for Replay {
    fn name(&self) -> String {
        format!("replay:{}", self.source.display())
    }

    fn uses_images(&self) -> bool {
        false
    }

    fn complete(&self, request: &Request) -> Result<Completion, BackendError> {
        if let Some(id) = &request.id {
            if let Some(text) = self.outputs.get(id) {
                return Ok(Completion::text(text.clone()));
            }
            if self.outputs.len() != 1 {
                return Err(BackendError::NoReplay(format!("the item '{id}'")));
            }
        }
        if self.outputs.len() == 1 {
            return Ok(Completion::text(self.outputs[0].clone()));
        }
        // A poisoned lock only means another thread panicked mid-increment.
        let mut next = self.next.lock().unwrap_or_else(|p| p.into_inner());
        let i = *next;
        *next += 1;
        self.outputs
            .get_index(i)
            .map(|(_, t)| Completion::text(t.clone()))
            .ok_or_else(|| {
                BackendError::NoReplay(format!(
                    "request {} (only {} outputs recorded)",
                    i + 1,
                    self.outputs.len()
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mg-vlm-replay-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn req(id: Option<&str>) -> Request {
        Request {
            id: id.map(str::to_string),
            ..Request::default()
        }
    }

    #[test]
    fn jsonl_by_id_and_in_order() {
        let d = scratch("jsonl");
        let f = d.join("out.jsonl");
        std::fs::write(
            &f,
            "{\"id\": 7, \"output\": \"seven\"}\n\n{\"id\": \"b\", \"response\": \"bee\"}\n",
        )
        .unwrap();
        let r = Replay::load(&f).unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!(r.complete(&req(Some("b"))).unwrap().text, "bee");
        assert_eq!(r.complete(&req(Some("7"))).unwrap().text, "seven");
        assert!(matches!(
            r.complete(&req(Some("x"))),
            Err(BackendError::NoReplay(_))
        ));
        assert_eq!(r.complete(&req(None)).unwrap().text, "seven");
        assert_eq!(r.complete(&req(None)).unwrap().text, "bee");
        assert!(r.complete(&req(None)).is_err());
    }

    #[test]
    fn directory_and_single_file() {
        let d = scratch("dir");
        std::fs::write(d.join("a.txt"), "alpha").unwrap();
        std::fs::write(d.join("b.md"), "beta").unwrap();
        let r = Replay::load(&d).unwrap();
        assert_eq!(r.complete(&req(Some("b"))).unwrap().text, "beta");
        let one = Replay::load(&d.join("a.txt")).unwrap();
        assert_eq!(one.complete(&req(Some("anything"))).unwrap().text, "alpha");
        assert_eq!(one.complete(&req(None)).unwrap().text, "alpha");
    }

    #[test]
    fn bad_jsonl_names_the_line() {
        let d = scratch("bad");
        let f = d.join("bad.jsonl");
        std::fs::write(&f, "{\"id\": 1, \"output\": \"x\"}\n{\"id\": 2}\n").unwrap();
        let e = Replay::load(&f).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("output"), "{e}");
        let e = Replay::load(&d.join("missing.jsonl"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.jsonl"), "{e}");
    }
}
