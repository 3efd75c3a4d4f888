//! Reading newline-delimited messages with a size limit: a line longer than
//! the limit is reported once and discarded up to its newline without being
//! stored, so a peer cannot make the reader hold more than the limit plus
//! one read buffer. A read that times out keeps the partial line.

use std::io::{self, Read};

/// What the next line is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Line {
    /// A complete line (without `\r\n`).
    Text(String),
    /// A line longer than the limit (its bytes are being discarded).
    TooLong,
    /// A line that is not UTF-8.
    NotUtf8,
    /// The peer closed the connection.
    Eof,
}

const CHUNK: usize = 8192;

/// A bounded line reader over a byte stream.
#[derive(Debug)]
pub struct LineReader<R> {
    inner: R,
    max: usize,
    line: Vec<u8>,
    chunk: Box<[u8; CHUNK]>,
    pos: usize,
    len: usize,
    discarding: bool,
}

impl<R: Read> LineReader<R> {
    /// A reader of lines of at most `max` bytes.
    pub fn new(inner: R, max: usize) -> LineReader<R> {
        LineReader {
            inner,
            max,
            line: Vec::new(),
            chunk: Box::new([0; CHUNK]),
            pos: 0,
            len: 0,
            discarding: false,
        }
    }

    /// The bytes held for the line being read (bounded by the limit).
    pub fn buffered(&self) -> usize {
        self.line.len()
    }

    /// The underlying stream.
    pub fn get_ref(&self) -> &R {
        &self.inner
    }

    /// The next non-empty line. I/O errors (a read time-out included) are
    /// returned as they come; the partial line is kept for the next call.
    pub fn next_line(&mut self) -> io::Result<Line> {
        loop {
            if self.pos < self.len {
                let avail = &self.chunk[self.pos..self.len];
                let nl = avail.iter().position(|&b| b == b'\n');
                let take = nl.unwrap_or(avail.len());
                if !self.discarding {
                    if self.line.len() + take > self.max + 1 {
                        // +1: a '\r' before the newline does not count.
                        self.line.clear();
                        self.line.shrink_to(CHUNK);
                        self.discarding = true;
                        self.pos += take;
                        return Ok(Line::TooLong);
                    }
                    self.line.extend_from_slice(&avail[..take]);
                }
                self.pos += take;
                if nl.is_some() {
                    self.pos += 1;
                    if std::mem::take(&mut self.discarding) {
                        continue;
                    }
                    let mut bytes = std::mem::take(&mut self.line);
                    if bytes.last() == Some(&b'\r') {
                        bytes.pop();
                    }
                    if bytes.len() > self.max {
                        return Ok(Line::TooLong);
                    }
                    if bytes.iter().all(u8::is_ascii_whitespace) {
                        continue;
                    }
                    return Ok(match String::from_utf8(bytes) {
                        Ok(s) => Line::Text(s),
                        Err(_) => Line::NotUtf8,
                    });
                }
                continue;
            }
            let n = self.inner.read(&mut self.chunk[..])?;
            if n == 0 {
                return Ok(Line::Eof);
            }
            self.pos = 0;
            self.len = n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(input: &[u8], max: usize) -> Vec<Line> {
        let mut r = LineReader::new(input, max);
        let mut out = Vec::new();
        loop {
            let l = r.next_line().unwrap_or(Line::Eof);
            let end = l == Line::Eof;
            out.push(l);
            if end {
                return out;
            }
        }
    }

    #[test]
    fn lines_crlf_empty_and_unterminated() {
        let got = all(b"a\r\n\n  \nbc\nlast", 10);
        assert_eq!(
            got,
            vec![Line::Text("a".into()), Line::Text("bc".into()), Line::Eof]
        );
    }

    #[test]
    fn too_long_is_reported_once_and_skipped() {
        let mut input = vec![b'x'; 50_000];
        input.extend_from_slice(b"\nok\n");
        let mut r = LineReader::new(&input[..], 100);
        assert_eq!(r.next_line().ok(), Some(Line::TooLong));
        assert!(r.buffered() <= 100);
        assert_eq!(r.next_line().ok(), Some(Line::Text("ok".into())));
        // Exactly the limit is fine.
        assert_eq!(
            all(b"12345\n123456\n", 5)[..2],
            [Line::Text("12345".into()), Line::TooLong]
        );
    }

    #[test]
    fn not_utf8() {
        assert_eq!(
            all(b"\xff\xfe\nz\n", 10)[..2],
            [Line::NotUtf8, Line::Text("z".into())]
        );
    }
}
