//! The depth-of-cut bit–rock law (Richard, Germay & Detournay 2007, J. Sound Vib. 305; Germay
//! et al. 2009; issue 15 item 1; PHYSICS-REVIEW §A2, §C4, §C5) in the twin's implicit Newmark
//! form, and its bottom-hole profile: a fixed-size ring buffer of past bit axial positions
//! indexed by bit angle.
//!
//! n blades on a bit of radius a; depth of cut per blade d_n, per revolution d = n·d_n:
//!
//! ```text
//!   W = W_c + W_f,   W_c = a·ζ·ε·d        (cutting)     W_f ∈ [0, a·σ·ℓ]   (wear-flat contact)
//!   T = T_c + T_f,   T_c = ½·a²·ε·d                     T_f = ½·μγ·a·W_f
//! ```
//!
//! **Set-valued, solved exactly** (not regularised): each part is a maximal monotone graph in
//! the step's unknown, so the bit's row `k̂ x + F(x) ∋ b` of the Newmark-effective system has one
//! solution, found in closed form by locating the branch — no iteration, no velocity band, no
//! creep, and an exact stick (the implicit step needs no tangent of a discontinuous law, and a
//! regularised law would either creep through the stick or need a stiff tangent that Gauss–Seidel
//! converges slowly on). Contact conditions [A]:
//! * axial: no force while the bit is above the surface the previous blade left (d < 0: bit off
//!   bottom); in contact, W_f = a·σ·ℓ while the bit moves down (absolute axial speed > 0), 0 while
//!   it moves up, anything in between at rest; touching (d = 0 exactly) the wear flats carry up
//!   to a·σ·ℓ;
//! * torsion: the cutting torque resists forward rotation only (0 backward: a PDC cutter does
//!   not cut in reverse), the frictional torque both ways; at rest the torque is anything in
//!   [−T_f, T_c + T_f]. So breaking loose forward needs T_c + T_f, backward only T_f.
//!
//! The estimator identifies the two torque parameters online (docs/estimation.md
//! "Identification"): the specific energy of the cutting *torque* ε_T (`torque_energy`;
//! T_c = ½·a²·ε_T·d, the weight side W_c = a·ζ·ε·d keeps the configured ε, so the depth of cut
//! at a given weight and the law's ROP are unchanged: an ε_T ≠ ε is a ratio T_c/W_c = a·ε_T/(2ζε)
//! other than the configured one) and μγ. It corrects the torque at a given weight, not the
//! weight.
//!
//! **Depth of cut** from the bit's axial and angular motion over one blade passage, through the
//! bottom-hole profile [`Profile`]: M bins over one blade sector 2π/n (the bottom is n-fold
//! symmetric), bin k at sector angle k·2π/(nM), each holding the axial position (absolute, + down)
//! the rock was last cut to there. Looking ahead of the blade gives the surface the previous
//! blade left; d_n = u_bit − s(θ_bit). At the end of a step in which the bit turned forward from
//! θ₀ to θ₁ and moved from u₀ to u₁, every bin centre passed is cut to the bit position there
//! (linear in angle between the step's ends), never raised (the rock does not heal: a bit that
//! bounced off bottom leaves the surface as it was). Indexing by angle, not by time, makes the
//! delay exact through rpm changes, stick (no angle passes, nothing is cut, the delay simply
//! waits) and backward rotation (nothing is cut; a blade turning back sees the rock it cut
//! itself, forward again it re-cuts only what lies below that). In steady drilling at ROP V and
//! bit speed Ω the bin ahead was cut one blade passage t_n = 2π/(nΩ) ago, so d_n = V·t_n =
//! 2π·V/(n·Ω) exactly (for positions linear in time; the profile's linear interpolation in angle
//! is exact then). Bounded work: at most M bins per step (a whole sector), M = [`PROFILE_BINS`].
//!
//! Coupling within the step: the axial solve needs s at the end-of-step angle, which the
//! torsional solve gives afterwards. The lookup uses the angle predicted from the step's start,
//! θ₀ + ω₀Δt + ½α₀Δt² (exact at constant speed); the profile ahead of the blade is the previous
//! blade's helix, of slope d_n per sector, so a prediction error δθ changes d_n by d_n·δθ·n/2π
//! (≈ 10⁻⁴ of d_n for a 1 ms step across a stick–slip speed jump). Bins the blade itself cut in
//! earlier steps are not mixed into the interpolation ahead of it.

use crate::loads::bit::{History, TorsionResult};
use crate::newmark::Newmark;

/// Bins of the bottom-hole profile per blade sector (M). At 300 rpm and Δt = 1 ms a 5-blade
/// bit sweeps 6.4 bins per step; 256 bins resolve the sector to 4.9 mrad.
pub const PROFILE_BINS: usize = 256;

/// The depth-of-cut law's parameters in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthOfCut {
    /// Number of blades n (as a float: it only multiplies).
    pub blades: f64,
    /// Bit radius a, m.
    pub radius: f64,
    /// Intrinsic specific energy ε, Pa.
    pub epsilon: f64,
    /// ζ.
    pub zeta: f64,
    /// Largest wear-flat contact force a·σ·ℓ, N.
    pub contact_max: f64,
    /// μγ.
    pub mu_gamma: f64,
    /// Specific energy of the cutting torque ε_T, Pa (T_c = ½·a²·ε_T·d): ε as configured,
    /// identified online by the estimator (the weight side keeps ε).
    pub torque_energy: f64,
}

/// The bit's axial solve under the depth-of-cut law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxialCut {
    /// Solved bit displacement (the twin's frame), m.
    pub u: f64,
    /// Bit force W = W_c + W_f, N (0 off bottom).
    pub force: f64,
    /// Wear-flat contact force W_f, N.
    pub contact: f64,
    /// Depth of cut per blade d_n ≥ 0, m.
    pub depth: f64,
}

impl DepthOfCut {
    /// Axial cutting stiffness per blade depth, ∂W_c/∂d_n = n·a·ζ·ε (N/m).
    #[inline]
    pub fn cutting_stiffness(&self) -> f64 {
        self.blades * self.radius * self.zeta * self.epsilon
    }

    /// Cutting torque per blade depth, ∂T_c/∂d_n = ½·n·a²·ε_T (N·m/m).
    #[inline]
    pub fn cutting_torque_rate(&self) -> f64 {
        0.5 * self.blades * self.radius * self.radius * self.torque_energy
    }

    /// Cutting weight W_c at depth of cut per blade `d_n` (negative depth cuts nothing), N.
    #[inline]
    pub fn cutting_weight(&self, d_n: f64) -> f64 {
        self.cutting_stiffness() * d_n.max(0.0)
    }

    /// Torque resisting forward rotation, T_c + T_f, N·m.
    #[inline]
    pub fn forward_torque(&self, d_n: f64, w_f: f64) -> f64 {
        self.cutting_torque_rate() * d_n.max(0.0) + self.friction_torque(w_f)
    }

    /// Torque resisting backward rotation (its magnitude), T_f, N·m.
    #[inline]
    pub fn backward_torque(&self, w_f: f64) -> f64 {
        self.friction_torque(w_f)
    }

    /// Frictional torque ½·μγ·a·W_f of a contact force `w_f`, N·m.
    #[inline]
    pub fn friction_torque(&self, w_f: f64) -> f64 {
        0.5 * self.mu_gamma * self.radius * w_f.max(0.0)
    }

    /// Steady drilling at ROP `rop_m_s` and bit speed `omega` > 0 with the wear flats carrying
    /// their full force: (d_n, W, T) with d_n = 2π·ROP/(n·Ω).
    pub fn steady(&self, rop_m_s: f64, omega: f64) -> (f64, f64, f64) {
        let d_n = 2.0 * core::f64::consts::PI * rop_m_s / (self.blades * omega);
        let w_f = self.contact_max;
        (
            d_n,
            self.cutting_weight(d_n) + w_f,
            self.forward_torque(d_n, w_f),
        )
    }

    /// The static split of a bit force `w` (≥ 0) on a rotating bit: the wear flats take up to
    /// a·σ·ℓ, cutting the rest. Returns (d_n, W_f, forward torque).
    pub fn at_weight(&self, w: f64) -> (f64, f64, f64) {
        let w = w.max(0.0);
        let w_f = w.min(self.contact_max);
        let d_n = (w - w_f) / self.cutting_stiffness();
        (d_n, w_f, self.forward_torque(d_n, w_f))
    }
}

/// Solve the bit's axial row `k̂ u + W(u) ∋ b` exactly. `surface` is the rock surface ahead of
/// the blade in the frame of `u` (d_n = u − surface), `frame_v` the frame's absolute speed (the
/// top's feed speed: the bit's absolute axial speed is the Newmark velocity plus it).
pub fn solve_axial(
    law: &DepthOfCut,
    nm: &Newmark,
    khat: f64,
    b: f64,
    h: History,
    surface: f64,
    frame_v: f64,
) -> AxialCut {
    let free = b / khat;
    if free < surface {
        // Above the surface ahead: off bottom.
        return AxialCut {
            u: free,
            force: 0.0,
            contact: 0.0,
            depth: 0.0,
        };
    }
    let kc = law.cutting_stiffness();
    let wfm = law.contact_max;
    let kk = khat + kc;
    // Where the bit is at rest (absolute axial speed 0).
    let rest = nm.displacement_for_velocity(-frame_v, h.u, h.v, h.a);
    let cut = |u: f64, w_f: f64| AxialCut {
        u,
        force: kc * (u - surface) + w_f,
        contact: w_f,
        depth: u - surface,
    };
    if rest <= surface {
        // Every position in the rock moves the bit down: the wear flats carry a·σ·ℓ.
        let u = (b + kc * surface - wfm) / kk;
        if u > surface {
            return cut(u, wfm);
        }
        // Touching: the wear flats carry what the string pushes, b − k̂·s ∈ [0, a·σ·ℓ].
        let w = (b - khat * surface).clamp(0.0, wfm);
        return AxialCut {
            u: surface,
            force: w,
            contact: w,
            depth: 0.0,
        };
    }
    // Between the surface and the rest position the bit moves up (no wear-flat force), below
    // the rest position down (a·σ·ℓ), at rest anything between.
    let up = (b + kc * surface) / kk;
    if up < rest {
        return cut(up, 0.0);
    }
    let down = (b + kc * surface - wfm) / kk;
    if down > rest {
        return cut(down, wfm);
    }
    let w_f = (b - khat * rest - kc * (rest - surface)).clamp(0.0, wfm);
    cut(rest, w_f)
}

/// Solve the bit's torsional row `k̂ φ + T(ω(φ)) ∋ b` exactly at depth of cut `d_n` and contact
/// force `w_f` (the axial solve of the same iterate): forward T_c + T_f, backward −T_f, stuck
/// anything between. `omega_top` is the top speed (the bit's absolute speed is Ω + φ̇).
#[allow(clippy::too_many_arguments)]
pub fn solve_torsion(
    law: &DepthOfCut,
    nm: &Newmark,
    khat: f64,
    b: f64,
    h: History,
    omega_top: f64,
    d_n: f64,
    w_f: f64,
) -> TorsionResult {
    let phi_star = nm.displacement_for_velocity(-omega_top, h.u, h.v, h.a);
    let t_req = b - khat * phi_star;
    let fwd = law.forward_torque(d_n, w_f);
    let bwd = -law.backward_torque(w_f);
    if t_req > fwd {
        return TorsionResult {
            phi: (b - fwd) / khat,
            torque: fwd,
            stuck: false,
        };
    }
    if t_req < bwd {
        return TorsionResult {
            phi: (b - bwd) / khat,
            torque: bwd,
            stuck: false,
        };
    }
    TorsionResult {
        phi: phi_star,
        torque: t_req,
        stuck: true,
    }
}

/// The bottom-hole profile under one blade sector: the ring buffer of past bit positions indexed
/// by bit angle (module head). The blade's place in the sector is kept as a bin coordinate
/// `pos` ∈ [0, M) (bin k's centre is at k), so no angle grows without bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    bins: [f64; PROFILE_BINS],
    /// The blade's place in the sector, in bins, [0, M).
    pos: f64,
    /// Bins per radian, M·n/2π.
    per_rad: f64,
    /// Sum of the bins (the hole depth is their mean), re-summed when the blade wraps.
    sum: f64,
}

impl Profile {
    /// A profile for `blades` blades (≥ 1), flat at 0.
    pub fn new(blades: f64) -> Self {
        Self {
            bins: [0.0; PROFILE_BINS],
            pos: 0.0,
            per_rad: PROFILE_BINS as f64 * blades.max(1.0) / (2.0 * core::f64::consts::PI),
            sum: 0.0,
        }
    }

    /// Reset to the bottom of steady drilling at depth of cut per blade `d_n` below a bit at
    /// `u_bit` (absolute): the surface one bin ahead of the blade is d_n above the bit, rising
    /// linearly to the bit position one sector ahead (the previous blade's helix). `d_n = 0`
    /// gives a flat bottom at the bit.
    pub fn reset(&mut self, u_bit: f64, d_n: f64) {
        let m = PROFILE_BINS as f64;
        let base = libm::floor(self.pos) as usize % PROFILE_BINS;
        for j in 0..PROFILE_BINS {
            // Bin base + j lies j − frac(pos) ahead of the blade (j = 0: at or behind it).
            let ahead = (j as f64 - (self.pos - libm::floor(self.pos))).max(0.0);
            let ahead = if j == 0 { m } else { ahead };
            self.bins[(base + j) % PROFILE_BINS] = u_bit - d_n * (1.0 - ahead / m);
        }
        self.resum();
    }

    /// The hole depth: the profile's mean axial position (absolute, + down), m.
    #[inline]
    pub fn hole_depth(&self) -> f64 {
        self.sum / PROFILE_BINS as f64
    }

    /// The surface ahead of the blade after it turns by `dtheta` rad from where it stands (|dθ|
    /// below a sector), linear between bins; with dθ > 0 a lower bin at or behind the blade's
    /// place (cut by this blade already) is not used: the two bins ahead are extrapolated back.
    #[inline]
    pub fn surface_ahead(&self, dtheta: f64) -> f64 {
        let m = PROFILE_BINS as f64;
        let dx = (dtheta * self.per_rad).max(-(m - 1.0)).min(m - 1.0);
        let x = wrap_bins(self.pos + dx);
        let x0 = libm::floor(x);
        let i0 = (x0 as usize).min(PROFILE_BINS - 1);
        let i1 = (i0 + 1) % PROFILE_BINS;
        let w = x - x0;
        if dx > 0.0 && w >= dx {
            // Bin i0 lies at or behind the blade's place: this blade cut it. Extrapolate back
            // from the two bins ahead, which the previous blade left (exact on its helix).
            let i2 = (i1 + 1) % PROFILE_BINS;
            return self.bins[i1] + (w - 1.0) * (self.bins[i2] - self.bins[i1]);
        }
        self.bins[i0] + w * (self.bins[i1] - self.bins[i0])
    }

    /// The blade turned by `dtheta` rad while the bit moved from `u0` to `u1` (absolute): cut
    /// every bin centre passed forward to the bit position there (never raise one), and move
    /// the blade. At most one sector is cut per call.
    pub fn sweep(&mut self, dtheta: f64, u0: f64, u1: f64) {
        let m = PROFILE_BINS as f64;
        let dx = dtheta * self.per_rad;
        if !dx.is_finite() {
            return;
        }
        if dx > 0.0 {
            let span = dx.min(m);
            // First bin centre strictly ahead of the blade.
            let first = libm::floor(self.pos) + 1.0;
            let mut k = first as usize;
            let mut off = first - self.pos;
            let mut n = 0;
            while off <= span && n < PROFILE_BINS {
                let u = u0 + (u1 - u0) * (off / dx);
                let i = k % PROFILE_BINS;
                let old = self.bins[i];
                if u > old {
                    self.bins[i] = u;
                    self.sum += u - old;
                }
                k += 1;
                off += 1.0;
                n += 1;
            }
        }
        let before = self.pos;
        self.pos = wrap_bins(self.pos + dx.max(-m).min(m));
        if dx > 0.0 && self.pos < before {
            // Wrapped: re-sum so that rounding in the running sum cannot accumulate.
            self.resum();
        }
    }

    /// The blade's place in the sector, in bins [0, M).
    pub fn position_bins(&self) -> f64 {
        self.pos
    }

    fn resum(&mut self) {
        self.sum = self.bins.iter().sum();
    }
}

/// Wrap a bin coordinate into [0, M).
#[inline]
fn wrap_bins(x: f64) -> f64 {
    let m = PROFILE_BINS as f64;
    let y = x - libm::floor(x / m) * m;
    if (0.0..m).contains(&y) { y } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    /// The PDC-like default on the paper's bit (shared `DepthOfCut::default`).
    fn pdc() -> DepthOfCut {
        DepthOfCut {
            blades: 5.0,
            radius: 0.1667,
            epsilon: 100e6,
            zeta: 0.8,
            contact_max: 0.1667 * 0.66e6,
            mu_gamma: 0.5,
            torque_energy: 100e6,
        }
    }

    /// Steady drilling: d_n = 2π·ROP/(n·Ω); W and T linear in d with the intercepts a·σ·ℓ and
    /// ½μγa²σℓ and the slopes n·aζε, ½n·a²ε; T/W slope a/(2ζ); the frictional part bounded by
    /// μγ·a·W/2; the realistic magnitude 4–8 kN·m at 140 kN.
    #[test]
    fn steady_law_matches_the_closed_forms() {
        let l = pdc();
        let (w0, t0) = (l.contact_max, l.friction_torque(l.contact_max));
        assert!((w0 - 0.1667 * 0.66e6).abs() < 1e-6);
        assert!((t0 - 0.5 * 0.5 * 0.1667 * 0.1667 * 0.66e6).abs() < 1e-6);
        let mut prev: Option<(f64, f64)> = None;
        for omega in [3.0, 12.566, 30.0] {
            for rop_m_h in [2.0, 16.0, 40.0] {
                let v = rop_m_h / 3600.0;
                let (d_n, w, t) = l.steady(v, omega);
                assert!((d_n - 2.0 * PI * v / (5.0 * omega)).abs() <= 1e-18);
                let wc = 5.0 * 0.1667 * 0.8 * 100e6 * d_n;
                let tc = 0.5 * 5.0 * 0.1667 * 0.1667 * 100e6 * d_n;
                assert!((w - (w0 + wc)).abs() <= 1e-9 * w);
                assert!((t - (t0 + tc)).abs() <= 1e-9 * t);
                if let Some((w1, t1)) = prev
                    && (w - w1).abs() > 1.0
                {
                    assert!(((t - t1) / (w - w1) - 0.1667 / 1.6).abs() < 1e-9);
                }
                prev = Some((w, t));
                // The frictional part never exceeds ½μγ·a·W (it is ½μγ·a·W_f, W_f ≤ W).
                assert!(l.friction_torque(l.contact_max) <= 0.5 * 0.5 * 0.1667 * w);
            }
        }
        let (d_n, w_f, t) = l.at_weight(140e3);
        assert_eq!(w_f, l.contact_max);
        assert!((l.cutting_weight(d_n) + w_f - 140e3).abs() < 1e-6);
        assert!((4e3..=8e3).contains(&t), "{t}");
        // 2.25 mm/rev: ROP = n d_n Ω / 2π = 16 m/h at 120 rpm.
        let rop_m_h = 5.0 * d_n * 12.566 / (2.0 * PI) * 3600.0;
        assert!((rop_m_h - 16.2).abs() < 0.3, "{rop_m_h}");
        // Below a·σ·ℓ nothing is cut.
        assert_eq!(l.at_weight(50e3).0, 0.0);
        assert_eq!(l.at_weight(50e3).1, 50e3);
    }

    /// The axial solve satisfies its row, and the wear-flat force follows the bit's axial
    /// motion: a·σ·ℓ moving down, 0 moving up, within [0, a·σ·ℓ] at rest; off bottom, no force.
    #[test]
    fn axial_solve_is_exact_on_every_branch() {
        let l = pdc();
        let nm = Newmark::new(1e-3, 0.5, 0.25);
        let khat = 2.0e8;
        let h = History {
            u: 1.0,
            v: 0.0,
            a: 0.0,
        };
        let rest = nm.displacement_for_velocity(0.0, h.u, h.v, h.a);
        for surface in [rest - 2e-3, rest - 1e-6, rest, rest + 1e-4] {
            for b in [
                -1e9,
                0.0,
                1.9e8,
                2.0e8,
                2.0e8 + 5e4,
                2.0e8 + 3e5,
                2.5e8,
                4e8,
            ] {
                let r = solve_axial(&l, &nm, khat, b, h, surface, 0.0);
                // the row: k̂ u + W = b
                assert!(
                    (khat * r.u + r.force - b).abs() <= 1e-6 * b.abs().max(1.0),
                    "s {surface} b {b}: {r:?}"
                );
                assert!(r.force >= 0.0 && r.contact >= 0.0 && r.contact <= l.contact_max);
                let v = nm.velocity(r.u, h.u, h.v, h.a);
                if r.u < surface {
                    assert_eq!(r.force, 0.0);
                } else {
                    let wc = l.cutting_weight(r.u - surface);
                    assert!((r.force - wc - r.contact).abs() <= 1e-6 * r.force.max(1.0));
                    if v > 1e-12 && r.u > surface {
                        assert_eq!(r.contact, l.contact_max, "moving down");
                    }
                    if v < -1e-12 {
                        assert_eq!(r.contact, 0.0, "moving up");
                    }
                }
            }
        }
    }

    /// Torsion: the cutting torque resists forward rotation only; stuck while the holding
    /// torque is within [−T_f, T_c + T_f]; the returned state satisfies its row.
    #[test]
    fn torsion_is_asymmetric_and_exact() {
        let l = pdc();
        let nm = Newmark::new(1e-3, 0.5, 0.25);
        let khat = 1e7;
        let h = History::default();
        let (d_n, w_f) = (4.5e-4, l.contact_max);
        let fwd = l.forward_torque(d_n, w_f);
        let bwd = l.backward_torque(w_f);
        assert!(fwd > bwd && bwd > 0.0);
        let phi_star = nm.displacement_for_velocity(0.0, h.u, h.v, h.a);
        for (t, stuck) in [
            (fwd * 0.99, true),
            (-bwd * 0.99, true),
            (0.0, true),
            (fwd * 1.01, false),
            (-bwd * 1.01, false),
            (-fwd * 0.9, false),
        ] {
            let b = khat * phi_star + t;
            let r = solve_torsion(&l, &nm, khat, b, h, 0.0, d_n, w_f);
            assert_eq!(r.stuck, stuck, "{t}: {r:?}");
            assert!((khat * r.phi + r.torque - b).abs() < 1e-6);
            let om = nm.velocity(r.phi, h.u, h.v, h.a);
            if !stuck {
                assert!(om * t > 0.0);
                assert_eq!(r.torque, if t > 0.0 { fwd } else { -bwd });
            } else {
                assert_eq!(r.torque, t);
            }
        }
        // The identified parameters: ε_T scales the cutting torque only (not the weight), μγ the
        // frictional torque only.
        let s = DepthOfCut {
            torque_energy: 1.5 * l.torque_energy,
            mu_gamma: 0.5 * l.mu_gamma,
            ..l
        };
        let t_c = l.cutting_torque_rate() * d_n;
        assert!((s.forward_torque(d_n, w_f) - (1.5 * t_c + 0.5 * bwd)).abs() < 1e-9);
        assert!((s.backward_torque(w_f) - 0.5 * bwd).abs() < 1e-9);
        assert_eq!(s.cutting_weight(d_n), l.cutting_weight(d_n));
    }

    /// Drive the profile with prescribed kinematics (ROP v, bit angle θ(t)) through a speed
    /// change, a stop and backward rotation, at two step sizes; the depth of cut looked up at
    /// the end-of-step angle is u(t) − u(t*) with θ(t*) = θ(t) − 2π/n (the blade passage
    /// before), exactly where that passage was forward and monotone.
    #[test]
    fn delay_is_exact_across_dt_rpm_stick_and_reverse() {
        let n = 5.0;
        let sector = 2.0 * PI / n;
        for dt in [1e-3, 3.7e-4] {
            let v = 5e-3; // m/s
            let omega = |t: f64| -> f64 {
                if t < 2.0 {
                    6.0
                } else if t < 3.0 {
                    20.0
                } else if t < 3.5 {
                    0.0
                } else if t < 3.7 {
                    -2.0
                } else {
                    9.0
                }
            };
            let mut p = Profile::new(n);
            p.reset(0.0, 0.0);
            let (mut t, mut theta) = (0.0f64, 0.0f64);
            // (θ, t) of every step end that reached new ground, for the exact delay.
            let mut hist = [(0.0f64, 0.0f64); 20_000];
            let mut nh = 1usize;
            let mut max_theta = 0.0f64;
            // Up to the largest angle reached before the last stop or backward step, bins may
            // have been cut twice (forward, back, forward again): not checked.
            let mut reversed_below = 0.0f64;
            let mut checked = 0;
            let bin = sector / PROFILE_BINS as f64;
            let mut kinks = [f64::NAN; 8];
            let mut nk = 0;
            let mut w_prev = omega(0.0);
            while t < 5.0 - 1e-12 {
                let w = omega(t + 0.5 * dt);
                if w != w_prev && nk < kinks.len() {
                    kinks[nk] = theta;
                    nk += 1;
                    w_prev = w;
                }
                let (t1, th1) = (t + dt, theta + w * dt);
                // The bit keeps moving down at v, turning or not.
                let (u, u1) = (v * t, v * t1);
                let d = u1 - p.surface_ahead(th1 - theta);
                let target = th1 - sector;
                if th1 > max_theta && target > 0.05 && target > reversed_below {
                    let k = hist[..nh].partition_point(|&(th, _)| th <= target);
                    if k > 0 && k < nh {
                        let (a, b) = (hist[k - 1], hist[k]);
                        let ts = a.1 + (target - a.0) / (b.0 - a.0) * (b.1 - a.1);
                        let exact = u1 - v * ts;
                        // Exact where u(θ) is linear over the bins used; within two bins of a
                        // speed change (a kink of u(θ)) the bins' linear interpolation is off
                        // by at most a bin width times the change of slope du/dθ = v/ω.
                        let near_kink = kinks.iter().any(|&k| (target - k).abs() < 2.0 * bin);
                        let tol = if near_kink {
                            bin * v * (1.0f64 / 6.0 - 1.0 / 20.0) * 2.0
                        } else {
                            1e-9 * exact.abs().max(1e-6)
                        };
                        assert!(
                            (d - exact).abs() <= tol,
                            "dt {dt} t {t1}: d {d} exact {exact}"
                        );
                        checked += 1;
                    }
                }
                p.sweep(th1 - theta, u, u1);
                if w <= 0.0 {
                    // Past a stop or a reversal, `hist` has a gap of one step's angle.
                    reversed_below = max_theta + 0.05;
                }
                if th1 > max_theta {
                    max_theta = th1;
                    if nh < hist.len() {
                        hist[nh] = (th1, t1);
                        nh += 1;
                    }
                }
                t = t1;
                theta = th1;
            }
            assert!(checked > 1000, "{checked}");
        }
    }

    /// A stop and backward rotation cut nothing; forward again the blade first passes the rock
    /// it cut itself (depth of cut = what it moved down since), and the hole depth is the
    /// profile's mean.
    #[test]
    fn stick_and_reverse_cut_nothing() {
        let mut p = Profile::new(4.0);
        p.reset(1.0, 1e-3);
        let before = p.clone();
        p.sweep(0.0, 1.0, 1.01);
        p.sweep(-0.3, 1.0, 1.02);
        assert_eq!(p.bins, before.bins);
        // Forward over the 0.3 rad it turned back: the surface there is its own last cut.
        let s = p.surface_ahead(0.1);
        assert!((1.0 - 1e-3..=1.0 + 1e-12).contains(&s), "{s}");
        // The mean of a steady profile is d_n/2 above the bit (to one bin).
        let mut q = Profile::new(5.0);
        q.reset(2.0, 1e-3);
        assert!((q.hole_depth() - (2.0 - 0.5e-3)).abs() < 1e-3 / PROFILE_BINS as f64 * 1.01);
        // A bounce (bit above the surface) does not raise the rock.
        let before = q.clone();
        q.sweep(0.2, 1.5, 1.5);
        assert_eq!(q.bins, before.bins);
        assert!((q.position_bins() - before.position_bins()).abs() > 1.0);
    }

    /// Bounded: a sweep of many sectors in one call cuts each bin at most once, and non-finite
    /// angles leave the profile unchanged.
    #[test]
    fn sweeps_are_bounded_and_safe() {
        let mut p = Profile::new(3.0);
        p.reset(0.0, 0.0);
        p.sweep(1e6, 0.0, 1.0);
        assert!(p.bins.iter().all(|&b| (0.0..=1.0).contains(&b)));
        assert!((0.0..PROFILE_BINS as f64).contains(&p.position_bins()));
        let before = p.clone();
        for x in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
            p.sweep(x, 0.0, 1.0);
            assert_eq!(p, before);
            let s = p.surface_ahead(x);
            let _ = s;
        }
    }
}
