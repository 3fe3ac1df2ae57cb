//! What the kernel end steps: the [`Stepper`] interface between the link and the physics, the
//! [`StepperFactory`] that builds one per host session from its configuration blob, the real
//! twin as a stepper ([`TwinStepper`], any compiled size through [`crate::twin_any::AnyTwin`]),
//! a deterministic stand-in for tests and benchmarks ([`LagStepper`]), and the configuration
//! blob's encoding (postcard [`drilltwin_shared::Config`], [`encode_config`] /
//! [`decode_config`]).

use std::time::{Duration, Instant};

use drilltwin_shared::config::{CONFIG_BLOB_MAX, fnv1a64};
use drilltwin_shared::{Config, ConfigError, Estimate, SurfaceInput};
use thiserror::Error;

use crate::twin_any::{AnyTwin, TwinError};

/// One fixed step of a twin: the interface between the link's kernel end and the physics.
pub trait Stepper {
    /// The fixed step, s.
    fn dt_s(&self) -> f64;
    /// Advance one step with the surface state at the step's end time.
    fn step(&mut self, input: &SurfaceInput) -> Estimate;
    /// The publish interval (in steps) this stepper's configuration asks for, e.g. from
    /// `sim.output_hz`. `None` (the default): the runner's
    /// [`super::kernel_end::KernelOptions::publish_every`].
    fn publish_every(&self) -> Option<u32> {
        None
    }
}

/// Why a [`StepperFactory`] rejected a session's configuration (the kernel logs it and tells
/// the host, which reports `LiveError::ConfigRejected`).
#[derive(Debug, Error)]
pub enum StepperError {
    /// The blob is not a configuration.
    #[error(transparent)]
    Blob(#[from] ConfigBlobError),
    /// A value of the configuration is out of range.
    #[error("{0}")]
    Invalid(ConfigError),
    /// No twin can be built from it (not a compiled size, or the kernel refused it).
    #[error(transparent)]
    Twin(#[from] TwinError),
    /// The kernel is locked to another configuration (`drilltwin kernel --config`).
    #[error("configuration {got:016x} differs from the kernel's --config ({locked:016x})")]
    NotTheLockedConfig {
        /// Hash of the blob the host sent.
        got: u64,
        /// Hash of the kernel's configuration.
        locked: u64,
    },
}

/// The configuration blob could not be encoded or decoded.
#[derive(Debug, Error)]
pub enum ConfigBlobError {
    /// The configuration does not fit [`CONFIG_BLOB_MAX`] bytes.
    #[error("configuration does not fit the {max}-byte wire blob: {source}")]
    TooLarge {
        /// The limit, bytes.
        max: usize,
        /// postcard's error.
        source: postcard::Error,
    },
    /// The blob does not decode as a configuration.
    #[error("cannot decode configuration: {0}")]
    Decode(postcard::Error),
}

/// Builds a fresh [`Stepper`] from a host's configuration blob (a postcard [`drilltwin_shared::Config`]).
/// Called once per host session; an `Err` rejects the session with that reason.
pub trait StepperFactory {
    /// Build a stepper for `cfg_blob`.
    fn build(&mut self, cfg_blob: &[u8]) -> Result<Box<dyn Stepper>, StepperError>;
}

impl<F> StepperFactory for F
where
    F: FnMut(&[u8]) -> Result<Box<dyn Stepper>, StepperError>,
{
    fn build(&mut self, cfg_blob: &[u8]) -> Result<Box<dyn Stepper>, StepperError> {
        self(cfg_blob)
    }
}

/// A deterministic stand-in for the twin: the bit speed follows the surface speed through a
/// first-order lag `τ`, the bit torque is `μ·WOB`, optionally with a busy-wait per step to
/// emulate a slow kernel. Used by the tests and by [`crate::bench::ipc::measure_round_trip`].
#[derive(Debug, Clone)]
pub struct LagStepper {
    dt_s: f64,
    tau_s: f64,
    bit_speed_rad_s: f64,
    steps: u64,
    work: Duration,
}

impl LagStepper {
    /// A lag with time constant `tau_s` at step `dt_s`.
    pub fn new(dt_s: f64, tau_s: f64) -> Self {
        Self {
            dt_s,
            tau_s,
            bit_speed_rad_s: 0.0,
            steps: 0,
            work: Duration::ZERO,
        }
    }
    /// Busy-wait this long in every step (a slow kernel).
    pub fn with_work(mut self, work: Duration) -> Self {
        self.work = work;
        self
    }
}

impl Stepper for LagStepper {
    fn dt_s(&self) -> f64 {
        self.dt_s
    }
    fn step(&mut self, u: &SurfaceInput) -> Estimate {
        if !self.work.is_zero() {
            let t0 = Instant::now();
            while t0.elapsed() < self.work {
                std::hint::spin_loop();
            }
        }
        self.steps += 1;
        let a = self.dt_s / (self.tau_s + self.dt_s);
        self.bit_speed_rad_s += a * (u.surface_speed_rad_s - self.bit_speed_rad_s);
        Estimate {
            time_s: self.steps as f64 * self.dt_s,
            input_time_s: u.time_s,
            surface_speed_rad_s: u.surface_speed_rad_s,
            bit_speed_rad_s: self.bit_speed_rad_s,
            bit_torque_nm: 0.02 * u.wob_setpoint_n,
            bit_force_n: u.wob_setpoint_n,
            surface_torque_nm: u.surface_torque_nm,
            hook_load_n: u.hook_load_n,
            stuck: u.tool_on,
            ..Estimate::default()
        }
    }
}

/// The real twin as a runner [`Stepper`].
#[derive(Debug)]
pub struct TwinStepper {
    twin: AnyTwin,
    every: u32,
}

impl TwinStepper {
    /// Build the twin for `cfg` (validated first). Call on a big-stack thread.
    pub fn new(cfg: &Config) -> Result<Self, StepperError> {
        cfg.validate().map_err(StepperError::Invalid)?;
        let twin = AnyTwin::new(cfg)?;
        let every = publish_every(cfg);
        Ok(Self { twin, every })
    }

    /// The twin.
    pub fn twin(&self) -> &AnyTwin {
        &self.twin
    }
}

/// Publish interval in steps for `cfg`: `round(1 / (sim.output_hz · sim.dt_s))`, at least 1.
pub fn publish_every(cfg: &Config) -> u32 {
    let k = (1.0 / (cfg.sim.output_hz * cfg.sim.dt_s)).round();
    if k.is_finite() && k >= 1.0 {
        k.min(f64::from(u32::MAX)) as u32
    } else {
        1
    }
}

impl Stepper for TwinStepper {
    fn dt_s(&self) -> f64 {
        self.twin.dt()
    }
    fn step(&mut self, input: &SurfaceInput) -> Estimate {
        self.twin.step(input)
    }
    fn publish_every(&self) -> Option<u32> {
        Some(self.every)
    }
}

/// The stepper factory of `drilltwin kernel`: each session's blob decoded and, if the kernel
/// is locked to a configuration (`--config`, the hash of its blob), checked against it, then
/// built into a [`TwinStepper`]. Call the factory on a thread with a big stack.
pub fn twin_factory(
    locked: Option<u64>,
) -> impl FnMut(&[u8]) -> Result<Box<dyn Stepper>, StepperError> {
    move |blob: &[u8]| -> Result<Box<dyn Stepper>, StepperError> {
        let cfg = decode_config(blob)?;
        if let Some(locked) = locked
            && fnv1a64(blob) != locked
        {
            return Err(StepperError::NotTheLockedConfig {
                got: fnv1a64(blob),
                locked,
            });
        }
        let st = TwinStepper::new(&cfg)?;
        log::info!(
            "twin: {} elements, dt {} s, publish every {} steps",
            st.twin.elements(),
            st.twin.dt(),
            st.every
        );
        Ok(Box::new(st))
    }
}

/// Decode a host's configuration blob.
pub fn decode_config(blob: &[u8]) -> Result<Config, ConfigBlobError> {
    postcard::from_bytes::<Config>(blob).map_err(ConfigBlobError::Decode)
}

/// Encode a configuration as the wire blob.
pub fn encode_config(cfg: &Config) -> Result<Vec<u8>, ConfigBlobError> {
    let mut buf = vec![0u8; CONFIG_BLOB_MAX];
    let n = postcard::to_slice(cfg, &mut buf)
        .map_err(|source| ConfigBlobError::TooLarge {
            max: CONFIG_BLOB_MAX,
            source,
        })?
        .len();
    buf.truncate(n);
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each way a configuration is rejected is its own error, naming what is wrong.
    #[test]
    fn rejections_are_typed() {
        let mut f = twin_factory(Some(1));
        let e = f(b"not a config").err().unwrap();
        assert!(
            matches!(e, StepperError::Blob(ConfigBlobError::Decode(_))),
            "{e}"
        );
        let blob = encode_config(&Config::default()).unwrap();
        let e = f(&blob).err().unwrap();
        assert!(
            matches!(e, StepperError::NotTheLockedConfig { locked: 1, .. }),
            "{e}"
        );
        assert!(e.to_string().contains("differs from the kernel's --config"));
        let mut bad = Config::default();
        bad.sim.dt_s = -1.0;
        let e = TwinStepper::new(&bad).err().unwrap();
        assert!(matches!(e, StepperError::Invalid(_)), "{e}");
        assert!(e.to_string().contains("sim.dt_s"), "{e}");
        let mut odd = Config::default();
        odd.sim.elements = 100;
        let e = TwinStepper::new(&odd).err().unwrap();
        assert!(
            matches!(e, StepperError::Twin(TwinError::NotCompiled(_))),
            "{e}"
        );
    }

    #[test]
    fn lag_stepper_converges() {
        let mut s = LagStepper::new(1e-3, 0.01);
        let u = SurfaceInput::new(0.0, 10.0, 1.0, false);
        let mut e = Estimate::default();
        for _ in 0..1000 {
            e = s.step(&u);
        }
        assert!((e.bit_speed_rad_s - 10.0).abs() < 1e-6);
    }
}
