//! Field interpretation: one JSON value of a known field to its typed value,
//! or the [`Problem`] that says why it cannot be one.
//!
//! The reader calls these once per field and records each problem with its
//! JSON path in [`crate::model::Uninterpreted`]; the writer calls them to
//! tell whether a raw value kept in an `extra` map still means the typed
//! value. Validation never calls them: it reports what the reader recorded.

use serde_json::Value;

use crate::diagnostic::Diagnostic;
use crate::json::schema::kind_of;
use crate::model::{BBox, GoalSpec, NodeState, OnOff, OpenClosed, SpatialRelation};
use crate::vocab::{Vocabulary, unknown_word_message};

/// Why a value could not be interpreted: a diagnostic code and message,
/// without the path (the reader knows where the value was).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Problem {
    /// `unknown-vocabulary` for a string that is no known word, else `invalid-value`.
    pub(crate) code: &'static str,
    /// What is wrong, lowercase, no trailing period.
    pub(crate) message: String,
}

impl Problem {
    /// A value of the wrong type or shape.
    fn invalid(message: String) -> Self {
        Problem {
            code: "invalid-value",
            message,
        }
    }

    /// A word that could not be read: unknown vocabulary when `v` is a string.
    fn word(v: &Value, message: String) -> Self {
        let code = if v.is_string() {
            "unknown-vocabulary"
        } else {
            "invalid-value"
        };
        Problem { code, message }
    }

    /// The error diagnostic of this problem at `path`.
    pub(crate) fn at(self, path: impl Into<String>) -> Diagnostic {
        Diagnostic::error(path, self.code, self.message)
    }
}

/// A plain field of a graph, node or edge: the message starts with its key
/// (`confidence must be a number, found a string`).
pub(crate) fn keyed<T>(key: &str, r: Result<T, String>) -> Result<T, Problem> {
    r.map_err(|m| Problem::invalid(format!("{key} {m}")))
}

/// A vocabulary word; the error is the did-you-mean message.
fn word<V: Vocabulary>(v: &Value) -> Result<V, String> {
    match v {
        Value::String(s) => V::parse_lenient(s).ok_or_else(|| unknown_word_message::<V>(s)),
        other => Err(format!(
            "{} must be a string, found {}",
            V::WHAT,
            kind_of(other)
        )),
    }
}

/// An optional vocabulary word: null, `""` and `"none"` are absent.
pub(crate) fn opt_word<V: Vocabulary>(v: &Value) -> Result<Option<V>, Problem> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) if is_none_word(s) => Ok(None),
        other => word::<V>(other).map(Some).map_err(|m| Problem::word(v, m)),
    }
}

fn is_none_word(s: &str) -> bool {
    matches!(crate::vocab::key(s).as_str(), "" | "none" | "null")
}

/// A string that may also be written as a number (`relation_id`,
/// `subgraph_id`, `scene_id`, a state's `setting`); null is absent.
pub(crate) fn opt_string(v: &Value) -> Result<Option<String>, String> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) => Ok(Some(s.clone())),
        Value::Number(n) => Ok(Some(n.to_string())),
        other => Err(format!("must be a string, found {}", kind_of(other))),
    }
}

/// A string that must be written as one (`task_instruction`, `part_of`);
/// null is absent.
pub(crate) fn opt_text(v: &Value) -> Result<Option<String>, String> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) => Ok(Some(s.clone())),
        other => Err(format!("must be a string, found {}", kind_of(other))),
    }
}

/// A boolean (null is absent).
pub(crate) fn opt_bool(v: &Value) -> Result<Option<bool>, String> {
    match v {
        Value::Null => Ok(None),
        Value::Bool(b) => Ok(Some(*b)),
        other => Err(format!("must be true or false, found {}", kind_of(other))),
    }
}

/// A number, such as a confidence (its range is checked by validation);
/// null is absent.
pub(crate) fn opt_number(v: &Value) -> Result<Option<f64>, String> {
    match v {
        Value::Null => Ok(None),
        Value::Number(n) => n
            .as_f64()
            .map(Some)
            .ok_or_else(|| "must be a number".to_string()),
        other => Err(format!("must be a number, found {}", kind_of(other))),
    }
}

/// A list of spatial relations (or a single one): the relations understood,
/// in canonical order without duplicates, and for each element that is not,
/// its index (`None`: the whole value) and the problem.
pub(crate) fn spatial(v: &Value) -> (Vec<SpatialRelation>, Vec<(Option<usize>, Problem)>) {
    let mut rels = Vec::new();
    let mut bad = Vec::new();
    match v {
        Value::Null => {}
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                match word::<SpatialRelation>(item) {
                    Ok(r) => rels.push(r),
                    Err(e) => bad.push((Some(i), Problem::word(item, e))),
                }
            }
        }
        Value::String(_) => match word::<SpatialRelation>(v) {
            Ok(r) => rels.push(r),
            Err(e) => bad.push((None, Problem::word(v, e))),
        },
        other => bad.push((
            None,
            Problem::invalid(format!(
                "must be an array of strings, found {}",
                kind_of(other)
            )),
        )),
    }
    rels.sort();
    rels.dedup();
    (rels, bad)
}

/// `on`/`off` (also `true`/`false`).
pub(crate) fn on_off(v: &Value) -> Result<OnOff, String> {
    match v {
        Value::Bool(true) => Ok(OnOff::On),
        Value::Bool(false) => Ok(OnOff::Off),
        Value::String(s) => match crate::vocab::key(s).as_str() {
            "on" | "true" => Ok(OnOff::On),
            "off" | "false" => Ok(OnOff::Off),
            _ => Err(format!("unknown value '{s}' (expected on or off)")),
        },
        other => Err(format!(
            "must be \"on\" or \"off\", found {}",
            kind_of(other)
        )),
    }
}

/// `open`/`closed` (also `true`/`false`).
pub(crate) fn open_closed(v: &Value) -> Result<OpenClosed, String> {
    match v {
        Value::String(s) => match crate::vocab::key(s).as_str() {
            "open" | "opened" => Ok(OpenClosed::Open),
            "closed" | "close" | "shut" => Ok(OpenClosed::Closed),
            _ => Err(format!("unknown value '{s}' (expected open or closed)")),
        },
        Value::Bool(true) => Ok(OpenClosed::Open),
        Value::Bool(false) => Ok(OpenClosed::Closed),
        other => Err(format!(
            "must be \"open\" or \"closed\", found {}",
            kind_of(other)
        )),
    }
}

/// Interprets one known state field; `Ok(false)` when `key` is not a state key.
fn apply_state_field(state: &mut NodeState, key: &str, v: &Value) -> Result<bool, String> {
    match key {
        "power" => state.power = opt(v, on_off)?,
        "door" => state.door = opt(v, open_closed)?,
        "water" => state.water = opt(v, on_off)?,
        "setting" => state.setting = opt_string(v)?,
        "plugged" => state.plugged = opt_bool(v)?,
        _ => return Ok(false),
    }
    Ok(true)
}

fn opt<T>(v: &Value, f: impl Fn(&Value) -> Result<T, String>) -> Result<Option<T>, String> {
    if v.is_null() {
        Ok(None)
    } else {
        f(v).map(Some)
    }
}

/// A state object. Known fields that do not parse stay raw in the state's
/// `extra`; returns the state and the key and problem of every such field.
pub(crate) fn state(v: &Value) -> Result<(NodeState, Vec<(String, Problem)>), Problem> {
    let Value::Object(map) = v else {
        return Err(Problem::invalid(format!(
            "state must be an object, found {}",
            kind_of(v)
        )));
    };
    let mut state = NodeState::default();
    let mut bad = Vec::new();
    for (k, val) in map {
        match apply_state_field(&mut state, k, val) {
            Ok(true) => {}
            Ok(false) => {
                state.extra.insert(k.clone(), val.clone());
            }
            Err(e) => {
                state.extra.insert(k.clone(), val.clone());
                bad.push((k.clone(), Problem::invalid(e)));
            }
        }
    }
    Ok((state, bad))
}

fn vec3(v: Option<&Value>, what: &str) -> Result<[f64; 3], String> {
    let Some(Value::Array(items)) = v else {
        return Err(format!("{what} must be an array of three numbers"));
    };
    if items.len() != 3 {
        return Err(format!(
            "{what} must have three numbers, found {}",
            items.len()
        ));
    }
    let mut out = [0.0; 3];
    for (o, item) in out.iter_mut().zip(items) {
        *o = item
            .as_f64()
            .ok_or_else(|| format!("{what} must hold numbers, found {}", kind_of(item)))?;
    }
    Ok(out)
}

/// A box `{"center": [x,y,z], "size": [dx,dy,dz]}` (other keys are ignored
/// here and kept by the reader).
pub(crate) fn bbox(v: &Value) -> Result<BBox, Problem> {
    let Value::Object(map) = v else {
        return Err(Problem::invalid(format!(
            "bbox must be an object, found {}",
            kind_of(v)
        )));
    };
    let center = vec3(map.get("center"), "bbox center").map_err(Problem::invalid)?;
    let size = vec3(map.get("size"), "bbox size").map_err(Problem::invalid)?;
    Ok(BBox { center, size })
}

/// A goal list `[{"node": id, "state": {...}}, ...]`; one problem for the
/// whole list, naming the first bad element.
pub(crate) fn goal(v: &Value) -> Result<Vec<GoalSpec>, Problem> {
    let Value::Array(items) = v else {
        return Err(Problem::invalid(format!(
            "goal must be an array, found {}",
            kind_of(v)
        )));
    };
    let mut goal = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let Value::Object(map) = item else {
            return Err(Problem::invalid(format!(
                "goal[{i}] must be an object, found {}",
                kind_of(item)
            )));
        };
        let node = match map.get("node") {
            Some(Value::String(s)) => s.clone(),
            _ => {
                return Err(Problem::invalid(format!(
                    "goal[{i}].node must be a node id string"
                )));
            }
        };
        let state = match map.get("state") {
            Some(s) => {
                let (state, bad) =
                    state(s).map_err(|p| Problem::invalid(format!("goal[{i}].{}", p.message)))?;
                if let Some((k, p)) = bad.into_iter().next() {
                    return Err(Problem::invalid(format!(
                        "goal[{i}].state.{k}: {}",
                        p.message
                    )));
                }
                state
            }
            None => return Err(Problem::invalid(format!("goal[{i}] needs a state"))),
        };
        goal.push(GoalSpec { node, state });
    }
    Ok(goal)
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::model::FunctionalRelation;

    #[test]
    fn words_are_unknown_vocabulary_only_when_strings() {
        let p = opt_word::<FunctionalRelation>(&json!("contrl")).unwrap_err();
        assert_eq!(p.code, "unknown-vocabulary");
        assert!(
            p.message.contains("did you mean 'control'"),
            "{}",
            p.message
        );
        let p = opt_word::<FunctionalRelation>(&json!(3)).unwrap_err();
        assert_eq!(p.code, "invalid-value");
        assert_eq!(opt_word::<FunctionalRelation>(&json!("none")), Ok(None));
    }

    #[test]
    fn spatial_problems_name_their_elements() {
        let (rels, bad) = spatial(&json!(["left of", 7, "sideways", "left_of"]));
        assert_eq!(rels, vec![SpatialRelation::LeftOf]);
        let found: Vec<(Option<usize>, &str)> = bad.iter().map(|(i, p)| (*i, p.code)).collect();
        assert_eq!(
            found,
            [(Some(1), "invalid-value"), (Some(2), "unknown-vocabulary")]
        );
        let (_, bad) = spatial(&json!({"a": 1}));
        assert_eq!(bad[0].0, None);
    }

    #[test]
    fn state_keeps_bad_fields_raw_with_their_problems() {
        let (s, bad) = state(&json!({"power": "maybe", "door": "open", "hue": 1})).unwrap();
        assert_eq!(s.door, Some(OpenClosed::Open));
        assert_eq!(s.power, None);
        assert_eq!(s.extra.keys().collect::<Vec<_>>(), ["power", "hue"]);
        assert_eq!(bad.len(), 1);
        assert_eq!(bad[0].0, "power");
        assert_eq!(
            bad[0].1.message,
            "unknown value 'maybe' (expected on or off)"
        );
    }

    #[test]
    fn keyed_fields_name_their_key() {
        let p = keyed("confidence", opt_number(&json!("high"))).unwrap_err();
        assert_eq!(p.message, "confidence must be a number, found a string");
        assert_eq!(p.at("edges[0].confidence").path, "edges[0].confidence");
    }
}
