//! A twin of any compiled size, chosen at run time from `sim.elements`.
//!
//! The kernel's element count is a const generic; the host offers the sizes in
//! `drilltwin_shared::config::COMPILED_ELEMENTS` and dispatches here. This is the only place
//! where `sim.elements` meets the compiled sizes: [`check_compiled`] (what the command line
//! checks before it starts anything) and [`AnyTwin::new`] (which builds the twin) both answer
//! with [`NotCompiled`]. Twins are boxed: a `Twin<256>` is about half a megabyte. Construct
//! them on a thread with a large stack ([`TWIN_STACK_BYTES`]) because `Twin::new` builds the
//! value before it is boxed.

use drilltwin_kernel::{NodeState, Probe, Twin};
use drilltwin_shared::config::COMPILED_ELEMENTS;
use drilltwin_shared::{Config, ConfigError, Estimate, SurfaceInput};
use thiserror::Error;

/// Stack size for threads that construct twins.
pub const TWIN_STACK_BYTES: usize = 64 << 20;

/// A boxed twin of one of the compiled sizes.
#[derive(Debug, Clone)]
pub enum AnyTwin {
    /// 32 elements.
    E32(Box<Twin<32>>),
    /// 64 elements.
    E64(Box<Twin<64>>),
    /// 128 elements.
    E128(Box<Twin<128>>),
    /// 256 elements.
    E256(Box<Twin<256>>),
}

/// `sim.elements` is not one of the sizes this build was compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("sim.elements = {elements} is not a compiled size (compiled: {COMPILED_ELEMENTS:?})")]
pub struct NotCompiled {
    /// The configured element count.
    pub elements: u32,
}

/// Why [`AnyTwin::new`] built no twin.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TwinError {
    /// `sim.elements` is not a compiled size.
    #[error(transparent)]
    NotCompiled(#[from] NotCompiled),
    /// The kernel refused the configuration.
    #[error("{0}")]
    Config(ConfigError),
}

impl From<ConfigError> for TwinError {
    fn from(e: ConfigError) -> Self {
        TwinError::Config(e)
    }
}

/// Is `elements` one of the compiled sizes ([`COMPILED_ELEMENTS`])?
pub fn check_compiled(elements: u32) -> Result<(), NotCompiled> {
    if COMPILED_ELEMENTS.contains(&elements) {
        Ok(())
    } else {
        Err(NotCompiled { elements })
    }
}

macro_rules! each {
    ($self:expr, $t:ident => $body:expr) => {
        match $self {
            AnyTwin::E32($t) => $body,
            AnyTwin::E64($t) => $body,
            AnyTwin::E128($t) => $body,
            AnyTwin::E256($t) => $body,
        }
    };
}

impl AnyTwin {
    /// Build the twin of size `cfg.sim.elements`.
    pub fn new(cfg: &Config) -> Result<Self, TwinError> {
        check_compiled(cfg.sim.elements)?;
        Ok(match cfg.sim.elements {
            32 => AnyTwin::E32(Box::new(Twin::new(cfg)?)),
            64 => AnyTwin::E64(Box::new(Twin::new(cfg)?)),
            128 => AnyTwin::E128(Box::new(Twin::new(cfg)?)),
            256 => AnyTwin::E256(Box::new(Twin::new(cfg)?)),
            elements => return Err(NotCompiled { elements }.into()),
        })
    }

    /// One step.
    pub fn step(&mut self, input: &SurfaceInput) -> Estimate {
        each!(self, t => t.step(input))
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        each!(self, t => t.dt())
    }

    /// The last estimate.
    pub fn estimate(&self) -> Estimate {
        each!(self, t => *t.estimate())
    }

    /// State at a probe position.
    pub fn probe(&self, p: Probe) -> NodeState {
        each!(self, t => t.probe(p))
    }

    /// Number of elements.
    pub fn elements(&self) -> usize {
        each!(self, t => t.model().elem.len())
    }

    /// Largest axial Courant number of the mesh.
    pub fn courant(&self) -> f64 {
        each!(self, t => t.model().courant(t.dt()))
    }

    /// Re-mesh the string to `length_m` (m; `Twin::remesh`, issue 14 item 3).
    pub fn remesh(&mut self, length_m: f64) -> Result<(), drilltwin_kernel::twin::RemeshError> {
        each!(self, t => t.remesh(length_m))
    }

    /// The string's length, m, and how many times it was re-meshed.
    pub fn string_length_m(&self) -> (f64, u32) {
        each!(self, t => (t.string_length_m(), t.remeshes()))
    }

    /// In-memory size of the twin, bytes.
    pub fn size_bytes(&self) -> usize {
        match self {
            AnyTwin::E32(_) => Twin::<32>::size_bytes(),
            AnyTwin::E64(_) => Twin::<64>::size_bytes(),
            AnyTwin::E128(_) => Twin::<128>::size_bytes(),
            AnyTwin::E256(_) => Twin::<256>::size_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every compiled size builds; any other is [`NotCompiled`], from the check and from
    /// `new` alike.
    #[test]
    fn compiled_sizes_build_and_others_are_refused() {
        std::thread::Builder::new()
            .stack_size(TWIN_STACK_BYTES)
            .spawn(|| {
                for n in COMPILED_ELEMENTS {
                    let mut cfg = Config::default();
                    cfg.sim.elements = n;
                    assert_eq!(check_compiled(n), Ok(()));
                    assert_eq!(AnyTwin::new(&cfg).unwrap().elements(), n as usize);
                }
                for n in [0, 31, 100, 512] {
                    let mut cfg = Config::default();
                    cfg.sim.elements = n;
                    assert_eq!(check_compiled(n), Err(NotCompiled { elements: n }));
                    let e = AnyTwin::new(&cfg).unwrap_err();
                    assert_eq!(e, TwinError::NotCompiled(NotCompiled { elements: n }));
                    assert!(
                        e.to_string().contains(&format!("sim.elements = {n} ")),
                        "{e}"
                    );
                }
            })
            .unwrap()
            .join()
            .unwrap();
    }
}
