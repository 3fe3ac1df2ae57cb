//! The hostile-input guard under the `csv` crate's buffer: [`LineBound`] counts the bytes of a
//! record as they arrive (quotes spanning line breaks included) and fails the read once a
//! record exceeds the limit, so an over-long record is never buffered beyond it.

use std::io::Read;

use thiserror::Error;

/// The payload of the I/O error [`LineBound`] returns (turned into [`CsvError::LineTooLong`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("line {line}: line longer than {limit_bytes} bytes")]
pub(super) struct LineTooLong {
    pub(super) line: u64,
    pub(super) limit_bytes: usize,
}

/// Where [`LineBound`] is in the CSV syntax: the states of `csv-core`'s reader (quote `"`,
/// doubled quotes, no escape, no comments) that decide whether a line break ends the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Quoting {
    /// At the start of a field (or of a record): a `"` opens a quoted field.
    FieldStart,
    /// In an unquoted field: a `"` is literal.
    Unquoted,
    /// In a quoted field: line breaks and delimiters are part of the field.
    Quoted,
    /// Just after a `"` in a quoted field: `""` is a literal quote, anything else closes it.
    QuoteInQuoted,
}

/// A [`Read`] adapter under the `csv` reader that counts the bytes of the current record (since
/// the last line terminator outside quotes) and fails with [`LineTooLong`] when it would exceed
/// the limit. The bytes before the overflow are returned first, so every complete record
/// before the over-long one is parsed; then every read fails.
pub(crate) struct LineBound<R> {
    pub(super) inner: R,
    limit: usize,
    delimiter: u8,
    state: Quoting,
    /// Bytes of the current record so far.
    len: usize,
    /// Physical line (1-based, counting `\n`) of the next byte.
    line: u64,
    /// Line on which the current record started.
    record_line: u64,
    /// Set once the limit was exceeded.
    failed: Option<LineTooLong>,
}

impl<R> LineBound<R> {
    pub(super) fn new(inner: R, limit: usize, delimiter: u8) -> Self {
        Self {
            inner,
            limit,
            delimiter,
            state: Quoting::FieldStart,
            len: 0,
            line: 1,
            record_line: 1,
            failed: None,
        }
    }

    /// Account for one byte; `false` if it makes the record too long (the byte is not taken).
    fn take(&mut self, c: u8) -> bool {
        let term = c == b'\n' || c == b'\r';
        let ends_record = term && self.state != Quoting::Quoted;
        if ends_record {
            self.state = Quoting::FieldStart;
            self.len = 0;
        } else {
            if self.len == self.limit {
                self.failed = Some(LineTooLong {
                    line: self.record_line,
                    limit_bytes: self.limit,
                });
                return false;
            }
            if self.len == 0 {
                self.record_line = self.line;
            }
            self.len += 1;
            self.state = match self.state {
                Quoting::FieldStart if c == b'"' => Quoting::Quoted,
                Quoting::Quoted if c == b'"' => Quoting::QuoteInQuoted,
                Quoting::Quoted => Quoting::Quoted,
                Quoting::QuoteInQuoted if c == b'"' => Quoting::Quoted,
                _ if c == self.delimiter => Quoting::FieldStart,
                _ => Quoting::Unquoted,
            };
        }
        if c == b'\n' {
            self.line += 1;
        }
        true
    }

    fn error(e: LineTooLong) -> std::io::Error {
        std::io::Error::new(std::io::ErrorKind::InvalidData, e)
    }
}

impl<R: Read> Read for LineBound<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if let Some(e) = self.failed {
            return Err(Self::error(e));
        }
        let n = self.inner.read(buf)?;
        for (i, &c) in buf[..n].iter().enumerate() {
            if !self.take(c) {
                return match (i, self.failed) {
                    (0, Some(e)) => Err(Self::error(e)),
                    _ => Ok(i),
                };
            }
        }
        Ok(n)
    }
}
