//! Deterministic mesher: string sections (top to bottom) → the fixed N elements.
//!
//! Every section gets at least one element. The remaining elements go, one at a time, to the
//! section whose weighted element length `w·L/n` is largest (ties to the upper section), where
//! `w = 1` for drill pipe and `w = bha_refinement` for everything else, so BHA elements come out
//! about `bha_refinement` times shorter than pipe elements (MODEL.md §7: pipe ≈ one joint or
//! more, BHA 1–5 m). The loop runs exactly `N − sections` times: bounded, no allocation.

use drilltwin_shared::config::{MAX_SECTIONS, Section};

/// Element counts per section (`counts[s]` for section `s`; unused tail is 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mesh {
    /// Elements in each section.
    pub counts: [u32; MAX_SECTIONS],
    /// Number of sections.
    pub sections: usize,
}

impl Mesh {
    /// Distribute `elements` over `sections`. Returns `None` when there are more sections than
    /// elements (or no sections); callers validate that first.
    pub fn build(sections: &[Section], elements: usize, bha_refinement: f64) -> Option<Self> {
        let ns = sections.len();
        if ns == 0 || ns > MAX_SECTIONS || elements < ns {
            return None;
        }
        let mut counts = [0u32; MAX_SECTIONS];
        for c in counts.iter_mut().take(ns) {
            *c = 1;
        }
        let weight = |s: &Section| if s.kind.is_bha() { bha_refinement } else { 1.0 };
        for _ in ns..elements {
            let mut best = 0usize;
            let mut best_len = f64::NEG_INFINITY;
            for (i, s) in sections.iter().enumerate() {
                let len = weight(s) * s.length_m / counts[i] as f64;
                if len > best_len {
                    best_len = len;
                    best = i;
                }
            }
            counts[best] += 1;
        }
        Some(Self {
            counts,
            sections: ns,
        })
    }

    /// Does this mesh give `sections` sections at least one element each and `elements`
    /// elements in all?
    pub fn fits(&self, sections: usize, elements: usize) -> bool {
        self.sections == sections
            && sections <= MAX_SECTIONS
            && self.counts[..sections].iter().all(|&c| c >= 1)
            && self.counts.iter().map(|&c| c as usize).sum::<usize>() == elements
    }

    /// Section index of element `e` (0 = top element), or `None` past the end.
    pub fn section_of(&self, e: usize) -> Option<usize> {
        let mut acc = 0usize;
        for s in 0..self.sections {
            acc += self.counts[s] as usize;
            if e < acc {
                return Some(s);
            }
        }
        None
    }

    /// Index of the first element of section `s`.
    pub fn first_element(&self, s: usize) -> usize {
        self.counts[..s.min(self.sections)]
            .iter()
            .map(|&c| c as usize)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drilltwin_shared::config::paper_sections;

    #[test]
    fn paper_mesh_is_deterministic_and_complete() {
        let secs = paper_sections(false);
        let m = Mesh::build(&secs, 128, 24.0).unwrap();
        let total: u32 = m.counts.iter().sum();
        assert_eq!(total, 128);
        assert!(m.counts[..secs.len()].iter().all(|&c| c >= 1));
        assert_eq!(m, Mesh::build(&secs, 128, 24.0).unwrap());
        // BHA elements are much shorter than pipe elements.
        let pipe = secs[0].length_m / m.counts[0] as f64;
        let dc = secs[2].length_m / m.counts[2] as f64;
        assert!(pipe / dc > 10.0, "pipe {pipe} m, collar {dc} m");
        assert_eq!(m.section_of(0), Some(0));
        assert_eq!(m.section_of(127), Some(secs.len() - 1));
        assert_eq!(m.section_of(128), None);
        assert!(Mesh::build(&secs, 5, 24.0).is_none());
        assert!(m.fits(secs.len(), 128));
        assert!(!m.fits(secs.len(), 127) && !m.fits(secs.len() - 1, 128));
    }
}
