//! A twin of any compiled size, chosen at run time from `sim.elements`.
//!
//! The kernel's element count is a const generic; the host offers the sizes in
//! `drilltwin_shared::config::COMPILED_ELEMENTS` and dispatches here. Twins are boxed: a
//! `Twin<256>` is about half a megabyte. Construct them on a thread with a large stack
//! ([`TWIN_STACK_BYTES`]) because `Twin::new` builds the value before it is boxed.

use drilltwin_kernel::{NodeState, Probe, Twin};
use drilltwin_shared::{Config, ConfigError, Estimate, SurfaceInput};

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
    pub fn new(cfg: &Config) -> Result<Self, ConfigError> {
        Ok(match cfg.sim.elements {
            32 => AnyTwin::E32(Box::new(Twin::new(cfg)?)),
            64 => AnyTwin::E64(Box::new(Twin::new(cfg)?)),
            128 => AnyTwin::E128(Box::new(Twin::new(cfg)?)),
            256 => AnyTwin::E256(Box::new(Twin::new(cfg)?)),
            n => {
                return Err(ConfigError::OutOfRange {
                    key: drilltwin_shared::config::Key {
                        path: "sim.elements (compiled: 32, 64, 128, 256)",
                        section: None,
                    },
                    value: n as f64,
                    min: 32.0,
                    max: 256.0,
                });
            }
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
