//! Lenient repair of the JSON a model prints: one pass over the characters
//! that writes strict JSON and records every repair it made.
//!
//! Repairs: single-quoted and smart-quoted strings become double-quoted;
//! trailing commas before `}` or `]` are dropped; raw control characters
//! inside strings are escaped; Python's `True`/`False`/`None` become
//! `true`/`false`/`null`; other bare words become strings; text after the
//! first complete value is ignored. When the input ends inside a value
//! (truncation), everything after the last complete element of the innermost
//! open container is dropped and the open containers are closed, so what the
//! model finished is kept and the half-written rest is not guessed at.
//!
//! The pass never panics: it only appends to its output, and every index it
//! keeps is a length of that output.

/// One kind of repair, in the order it was first needed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Repair {
    /// Strings quoted with `'`.
    SingleQuotes,
    /// Strings quoted with typographic quotes (`“ ” ‘ ’`).
    SmartQuotes,
    /// A comma before `}` or `]`.
    TrailingComma,
    /// A raw newline, tab or other control character inside a string.
    ControlCharacter,
    /// `True`, `False` or `None` written the Python way.
    PythonLiteral,
    /// An unquoted word other than a JSON literal or number.
    BareWord,
    /// The input ended inside a value; open containers were closed.
    Truncated,
}

impl Repair {
    /// A short description for diagnostics.
    pub fn describe(self) -> &'static str {
        match self {
            Repair::SingleQuotes => "single-quoted strings were re-quoted",
            Repair::SmartQuotes => "typographic quotes were read as quotes",
            Repair::TrailingComma => "trailing commas were dropped",
            Repair::ControlCharacter => "raw control characters in strings were escaped",
            Repair::PythonLiteral => "Python literals (True/False/None) were converted",
            Repair::BareWord => "unquoted words were read as strings",
            Repair::Truncated => {
                "the output ends inside the JSON: the unfinished element was dropped and open brackets closed"
            }
        }
    }
}

/// The result of a repair pass.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Repaired {
    /// Strict JSON text (may still be invalid JSON when the input was not JSON-like).
    pub json: String,
    /// The repairs made, each once, in the order first needed.
    pub repairs: Vec<Repair>,
}

/// What an object container expects next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    /// An array element, or an object key.
    Key,
    /// An object value (after `:`).
    Value,
}

#[derive(Debug, Clone, Copy)]
struct Open {
    /// `}` or `]`.
    closer: char,
    /// Output length after the last complete element (or the opener).
    safe: usize,
    /// For objects: what comes next.
    slot: Slot,
}

/// Kinds of quote that open a string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quote {
    /// `"`: standard JSON, closes only on an unescaped `"`.
    Double,
    /// `'`, `‘`, `’`, `“`, `”`, `„`: closes on one of its family when the
    /// next non-blank character ends a value.
    Loose(Family),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    Single,
    SmartSingle,
    SmartDouble,
}

fn loose_family(c: char) -> Option<Family> {
    match c {
        '\'' => Some(Family::Single),
        '\u{2018}' | '\u{2019}' => Some(Family::SmartSingle),
        '\u{201C}' | '\u{201D}' | '\u{201E}' => Some(Family::SmartDouble),
        _ => None,
    }
}

fn closes(f: Family, c: char) -> bool {
    match f {
        Family::Single => c == '\'' || c == '\u{2019}',
        Family::SmartSingle => matches!(c, '\u{2018}' | '\u{2019}' | '\''),
        Family::SmartDouble => matches!(c, '\u{201C}' | '\u{201D}' | '"'),
    }
}

struct Repairer {
    out: String,
    stack: Vec<Open>,
    repairs: Vec<Repair>,
    done: bool,
}

impl Repairer {
    fn note(&mut self, r: Repair) {
        if !self.repairs.contains(&r) {
            self.repairs.push(r);
        }
    }

    /// A complete value was written at the current level.
    fn value_done(&mut self) {
        let len = self.out.len();
        match self.stack.last_mut() {
            None => self.done = true,
            Some(top) => {
                let is_object = top.closer == '}';
                if !is_object || top.slot == Slot::Value {
                    top.safe = len;
                }
            }
        }
    }

    fn open(&mut self, c: char) {
        self.out.push(c);
        let closer = if c == '{' { '}' } else { ']' };
        self.stack.push(Open {
            closer,
            safe: self.out.len(),
            slot: Slot::Key,
        });
    }

    fn close(&mut self, c: char) {
        // A closer that matches no open container is ignored.
        let Some(pos) = self.stack.iter().rposition(|o| o.closer == c) else {
            return;
        };
        // Close any inner containers the model forgot to close.
        while self.stack.len() > pos + 1 {
            if let Some(inner) = self.stack.pop() {
                self.strip_trailing_comma();
                self.out.push(inner.closer);
                self.value_done();
            }
        }
        self.strip_trailing_comma();
        self.out.push(c);
        self.stack.pop();
        self.value_done();
    }

    fn strip_trailing_comma(&mut self) {
        let trimmed = self.out.trim_end().len();
        if self.out[..trimmed].ends_with(',') {
            self.out.truncate(trimmed - 1);
            self.note(Repair::TrailingComma);
        }
    }

    fn push_escaped(&mut self, c: char) {
        match c {
            '"' => self.out.push_str("\\\""),
            '\\' => self.out.push_str("\\\\"),
            '\n' => {
                self.out.push_str("\\n");
                self.note(Repair::ControlCharacter);
            }
            '\r' => {
                self.out.push_str("\\r");
                self.note(Repair::ControlCharacter);
            }
            '\t' => {
                self.out.push_str("\\t");
                self.note(Repair::ControlCharacter);
            }
            c if (c as u32) < 0x20 => {
                self.out.push_str(&format!("\\u{:04x}", c as u32));
                self.note(Repair::ControlCharacter);
            }
            c => self.out.push(c),
        }
    }

    /// Ends the pass on truncated input: back to the last complete element
    /// of the innermost container, then close everything.
    fn truncate_and_close(&mut self) {
        self.note(Repair::Truncated);
        if let Some(top) = self.stack.last() {
            self.out.truncate(top.safe);
        }
        while let Some(o) = self.stack.pop() {
            self.strip_trailing_comma();
            self.out.push(o.closer);
        }
    }
}

/// Next non-blank character at or after `i`.
fn next_significant(chars: &[char], i: usize) -> Option<char> {
    chars[i.min(chars.len())..]
        .iter()
        .copied()
        .find(|c| !c.is_whitespace())
}

/// Repairs the JSON value that starts at the first `{` or `[` of `text`.
///
/// Returns `None` when the text has no `{` or `[` at all.
pub fn repair_json(text: &str) -> Option<Repaired> {
    let start = text.find(['{', '['])?;
    let chars: Vec<char> = text[start..].chars().collect();
    let mut r = Repairer {
        out: String::with_capacity(text.len() - start + 8),
        stack: Vec::new(),
        repairs: Vec::new(),
        done: false,
    };
    let mut i = 0;
    let mut in_string: Option<Quote> = None;
    while i < chars.len() && !r.done {
        let c = chars[i];
        if let Some(q) = in_string {
            match q {
                Quote::Double => {
                    if c == '\\' {
                        match chars.get(i + 1) {
                            Some(&n) if "\"\\/bfnrtu".contains(n) => {
                                r.out.push('\\');
                                r.out.push(n);
                                i += 2;
                                continue;
                            }
                            Some(&n) => {
                                // An escape JSON does not know: keep the character.
                                r.push_escaped(n);
                                i += 2;
                                continue;
                            }
                            None => {
                                i += 1;
                                continue;
                            }
                        }
                    }
                    if c == '"' {
                        r.out.push('"');
                        in_string = None;
                        r.value_done();
                    } else {
                        r.push_escaped(c);
                    }
                }
                Quote::Loose(f) => {
                    if c == '\\' && chars.get(i + 1).is_some_and(|&n| closes(f, n)) {
                        r.push_escaped(chars[i + 1]);
                        i += 2;
                        continue;
                    }
                    let ends = matches!(
                        next_significant(&chars, i + 1),
                        None | Some(',' | ':' | '}' | ']')
                    );
                    if closes(f, c) && ends {
                        r.out.push('"');
                        in_string = None;
                        r.value_done();
                    } else {
                        r.push_escaped(c);
                    }
                }
            }
            i += 1;
            continue;
        }
        match c {
            '{' | '[' => r.open(c),
            '}' | ']' => r.close(c),
            '"' => {
                r.out.push('"');
                in_string = Some(Quote::Double);
            }
            ',' => {
                r.out.push(',');
                if let Some(top) = r.stack.last_mut() {
                    top.slot = Slot::Key;
                }
            }
            ':' => {
                r.out.push(':');
                if let Some(top) = r.stack.last_mut() {
                    top.slot = Slot::Value;
                }
            }
            c if c.is_whitespace() => r.out.push(c),
            c => {
                if let Some(f) = loose_family(c) {
                    r.note(if f == Family::Single {
                        Repair::SingleQuotes
                    } else {
                        Repair::SmartQuotes
                    });
                    r.out.push('"');
                    in_string = Some(Quote::Loose(f));
                    i += 1;
                    continue;
                }
                // A bare token: up to the next structural character.
                let mut j = i;
                while j < chars.len() && !matches!(chars[j], ',' | ':' | '}' | ']' | '{' | '[') {
                    j += 1;
                }
                let word: String = chars[i..j].iter().collect();
                let word = word.trim_end();
                let consumed = i + word.chars().count();
                if j == chars.len() && !r.stack.is_empty() {
                    // The token runs into the end of the input: unfinished.
                    break;
                }
                match word {
                    "true" | "false" | "null" => r.out.push_str(word),
                    "True" => {
                        r.out.push_str("true");
                        r.note(Repair::PythonLiteral);
                    }
                    "False" => {
                        r.out.push_str("false");
                        r.note(Repair::PythonLiteral);
                    }
                    "None" => {
                        r.out.push_str("null");
                        r.note(Repair::PythonLiteral);
                    }
                    w if serde_json::from_str::<serde_json::Number>(w).is_ok() => r.out.push_str(w),
                    w => {
                        r.out.push('"');
                        for ch in w.chars() {
                            r.push_escaped(ch);
                        }
                        r.out.push('"');
                        r.note(Repair::BareWord);
                    }
                }
                r.value_done();
                i = consumed;
                continue;
            }
        }
        i += 1;
    }
    if !r.stack.is_empty() {
        r.truncate_and_close();
    }
    Some(Repaired {
        json: r.out,
        repairs: r.repairs,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn fix(s: &str) -> (String, Vec<Repair>) {
        let r = repair_json(s).unwrap();
        (r.json, r.repairs)
    }

    #[test]
    fn strict_json_is_unchanged() {
        let s = r#"{"a": [1, 2.5e3, "x\"y"], "b": {"c": null, "d": true}}"#;
        assert_eq!(fix(s), (s.to_string(), vec![]));
    }

    #[test]
    fn trailing_commas() {
        let (j, r) = fix(r#"{"a": [1, 2,], "b": 3, }"#);
        assert_eq!(j, r#"{"a": [1, 2], "b": 3}"#);
        assert_eq!(r, vec![Repair::TrailingComma]);
    }

    #[test]
    fn single_and_smart_quotes() {
        let (j, r) = fix("{'nodes': ['kid's lamp', “toaster”], ‘a’: 'say \"hi\"'}");
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["nodes"][0], "kid's lamp");
        assert_eq!(v["nodes"][1], "toaster");
        assert_eq!(v["a"], "say \"hi\"");
        assert_eq!(r, vec![Repair::SingleQuotes, Repair::SmartQuotes]);
    }

    #[test]
    fn apostrophe_inside_double_quotes_stays() {
        let (j, r) = fix(r#"{"t": "Turn on the kid's lamp."}"#);
        assert_eq!(j, r#"{"t": "Turn on the kid's lamp."}"#);
        assert!(r.is_empty());
    }

    #[test]
    fn text_after_the_value_is_ignored() {
        let (j, _) = fix("here: {\"a\": 1}\n```\nmore {\"b\": 2}");
        assert_eq!(j, r#"{"a": 1}"#);
    }

    #[test]
    fn truncation_keeps_complete_elements() {
        let (j, r) = fix(r#"{"nodes": ["toaster", "electric out"#);
        assert_eq!(j, r#"{"nodes": ["toaster"]}"#);
        assert_eq!(r, vec![Repair::Truncated]);
        let (j, _) = fix(r#"{"a": 1, "edges": [{"x": "y", "object1": "to"#);
        assert_eq!(j, r#"{"a": 1, "edges": [{"x": "y"}]}"#);
        let (j, _) = fix(r#"{"a": 1, "b""#);
        assert_eq!(j, r#"{"a": 1}"#);
        let (j, _) = fix(r#"{"a": 12"#);
        assert_eq!(j, r#"{}"#);
    }

    #[test]
    fn python_literals_and_bare_words() {
        let (j, r) = fix("{flag: True, none: None, n: -1.5, w: toaster oven}");
        assert_eq!(
            j,
            r#"{"flag": true, "none": null, "n": -1.5, "w": "toaster oven"}"#
        );
        assert!(r.contains(&Repair::PythonLiteral) && r.contains(&Repair::BareWord));
    }

    #[test]
    fn raw_newlines_in_strings_are_escaped() {
        let (j, r) = fix("{\"a\": \"x\ny\"}");
        assert_eq!(j, "{\"a\": \"x\\ny\"}");
        assert_eq!(r, vec![Repair::ControlCharacter]);
    }

    #[test]
    fn no_bracket_is_none() {
        assert!(repair_json("no json here").is_none());
    }
}
