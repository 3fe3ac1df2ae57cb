//! Bit–rock laws at the lower boundary, each solved exactly as a set-valued (maximal monotone)
//! law together with the incoming characteristic of the cell above the bit.
//!
//! At the bit node the torsional equation is `k·ω + T_bit(ω) ∋ a` (k = Z of the bit cell plus the
//! node's lumped drag, `a` the arriving invariant T + Zω), and the axial one
//! `k_a·v + W_bit(u, v) ∋ p`. The bit's and the BHA's inertia are in the cells above (the BHA is
//! sections, not a lumped inertia); the stick logic is exact: ω = 0 exactly when the torque the
//! string would need to hold the bit still is within the static range — no velocity band, no tanh.
//!
//! **Paper law** (MODEL.md §4, Navarro-López & Cortés 2007 form):
//! `T_bit = W·R·μ(ω)·sgn ω`, `μ(ω) = μ_c + (μ_s − μ_c)·e^{−γ|ω|}` while slipping,
//! `T_bit ∈ [−μ_s W R, μ_s W R]` while stuck. The slip equation `k ω + W R μ(ω) = a − …` is convex
//! and increasing in ω when `k > γ(μ_s − μ_c) W R` (checked at construction for the static W;
//! otherwise Newton from the upper bound still returns the largest root); Newton from the root of
//! the μ = μ_c line (an upper bound) converges monotonically.
//!
//! **Depth-of-cut law** (Richard, Germay & Detournay 2007, J. Sound Vib. 305:432–456; Germay et
//! al. 2009; not retrieved — the factor ½μγa of the frictional torque is confirmed in public code):
//! n blades on a bit of radius a, depth of cut per blade d_n, total d = n·d_n,
//!
//! ```text
//!   W = W_c + W_f,  W_c = a·ζ·ε·d   (cutting),     W_f ∈ [0, a·σ·ℓ]  (wear-flat contact)
//!   T = T_c + T_f,  T_c = ½·a²·ε·d,                T_f = ½·μ·γ·a·W_f
//! ```
//!
//! with the set-valued parts (my reading of the model's contact conditions [A]): W_f = aσℓ while
//! the bit moves down, 0 while it moves up, anywhere in [0, aσℓ] at rest; the cutting torque
//! resists forward rotation only (0 backward, [0, T_c] at rest), the frictional torque both ways.
//! The depth of cut comes from a bottom-hole profile indexed by the bit angle ([`Profile`]):
//! d_n = u_bit − s(θ_bit), where s(φ) is the surface the previous blade left at angle φ; a
//! forward sweep of the blade sets s to the bit position. In steady drilling at ROP V and speed
//! Ω this gives d_n = 2π·V/(n·Ω) exactly (the regenerative delay t_n = 2π/(nΩ) without a delay
//! equation, so it stays exact through rpm changes, stick and backward rotation).

use std::f64::consts::PI;

/// The paper's velocity-weakening law (MODEL.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLaw {
    /// Coulomb (dynamic) friction μ_c.
    pub mu_c: f64,
    /// Static friction μ_s.
    pub mu_s: f64,
    /// Decay γ, s/rad.
    pub gamma_s_rad: f64,
    /// Bit radius R_b, m.
    pub radius_m: f64,
}

/// A bit speed solved at the lower boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BitSolve {
    /// Bit speed, rad/s.
    pub(crate) omega: f64,
    /// Torque the rock applies, N·m (positive resisting forward rotation).
    pub(crate) torque: f64,
    /// Stuck (ω = 0 exactly).
    pub(crate) stuck: bool,
    /// Wall friction taken by the bit node (the part of the set-valued reaction beyond the bit).
    pub(crate) wall: f64,
}

impl PaperLaw {
    /// Slip torque at `w_n` and speed `omega`: W·R·μ(|ω|)·sgn ω, N·m.
    pub fn slip_torque(&self, w_n: f64, omega: f64) -> f64 {
        let mu = self.mu_c + (self.mu_s - self.mu_c) * (-self.gamma_s_rad * omega.abs()).exp();
        w_n * self.radius_m * mu * omega.signum()
    }

    /// Static torque T_s = μ_s W R, N·m.
    pub fn static_torque(&self, w_n: f64) -> f64 {
        self.mu_s * w_n * self.radius_m
    }

    /// Largest negative slope of the slip torque, γ(μ_s − μ_c)·W·R, N·m·s/rad.
    pub fn max_weakening(&self, w_n: f64) -> f64 {
        self.gamma_s_rad * (self.mu_s - self.mu_c).max(0.0) * w_n * self.radius_m
    }

    /// Solve `k·ω + wall·Sgn ω + T_bit(ω) ∋ a` (wall: the node's wall-friction capacity).
    pub(crate) fn solve(&self, a: f64, k: f64, wall: f64, w_n: f64) -> BitSolve {
        let w_n = w_n.max(0.0);
        let ts = self.static_torque(w_n);
        if a.abs() <= ts + wall {
            let torque = a.clamp(-ts, ts);
            return BitSolve {
                omega: 0.0,
                torque,
                stuck: true,
                wall: a - torque,
            };
        }
        let s = a.signum();
        let r = a.abs() - wall; // forward problem in |ω|: k x + W R μ(x) = r, x > 0
        let wr = w_n * self.radius_m;
        let dmu = (self.mu_s - self.mu_c).max(0.0);
        let mut x = ((r - wr * self.mu_c) / k).max(0.0);
        for _ in 0..30 {
            let e = (-self.gamma_s_rad * x).exp();
            let g = k * x + wr * (self.mu_c + dmu * e) - r;
            let dg = k - self.gamma_s_rad * wr * dmu * e;
            if dg <= 0.0 {
                break;
            }
            let step = g / dg;
            x -= step;
            if step.abs() <= 1e-13 * (1.0 + x.abs()) {
                break;
            }
        }
        let x = x.max(0.0);
        BitSolve {
            omega: s * x,
            torque: s * wr * (self.mu_c + dmu * (-self.gamma_s_rad * x).exp()),
            stuck: x == 0.0,
            wall: s * wall,
        }
    }
}

/// The Richard–Germay–Detournay depth-of-cut law's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgd {
    /// Number of blades n.
    pub blades: u32,
    /// Bit radius a, m.
    pub radius_m: f64,
    /// Intrinsic specific energy ε, Pa.
    pub epsilon_pa: f64,
    /// Ratio ζ of the normal to the tangential cutting force (W_c = ζ·ε·a·d).
    pub zeta: f64,
    /// Contact stress σ at the wear flats, Pa.
    pub sigma_pa: f64,
    /// Total wear-flat length ℓ (all blades), m.
    pub wearflat_m: f64,
    /// Friction coefficient μ at the wear flats.
    pub mu: f64,
    /// Bit constant γ (orientation and distribution of the contact forces).
    pub gamma: f64,
    /// Angular bins of the bottom-hole profile per blade sector.
    pub profile_bins: usize,
}

impl Rgd {
    /// A PDC-like default on a bit of radius `radius_m` [A]: 5 blades, ε = 100 MPa, ζ = 0.8,
    /// σℓ = 0.66 MN/m (66 MPa × 10 mm: a·σ·ℓ = 110 kN on the paper's 333 mm bit), μγ = 0.5.
    /// On the paper's bit at 140 kN this gives d ≈ 2.25 mm/rev (16 m/h at 120 rpm) and a bit
    /// torque ≈ 7.7 kN·m: inside the 4–8 kN·m of a real PDC (issue 15).
    pub fn pdc_default(radius_m: f64) -> Self {
        Self {
            blades: 5,
            radius_m,
            epsilon_pa: 100.0e6,
            zeta: 0.8,
            sigma_pa: 66.0e6,
            wearflat_m: 0.01,
            mu: 0.5,
            gamma: 1.0,
            profile_bins: 4096,
        }
    }

    /// Cutting force and torque (W_c, T_c) at depth of cut per blade `d_n` ≥ 0, (N, N·m).
    pub fn cutting(&self, d_n: f64) -> (f64, f64) {
        let d = self.blades as f64 * d_n.max(0.0);
        let a = self.radius_m;
        (
            a * self.zeta * self.epsilon_pa * d,
            0.5 * a * a * self.epsilon_pa * d,
        )
    }

    /// Largest wear-flat contact force a·σ·ℓ, N.
    pub fn contact_force_max(&self) -> f64 {
        self.radius_m * self.sigma_pa * self.wearflat_m
    }

    /// Frictional torque of a contact force `w_f`: ½·μ·γ·a·W_f, N·m.
    pub fn contact_torque(&self, w_f: f64) -> f64 {
        0.5 * self.mu * self.gamma * self.radius_m * w_f
    }

    /// Axial stiffness of the cutting force in the bit position, n·a·ζ·ε (N/m).
    pub fn cutting_stiffness(&self) -> f64 {
        self.blades as f64 * self.radius_m * self.zeta * self.epsilon_pa
    }

    /// Steady drilling at rate of penetration `rop_m_s` and bit speed `omega` > 0: depth of
    /// cut per blade, WOB and torque with the wear flats at their full contact force.
    pub fn steady(&self, rop_m_s: f64, omega: f64) -> (f64, f64, f64) {
        let d_n = 2.0 * PI * rop_m_s / (self.blades as f64 * omega);
        let (wc, tc) = self.cutting(d_n);
        let wf = self.contact_force_max();
        (d_n, wc + wf, tc + self.contact_torque(wf))
    }

    /// The axial solve: `k·v + wall·Sgn v + W_bit(v) ∋ p`, with the depth of cut per blade
    /// `d0 + h·v` (h = Δt/2: trapezoidal bit position). Returns (v, W_bit, W_f, d_n, wall part).
    pub(crate) fn solve_axial(
        &self,
        p: f64,
        k: f64,
        wall: f64,
        d0: f64,
        h: f64,
    ) -> (f64, f64, f64, f64, f64) {
        let kc = self.cutting_stiffness();
        let wfm = self.contact_force_max();
        // In contact: (k + kc·h) v + kc·d0 + [wall·Sgn v + wfm·H(v)] = p.
        let kk = k + kc * h;
        let q = p - kc * d0;
        let (v, set) = crate::node::coulomb_asym(q, kk, wall, wall + wfm);
        let d = d0 + h * v;
        if d > 0.0 {
            let (w_f, wall_part) = if v > 0.0 {
                (wfm, wall)
            } else if v < 0.0 {
                (0.0, -wall)
            } else {
                let wf = set.clamp(0.0, wfm);
                (wf, set - wf)
            };
            return (v, kc * d + w_f, w_f, d, wall_part);
        }
        // Off the rock: k v + wall·Sgn v = p.
        let (vf, wall_f) = crate::node::coulomb(p, k, wall);
        if d0 + h * vf <= 0.0 {
            return (vf, 0.0, 0.0, 0.0, wall_f);
        }
        // Touching (d = 0 exactly): the wear flats carry what is needed, up to a·σ·ℓ.
        let vb = -d0 / h;
        let wall_b = wall * vb.signum();
        let w = (p - k * vb - wall_b).clamp(0.0, wfm);
        (vb, w, w, 0.0, wall_b)
    }

    /// The torsional solve at depth of cut `d_n` and contact force `w_f`:
    /// `k·ω + wall·Sgn ω + T_bit(ω) ∋ a`.
    pub(crate) fn solve_torsion(&self, a: f64, k: f64, wall: f64, d_n: f64, w_f: f64) -> BitSolve {
        let (_, tc) = self.cutting(d_n);
        let tf = self.contact_torque(w_f);
        let (omega, set) = crate::node::coulomb_asym(a, k, wall + tf, wall + tc + tf);
        let torque = if omega > 0.0 {
            tc + tf
        } else if omega < 0.0 {
            -tf
        } else {
            set.clamp(-tf, tc + tf)
        };
        BitSolve {
            omega,
            torque,
            stuck: omega == 0.0,
            wall: set - torque,
        }
    }
}

/// The bottom-hole profile under one blade sector (n-fold symmetric), indexed by bit angle.
#[derive(Debug, Clone)]
pub struct Profile {
    bins: Vec<f64>,
    sector: f64,
}

impl Profile {
    /// A flat bottom at depth `surface_m` (bit-position coordinate, + down) for `blades` blades.
    pub fn new(blades: u32, bins: usize, surface_m: f64) -> Self {
        Self {
            bins: vec![surface_m; bins.max(8)],
            sector: 2.0 * PI / blades.max(1) as f64,
        }
    }

    fn index(&self, theta: f64) -> f64 {
        let m = self.bins.len() as f64;
        (theta.rem_euclid(self.sector) / self.sector * m).rem_euclid(m)
    }

    /// The surface the previous blade left ahead of a blade at bit angle `theta`, with the bins
    /// at or behind `behind` (the blade's angle at the start of the step) not used: they were cut
    /// by this blade already. Linear between bins.
    pub fn surface_ahead(&self, theta: f64, behind: f64) -> f64 {
        let m = self.bins.len();
        let f = self.index(theta);
        let i0 = f.floor() as usize % m;
        let i1 = (i0 + 1) % m;
        let w = f - f.floor();
        let swept = theta - behind;
        // The lower bin is behind the blade if it lies within `swept` of `theta` going back.
        let bin_width = self.sector / m as f64;
        if w * bin_width >= swept {
            return self.bins[i1];
        }
        self.bins[i0] + w * (self.bins[i1] - self.bins[i0])
    }

    /// The blade moved from `theta0` (bit position `u0`) to `theta1` (`u1`): every bin swept
    /// forward is cut to the bit position at that angle (the surface only deepens). At most one
    /// sector is swept per call.
    pub fn sweep(&mut self, theta0: f64, theta1: f64, u0: f64, u1: f64) {
        let swept = theta1 - theta0;
        if swept <= 0.0 {
            return;
        }
        let m = self.bins.len();
        let bin_width = self.sector / m as f64;
        let f0 = self.index(theta0);
        // First bin centre strictly ahead of theta0 (bin i sits at angle i·width).
        let mut k = f0.floor() as usize + 1;
        let first = (k as f64 - f0) * bin_width;
        let mut ang = first;
        let limit = swept.min(self.sector);
        while ang <= limit {
            let u = u0 + (u1 - u0) * (ang / swept);
            let b = &mut self.bins[k % m];
            if u > *b {
                *b = u;
            }
            k += 1;
            ang += bin_width;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> PaperLaw {
        PaperLaw {
            mu_c: 0.02,
            mu_s: 0.08,
            gamma_s_rad: 0.18,
            radius_m: 0.1667,
        }
    }

    #[test]
    fn paper_law_matches_model_numbers() {
        // MODEL.md §4: T_c 467, T_s 1867, T(120 rpm) 613 N·m at 140 kN.
        let l = law();
        let w = 140e3;
        assert!((l.static_torque(w) - 1867.0).abs() < 1.0);
        assert!((l.slip_torque(w, 12.566) - 613.0).abs() < 1.0);
        assert!((l.slip_torque(w, 1e9) - 467.0).abs() < 1.0);
    }

    #[test]
    fn paper_law_stick_and_slip_are_exact() {
        let l = law();
        let (k, w) = (6604.0, 140e3);
        // Within the static range: stuck, torque = a.
        let s = l.solve(1500.0, k, 0.0, w);
        assert!(s.stuck && s.omega == 0.0 && s.torque == 1500.0);
        // Beyond it: slips, and the solution satisfies the equation to rounding.
        for a in [1900.0, 5000.0, 90_000.0, -2500.0] {
            let s = l.solve(a, k, 0.0, w);
            assert!(!s.stuck && s.omega.signum() == a.signum());
            let r = k * s.omega + l.slip_torque(w, s.omega) - a;
            assert!(r.abs() < 1e-8 * a.abs(), "{a}: residual {r}");
            assert_eq!(s.torque, l.slip_torque(w, s.omega));
        }
        // Continuity at the threshold: just above T_s the speed is tiny.
        let s = l.solve(l.static_torque(w) + 1e-6, k, 0.0, w);
        assert!(s.omega > 0.0 && s.omega < 1e-8);
    }

    #[test]
    fn rgd_is_linear_in_depth_of_cut_with_the_stated_intercepts() {
        let r = Rgd::pdc_default(0.1667);
        let (w0, t0) = (
            r.contact_force_max(),
            r.contact_torque(r.contact_force_max()),
        );
        // Intercepts: a·σ·ℓ and ½μγa²σℓ.
        assert!((w0 - 0.1667 * 66e6 * 0.01).abs() < 1e-6);
        assert!((t0 - 0.5 * 0.5 * 0.1667 * 0.1667 * 66e6 * 0.01).abs() < 1e-6);
        let omega = 12.566;
        let mut prev: Option<(f64, f64, f64)> = None;
        for rop_m_h in [5.0, 10.0, 20.0, 40.0] {
            let (d_n, w, t) = r.steady(rop_m_h / 3600.0, omega);
            // d = 2π·ROP/(n·Ω) per blade.
            assert!((d_n - 2.0 * PI * rop_m_h / 3600.0 / (5.0 * omega)).abs() < 1e-15);
            // Slopes aζε·n and ½a²ε·n per blade depth; the ratio T/W slope is a/(2ζ).
            assert!((w - w0 - 5.0 * 0.1667 * 0.8 * 100e6 * d_n).abs() < 1e-6 * w);
            assert!((t - t0 - 5.0 * 0.5 * 0.1667 * 0.1667 * 100e6 * d_n).abs() < 1e-6 * t);
            if let Some((d1, w1, t1)) = prev {
                let ratio = (t - t1) / (w - w1);
                assert!((ratio - 0.1667 / 1.6).abs() < 1e-9, "{ratio} {d1}");
            }
            prev = Some((d_n, w, t));
        }
        // Realistic magnitude at 140 kN (issue 15: 4–8 kN·m).
        let d_n = (140e3 - w0) / r.cutting_stiffness();
        let t = r.cutting(d_n).1 + t0;
        assert!((4e3..=8e3).contains(&t), "{t}");
        // The frictional part is bounded by μ·W (T_f ≤ ½μγa·W_f, γ = 1: ≤ μ·W·a/2).
        assert!(t0 <= 0.5 * r.mu * r.gamma * r.radius_m * w0 + 1e-9);
    }

    #[test]
    fn rgd_set_valued_solves() {
        let r = Rgd::pdc_default(0.1667);
        let k = 1.5e6;
        // At rest on a flat bottom with W within the wear-flat range: stays at rest.
        let (v, w, wf, d, _) = r.solve_axial(50e3, k, 0.0, 0.0, 5e-4);
        assert!(v == 0.0 && (w - 50e3).abs() < 1e-9 && wf == w && d == 0.0);
        // More load than the wear flats carry: the bit moves down, W = W_c + aσℓ.
        let (v, w, wf, d, _) = r.solve_axial(300e3, k, 0.0, 1e-4, 5e-4);
        assert!(v > 0.0 && wf == r.contact_force_max());
        assert!((w - r.cutting(d).0 - wf).abs() < 1e-6);
        // Pulled up off the rock: no force.
        let (v, w, ..) = r.solve_axial(-1e5, k, 0.0, -1e-3, 5e-4);
        assert!(v < 0.0 && w == 0.0);
        // Torsion: the cutting torque resists forward rotation only.
        let (_, tc) = r.cutting(1e-3);
        let tf = r.contact_torque(r.contact_force_max());
        let s = r.solve_torsion(tc + tf - 1.0, 6604.0, 0.0, 1e-3, r.contact_force_max());
        assert!(s.stuck);
        let s = r.solve_torsion(-tf - 1.0, 6604.0, 0.0, 1e-3, r.contact_force_max());
        assert!(s.omega < 0.0 && s.torque == -tf);
    }

    /// The profile gives the exact regenerative depth of cut for prescribed kinematics, across
    /// speed changes, a stop and backward rotation, for two step sizes.
    #[test]
    fn profile_depth_of_cut_is_exact_across_dt_and_rpm() {
        let n = 4u32;
        for dt in [1e-3, 2.5e-4] {
            let mut p = Profile::new(n, 8192, 0.0);
            let v = 0.004; // ROP, m/s
            let mut t = 0.0;
            let mut theta = 0.0;
            let omega_at = |t: f64| if t < 2.0 { 6.0 } else { 15.0 };
            let mut history: Vec<(f64, f64)> = vec![(0.0, 0.0)]; // (θ, t)
            while t < 4.0 {
                let w = omega_at(t + dt);
                let (th1, u0, u1) = (theta + w * dt, v * t, v * (t + dt));
                // Before the first full sector the blade cuts into the flat bottom at 0.
                let s = p.surface_ahead(th1, theta);
                let d = u1 - s;
                // Expected: u(t) − u(t*) with θ(t*) = θ(t) − 2π/n.
                let target = th1 - 2.0 * PI / n as f64;
                if target > 0.1 {
                    let k = history.partition_point(|&(th, _)| th <= target);
                    let (a, b) = (history[k - 1], history[k]);
                    let ts = a.1 + (target - a.0) / (b.0 - a.0) * (b.1 - a.1);
                    let exact = u1 - v * ts;
                    assert!(
                        (d - exact).abs() < 2e-3 * exact,
                        "dt {dt} t {t}: d {d} exact {exact}"
                    );
                }
                p.sweep(theta, th1, u0, u1);
                theta = th1;
                t += dt;
                history.push((theta, t));
            }
            // A stop, then backward rotation: no cutting, the surface is unchanged.
            let before = p.clone();
            p.sweep(theta, theta, v * t, v * t);
            p.sweep(theta, theta - 0.3, v * t, v * t + 1e-3);
            assert_eq!(p.bins, before.bins);
        }
    }
}
