//! Fixed-size, pointer-free payloads that cross a boundary. All are `#[repr(C)]` (or
//! `#[repr(transparent)]` over a `u32`) and `Copy`, with explicit padding, so they can be sent
//! zero-copy through shared memory (iceoryx2) and recorded byte-for-byte; each message type
//! carries a versioned iceoryx2 `type_name` (`drilltwin.Estimate.v3`), bumped whenever its
//! layout changes.
//!
//! * [`step`]: what the kernel consumes and produces each fixed step — [`SurfaceInput`],
//!   [`Estimate`] (with its field list, [`Estimate::FIELD_NAMES`]), [`Health`],
//!   [`EstimatorFlags`];
//! * [`sample`]: what ingest produces — [`SurfaceSample`] and its validity bits [`Channels`];
//! * [`link`]: the messages of the live link between the host and the kernel runner —
//!   [`ConfigMsg`], [`EstimateMsg`], [`Heartbeat`] with [`role`] and [`peer_state`],
//!   [`Interpolation`], [`RunnerOptions`].
//!
//! Units are SI and carried in every field name (`bit_torque_nm`, `surface_speed_rad_s`).

#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
// The derive expands to an unqualified `ZeroCopySend::...`, so the trait must be in scope.
#[cfg(feature = "iceoryx2")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

pub mod link;
pub mod sample;
pub mod step;

pub use link::*;
pub use sample::*;
pub use step::*;

// SAFETY: `Channels` and `Health` are `#[repr(transparent)]` over a `u32`: no pointers, no
// padding, every bit pattern valid, so they can live in shared memory like the `u32` itself.
// (The derive insists on `repr(C)`, which these newtypes deliberately are not.)
#[cfg(feature = "iceoryx2")]
unsafe impl ZeroCopySend for Channels {}
#[cfg(feature = "iceoryx2")]
unsafe impl ZeroCopySend for Health {}
