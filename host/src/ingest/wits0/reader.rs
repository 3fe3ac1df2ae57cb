//! [`Wits0Reader`]: the parser over any [`Read`], yielding each frame as soon as its `!!` line
//! has been read.

use std::collections::VecDeque;
use std::io::{self, Read};

use super::*;

/// Frames from any byte source (file, stdin, TCP stream), as an iterator.
///
/// Yields each frame as soon as its `!!` line has been read. At end of input the parser is
/// [finished](Wits0Parser::finish). An I/O error is yielded once and ends the iteration.
#[derive(Debug)]
pub struct Wits0Reader<R> {
    inner: R,
    parser: Wits0Parser,
    pending: VecDeque<Frame>,
    scratch: Vec<Frame>,
    buf: Vec<u8>,
    done: bool,
}

impl<R: Read> Wits0Reader<R> {
    /// Read from `inner` with the given parser configuration.
    pub fn new(inner: R, cfg: Wits0Config) -> Self {
        Self {
            inner,
            parser: Wits0Parser::new(cfg),
            pending: VecDeque::new(),
            scratch: Vec::new(),
            buf: vec![0; 8192],
            done: false,
        }
    }

    /// The parser (for its stats and diagnostics).
    pub fn parser(&self) -> &Wits0Parser {
        &self.parser
    }

    /// The parser, mutable (e.g. to [take its diagnostics](Wits0Parser::take_diagnostics)).
    pub fn parser_mut(&mut self) -> &mut Wits0Parser {
        &mut self.parser
    }
}

impl<R: Read> Iterator for Wits0Reader<R> {
    type Item = io::Result<Frame>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some(f) = self.pending.pop_front() {
                return Some(Ok(f));
            }
            if self.done {
                return None;
            }
            match self.inner.read(&mut self.buf) {
                Ok(0) => {
                    self.done = true;
                    self.parser.finish(&mut self.scratch);
                }
                Ok(n) => {
                    let n = n.min(self.buf.len());
                    self.parser.feed(&self.buf[..n], &mut self.scratch);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
            self.pending.extend(self.scratch.drain(..));
        }
    }
}
