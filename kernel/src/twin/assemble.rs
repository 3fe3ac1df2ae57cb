//! Stage 4 of [`Twin::step`], and the assembly of the linear system it builds on.
//!
//! * [`System::assemble`] (once, in [`Twin::new`]): element matrices (MODEL.md §1.2, §2,
//!   [`crate::model::element`]) scattered into one chain per DOF group — axial and torsional
//!   tridiagonal, lateral 4×4 block tridiagonal — with gravity (§1.3), fluid drag (§1.5) and
//!   eccentric mass (§1.4); the constant Newmark-effective axial and torsional matrices
//!   `K̂ = (1 + a1 β) K + a0 M + a1 C` (§7) and their factorisations.
//! * `refresh_lateral`: the effective lateral blocks with this step's geometric stiffness K_N
//!   (axial force and torque, §2.1–2.3: per step, or frozen at the initial static state, or off),
//!   the bit's lateral restraint (§3.2), and the diagonal inverses of node iteration.
//! * `assemble_rhs`: the Newmark right-hand side `R̂ = F + M(a0 u + a2 u̇ + a3 ü) +
//!   C(a1 u + a4 u̇ + a5 ü)` (§7, eq. 13) for all three groups, with the fluid drag on the rigid
//!   rotation, eccentric-mass loads (§1.4) and tool pulses (§5, eq. 4), and the predictor as the
//!   first iterate.
//! * `hole_loads` (a surveyed well, `crate::model::placement`): the lateral loads of the
//!   curved, inclined hole on each node's tributary length ℓ_i (soft string: Johancsik et al.,
//!   SPE 11380, 1984; Aadnøy et al., JCPT 49(10), 2010) — the lateral weight `−q sin i · ℓ_i`
//!   toward the low side (constant, `System::lat_gravity`) and the effective tension ×
//!   curvature `N↑ b↑ + N↓ b↓` toward the inside of the bend (`b` the bend of the centre line
//!   over each half element, `∫κ ds`: `crate::model::placement`), with the element forces N of
//!   the state at the start of the step (explicit in the axial state: the tension follows the
//!   dynamic axial state, a trip's drag included). The axial weight on a surveyed path is
//!   `q ΔTVD_e / 2` per element end (`q cos i` integrated exactly), in [`System::assemble`];
//!   the buoyancy stays the factor method of §1.3. Not modelled: the bending pre-load EI·κ of
//!   pipe bent to the hole (stiff string).

use drilltwin_shared::config::{GeometricUpdate, Solver};
use drilltwin_shared::wire::Health;

use super::{System, Twin};
use crate::model::Model;
use crate::model::element;
use crate::newmark::Newmark;
use crate::solver::{Blocks, Chain, Factor, M4};

impl<const N: usize> Twin<N> {
    /// Stage 4: refresh the lateral blocks (per-step geometric stiffness, only while the
    /// lateral DOFs are live) and build the right-hand side; a singular lateral block flags the
    /// step.
    #[inline]
    pub(super) fn assemble(&mut self, health: &mut Health) {
        if self.lateral_live
            && self.geometric == GeometricUpdate::PerStep
            && !self.refresh_lateral()
        {
            health.0 |= Health::STATE_RECOVERED;
        }
        self.assemble_rhs();
    }

    // Element forces from the current state.

    /// Axial force of element `e` (tension positive), N.
    pub(super) fn element_force(&self, e: usize) -> f64 {
        let up = if e > 0 { self.ax.x[e - 1] } else { 0.0 };
        let p = &self.model.elem[e];
        p.ea * (self.ax.x[e] - up) / p.length
    }

    /// Torque of element `e`, N·m.
    pub(super) fn element_torque(&self, e: usize) -> f64 {
        let up = if e > 0 { self.to.x[e - 1] } else { 0.0 };
        let p = &self.model.elem[e];
        p.gj * (self.to.x[e] - up) / p.length
    }

    /// The curved, inclined hole's lateral load on node `i` (module head), (high side, right),
    /// N: lateral weight and effective tension × curvature from the current axial state. Zero
    /// without a survey.
    pub(super) fn hole_loads(&self, i: usize) -> [f64; 2] {
        let Some(pl) = &self.model.placement else {
            return [0.0; 2];
        };
        let (up, down) = (pl.bend_above[i], pl.bend_below[i]);
        let n_up = self.element_force(i);
        let n_down = if i + 1 < N {
            self.element_force(i + 1)
        } else {
            0.0
        };
        [
            self.sys.lat_gravity[i] + n_up * up[0] + n_down * down[0],
            n_up * up[1] + n_down * down[1],
        ]
    }

    /// Refresh the effective lateral blocks with the geometric stiffness of this step and invert
    /// their diagonals (MODEL.md §2.3: once per step).
    pub(super) fn refresh_lateral(&mut self) -> bool {
        let nm = self.nm;
        let beta = self.model.beta;
        let alpha = self.model.alpha;
        let kl = 1.0 + nm.a1 * beta;
        let km = nm.a0 + nm.a1 * alpha;
        for i in 0..N {
            self.sys.la_hat.d[i] = self.sys.la_k.d[i] * kl + self.sys.la_m.d[i] * km;
            let c = nm.a1 * self.sys.la_c[i];
            self.sys.la_hat.d[i][(0, 0)] += c;
            self.sys.la_hat.d[i][(1, 1)] += c;
            self.sys.la_hat.o[i] = self.sys.la_k.o[i] * kl + self.sys.la_m.o[i] * km;
        }
        if self.geometric != GeometricUpdate::Off {
            for e in 0..N {
                let (n_e, t_e) = match self.geometric {
                    GeometricUpdate::Frozen => (self.sys.frozen_n[e], self.sys.frozen_t[e]),
                    _ => (self.element_force(e), self.element_torque(e)),
                };
                let p = &self.model.elem[e];
                let half = p.q * p.length / 2.0;
                let kg = element::geometric_axial(n_e + half, n_e - half, p.length)
                    + element::geometric_torsion(t_e, p.length);
                add_element_blocks(&mut self.sys.la_hat, e, &kg);
            }
        }
        // Bit: lateral displacement restrained (v = w = 0), rotations free (MODEL.md §3.2).
        let b = N - 1;
        for k in 0..2 {
            for j in 0..4 {
                self.sys.la_hat.d[b][(k, j)] = 0.0;
                self.sys.la_hat.d[b][(j, k)] = 0.0;
                self.sys.la_hat.o[b][(j, k)] = 0.0;
            }
            self.sys.la_hat.d[b][(k, k)] = 1.0;
        }
        let mut ok = true;
        if self.solver != Solver::NodeIteration {
            return ok;
        }
        for i in 0..N {
            match self.sys.la_hat.d[i].try_inverse() {
                Some(inv) => self.sys.la_dinv[i] = inv,
                None => {
                    ok = false;
                    self.sys.la_dinv[i] = M4::zeros();
                }
            }
        }
        ok
    }

    /// Build R̂ = F + M(a0 u + a2 u̇ + a3 ü) + C(a1 u + a4 u̇ + a5 ü) for all groups, and the
    /// predictor as the starting iterate.
    pub(super) fn assemble_rhs(&mut self) {
        let nm = self.nm;
        let beta = self.model.beta;
        let alpha = self.model.alpha;
        let omega = self.loads.omega;
        let (ya, za, yt, zt) = (
            &mut self.work.scratch_a,
            &mut self.work.scratch_b,
            &mut self.work.scratch_c,
            &mut self.work.ax_x,
        );
        // Axial and torsional history terms (ax_x / to_x are reused as scratch before the predictor).
        for i in 0..N {
            ya[i] = nm.mass_term(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            za[i] = nm.damp_term(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
        }
        // Fluid drag acts on the absolute axial speed, stored + the top's feed speed.
        let top_v = self.loads.top_v;
        for i in 0..N {
            self.work.ax_r[i] = self.sys.gravity[i] - self.sys.ax_c[i] * top_v
                + self.sys.ax_m.row_mul(ya, i)
                + beta * self.sys.ax_k.row_mul(za, i)
                + self.sys.ax_c[i] * za[i];
        }
        for i in 0..N {
            yt[i] = nm.mass_term(self.to.x[i], self.to.v[i], self.to.a[i]);
            zt[i] = nm.damp_term(self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        for i in 0..N {
            self.work.to_r[i] = -self.sys.to_c[i] * omega
                + self.sys.to_m.row_mul(yt, i)
                + beta * self.sys.to_k.row_mul(zt, i)
                + self.sys.to_c[i] * zt[i];
        }
        // Lateral (only while live; otherwise R̂, state and iterate are exactly zero):
        // R̂ = M(y + αz) + βK z + c∘z with y, z the history terms.
        if self.lateral_live {
            for i in 0..N {
                let (x, v, a) = (self.la.x[i], self.la.v[i], self.la.a[i]);
                let z = nm.damp_term(x, v, a);
                self.work.la_rhs[i] = nm.mass_term(x, v, a) + z * alpha;
                self.work.la_x[i] = z;
            }
            for i in 0..N {
                let z = self.work.la_x[i];
                let mut r = self.sys.la_m.row_mul(&self.work.la_rhs, i)
                    + self.sys.la_k.row_mul(&self.work.la_x, i) * beta;
                r[0] += self.sys.la_c[i] * z[0];
                r[1] += self.sys.la_c[i] * z[1];
                self.work.la_r[i] = r;
            }
            // Eccentric mass loads (MODEL.md §1.4), explicit from the state at t.
            if self.sys.any_ecc {
                for i in 0..N {
                    let me = self.sys.ecc[i];
                    if me == 0.0 {
                        continue;
                    }
                    let th = self.theta_top + self.to.x[i];
                    let w = omega + self.to.v[i];
                    let acc = self.to.a[i];
                    let (s, c) = (libm::sin(th), libm::cos(th));
                    self.work.la_r[i][0] += me * (w * w * c + acc * s);
                    self.work.la_r[i][1] += me * (w * w * s - acc * c);
                }
            }
            // The curved, inclined hole.
            if self.model.placement.is_some() {
                for i in 0..N - 1 {
                    let f = self.hole_loads(i);
                    self.work.la_r[i][0] += f[0];
                    self.work.la_r[i][1] += f[1];
                }
            }
            // Bit lateral restraint.
            self.work.la_r[N - 1][0] = 0.0;
            self.work.la_r[N - 1][1] = 0.0;
        }
        // Tool pulses (MODEL.md §5, eq. 4).
        if let (Some(p), Some(t_on)) = (self.model.tool, self.tool_on_since) {
            let (f, t) = p.loads(self.time - t_on);
            let n = self.model.tool_node;
            self.work.ax_r[n] += f;
            self.work.to_r[n] += t;
            if let (true, Some(u)) = (self.model.tool_force_pair, self.model.tool_upper_node) {
                self.work.ax_r[u] -= f;
            }
        }
        // Predictor.
        for i in 0..N {
            self.work.ax_x[i] = nm.predict(self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            self.work.to_x[i] = nm.predict(self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        if self.lateral_live {
            for i in 0..N {
                let mut x = nm.predict(self.la.x[i], self.la.v[i], self.la.a[i]);
                if i == N - 1 {
                    x[0] = 0.0;
                    x[1] = 0.0;
                }
                self.work.la_x[i] = x;
            }
        }
    }
}

/// Scatter an 8×8 lateral element matrix of element `e` into the block chain.
pub(super) fn add_element_blocks<const N: usize>(b: &mut Blocks<N>, e: usize, k: &element::M8) {
    let lower = k.fixed_view::<4, 4>(4, 4);
    b.d[e] += lower;
    if e > 0 {
        b.d[e - 1] += k.fixed_view::<4, 4>(0, 0);
    }
    b.o[e] += k.fixed_view::<4, 4>(0, 4);
}

impl<const N: usize> System<N> {
    /// Assemble the linear matrices, loads and fluid coefficients from the model.
    pub(super) fn assemble(model: &Model<N>, nm: &Newmark) -> Self {
        let mut s = Self {
            ax_k: Chain::zeros(),
            ax_m: Chain::zeros(),
            ax_c: [0.0; N],
            to_k: Chain::zeros(),
            to_m: Chain::zeros(),
            to_c: [0.0; N],
            la_k: Blocks::zeros(),
            la_m: Blocks::zeros(),
            la_c: [0.0; N],
            ax_hat: Chain::zeros(),
            to_hat: Chain::zeros(),
            ax_fact: Factor {
                inv: [0.0; N],
                cp: [0.0; N],
            },
            to_fact: Factor {
                inv: [0.0; N],
                cp: [0.0; N],
            },
            la_hat: Blocks::zeros(),
            la_dinv: [M4::zeros(); N],
            gravity: [0.0; N],
            lat_gravity: [0.0; N],
            top_gravity: 0.0,
            top_tors_drag: 0.0,
            ecc: [0.0; N],
            any_ecc: false,
            frozen_n: [0.0; N],
            frozen_t: [0.0; N],
        };
        let add_bar = |c: &mut Chain<N>, e: usize, dd: f64, oo: f64| {
            c.d[e] += dd;
            if e > 0 {
                c.d[e - 1] += dd;
            }
            c.o[e] += oo;
        };
        for (e, p) in model.elem.iter().enumerate() {
            let l = p.length;
            let ka = element::bar_stiffness(p.ea, l);
            let kt = element::bar_stiffness(p.gj, l);
            add_bar(&mut s.ax_k, e, ka, -ka);
            add_bar(&mut s.to_k, e, kt, -kt);
            let (md, mo) = element::bar_mass(p.rho_a, l, model.consistent);
            add_bar(&mut s.ax_m, e, md, mo);
            let (jd, jo) = element::bar_mass(p.rho_j, l, model.consistent);
            add_bar(&mut s.to_m, e, jd, jo);
            add_element_blocks(&mut s.la_k, e, &element::bending_stiffness(p.ei, l));
            add_element_blocks(
                &mut s.la_m,
                e,
                &element::lateral_mass(p.m_lat, l, model.consistent),
            );
            let half = |x: f64| x * l / 2.0;
            // Axial weight: q L/2 per element end in the vertical hole, q ΔTVD/2 on a path.
            let g_half = match &model.placement {
                Some(pl) => p.q * pl.delta_tvd(e) / 2.0,
                None => half(p.q),
            };
            // Lateral weight toward the low side, −q sin i at the node, per element end.
            if let Some(pl) = &model.placement {
                s.lat_gravity[e] -= half(p.q) * pl.sin_inc[e];
                if e > 0 {
                    s.lat_gravity[e - 1] -= half(p.q) * pl.sin_inc[e - 1];
                }
            }
            s.gravity[e] += g_half;
            s.ax_c[e] += half(p.c_axial);
            s.to_c[e] += half(p.c_tors);
            s.la_c[e] += half(p.c_lat);
            s.ecc[e] += half(p.rho_a) * p.eccentricity;
            if e > 0 {
                s.gravity[e - 1] += g_half;
                s.ax_c[e - 1] += half(p.c_axial);
                s.to_c[e - 1] += half(p.c_tors);
                s.la_c[e - 1] += half(p.c_lat);
                s.ecc[e - 1] += half(p.rho_a) * p.eccentricity;
            } else {
                s.top_gravity = g_half;
                s.top_tors_drag = half(p.c_tors);
            }
        }
        s.any_ecc = s.ecc.iter().any(|&x| x != 0.0);
        // Effective axial and torsional matrices: K̂ = (1 + a1 β) K + a0 M + a1 C_fluid.
        let kl = 1.0 + nm.a1 * model.beta;
        for i in 0..N {
            s.ax_hat.d[i] = kl * s.ax_k.d[i] + nm.a0 * s.ax_m.d[i] + nm.a1 * s.ax_c[i];
            s.ax_hat.o[i] = kl * s.ax_k.o[i] + nm.a0 * s.ax_m.o[i];
            s.to_hat.d[i] = kl * s.to_k.d[i] + nm.a0 * s.to_m.d[i] + nm.a1 * s.to_c[i];
            s.to_hat.o[i] = kl * s.to_k.o[i] + nm.a0 * s.to_m.o[i];
        }
        s.ax_fact = Factor::new(&s.ax_hat.d, &s.ax_hat.o);
        s.to_fact = Factor::new(&s.to_hat.d, &s.to_hat.o);
        s
    }
}
