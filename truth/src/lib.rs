//! drilltwin-truth: an independent drill-string simulator of another model family, to produce
//! synthetic rig streams with truth for evaluating the twin (issues 13–15: "evaluate against
//! truth of another model family").
//!
//! The twin is a 3-D finite-element beam model (Newmark, block solve, Hertz–Coulomb lateral
//! contact). This crate is the distributed axial–torsional model of the drilling-dynamics
//! literature instead, and shares nothing of the twin's dynamics — only the configuration schema
//! (`drilltwin_shared::Config`): it does not depend on `drilltwin-kernel` (tested:
//! `tests/independence.rs`).
//!
//! * `line` — torsional and axial wave equations, exact by the method of
//!   characteristics on a grid with Δx = c·Δt (Aarsnes & van de Wouw 2018, "Dynamics of a
//!   distributed drill string system: characteristic parameters and stability maps", J. Sound
//!   Vib. 417:376–412; 2019, "Axial and torsional self-excited vibrations of a distributed
//!   drill-string", J. Sound Vib. 444:127–151; Tucker & Wang 1999, J. Sound Vib. 224:123–165;
//!   not retrieved), laminar Couette drag (MODEL.md §1.5), lumped at the nodes;
//! * [`path`] — the well path and the soft-string normal force (Johancsik, Friesen & Dawson 1984,
//!   SPE 11380) with Coulomb wall friction split along the sliding velocity (axial and
//!   circumferential), exact set-valued stick at every node;
//! * [`bit`] — the paper's velocity-weakening law with an exact stick phase (MODEL.md §4) and the
//!   Richard–Germay–Detournay depth-of-cut law (Richard, Germay & Detournay 2007, J. Sound Vib.
//!   305:432–456; Germay, van de Wouw, Nijmeijer & Sepulchre 2009, SIAM J. Appl. Dyn. Syst.
//!   8:527–553; Kamel & Yigit 2014, J. Sound Vib. 333:6885–6899 for the axial–torsional bit
//!   bounce; not retrieved) on a bottom-hole profile indexed by the bit angle;
//! * [`top`] — prescribed quill speed or a top drive (inertia, PI speed control, torque limit,
//!   soft-torque tuning after Kyllingstad & Nessjøen 2009, SPE/IADC 119660);
//! * [`motor`] — a positive-displacement mud motor as a split node;
//! * [`sim`] — the coupled step ([`Simulator::new`], [`Simulator::step`],
//!   [`Simulator::sample`]);
//! * [`output`] — the rig-like CSV (columns of `drilltwin synth`) with optional sensor noise.
//!
//! The equations are in each module's head and in `truth/README.md`, with what differs from the
//! twin and why.

pub mod bit;
pub(crate) mod line;
pub mod motor;
pub(crate) mod node;
pub mod output;
pub mod path;
pub mod sim;
pub mod top;

pub use bit::{PaperLaw, Profile, Rgd};
pub use motor::MudMotor;
pub use output::{CsvWriter, SensorNoise, WobColumn};
pub use path::{BuildHold, HoleSection, PathPoint, Slant, Survey, Vertical, WellPath};
pub use sim::{AxialTop, BitLaw, Options, Sample, Simulator, Top, TruthError};
pub use top::TopDrive;
