//! The string length follows the rig (issue 14 item 3). At every connection a stand is added at
//! the top (over a bit run the string grows by 4–20 %); on a trip one is laid down per slips
//! cycle. N is fixed at compile time, so the twin re-meshes: the top pipe section takes the new
//! length over its elements — the number of elements per section stays the construction's, so
//! the pipe elements' length changes and the BHA's elements do not — and the model and its
//! linear system are rebuilt from the configuration the way construction builds them
//! ([`Twin::remesh`]: [`Model::build`] with the construction's mesh, the motor's place, the
//! system assembly, `Twin::settle`), so whatever construction computes per node is computed
//! again. The twin restarts from the static state at the new length, hanging where the old
//! string hung, with the estimator's learned scales carried across. No new equation: MODEL.md
//! §1–§2 (the model) and the static state of `static_state.rs` (§1.3, §3.2) at another length.
//!
//! **The rule** — what the rig gives: a rig's bit depth is the pipe tally less the stick-up (the
//! string's top above the rig floor), so the string length is bit depth + block position +
//! `rig.stick_up_offset_m`. In the slips that sum is not yet the new string's: the bit depth is
//! held and the block travels empty (up a stand for a connection, down one on a trip out). It is
//! the new string's once the stand is made up and the string picked up out of the slips, which
//! is where the slips state ends. So, when the operating state leaves `in-slips` after a slips
//! period of at least `rig.remesh_min_slips_s`, with both channels held, and the rig's length
//! (low-passed through the slips period with the classifier's 0.1 s, [`LOW_PASS_S`]) differs
//! from the twin's by more than `rig.remesh_threshold_m`, the twin re-meshes to it, in that
//! step, before its boundary is applied. A connection (+ a stand) and a trip (− a stand) alike;
//! without the block position or the bit depth nothing changes (the paper case stays
//! bit-identical).
//!
//! **Refused**, never a panic: a non-finite length, one shorter than the BHA plus
//! [`MIN_PIPE_ELEMENT_M`] per pipe element, one longer than `rig.max_string_length_ratio` × the
//! configured length (the mesh-quality limit), a top section that is not drill pipe, or a
//! configuration that does not validate at the new length (a hole section the longer string
//! cannot pass): the twin keeps its string, flagged `Health::STRING_LENGTH_REFUSED` on every
//! step until a slips period ends with a length it takes.
//!
//! **Carried across**: in the lift mode (off bottom, the slips) the feed's WOBs scale by
//! C_old/C_new (C = the static compliance from the top to the rock), so every length they stand
//! for is kept — the measured gap the lift mode follows, the stretch W_b·C it releases before the
//! bit leaves bottom — and with it the bit's clearance above the rock
//! ([`Twin::bit_clearance_m`]); fed by the set-point (on bottom, a [`Twin::remesh`] called
//! while drilling) the feed's WOB is a force, kept; the estimator's friction scales and WOB
//! offset (`Estimator::carry_across_remesh`); time, steps, the top's angle, the held input and
//! the classifier. Restarted: the Newmark state (the static state at the new length, at the top
//! speed of the last step), the severity window, the estimator's injection, the top drive as a
//! machine (steady at that speed).
//!
//! Bounded work, no allocation: one model build (a loop over the N elements and the sections,
//! the configuration's validation), one system assembly and the static solves of construction
//! (Thomas, O(N)); its time is measured in benches (`remesh`, benches/README.md).

use drilltwin_shared::config::{Config, ConfigError, SectionKind};
use drilltwin_shared::wire::{Channels, Health, OperatingState};

use super::{System, Twin, Work, motor};
use crate::feed::Feed;
use crate::model::Model;
use crate::operation::LOW_PASS_S;

/// The shortest pipe element a re-mesh makes, m: a string shorter than the BHA plus this per
/// pipe element is refused. 1 m: a tenth of a joint; below it the pipe would be meshed finer
/// than the BHA (≈ 4 m collars, 0.4 m bit), and the string is nearly out of the hole.
pub const MIN_PIPE_ELEMENT_M: f64 = 1.0;

/// Why [`Twin::remesh`] refused a length (the twin keeps its string).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RemeshError {
    /// The length is not a finite number.
    NotFinite,
    /// Shorter than the BHA plus [`MIN_PIPE_ELEMENT_M`] per pipe element.
    TooShort {
        /// The length asked for, m.
        length_m: f64,
        /// The shortest the twin takes, m.
        min_m: f64,
    },
    /// Longer than `rig.max_string_length_ratio` × the configured length.
    TooLong {
        /// The length asked for, m.
        length_m: f64,
        /// The longest the twin takes, m.
        max_m: f64,
    },
    /// The top section is not drill pipe (stands are added to drill pipe).
    TopNotPipe,
    /// The configuration at the new length does not validate (the twin is unchanged).
    Config(ConfigError),
}

/// The re-mesh rule's parameters (from `[rig]`) and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Remesh {
    threshold_m: f64,
    offset_m: f64,
    min_slips_steps: u32,
    max_length_m: f64,
    alpha: f64,
    /// Consecutive steps in slips so far (0: not in slips).
    slips_steps: u32,
    /// The rig's string length low-passed through the slips period, m (NaN: none yet).
    length_lp: f64,
    /// Re-meshes done.
    count: u32,
    /// The last slips period ended with a length the twin refused.
    refused: bool,
}

impl Remesh {
    pub(super) fn new(cfg: &Config) -> Self {
        let r = &cfg.rig;
        let dt = cfg.sim.dt_s;
        let n = libm::ceil(r.remesh_min_slips_s / dt);
        Self {
            threshold_m: r.remesh_threshold_m,
            offset_m: r.stick_up_offset_m,
            // `as` saturates (and maps NaN to 0): bounded for any configuration.
            min_slips_steps: if n.is_finite() { n as u32 } else { 0 },
            max_length_m: r.max_string_length_ratio * cfg.string_length_m(),
            alpha: 1.0 - libm::exp(-dt / LOW_PASS_S),
            slips_steps: 0,
            length_lp: f64::NAN,
            count: 0,
            refused: false,
        }
    }
}

impl<const N: usize> Twin<N> {
    /// Stage 1, last part: the re-mesh rule of the module head, on the held channels and the
    /// operating state just classified.
    pub(super) fn follow_string_length(&mut self, health: &mut Health) {
        let g = &self.last_good;
        let rig_length = if g.valid.has(Channels::DEPTH) && g.valid.has(Channels::BLOCK_POSITION) {
            g.bit_depth_m + g.block_position_m + self.remesh.offset_m
        } else {
            f64::NAN
        };
        let r = &mut self.remesh;
        if self.classifier.state() == OperatingState::InSlips {
            r.slips_steps = r.slips_steps.saturating_add(1);
            if rig_length.is_finite() {
                r.length_lp = if r.length_lp.is_finite() {
                    r.length_lp + r.alpha * (rig_length - r.length_lp)
                } else {
                    rig_length
                };
            }
        } else if r.slips_steps > 0 {
            // The end of a slips period: the string picked up.
            let (steps, length) = (r.slips_steps, r.length_lp);
            r.slips_steps = 0;
            r.length_lp = f64::NAN;
            if steps >= r.min_slips_steps && length.is_finite() {
                let threshold = r.threshold_m;
                let from = self.model.length();
                let taken = if libm::fabs(length - from) > threshold {
                    match self.remesh(length) {
                        Ok(()) => {
                            log::info!(
                                "drilltwin: re-meshed at t = {} s: string {from} m → {length} m",
                                self.time
                            );
                            true
                        }
                        Err(e) => {
                            log::warn!(
                                "drilltwin: string length {length} m refused at t = {} s ({e:?}); the twin keeps {from} m",
                                self.time
                            );
                            false
                        }
                    }
                } else {
                    true
                };
                self.remesh.refused = !taken;
            }
        }
        if self.remesh.refused {
            health.0 |= Health::STRING_LENGTH_REFUSED;
        }
    }

    /// Re-mesh the string to total length `length_m` (m) and restart from the static state
    /// there (the module head): the top pipe section takes the change over its elements, the
    /// model and system are rebuilt as construction builds them, the bit keeps its clearance
    /// above the rock, the estimator its learned scales. Refused lengths leave the twin as it
    /// was ([`RemeshError`]). Bounded, no allocation. Never inlined: its temporaries (a model
    /// and a system, as construction builds them) live in its own stack frame, not in
    /// [`Twin::step`]'s, which only calls it at the end of a slips period.
    #[cold]
    #[inline(never)]
    pub fn remesh(&mut self, length_m: f64) -> Result<(), RemeshError> {
        if !length_m.is_finite() {
            return Err(RemeshError::NotFinite);
        }
        let Some(top) = self.cfg.string.sections.first() else {
            return Err(RemeshError::TopNotPipe);
        };
        if top.kind != SectionKind::Pipe {
            return Err(RemeshError::TopNotPipe);
        }
        let old_pipe_m = top.length_m;
        let bha_m = self.cfg.string_length_m() - old_pipe_m;
        let min_m = bha_m + MIN_PIPE_ELEMENT_M * f64::from(self.model.mesh.counts[0]);
        if length_m < min_m {
            return Err(RemeshError::TooShort { length_m, min_m });
        }
        let max_m = self.remesh.max_length_m;
        if length_m > max_m {
            return Err(RemeshError::TooLong { length_m, max_m });
        }
        self.cfg.string.sections[0].length_m = length_m - bha_m;
        let built = Model::<N>::build(&self.cfg, Some(self.model.mesh)).and_then(|mut m| {
            let place = motor::place(&mut m, &self.cfg)?;
            Ok((m, place))
        });
        let (model, place) = match built {
            Ok(x) => x,
            Err(e) => {
                self.cfg.string.sections[0].length_m = old_pipe_m;
                return Err(RemeshError::Config(e));
            }
        };
        // What is carried across, read before the rebuild.
        let c_old = self.feed_params.compliance_m_n;
        let w_feed = self.feed.wob_n();
        let lifting = self.feed_target(0.0).1;
        let weight_old = self.buoyed_weight;
        let omega = self.omega;

        self.sys = System::assemble(&model, &self.nm);
        self.model = model;
        self.motor = place;
        self.work = Work::zeros();
        self.settle();
        // In the lift mode the feed's WOBs stand for lengths (the measured gap, the stretch to
        // release): scaled to the new compliance, they stand for the same ones. Fed by the
        // set-point (on bottom) the feed's WOB is a force, and kept.
        let c_new = self.feed_params.compliance_m_n;
        let k = if lifting && c_new > 0.0 {
            c_old / c_new
        } else {
            1.0
        };
        let w = w_feed * k;
        self.lift_base_n *= k;
        self.feed = Feed::new(w);
        self.rock_u = self.rock_position(w);
        self.set_static_state(omega, w.max(0.0));
        if self.model.cut.is_some() {
            if w < 0.0 {
                // Off bottom: a flat bottom the bit's clearance −w·C below it.
                let u_bit = self.ax.x[N - 1];
                self.profile.reset(u_bit - w * c_new, 0.0);
            }
            // The top's follow of the hole counts from here (the feed restarts at 0).
            self.hole_ref = self.profile.hole_depth();
        }
        self.lateral_live = self.sys.any_ecc;
        self.refresh_lateral();
        self.init_drive(omega);
        // The learned scales, written into the new model as the estimator stage does.
        let s = self.estimator.friction_scale();
        self.model.bit.mu_c = self.mu_nominal.0 * s;
        self.model.bit.mu_s = self.mu_nominal.1 * s;
        if let Some(law) = self.model.cut.as_mut() {
            law.torque_scale = s;
        }
        for wall in self.model.wall.iter_mut().flatten() {
            wall.friction = self.mu_wall_applied;
        }
        self.estimator
            .carry_across_remesh(self.buoyed_weight - weight_old);
        self.severity.reset();
        self.remesh.count = self.remesh.count.saturating_add(1);
        Ok(())
    }

    /// The string's length, m (the configured one until a re-mesh).
    pub fn string_length_m(&self) -> f64 {
        self.model.length()
    }

    /// How many times the string was re-meshed.
    pub fn remeshes(&self) -> u32 {
        self.remesh.count
    }

    /// The bit's clearance above the rock, m: the rock surface (the hole's mean bottom with the
    /// depth-of-cut law) less the bit's absolute axial position; negative on bottom (the bit
    /// pressed into the rock spring, or standing below the hole's mean in its cut). NaN with
    /// the applied-force bit (no rock).
    pub fn bit_clearance_m(&self) -> f64 {
        let u_bit = self.ax.x[N - 1] + self.feed.position_m();
        match (self.model.cut, self.model.bit_axial) {
            (Some(_), _) => self.profile.hole_depth() - u_bit,
            (None, crate::loads::bit::Axial::RockSpring { .. }) => self.rock_u - u_bit,
            (None, crate::loads::bit::Axial::Force) => f64::NAN,
        }
    }
}
