//! The online estimator: an impedance-matched output-injection observer on the torsional state
//! and slow, bounded adaptation of the bit law's parameters (or one friction scale), the wall
//! friction scale and a WOB offset
//! (docs/estimation.md; MODEL.md §3.1 for the top boundary and its reaction, §4 for the bit law).
//!
//! ## Why the top
//!
//! At the surface both the speed Ω and the torque T are measured: the Cauchy data of the
//! torsional wave equation. In a pipe of characteristic impedance Z = √(GJ·ρJ) (N·m·s/rad) the
//! speed and torque at the top split into a down-going and an up-going wave,
//! `Ω = f + g`, `T = Z (f − g)`. The open-loop twin prescribes Ω (Dirichlet): its down-going
//! wave is `f̂ = Ω − ĝ`, the reflection of *its own* up-going wave ĝ, so any error of its bit
//! (friction, WOB) is fed back into the string and its stick–slip limit cycle drifts out of
//! phase with the real one. The real down-going wave is known from the measurements,
//! `2 Z f = Z Ω + T_meas`. Driving the twin's top node with the torque
//! `T_top = T_meas + Z (Ω − ω̂_top)` (a matched dashpot to the measured speed plus the measured
//! torque) makes the twin's down-going wave equal the real one, `f̂ = f`, whatever ĝ is: the
//! twin's up-going wave is absorbed instead of reflected, and its BHA sees the real string's
//! incoming wave. Because the kernel keeps the speed-driven (twist) formulation, the same
//! boundary is realised as a correction δ of the prescribed top speed, `ω̂_top = Ω + δ`, with
//! the dashpot relation `δ = e / Z`, `e = T_meas − T̂` (T̂ the twin's top reaction).
//!
//! ## Equations (per step of length Δt; `α(τ) = 1 − exp(−Δt/τ)`, so behaviour is set by the
//! physical time constants, not by Δt)
//!
//! * innovation: `e = T_meas − T̂⁻` (T̂⁻ the twin's surface torque after the previous step); used
//!   only if the torque channel is valid and `|e| ≤ e_max`;
//! * innovation statistics: `ē ← ē + α(τ_w)(e − ē)`, `m ← m + α(τ_w)(e² − m)`, quality
//!   `RMS = √m` (flagged above the threshold);
//! * injection of the innovation's fluctuation about its mean:
//!   `δ* = sat(sat((e − ē)/Z, ±δ_max) − (ψ − ψ_hp)/τ_ψ, ±δ_max)`,
//!   `δ ← δ + α(τ_inj)(δ* − δ)`, `ψ ← ψ + δ Δt`, with ψ the twin's top angle relative to the
//!   measured one and `ψ_hp = c ē/Z − ψ_x`, `c = Δt (1 − α(τ_w))/α(τ_w) ≈ τ_w`, the angle that
//!   the mean-free injection itself accumulates (`c ē/Z` is exactly `Σ Δt (e − ē)/Z` for the
//!   low-pass ē, bounded) less what of it was not applied,
//!   `ψ_x = Σ Δt ((e − ē)/Z − λ·sat((e − ē)/Z, ±δ_max))` (0 in the normal, unsaturated case: bit
//!   for bit the earlier law). Without ψ_x a saturated injection left ψ far behind ψ_hp and the
//!   restore spun the twin's string at up to +δ_max for minutes (FINDINGS B1). With the
//!   out-of-reach weight λ (below) the whole target is `λ·δ*`. The mean of e is a parameter
//!   error (friction, wall contact), left to the adaptation below: injected, it would turn the
//!   whole twin at ē/Z off the measured mean speed (the open-loop twin's mean speed is right by
//!   construction). The weak restore of the rest
//!   (saturation, lag; τ_ψ ≫ stick–slip period) keeps the twin's mean top speed equal to the
//!   measured one. With the torque unused, `δ* = 0`: the twin relaxes to the open-loop boundary.
//! * friction scales, bit `s` (on μ_c and μ_s) and wall `s_w` (on the wellbore contact
//!   friction μ_w, MODEL.md §6 eq. 8): a normalised-gradient step on the mean torque balance
//!   `T̄ ≈ s·T_ref + s_w·T_w + …` with the sensitivities `g_b = T_ref = max(W R_b μ_b(Ω), 100 N·m)`
//!   of the configured bit law and `g_w = T̄_w / s_w` (T̄_w the twin's wellbore friction torque,
//!   low-passed over τ_w like ē; 0 without contact), `r = g_w / g_b`:
//!   `s ← Π[s_min, s_max](s + Δt/τ_μ · ē / (g_b (1 + r²)))`,
//!   `s_w ← Π[s_w,min, s_w,max](s_w + Δt/τ_μ · ē r / (g_b (1 + r²)))`.
//!   The mean torque alone cannot tell bit from wall friction; the step is the minimum-norm
//!   correction, shared in proportion to each one's part of the twin's torque budget, so the
//!   mean torque converges with time constant ≈ τ_μ either way. Without contact `r = 0` and this
//!   is exactly the bit-only law `s ← Π(s + Δt/τ_μ · ē / T_ref)`, which absorbs every other
//!   source of mean torque error (μ, γ, fluid drag) at the bit, which is what the twin needs.
//! * identification of the bit law (issue 15 item 4, `identify_bit_law`, on by default;
//!   docs/estimation.md "Identification of the bit law"): instead of one scale, the law's
//!   parameters p (paper: μ_c, μ_s; depth of cut: ε_T, μγ) within physical bounds, from the
//!   sensitivities g_i = ∂T̄/∂p_i the twin gives ([`BitSense`]): on the mean, one step along a
//!   direction v (depth of cut: v = p; paper: v = (B/(W·R))·(1, 1), keeping μ_s − μ_c) with
//!   `B = Σ g_i v_i`, `a = (Δt/τ_μ)·ē/(B² + (s_w T̄_w)²)`, `p ← Π(p + a·B·v)`,
//!   `s_w ← Π(s_w (1 + a·s_w T̄_w))` (bit against wall minimum-norm in relative terms; a parameter
//!   at the bound it is pushed to drops out of v); on the break-away peaks (paper law, while the
//!   measured torque swings more than `breakout_swing_knm` above its mean),
//!   `μ_s ← Π(μ_s + (Δt/τ_μ)·((P_meas − P_twin) − ē)/(W·R))`, P the decaying peaks (τ_w) of the
//!   0.1 s-filtered measured and twin torque; μ_s ≥ μ_c. Out of reach with a mean reason the
//!   parameters relax to the configured values; out of reach only because the injection
//!   saturates they are held.
//! * WOB offset: averaged over time the axial balance of the string is `H + W_bit = G_b + F̄`
//!   (buoyed weight G_b, mean F̄ of the tool's axial pulses; no axial drag without axial
//!   motion), and since the rock spring is far stiffer than the string (k_r = 5·10⁸ N/m against
//!   EA/L ≈ 2·10⁵ N/m) the pulses' mean goes into the bit, `W̄_bit = W0 + F̄`: so `H̄ = G_b − W0`
//!   with or without the tool. With the low-pass `H̄ ← H̄ + α(τ_W/2)(H_meas − H̄)` of the measured
//!   hook load (two such stages of τ_W/2 in cascade, so that sensor noise reaching the twin's WOB
//!   is attenuated by a second order at the axial modes) the true static WOB is `G_b − H̄` and the offset is read directly,
//!   `ΔW = Π[−ΔW_max, ΔW_max](G_b − H̄ − W_set)`, G_b from the twin's own model. This is
//!   feed-forward on purpose: a feedback loop through the twin's hook load would close over the
//!   string's nearly undamped axial modes (Q ≈ 10³ at 0.47 Hz) and ring. A sample is used if
//!   the channel is valid and the innovation `e_H = H_meas − Ĥ⁻` is within `e_H,max`. H̄ starts
//!   at the twin's own hook load, so ΔW ramps in from 0 with τ_W (a step in the WOB would ring
//!   those modes too).
//!
//! * out of reach ([`super::reach`]): a mean innovation beyond the headroom of the bounded
//!   scales (or an injection saturated at the onset of a misfit) trips the supervisor, with
//!   hysteresis and a reason code; the injection weight λ drops to 0 (open-loop boundary), the
//!   scales relax to 1 with `s ← s + Δt/τ_μ·(1 − s)` instead of adapting, and λ returns to 1
//!   (τ_r) once the mean has settled: the misfit of the mean is not injected, its fluctuation is
//!   the real string's. Flagged `EstimatorFlags::OUT_OF_REACH` with the reason code on the
//!   estimate until it clears, and `Health::ESTIMATOR_OPEN_LOOP` while λ < 1/2.
//!
//! Work per step is a fixed handful of flops; no state beyond a few scalars.

use drilltwin_shared::config::EstimatorConfig;
use drilltwin_shared::units::{MPA, kn_to_n, knm_to_nm, rpm_to_rad_s};
use drilltwin_shared::wire::{Estimate, EstimatorFlags, Health};

use super::reach::{OPEN_LOOP_WEIGHT, Reach, ReachParams};

/// Floor of the reference bit torque in the friction adaptation, N·m.
pub const TORQUE_REF_FLOOR_NM: f64 = 100.0;

/// The estimator's parameters in SI, with the per-step factors for one Δt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Estimator on.
    pub enabled: bool,
    /// Coupling impedance Z, N·m·s/rad.
    pub impedance: f64,
    /// α(τ_inj).
    pub a_inj: f64,
    /// δ_max, rad/s.
    pub max_delta: f64,
    /// τ_ψ, s.
    pub restore_s: f64,
    /// α(τ_w) of the innovation statistics.
    pub a_win: f64,
    /// c = Δt (1 − α(τ_w)) / α(τ_w) ≈ τ_w − Δt/2, s: `Σ Δt (x − LP(x)) = c·LP(x)` for the
    /// low-pass LP of the innovation statistics.
    pub hp_s: f64,
    /// Quality threshold on the torque innovation RMS, N·m.
    pub quality_nm: f64,
    /// e_max, N·m.
    pub gate_torque: f64,
    /// Δt/τ_μ (0: no friction adaptation).
    pub k_mu: f64,
    /// Friction scale bounds.
    pub scale_min: f64,
    /// Friction scale upper bound.
    pub scale_max: f64,
    /// Wall-friction scale bounds.
    pub wall_scale_min: f64,
    /// Wall-friction scale upper bound.
    pub wall_scale_max: f64,
    /// α(τ_W/2) of each of the two hook-load low-pass stages (0: no WOB adaptation).
    pub a_wob: f64,
    /// ΔW_max, N.
    pub max_wob: f64,
    /// e_H,max, N.
    pub gate_hook: f64,
    /// The out-of-reach supervisor's parameters.
    pub reach: ReachParams,
    /// The identified bit-law parameters: which, their configured values and bounds.
    pub bit: BitParams,
    /// α([`PEAK_PREFILTER_S`]) of the peak detectors' noise low-pass.
    pub a_peak: f64,
    /// Δt, s.
    pub dt: f64,
}

/// Which law's parameters the estimator identifies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdentLaw {
    /// The paper's law: p = (μ_c, μ_s).
    Paper,
    /// The depth-of-cut law: p = (ε_T in Pa, μγ).
    DepthOfCut,
}

/// The bit-law parameters the estimator identifies (module head, "Identification").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BitParams {
    /// The law.
    pub law: IdentLaw,
    /// Identified separately (`estimator.identify_bit_law`), else one shared scale within
    /// the friction-scale bounds.
    pub separate: bool,
    /// The configured values p₀ (paper: μ_c, μ_s; depth of cut: ε_T Pa, μγ).
    pub nominal: [f64; 2],
    /// Lower bounds (the configured ones, widened to hold p₀).
    pub min: [f64; 2],
    /// Upper bounds (the configured ones, widened to hold p₀).
    pub max: [f64; 2],
    /// Measured torque swing above its mean from which break-away peaks count as observed, N·m.
    pub swing_nm: f64,
}

impl BitParams {
    /// From the (validated) configuration and the law's configured values `nominal`.
    pub fn new(cfg: &EstimatorConfig, law: IdentLaw, nominal: [f64; 2]) -> Self {
        let (lo, hi) = match law {
            IdentLaw::Paper => (
                [cfg.coulomb_friction_min, cfg.static_friction_min],
                [cfg.coulomb_friction_max, cfg.static_friction_max],
            ),
            IdentLaw::DepthOfCut => (
                [cfg.torque_energy_min_mpa * MPA, cfg.contact_friction_min],
                [cfg.torque_energy_max_mpa * MPA, cfg.contact_friction_max],
            ),
        };
        Self {
            law,
            separate: cfg.identify_bit_law,
            nominal,
            min: [lo[0].min(nominal[0]), lo[1].min(nominal[1])],
            max: [hi[0].max(nominal[0]), hi[1].max(nominal[1])],
            swing_nm: knm_to_nm(cfg.breakout_swing_knm),
        }
    }

    /// Is p₂ the break-out parameter, identified from the peaks (paper law, separately)?
    fn peak_identified(&self) -> bool {
        self.separate && self.law == IdentLaw::Paper
    }

    /// Is p_i adapted on the mean torque? Both, of either law (the peaks move μ_s on top).
    fn on_mean(&self, i: usize) -> bool {
        i < 2
    }
}

/// The bit law's torque sensitivities at the operating point, from the twin each step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BitSense {
    /// ∂T̄/∂p_i of the mean (slip) torque at the WOB set-point W and the surface speed Ω, N·m
    /// per unit of p_i. Paper: (W·R·(1 − e^(−γΩ)), W·R·e^(−γΩ)); depth of cut:
    /// (½·n·a²·d_n, ½·a·W_f) with d_n, W_f the law's static split of W.
    pub mean: [f64; 2],
    /// ∂T_s/∂μ_s = W·R, the break-out torque's sensitivity to p₂ (paper law); 0 with the
    /// depth-of-cut law (its break-out torque is its slip torque T_c + T_f).
    pub breakout: f64,
}

/// Time constant of the noise low-pass ahead of the break-away peak detectors, s: 1 % torque
/// noise at 100 Hz (≈ 100 N·m) comes down to ≈ 20 N·m, while a break-out (≈ 1 s rise) passes.
pub const PEAK_PREFILTER_S: f64 = 0.1;

/// `1 − exp(−dt/τ)`, in (0, 1] for τ > 0.
fn alpha(dt: f64, tau: f64) -> f64 {
    if tau > 0.0 {
        1.0 - libm::exp(-dt / tau)
    } else {
        1.0
    }
}

fn ratio(dt: f64, tau: f64) -> f64 {
    if tau > 0.0 { dt / tau } else { 0.0 }
}

impl Params {
    /// From the (validated) configuration, the identified bit parameters, the top section's GJ
    /// (N·m²) and ρJ (kg·m), and Δt.
    pub fn new(cfg: &EstimatorConfig, bit: BitParams, gj: f64, rho_j: f64, dt: f64) -> Self {
        Self {
            enabled: cfg.enabled,
            impedance: cfg.impedance_scale * libm::sqrt(gj * rho_j),
            a_inj: alpha(dt, cfg.injection_time_constant_s),
            max_delta: rpm_to_rad_s(cfg.max_speed_correction_rpm),
            restore_s: cfg.angle_restore_time_s,
            a_win: alpha(dt, cfg.innovation_window_s),
            hp_s: {
                let a = alpha(dt, cfg.innovation_window_s);
                dt * (1.0 - a) / a
            },
            quality_nm: knm_to_nm(cfg.quality_threshold_knm),
            gate_torque: knm_to_nm(cfg.max_torque_innovation_knm),
            k_mu: ratio(dt, cfg.friction_time_constant_s),
            scale_min: cfg.friction_scale_min,
            scale_max: cfg.friction_scale_max,
            wall_scale_min: cfg.wall_friction_scale_min,
            wall_scale_max: cfg.wall_friction_scale_max,
            a_wob: if cfg.wob_time_constant_s > 0.0 {
                alpha(dt, 0.5 * cfg.wob_time_constant_s)
            } else {
                0.0
            },
            max_wob: kn_to_n(cfg.max_wob_offset_kn),
            gate_hook: kn_to_n(cfg.max_hook_innovation_kn),
            reach: ReachParams {
                margin_nm: knm_to_nm(cfg.reach_margin_knm),
                a_return: alpha(dt, cfg.return_time_constant_s),
                a_sat: alpha(dt, super::reach::SATURATION_WINDOW_S),
                // `as` saturates (and maps NaN to 0): bounded for any configuration.
                dwell_steps: libm::ceil(ratio(cfg.innovation_window_s, dt)) as u32,
            },
            bit,
            a_peak: alpha(dt, PEAK_PREFILTER_S),
            dt,
        }
    }
}

/// Observer and adaptation state of the estimator (a few scalars).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    p: Params,
    delta: f64,
    psi: f64,
    e: f64,
    e_mean: f64,
    /// ē₂: ē low-passed once more (its drift ē − ē₂ ≈ τ_w dē/dt says whether the mean settled).
    e_mean2: f64,
    /// ē when the injection state was last reset (ψ_hp is counted from there).
    e_mean0: f64,
    e_ms: f64,
    e_hook: f64,
    hook_lp: Option<(f64, f64)>,
    scale: f64,
    wall_mean: f64,
    wall_scale: f64,
    wob_offset: f64,
    /// Σ Δt (raw − λ·sat(raw)): the part of the fluctuation injection that was commanded but not
    /// applied (saturation, back-off), which ψ_hp must not count.
    psi_x: f64,
    reach: Reach,
    /// The identified bit parameters p (paper: μ_c, μ_s; depth of cut: ε_T, μγ).
    bit: [f64; 2],
    /// The bit torque at the operating point over the configured law's.
    torque_ratio: f64,
    /// Noise-filtered measured and twin surface torque (peak detectors' input), N·m.
    lp_meas: f64,
    lp_twin: f64,
    /// Decaying peak of each (τ_w), N·m.
    peak_meas: f64,
    peak_twin: f64,
    /// Mean measured torque over τ_w, N·m.
    mean_meas: f64,
    /// Break-away peak innovation used this step, N·m.
    e_break: f64,
    /// Used torque samples seen by the peak detectors (saturating): they start at the first
    /// sample and count as filled after τ_w.
    peak_samples: u32,
    flags: u8,
}

impl Estimator {
    /// A fresh estimator (no correction, friction scale 1, WOB offset 0).
    pub fn new(p: Params) -> Self {
        Self {
            p,
            delta: 0.0,
            psi: 0.0,
            e: 0.0,
            e_mean: 0.0,
            e_mean2: 0.0,
            e_mean0: 0.0,
            e_ms: 0.0,
            e_hook: 0.0,
            hook_lp: None,
            scale: 1.0,
            wall_mean: 0.0,
            wall_scale: 1.0,
            wob_offset: 0.0,
            psi_x: 0.0,
            reach: Reach::new(),
            bit: p.bit.nominal,
            torque_ratio: 1.0,
            lp_meas: 0.0,
            lp_twin: 0.0,
            peak_meas: 0.0,
            peak_twin: 0.0,
            mean_meas: 0.0,
            e_break: 0.0,
            peak_samples: 0,
            flags: if p.enabled {
                EstimatorFlags::ENABLED
                    | EstimatorFlags::TORQUE_UNUSED
                    | EstimatorFlags::HOOK_UNUSED
            } else {
                0
            },
        }
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// Is the estimator enabled?
    pub fn enabled(&self) -> bool {
        self.p.enabled
    }

    /// Top-speed correction δ, rad/s.
    pub fn speed_correction(&self) -> f64 {
        self.delta
    }

    /// The bit torque at the operating point over the configured law's (with
    /// `identify_bit_law = false` the one adapted scale s).
    pub fn friction_scale(&self) -> f64 {
        self.torque_ratio
    }

    /// The bit-law parameters in use (paper: μ_c, μ_s; depth of cut: ε_T in Pa, μγ).
    pub fn bit_params(&self) -> [f64; 2] {
        self.bit
    }

    /// Break-away peak innovation used this step, N·m (0 while μ_s is not observable).
    pub fn breakout_innovation(&self) -> f64 {
        self.e_break
    }

    /// Wall-friction scale s_w (on the wellbore contact friction μ_w).
    pub fn wall_friction_scale(&self) -> f64 {
        self.wall_scale
    }

    /// WOB offset ΔW, N.
    pub fn wob_offset(&self) -> f64 {
        self.wob_offset
    }

    /// The out-of-reach supervisor.
    pub fn reach(&self) -> &Reach {
        &self.reach
    }

    /// Mean torque innovation ē over the window, N·m.
    pub fn innovation_mean(&self) -> f64 {
        self.e_mean
    }

    /// Torque innovation RMS over the window, N·m.
    pub fn innovation_rms(&self) -> f64 {
        libm::sqrt(self.e_ms.max(0.0))
    }

    /// One update (the module head's equations). `torque` / `hook` are the measured values if
    /// their channel is valid this step; `twin_torque` / `twin_hook` the twin's after the
    /// previous step; `buoyed_weight` the twin's G_b; `sense` the configured bit law's torque
    /// sensitivities at the operating point; `wob_setpoint` the WOB set-point W_set;
    /// `wall_torque` the twin's wellbore friction torque after the previous step (resisting
    /// rotation positive, N·m; 0 without contact).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        torque: Option<f64>,
        hook: Option<f64>,
        twin_torque: f64,
        twin_hook: f64,
        buoyed_weight: f64,
        sense: BitSense,
        wob_setpoint: f64,
        wall_torque: f64,
    ) {
        if !self.p.enabled {
            return;
        }
        let p = self.p;
        if wall_torque.is_finite() {
            self.wall_mean += p.a_win * (wall_torque - self.wall_mean);
        }
        let mut flags = EstimatorFlags::ENABLED;
        let e = torque
            .map(|t| t - twin_torque)
            .filter(|e| e.is_finite() && libm::fabs(*e) <= p.gate_torque);
        let g = sense
            .mean
            .map(|x| if x.is_finite() { x.max(0.0) } else { 0.0 });
        let nominal_torque = p.bit.nominal[0] * g[0] + p.bit.nominal[1] * g[1];
        self.e_break = 0.0;
        let target = match e {
            Some(e) => {
                self.e = e;
                self.e_mean += p.a_win * (e - self.e_mean);
                self.e_mean2 += p.a_win * (self.e_mean - self.e_mean2);
                self.e_ms += p.a_win * (e * e - self.e_ms);
                // Only the innovation's fluctuation about its mean is injected (module head).
                let raw = (e - self.e_mean) / p.impedance;
                let sat = raw.clamp(-p.max_delta, p.max_delta);
                if sat != raw {
                    flags |= EstimatorFlags::SATURATED;
                }
                let t_ref = if nominal_torque.is_finite() {
                    nominal_torque.max(TORQUE_REF_FLOOR_NM)
                } else {
                    TORQUE_REF_FLOOR_NM
                };
                // g_w = T̄_w / s_w and r = g_w / g_b (0 without contact: then exactly the
                // bit-only law).
                let g_w = self.wall_mean.max(0.0) / self.wall_scale;
                let r = g_w / t_ref;
                let (r, g_w) = if r.is_finite() { (r, g_w) } else { (0.0, 0.0) };
                // Out of reach: what the bounded parameters can still add or remove on the
                // mean torque (reach.rs); nothing with the adaptation off.
                let (up, down) = if p.k_mu <= 0.0 {
                    (0.0, 0.0)
                } else if p.bit.separate {
                    let (mut up, mut down) = (
                        (p.wall_scale_max - self.wall_scale) * g_w,
                        (self.wall_scale - p.wall_scale_min) * g_w,
                    );
                    for i in 0..2 {
                        if p.bit.on_mean(i) {
                            up += (p.bit.max[i] - self.bit[i]) * g[i];
                            down += (self.bit[i] - p.bit.min[i]) * g[i];
                        }
                    }
                    (up, down)
                } else {
                    (
                        (p.scale_max - self.scale) * t_ref
                            + (p.wall_scale_max - self.wall_scale) * g_w,
                        (self.scale - p.scale_min) * t_ref
                            + (self.wall_scale - p.wall_scale_min) * g_w,
                    )
                };
                let lambda = self.reach.weight();
                self.reach.update(
                    &p.reach,
                    self.e_mean,
                    self.e_mean - self.e_mean2,
                    up,
                    down,
                    libm::fabs(lambda * raw) > p.max_delta,
                );
                let lambda = self.reach.weight();
                let mean_misfit = self.reach.out()
                    && self.reach.reason() != super::reach::ReachReason::INJECTION_SATURATED;
                if self.reach.out() && (mean_misfit || !p.bit.separate) {
                    // The misfit is not the parameters': back to the configured values.
                    let k = p.k_mu.min(1.0);
                    self.scale += k * (1.0 - self.scale);
                    self.wall_scale += k * (1.0 - self.wall_scale);
                    for i in 0..2 {
                        self.bit[i] += k * (p.bit.nominal[i] - self.bit[i]);
                    }
                } else if self.reach.out() {
                    // Out of reach only because the injection saturates, with the headroom
                    // covering the mean: a law of the wrong magnitude makes the innovation
                    // swing as a misfit's onset does. Hold: relaxing would undo what the
                    // identification found, adapting would let an offset the model cannot
                    // produce into the bit law before the mean shows it (measured: contact and
                    // +15 kN·m cases worse than open loop).
                } else if p.bit.separate {
                    self.identify_on_mean(g, g_w);
                    self.identify_on_peaks(e + twin_torque, twin_torque, sense.breakout);
                } else {
                    let step = p.k_mu * self.e_mean / (t_ref * (1.0 + r * r));
                    self.scale = (self.scale + step).clamp(p.scale_min, p.scale_max);
                    self.wall_scale =
                        (self.wall_scale + step * r).clamp(p.wall_scale_min, p.wall_scale_max);
                    self.bit = p.bit.nominal.map(|x| x * self.scale);
                }
                // ψ_hp, the angle the mean-free injection accumulates by construction, is not
                // restored (restoring it would re-introduce the mean speed error); of it, only
                // what was applied counts (ψ_x: saturation, back-off).
                let applied = lambda * sat;
                self.psi_x += p.dt * (raw - applied);
                let psi_hp = p.hp_s * (self.e_mean - self.e_mean0) / p.impedance - self.psi_x;
                let target = lambda
                    * (sat - (self.psi - psi_hp) / p.restore_s).clamp(-p.max_delta, p.max_delta);
                if self.reach.open_loop() && lambda < OPEN_LOOP_WEIGHT {
                    // At the open-loop boundary: restart the angle bookkeeping, so that the
                    // injection comes back from a clean state when the misfit goes away.
                    self.reset_bookkeeping();
                }
                target
            }
            None => {
                self.e = 0.0;
                flags |= EstimatorFlags::TORQUE_UNUSED;
                self.reach.hold(&p.reach);
                0.0
            }
        };
        self.delta += p.a_inj * (target - self.delta);
        self.psi += self.delta * p.dt;
        match hook.filter(|h| {
            let eh = h - twin_hook;
            eh.is_finite() && libm::fabs(eh) <= p.gate_hook
        }) {
            Some(h) if p.a_wob > 0.0 => {
                self.e_hook += p.a_win * ((h - twin_hook) - self.e_hook);
                // Starts from the twin's own hook load (ΔW = 0) so that the offset ramps in
                // with τ_W and does not ring the axial modes.
                let (h1, h2) = self.hook_lp.unwrap_or((twin_hook, twin_hook));
                let h1 = h1 + p.a_wob * (h - h1);
                let hm = h2 + p.a_wob * (h1 - h2);
                self.hook_lp = Some((h1, hm));
                let off = buoyed_weight - hm - wob_setpoint;
                if off.is_finite() {
                    self.wob_offset = off.clamp(-p.max_wob, p.max_wob);
                }
            }
            _ => flags |= EstimatorFlags::HOOK_UNUSED,
        }
        self.torque_ratio = if p.bit.separate && nominal_torque > 0.0 {
            (self.bit[0] * g[0] + self.bit[1] * g[1]) / nominal_torque
        } else {
            self.scale
        };
        if self.innovation_rms() > p.quality_nm {
            flags |= EstimatorFlags::POOR_QUALITY;
        }
        if self.reach.out() {
            flags |= EstimatorFlags::OUT_OF_REACH
                | ((self.reach.reason() << EstimatorFlags::REACH_REASON_SHIFT)
                    & EstimatorFlags::REACH_REASON_MASK);
        }
        self.flags = flags;
    }

    /// The mean-torque identification (module head): a normalised-gradient step on the mean
    /// torque balance `T̄ ≈ Σ g_i·p_i + s_w·g_w` along one direction v of the bit's parameters
    /// and the wall scale's own, minimum-norm between the two in relative terms. Depth of cut:
    /// v = (ε_T, μγ), one common relative step (the mean torque at one WOB cannot tell them
    /// apart). Paper: v = (B/(W·R))·(1, 1) with B = Σ g_i·p_i the bit's torque, μ_c and μ_s
    /// shifted alike, so that μ_s − μ_c (the velocity weakening, set by the break-away peaks)
    /// is kept; scaled so that Σ g_i·v_i = B, the bit's share against the wall's being its
    /// torque's as with a common relative step. A parameter at the bound the
    /// step pushes it to is left out; projection onto the bounds, and μ_s ≥ μ_c.
    fn identify_on_mean(&mut self, g: [f64; 2], g_w: f64) {
        let p = &self.p;
        let up = self.e_mean > 0.0;
        let free = |x: f64, lo: f64, hi: f64| if up { x < hi } else { x > lo };
        // Scaled so that the bit's share of the step against the wall's is its torque's, as a
        // common relative step would give: Σ g_i·v_i = B.
        let b_now = g[0] * self.bit[0] + g[1] * self.bit[1];
        let dir = match p.bit.law {
            IdentLaw::Paper => {
                let shift = b_now / (g[0] + g[1]);
                [shift, shift]
            }
            IdentLaw::DepthOfCut => self.bit,
        };
        let mut v = [0.0; 2];
        for (i, v) in v.iter_mut().enumerate() {
            if p.bit.on_mean(i) && free(self.bit[i], p.bit.min[i], p.bit.max[i]) {
                *v = dir[i];
            }
        }
        let bit = g[0] * v[0] + g[1] * v[1];
        let wall = if free(self.wall_scale, p.wall_scale_min, p.wall_scale_max) {
            g_w * self.wall_scale
        } else {
            0.0
        };
        let den = bit * bit + wall * wall;
        // (NaN or too small: no step)
        if den.partial_cmp(&(TORQUE_REF_FLOOR_NM * TORQUE_REF_FLOOR_NM))
            != Some(core::cmp::Ordering::Greater)
        {
            return;
        }
        let a = p.k_mu * self.e_mean / den;
        for i in 0..2 {
            self.bit[i] = (self.bit[i] + a * bit * v[i]).clamp(p.bit.min[i], p.bit.max[i]);
        }
        self.wall_scale =
            (self.wall_scale * (1.0 + a * wall)).clamp(p.wall_scale_min, p.wall_scale_max);
        if p.bit.law == IdentLaw::Paper {
            self.bit[1] = self.bit[1].max(self.bit[0]);
        }
    }

    /// The break-away identification of μ_s (paper law; module head): decaying peaks of the
    /// noise-filtered measured and twin surface torque; while the measured torque swings more
    /// than the threshold above its mean (stick–slip: the peaks are break-outs), μ_s moves by
    /// the peak innovation less the mean innovation (which μ_c explains), normalised by
    /// ∂T_s/∂μ_s = W·R.
    fn identify_on_peaks(&mut self, measured: f64, twin: f64, breakout: f64) {
        let p = &self.p;
        if !(p.bit.peak_identified() && measured.is_finite() && twin.is_finite()) {
            return;
        }
        if self.peak_samples == 0 {
            (self.lp_meas, self.lp_twin, self.mean_meas) = (measured, twin, measured);
            (self.peak_meas, self.peak_twin) = (measured, twin);
        }
        self.peak_samples = self.peak_samples.saturating_add(1);
        self.lp_meas += p.a_peak * (measured - self.lp_meas);
        self.lp_twin += p.a_peak * (twin - self.lp_twin);
        self.mean_meas += p.a_win * (measured - self.mean_meas);
        let decay = |peak: f64, x: f64| x.max(peak - p.a_win * (peak - x));
        self.peak_meas = decay(self.peak_meas, self.lp_meas);
        self.peak_twin = decay(self.peak_twin, self.lp_twin);
        // Observable: a swing above the mean (stick–slip), the detectors filled (τ_w), a real
        // break-out torque. (A step D of the torque level looks like a swing for ≈ τ_w: it moves
        // μ_s by at most ≈ (τ_w/τ_μ)·D/(W·R), 0.014 for 2 kN·m on the paper bit.)
        if !(self.peak_meas - self.mean_meas > p.bit.swing_nm
            && self.peak_samples > p.reach.dwell_steps
            && breakout > TORQUE_REF_FLOOR_NM)
        {
            return;
        }
        let e_b = (self.peak_meas - self.peak_twin) - self.e_mean;
        if !e_b.is_finite() {
            return;
        }
        self.e_break = e_b;
        self.bit[1] = (self.bit[1] + p.k_mu * e_b / breakout)
            .clamp(p.bit.min[1], p.bit.max[1])
            .max(self.bit[0]);
    }

    /// Forget the injection state (after a state recovery); the adapted parameters are kept
    /// (they are bounded).
    pub fn reset_injection(&mut self) {
        self.delta = 0.0;
        self.reset_bookkeeping();
    }

    /// The twin's string was re-meshed to a new length (issue 14 item 3, `twin/remesh.rs`), its
    /// buoyed weight G_b changed by `d_weight_n` (N): what was learned is carried across — the
    /// friction scales s, s_w and the WOB offset ΔW stay as they are. ΔW is read as
    /// G_b − H̄ − W_set, so the hook-load low-pass H̄ is shifted by the weight change (the
    /// longer string hangs heavier by as much) and the offset reads the same; the injection
    /// restarts, as after a state recovery (the twin restarts from a static state). A
    /// non-finite `d_weight_n` shifts nothing.
    pub fn carry_across_remesh(&mut self, d_weight_n: f64) {
        if let Some((h1, h2)) = self.hook_lp
            && d_weight_n.is_finite()
        {
            self.hook_lp = Some((h1 + d_weight_n, h2 + d_weight_n));
        }
        self.reset_injection();
    }

    /// ψ = ψ_hp = 0: the restore starts from no angle error.
    fn reset_bookkeeping(&mut self) {
        self.psi = 0.0;
        self.psi_x = 0.0;
        self.e_mean0 = self.e_mean;
    }

    /// Write the estimator fields of an estimate.
    pub fn fill(&self, est: &mut Estimate) {
        est.torque_innovation_nm = self.e;
        est.torque_innovation_rms_nm = self.innovation_rms();
        est.hook_load_innovation_n = self.e_hook;
        est.speed_correction_rad_s = self.delta;
        est.friction_scale = self.torque_ratio;
        est.breakout_innovation_nm = self.e_break;
        est.wob_offset_n = self.wob_offset;
        est.estimator = self.flags;
        if self.reach.backed_off() {
            est.health.0 |= Health::ESTIMATOR_OPEN_LOOP;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper law's sensitivities with W·R = 23.1 kN·m and e^(−γΩ) = 0.1: the configured
    /// μ_c = 0.02, μ_s = 0.08 give 600 N·m.
    const WR: f64 = 600.0 / 0.026;
    fn sense() -> BitSense {
        BitSense {
            mean: [0.9 * WR, 0.1 * WR],
            breakout: WR,
        }
    }

    fn params_with(cfg: &EstimatorConfig, dt: f64) -> Params {
        let bit = BitParams::new(cfg, IdentLaw::Paper, [0.02, 0.08]);
        Params::new(cfg, bit, 1.273e6, 0.1262, dt)
    }

    fn params(dt: f64) -> Params {
        params_with(&EstimatorConfig::default(), dt)
    }

    /// The estimator before issue 15 item 4: one friction scale on μ_c and μ_s.
    fn shared_params(dt: f64) -> Params {
        params_with(
            &EstimatorConfig {
                identify_bit_law: false,
                ..Default::default()
            },
            dt,
        )
    }

    /// The matched impedance of the paper's drill pipe is ≈ 401 N·m·s/rad.
    #[test]
    fn pipe_impedance() {
        let p = params(1e-3);
        assert!((p.impedance - 400.8).abs() < 1.0, "{}", p.impedance);
    }

    /// A constant innovation against a twin that does not respond, with the out-of-reach
    /// supervisor off: δ saturates at δ_max, the friction scale and the WOB offset stay inside
    /// their bounds (projection), and nothing diverges on garbage input.
    #[test]
    fn bounded_on_persistent_and_bad_innovations() {
        let cfg = EstimatorConfig {
            reach_margin_knm: 0.0,
            identify_bit_law: false,
            ..Default::default()
        };
        let p = params_with(&cfg, 1e-3);
        let mut o = Estimator::new(p);
        for k in 0..200_000 {
            let t = if k % 7 == 0 { f64::NAN } else { 25e3 };
            o.update(Some(t), Some(-1e9), 0.0, 0.0, 0.0, sense(), 140e3, 0.0);
            assert!(o.speed_correction().abs() <= p.max_delta + 1e-12);
        }
        assert_eq!(o.friction_scale(), p.scale_max);
        assert!(!o.reach().out());
        // the hook innovation −1e9 N is implausible (gated): no WOB adaptation
        assert_eq!(o.wob_offset(), 0.0);
        for _ in 0..100_000 {
            o.update(None, Some(1.0e6), 0.0, 1.0e6, 1.5e6, sense(), 140e3, 0.0);
        }
        // G_b − H − W_set = 360 kN: clamped to the bound
        assert_eq!(o.wob_offset(), p.max_wob);
        // torque unused: δ relaxes to 0
        assert!(
            o.speed_correction().abs() < 1e-9,
            "{}",
            o.speed_correction()
        );
    }

    /// The same 25 kN·m innovation with the supervisor on (the default): out of reach within a
    /// second (reason: torque above the model), the friction scale is not pinned at its bound
    /// but back at the configured value, and once the mean has settled the speed correction
    /// is small (the injection is back, mean-free), still flagged.
    #[test]
    fn out_of_reach_holds_the_adaptation() {
        let p = params(1e-3);
        let mut o = Estimator::new(p);
        let mut trip = None;
        let mut last = o.speed_correction();
        for k in 0..200_000 {
            o.update(Some(25e3), None, 0.0, 0.0, 0.0, sense(), 140e3, 0.0);
            if o.reach().out() && trip.is_none() {
                trip = Some(k);
            }
            assert!(o.speed_correction().abs() <= p.max_delta + 1e-12);
            // no step in the twin's top speed: the back-off goes through the injection lag
            let d = o.speed_correction();
            assert!(
                (d - last).abs() <= 2.0 * p.a_inj * p.max_delta + 1e-12,
                "step {k}"
            );
            last = d;
            assert!(
                o.friction_scale() <= 1.01,
                "{k}: {} {:?} out {}",
                o.friction_scale(),
                o.bit_params(),
                o.reach().out()
            );
        }
        assert!(trip.unwrap() < 1000, "{trip:?}");
        let mut e = Estimate::default();
        o.fill(&mut e);
        assert_ne!(e.estimator & EstimatorFlags::OUT_OF_REACH, 0);
        assert_eq!(
            o.reach().reason(),
            super::super::reach::ReachReason::TORQUE_ABOVE_MODEL
        );
        assert!(
            (o.friction_scale() - 1.0).abs() < 1e-3,
            "{}",
            o.friction_scale()
        );
        assert!(o.reach().weight() > 0.999, "{}", o.reach().weight());
        assert!(
            o.speed_correction().abs() < 0.05 * p.max_delta,
            "{}",
            o.speed_correction()
        );
    }

    /// The WOB offset follows the low-passed hook load with its configured time constant
    /// whatever Δt is: two stages of τ_W/2 leave (1 + 2)·e⁻² of a step after τ_W.
    #[test]
    fn wob_offset_converges_independently_of_dt() {
        for dt in [1e-4, 1e-3] {
            let p = params(dt);
            let mut o = Estimator::new(p);
            let (g_b, w_set) = (1.5e6, 140e3);
            let h_before = g_b - w_set;
            for _ in 0..10 {
                o.update(
                    None,
                    Some(h_before),
                    0.0,
                    h_before,
                    g_b,
                    sense(),
                    w_set,
                    0.0,
                );
            }
            assert!(o.wob_offset().abs() < 1e-6);
            let w_true = w_set + 10e3;
            let steps = (10.0 / dt).round() as usize; // τ_W = 10 s
            for _ in 0..steps {
                let w_twin = w_set + o.wob_offset();
                o.update(
                    None,
                    Some(g_b - w_true),
                    0.0,
                    g_b - w_twin,
                    g_b,
                    sense(),
                    w_set,
                    0.0,
                );
            }
            let rel = (10e3 - o.wob_offset()) / 10e3;
            assert!((rel - 3.0 * (-2.0f64).exp()).abs() < 2e-3, "dt {dt}: {rel}");
        }
    }

    /// A persistent mean torque innovation (a parameter error the twin cannot follow) is not
    /// injected: after the windows have settled the top-speed correction is a small fraction of
    /// e/Z (open-loop mean speed), while a fluctuating innovation at the stick–slip frequency
    /// still is (≈ its e/Z amplitude).
    #[test]
    fn mean_innovation_is_not_injected_fluctuation_is() {
        let dt = 1e-3;
        let p = params(dt);
        let mut o = Estimator::new(p);
        let e0 = 400.0; // e/Z ≈ 1 rad/s
        let mut worst_late = 0.0f64;
        for k in 0..(120.0 / dt) as usize {
            o.update(Some(e0), None, 0.0, 0.0, 0.0, sense(), 140e3, 0.0);
            if k as f64 * dt > 90.0 {
                worst_late = worst_late.max(o.speed_correction().abs());
            }
        }
        assert!(worst_late < 0.05 * e0 / p.impedance, "{worst_late}");
        // a 0.1 Hz fluctuation on top of the mean: passed with ≈ its amplitude
        let mut peak = 0.0f64;
        for k in 0..(60.0 / dt) as usize {
            let t = k as f64 * dt;
            let e = e0 + 200.0 * libm::sin(2.0 * core::f64::consts::PI * 0.1 * t);
            o.update(Some(e), None, 0.0, 0.0, 0.0, sense(), 140e3, 0.0);
            if t > 30.0 {
                peak = peak.max(o.speed_correction().abs());
            }
        }
        let amp = 200.0 / p.impedance;
        assert!(peak > 0.8 * amp && peak < 1.3 * amp, "{peak} vs {amp}");
    }

    /// The mean torque innovation is shared between the bit and the wall friction scale by
    /// their part of the twin's torque: no wall torque, only the bit scale moves; a wall torque
    /// equal to the bit's reference torque, both move by the same amount; the mean torque
    /// correction s·T_ref + s_w·T_w is the same.
    #[test]
    fn friction_adaptation_is_shared_with_the_wall() {
        let p = shared_params(1e-3);
        let (t_ref, e) = (600.0, 60.0);
        let mut bit_only = Estimator::new(p);
        let mut shared = Estimator::new(p);
        // the twin's wall torque settles in its low-pass first (no torque channel: frozen)
        for _ in 0..200_000 {
            shared.update(None, None, 0.0, 0.0, 0.0, sense(), 140e3, t_ref);
        }
        assert_eq!(shared.friction_scale(), 1.0);
        for _ in 0..20_000 {
            bit_only.update(Some(e), None, 0.0, 0.0, 0.0, sense(), 140e3, 0.0);
            shared.update(Some(e), None, 0.0, 0.0, 0.0, sense(), 140e3, t_ref);
        }
        assert_eq!(bit_only.wall_friction_scale(), 1.0);
        let (db, dw) = (
            shared.friction_scale() - 1.0,
            shared.wall_friction_scale() - 1.0,
        );
        // r = T_w / (s_w T_ref) falls from 1 to 1/s_w as s_w grows: dw lags db by at most db·dw
        assert!(db > 0.0 && dw > 0.0 && db - dw <= db * dw, "{db} {dw}");
        let d_bit_only = bit_only.friction_scale() - 1.0;
        let torque_shared = (db + dw) * t_ref;
        assert!(
            (torque_shared - d_bit_only * t_ref).abs() < 0.05 * d_bit_only * t_ref,
            "{torque_shared} vs {}",
            d_bit_only * t_ref
        );
    }

    #[test]
    fn disabled_does_nothing() {
        let cfg = EstimatorConfig {
            enabled: false,
            ..Default::default()
        };
        let mut o = Estimator::new(params_with(&cfg, 1e-3));
        o.update(Some(1e3), Some(1e3), 0.0, 0.0, 0.0, sense(), 1e3, 0.0);
        assert_eq!(o.speed_correction(), 0.0);
        assert_eq!(o.friction_scale(), 1.0);
        let mut e = Estimate::default();
        o.fill(&mut e);
        assert_eq!(e.estimator, 0);
    }
}
