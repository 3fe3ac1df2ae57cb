//! The hole along the well by measured depth: riser, casing and liner sections and the open hole,
//! each with its inner diameter and string–wall friction factor (the `[[well.hole]]` list of
//! `drilltwin_shared::config`, whose module docs give the rules).
//!
//! MODEL.md §6 (the Hertz–Coulomb wall contact) takes its wall radius and μ_w from here when
//! the configuration lists hole sections (`crate::model::Model::new`, issue 13 item 2). A depth on a shoe belongs to the
//! section above it; below the last listed section, and everywhere when none is listed, the
//! hole is open hole of `well.hole_diameter_mm` (default: the bit diameter) with
//! `contact.friction` — today's single hole. SI throughout: diameters in m.

use drilltwin_shared::config::{Config, ConfigError, MAX_HOLE_SECTIONS};
use drilltwin_shared::units::mm_to_m;

/// The hole at one measured depth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HoleAt {
    /// Inner diameter (casing) or gauge (open hole), m.
    pub diameter: f64,
    /// String–wall friction factor μ_w.
    pub friction: f64,
    /// Steel wall (riser, casing, liner) rather than rock.
    pub cased: bool,
    /// Index of the section in `well.hole`, or `None` for the open hole below the list.
    pub section: Option<u8>,
}

/// One section: down to `bottom` (m), with its properties.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Part {
    bottom: f64,
    at: HoleAt,
}

/// The hole profile: up to [`MAX_HOLE_SECTIONS`] listed sections and the open hole below them.
#[derive(Debug, Clone, PartialEq)]
pub struct Hole {
    parts: [Part; MAX_HOLE_SECTIONS + 1],
    len: usize,
}

impl Hole {
    /// The hole of a configuration (validated first).
    pub fn from_config(cfg: &Config) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let mut parts = [Part::default(); MAX_HOLE_SECTIONS + 1];
        let mut len = 0;
        for (j, h) in cfg.well.hole.iter().enumerate().take(MAX_HOLE_SECTIONS) {
            let (_, d_mm, mu, cased) = cfg.hole_at_md(h.bottom_md_m);
            parts[len] = Part {
                bottom: h.bottom_md_m,
                at: HoleAt {
                    diameter: mm_to_m(d_mm),
                    friction: mu,
                    cased,
                    section: Some(j as u8),
                },
            };
            len += 1;
        }
        let (_, d_mm, mu, cased) = cfg.hole_at_md(f64::INFINITY);
        parts[len] = Part {
            bottom: f64::INFINITY,
            at: HoleAt {
                diameter: mm_to_m(d_mm),
                friction: mu,
                cased,
                section: None,
            },
        };
        Ok(Self {
            parts,
            len: len + 1,
        })
    }

    /// Number of parts (listed sections + the open hole below them).
    pub fn parts(&self) -> usize {
        self.len
    }

    /// Measured depths of the listed sections' bottoms (shoes), m, top to bottom.
    pub fn boundaries(&self) -> impl Iterator<Item = f64> + '_ {
        self.parts[..self.len - 1].iter().map(|p| p.bottom)
    }

    fn index(&self, md: f64) -> usize {
        let mut k = 0;
        while k + 1 < self.len && (md > self.parts[k].bottom || md.is_nan()) {
            k += 1;
        }
        k
    }

    /// The hole at measured depth `md` (a NaN depth gives the open hole below the list).
    pub fn at(&self, md: f64) -> HoleAt {
        self.parts[self.index(md)].at
    }

    /// A cursor for a sweep in increasing measured depth (O(N + sections)).
    pub fn cursor(&self) -> HoleCursor<'_> {
        HoleCursor { hole: self, k: 0 }
    }
}

/// A sweep over a [`Hole`] in increasing measured depth.
#[derive(Debug, Clone)]
pub struct HoleCursor<'a> {
    hole: &'a Hole,
    k: usize,
}

impl HoleCursor<'_> {
    /// The hole at `md`; a depth above the previous one's section searches from the top.
    pub fn at(&mut self, md: f64) -> HoleAt {
        let h = self.hole;
        let above = self.k > 0 && md <= h.parts[self.k - 1].bottom;
        if above {
            self.k = 0;
        }
        while self.k + 1 < h.len && (md > h.parts[self.k].bottom || md.is_nan()) {
            self.k += 1;
        }
        h.parts[self.k].at
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::config::{HoleKind, HoleSection};

    #[test]
    fn no_list_is_one_open_hole_of_the_bit() {
        let cfg = Config::default();
        let h = Hole::from_config(&cfg).unwrap();
        assert_eq!(h.parts(), 1);
        let a = h.at(3000.0);
        assert_eq!(
            (a.diameter, a.friction, a.cased, a.section),
            (mm_to_m(333.4), 0.25, false, None)
        );
    }

    #[test]
    fn sections_by_depth() {
        let mut cfg = Config::default();
        for (kind, bottom, d, mu) in [
            (HoleKind::Riser, 146.0, 486.8, Some(0.15)),
            (HoleKind::Casing, 1500.0, 381.3, None),
        ] {
            cfg.well
                .hole
                .push(HoleSection {
                    kind,
                    bottom_md_m: bottom,
                    inner_diameter_mm: d,
                    friction: mu,
                })
                .unwrap();
        }
        cfg.well.hole_diameter_mm = Some(340.0);
        let h = Hole::from_config(&cfg).unwrap();
        assert_eq!(
            h.boundaries().collect::<heapless::Vec<f64, 4>>(),
            [146.0, 1500.0]
        );
        let a = h.at(146.0);
        assert_eq!(
            (a.diameter, a.friction, a.cased),
            (mm_to_m(486.8), 0.15, true)
        );
        let b = h.at(146.5);
        assert_eq!(
            (b.diameter, b.friction, b.cased, b.section),
            (mm_to_m(381.3), 0.25, true, Some(1))
        );
        let c = h.at(1500.5);
        assert_eq!(
            (c.diameter, c.cased, c.section),
            (mm_to_m(340.0), false, None)
        );
        let mut cur = h.cursor();
        for md in [
            0.0, 100.0, 146.0, 147.0, 1499.0, 1600.0, 5000.0, 10.0, 2000.0,
        ] {
            assert_eq!(cur.at(md), h.at(md), "{md}");
        }
        assert_eq!(h.at(f64::NAN).section, None);
    }
}
