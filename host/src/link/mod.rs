//! The live link between the host and the kernel runner, over iceoryx2 shared memory:
//!
//! ```text
//! source ─▶ host_end ─▶ transport ─▶ kernel_end ─▶ resample ─▶ stepper (twin)
//!   sinks ◀─ host_end ◀─ transport ◀─ kernel_end ◀── estimates ─┘
//! ```
//!
//! * [`transport`]: the services, ports, wake-ups, wait strategies, liveness clock, stale
//!   resources and the stop signal (both ends open everything the same way);
//! * [`host_end`]: sends the configuration, streams samples under credit (back-pressure, not
//!   silent loss), receives estimates, keeps the books (`published == consumed + rejected +
//!   dropped + …`) across kernel losses, reconnects and takeovers;
//! * [`kernel_end`]: serves one host session after the other, steps the session's stepper on
//!   rig time ([`crate::resample`]), publishes estimates and heartbeats with its counters;
//! * [`stepper`]: what the kernel end steps (the twin, or a stand-in) and the configuration
//!   blob;
//! * [`supervisor`]: the kernel as a child process, restarted when it dies;
//! * [`instance`]: one kernel per instance (the lock), and the files of a private instance.
//!
//! The host end does not depend on the kernel end: they share only the wire types
//! (`drilltwin_shared::wire`) and [`transport`]. Their protocol — credit, heartbeats, where a
//! session starts counting, takeovers, the accounting identity — is described in
//! [`host_end`] and [`kernel_end`]; the two are tested together in `link/tests.rs`.

pub mod host_end;
pub mod instance;
pub mod kernel_end;
pub mod stepper;
pub mod supervisor;
pub mod transport;

#[cfg(test)]
mod tests;
