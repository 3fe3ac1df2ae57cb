//! [`Wits0Writer`]: surface samples as WITS0 frames (CR LF line endings), what the parser
//! reads back.

use std::fmt::Write as _;
use std::io::{self, Write};

use drilltwin_shared::SurfaceSample;

use super::*;

/// Writes [`SurfaceSample`]s as WITS0 frames (CR LF line endings).
#[derive(Debug, Clone, PartialEq)]
pub struct Wits0Writer {
    items: ItemMap,
    null: Option<f64>,
    decimals: usize,
}

impl Wits0Writer {
    /// A writer using `items` for codes and units; invalid channels are left out, values get 3
    /// decimals.
    pub fn new(items: ItemMap) -> Self {
        Self {
            items,
            null: None,
            decimals: 3,
        }
    }

    /// Write invalid channels as this null sentinel instead of leaving them out.
    pub fn with_null(mut self, null: Option<f64>) -> Self {
        self.null = null;
        self
    }

    /// Number of decimals written per value.
    pub fn with_decimals(mut self, decimals: usize) -> Self {
        self.decimals = decimals.min(17);
        self
    }

    /// The frame text for one sample. Items whose channel has no [`SurfaceSample`] field (hole
    /// depth, ROP, standpipe pressure) are not written.
    pub fn frame_string(&self, s: &SurfaceSample) -> String {
        let mut out = String::from("&&\r\n");
        for m in self.items.entries() {
            if m.channel.sample_bit().is_none() {
                continue;
            }
            // Writing to a String cannot fail.
            let _ = match (m.channel.get(s), self.null) {
                (Some(si), _) => {
                    write!(
                        out,
                        "{:04}{:.*}\r\n",
                        m.code,
                        self.decimals,
                        m.unit.from_si(si)
                    )
                }
                (None, Some(null)) => write!(out, "{:04}{}\r\n", m.code, null),
                (None, None) => Ok(()),
            };
        }
        out.push_str("!!\r\n");
        out
    }

    /// Write one frame for `s` to `out` (in a single `write_all`).
    pub fn write_frame(&self, s: &SurfaceSample, out: &mut impl Write) -> io::Result<()> {
        out.write_all(self.frame_string(s).as_bytes())
    }
}
