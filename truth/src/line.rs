//! One characteristic line: the wave equation of the torsional (ω, T) or the axial (v, −N) motion
//! of the whole string, solved exactly by the method of characteristics on one grid.
//!
//! Both motions have the same form (x measured depth, downward; `e` the "effort": the torque T
//! for torsion, the axial compression −N for axial motion; `v` the speed ω or u̇; m the inertia
//! per length ρJ or ρA; s the distributed source):
//!
//! ```text
//!   m ∂v/∂t = −∂e/∂x − c′ v − f + s,      ∂e/∂t = −(m c²) ∂v/∂x
//!   (∂t + c ∂x)(e + Z v) = c (s − c′v − f),   (∂t − c ∂x)(e − Z v) = −c (s − c′v − f),   Z = m c
//! ```
//!
//! (Aarsnes & van de Wouw 2018, 2019, J. Sound Vib. 417, 444 — their distributed axial–torsional
//! model; the Riemann-invariant form is the standard one of a 2×2 hyperbolic system.) With one
//! steel, c = √(G/ρ) (torsion) or √(E/ρ) (axial) is the same in every section; the grid has
//! Δx = c·Δt, so the invariants travel exactly one cell per step and the homogeneous equation is
//! solved without dispersion or numerical damping. Impedance changes at cell boundaries reflect
//! and transmit exactly (continuity of v and e at the node).
//!
//! **Cells.** K = round(L/(cΔt)) cells of equal actual length L/K; cell i's impedance is its exact
//! inertia over Δt, Z_i = (∫ m dx)/Δt, so the string's mass (polar inertia) is exact section by
//! section, also for a BHA part shorter than a cell (a 0.4 m bit, a 2 m stabilizer: their own
//! wave content is above the grid's Nyquist frequency, so they are rigid inertia inside a cell).
//! The price: the total travel time is KΔt, within Δt/2 of L/c, and the compliance is off by the
//! factor (KcΔt/L)² (≤ 1/K: 0.3 % at the default K = 343 torsional cells).
//!
//! **Sources** (drag c′v, wall friction f, weight s) are lumped at the nodes (half of each
//! adjacent cell), which makes them first-order accurate in Δx. Each node is massless and solved
//! implicitly with the set-valued Coulomb law (exact stick, no regularisation):
//!
//! ```text
//!   (Z_up + Z_down + D_j)·v_j + F_j = a_j − b_j + S_j,   F_j ∈ C_j·Sgn(v_j)
//! ```
//!
//! a_j the invariant e + Zv arriving from the cell above, b_j the invariant e − Zv arriving from
//! the cell below, D_j the lumped drag, S_j the lumped source, C_j the friction capacity. Closed
//! form: v_j = sgn(p)·max(|p| − C_j, 0)/k_j. The outgoing invariants are e⁺ + Z_down·v into the
//! cell below and e⁻ − Z_up·v into the cell above.
//!
//! **Internal (stiffness-proportional) damping**, optional, the twin's Rayleigh β on the linear
//! stiffness (MODEL.md §1.5): a Kelvin–Voigt stress β·(m c²)·∂v/∂x, i.e. a dashpot
//! c_i = β·Z_i/Δt (β times the cell stiffness) across each cell, in parallel with the elastic
//! wave. It cannot ride on the characteristics (it makes the equation parabolic), so it enters
//! node j as the source c_{j−1}(v_{j−1} − v_j) − c_j(v_j − v_{j+1}): diagonal implicit, the
//! neighbours' speeds from a predictor sweep at the *new* time level (the node solve without the
//! dashpots). Unconditionally stable (the highest grid mode is scaled by (k − 2c)/(k + 2c)), and
//! it adds no inertia: with the neighbours' speeds lagged one step instead, the lag acts as an
//! added mass c·Δt per node, β/Δt = 32 % of the node's at β = 0.32 ms, Δt = 1 ms — measured: the
//! axial f1 fell by 13 %. Measured with the predictor: f1 0.15–0.3 % low at Δt = 5 ms. ζ = βω/2 for the resolved modes, as in the continuum. The invariants
//! keep carrying the elastic part only.

use crate::path::WellPath;
use drilltwin_shared::config::{Config, SectionKind};
use drilltwin_shared::units::{G_CM3, G_STANDARD, GPA, MM};

/// Which motion a line carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Family {
    /// Angular speed ω (rad/s) and torque T (N·m).
    Torsion,
    /// Axial speed u̇ (m/s, + down) and compression −N (N).
    Axial,
}

/// One uniform section of the string in SI.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sec {
    top_m: f64,
    bottom_m: f64,
    /// Axial mass per length, kg/m: the section's nominal `linear_mass_kg_m` (tool joints, upsets)
    /// if the configuration gives one, else the body's ρA, as the twin reads it. On the uniform
    /// characteristic grid (Δx = c·Δt with the steel's c) a cell's impedance follows its mass, so
    /// such a section is axially stiffer than its body by m/(ρA) (+8.6 % for 5-in pipe at 29 vs
    /// 26.7 kg/m); its weight, which decides hook load and drag, is exact.
    mass_per_m: f64,
    polar_m4: f64,
    od_m: f64,
    contact_radius_m: f64,
    hole_m: f64,
    stabilizer: bool,
}

/// The string in SI: sections, steel, mud.
#[derive(Debug, Clone)]
pub(crate) struct StringModel {
    pub(crate) secs: Vec<Sec>,
    pub(crate) length_m: f64,
    pub(crate) rho: f64,
    pub(crate) rho_f: f64,
    pub(crate) e_pa: f64,
    pub(crate) g_pa: f64,
    pub(crate) mud_viscosity_pa_s: f64,
}

impl StringModel {
    /// The configuration's string in SI (the one place of unit conversion for the geometry).
    pub(crate) fn from_config(cfg: &Config) -> Self {
        let mut top = 0.0;
        let secs = cfg
            .string
            .sections
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let (od, id) = (s.od_mm * MM, s.id_mm * MM);
                let area = std::f64::consts::PI / 4.0 * (od * od - id * id);
                let sec = Sec {
                    top_m: top,
                    bottom_m: top + s.length_m,
                    mass_per_m: s
                        .linear_mass_kg_m
                        .unwrap_or(cfg.material.density_kg_m3 * area),
                    polar_m4: std::f64::consts::PI / 32.0 * (od.powi(4) - id.powi(4)),
                    od_m: od,
                    contact_radius_m: s.contact_diameter_mm.unwrap_or(s.od_mm) * MM / 2.0,
                    hole_m: cfg.hole_diameter_mm(i) * MM,
                    stabilizer: s.kind == SectionKind::Stabilizer,
                };
                top += s.length_m;
                sec
            })
            .collect();
        let e_pa = cfg.material.youngs_modulus_gpa * GPA;
        Self {
            secs,
            length_m: top,
            rho: cfg.material.density_kg_m3,
            rho_f: cfg.well.mud_density_g_cm3 * G_CM3,
            e_pa,
            g_pa: e_pa / (2.0 * (1.0 + cfg.material.poisson_ratio)),
            mud_viscosity_pa_s: cfg.damping.mud_plastic_viscosity_pa_s,
        }
    }

    /// Wave speed of a family, m/s.
    pub(crate) fn wave_speed(&self, f: Family) -> f64 {
        match f {
            Family::Torsion => (self.g_pa / self.rho).sqrt(),
            Family::Axial => (self.e_pa / self.rho).sqrt(),
        }
    }

    /// Buoyed weight per length of a section, N/m: (1 − ρ_f/ρ)·g·m, i.e. (ρ − ρ_f)·g·A for the
    /// body alone (the pipe is full of mud).
    pub(crate) fn weight_per_m(&self, s: &Sec) -> f64 {
        (1.0 - self.rho_f / self.rho) * G_STANDARD * s.mass_per_m
    }

    /// Calls `f(section, a, b)` for every part [a, b] of [x0, x1] inside one section.
    fn pieces(&self, x0: f64, x1: f64, mut f: impl FnMut(&Sec, f64, f64)) {
        for s in &self.secs {
            let (a, b) = (x0.max(s.top_m), x1.min(s.bottom_m));
            if b > a {
                f(s, a, b);
            }
        }
    }
}

/// Per-length properties of a section at a point of the path: (inertia, drag coefficient).
fn per_length(m: &StringModel, s: &Sec, fam: Family, hole_m: f64) -> (f64, f64) {
    let (ro, rh) = (s.od_m / 2.0, hole_m / 2.0);
    let mu = m.mud_viscosity_pa_s;
    // MODEL.md §1.5: laminar Couette drag, none on stabilizers (blades and junk slots).
    let couette = !s.stabilizer && rh > ro && mu > 0.0;
    match fam {
        Family::Torsion => {
            let c = if couette {
                4.0 * std::f64::consts::PI * mu * ro * ro * rh * rh / (rh * rh - ro * ro)
            } else {
                0.0
            };
            (m.rho * s.polar_m4, c)
        }
        Family::Axial => {
            let c = if couette {
                2.0 * std::f64::consts::PI * mu / (rh / ro).ln()
            } else {
                0.0
            };
            (s.mass_per_m, c)
        }
    }
}

/// Integrals over [x0, x1] of (inertia, drag, weight·cos i, weight, weight·r_contact, length·r).
fn integrate(m: &StringModel, path: &dyn WellPath, fam: Family, x0: f64, x1: f64) -> [f64; 6] {
    let mut acc = [0.0; 6];
    m.pieces(x0, x1, |s, a, b| {
        let p = path.at(0.5 * (a + b));
        let hole = p.hole_diameter_m.unwrap_or(s.hole_m);
        let (inertia, drag) = per_length(m, s, fam, hole);
        let w = m.weight_per_m(s);
        let len = b - a;
        acc[0] += inertia * len;
        acc[1] += drag * len;
        acc[2] += w * p.inclination_rad.cos() * len;
        acc[3] += w * len;
        acc[4] += w * s.contact_radius_m * len;
        acc[5] += s.contact_radius_m * len;
    });
    acc
}

/// Static soft-string geometry of a node (see `crate::path`): the normal force over the node's
/// share ℓ of the string is √((T·g1)² + (g0 − T·g2)²) with g0 = sin i·∫w, g1 = sin i·α′·ℓ,
/// g2 = i′·ℓ; the friction capacity is μ times that (× the contact radius for torque).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct NodeGeo {
    pub(crate) g0: f64,
    pub(crate) g1: f64,
    pub(crate) g2: f64,
    pub(crate) mu: f64,
    pub(crate) radius_m: f64,
}

impl NodeGeo {
    /// Coulomb friction force capacity μ·n·ℓ at tension `t_n` (N, tension positive), N.
    #[inline]
    pub(crate) fn capacity(&self, t_n: f64) -> f64 {
        let (x, y) = (t_n * self.g1, self.g0 - t_n * self.g2);
        self.mu * (x * x + y * y).sqrt()
    }
}

/// One characteristic line (see the module head): coefficients and wave state.
#[derive(Debug, Clone)]
pub(crate) struct Line {
    /// Number of cells K (nodes 0..=K).
    pub(crate) cells: usize,
    /// Cell impedance Z_i, (N·m·s/rad or N·s/m).
    pub(crate) z: Vec<f64>,
    /// Actual measured depth of node j, m.
    pub(crate) depth_m: Vec<f64>,
    /// Lumped drag coefficient at node j.
    pub(crate) drag: Vec<f64>,
    /// Lumped source at node j (axial: buoyed weight × cos i; torsion: 0).
    pub(crate) src: Vec<f64>,
    /// Per-node coefficients of the interior sweep.
    coef: Vec<Coef>,
    /// Kelvin–Voigt dashpot across cell i, c_i = β·Z_i/Δt (0 without internal damping).
    pub(crate) visc: Vec<f64>,
    /// With internal damping (a predictor sweep is needed).
    damped: bool,
    /// Predicted node speeds of this step (internal damping).
    pred: Vec<f64>,
    /// The node effort is kept up to date in the sweep (the axial line with wall friction needs
    /// the tension); otherwise only the boundary nodes' effort is.
    track_effort: bool,

    /// Soft-string geometry per node.
    pub(crate) geo: Vec<NodeGeo>,
    /// True if any node can carry wall friction.
    pub(crate) has_friction: bool,
    /// Wall-friction data of the nodes from the first that can carry friction down (set up by
    /// [`Line::link`]).
    fric: Friction,
    /// Invariant e + Zv arriving at node j from above (this step).
    down: Vec<f64>,
    /// Invariant e − Zv arriving at node j from below (this step).
    up: Vec<f64>,
    down_next: Vec<f64>,
    up_next: Vec<f64>,
    /// Node speed after the last step.
    pub(crate) vel: Vec<f64>,
    /// Node effort (mean of the two sides) after the last step.
    pub(crate) effort: Vec<f64>,
    /// Friction capacity of node j for this step (set before [`Line::sweep`]).
    pub(crate) cap: Vec<f64>,
}

impl Line {
    /// Build the line of family `fam` for time step `dt_s`, internal damping `beta_s` (s).
    pub(crate) fn new(
        m: &StringModel,
        path: &dyn WellPath,
        fam: Family,
        dt_s: f64,
        beta_s: f64,
    ) -> Self {
        let c = m.wave_speed(fam);
        let k = ((m.length_m / (c * dt_s)).round() as usize).max(2);
        let h = m.length_m / k as f64;
        let depth_m: Vec<f64> = (0..=k).map(|j| j as f64 * h).collect();
        let cell: Vec<[f64; 6]> = (0..k)
            .map(|i| integrate(m, path, fam, depth_m[i], depth_m[i + 1]))
            .collect();
        let z: Vec<f64> = cell.iter().map(|c| c[0] / dt_s).collect();
        let visc: Vec<f64> = z.iter().map(|z| beta_s.max(0.0) * z / dt_s).collect();
        let half = |j: usize, q: usize| {
            0.5 * (if j > 0 { cell[j - 1][q] } else { 0.0 } + if j < k { cell[j][q] } else { 0.0 })
        };
        let drag: Vec<f64> = (0..=k).map(|j| half(j, 1)).collect();
        let src: Vec<f64> = (0..=k)
            .map(|j| match fam {
                Family::Axial => half(j, 2),
                Family::Torsion => 0.0,
            })
            .collect();
        let damped = visc.iter().any(|&c| c > 0.0);
        let coef = (0..=k)
            .map(|j| {
                if j == 0 || j == k {
                    return Coef::default();
                }
                let base = z[j - 1] + z[j] + drag[j];
                Coef {
                    inv_k: 1.0 / (base + visc[j - 1] + visc[j]),
                    inv_k0: 1.0 / base,
                    z2u: 2.0 * z[j - 1],
                    z2d: 2.0 * z[j],
                    src: src[j],
                    cu: visc[j - 1],
                    cd: visc[j],
                }
            })
            .collect();
        let geo: Vec<NodeGeo> = (0..=k)
            .map(|j| {
                let p = path.at(depth_m[j]);
                let share = if j == 0 || j == k { 0.5 * h } else { h };
                let w = half(j, 3);
                let radius_m = if w > 0.0 {
                    half(j, 4) / w
                } else {
                    half(j, 5) / share
                };
                let si = p.inclination_rad.sin();
                NodeGeo {
                    g0: si * w,
                    g1: si * p.turn_rate_rad_m * share,
                    g2: p.build_rate_rad_m * share,
                    mu: p.friction.max(0.0),
                    radius_m,
                }
            })
            .collect();
        let lo = geo
            .iter()
            .position(|g| g.mu > 0.0 && (g.g0 != 0.0 || g.g1 != 0.0 || g.g2 != 0.0));
        let has_friction = lo.is_some();
        let fric = Friction::new(&geo, lo.unwrap_or(k + 1));
        let zeros = vec![0.0; k + 1];
        Self {
            cells: k,
            z,
            depth_m,
            drag,
            src,
            coef,
            visc,
            damped,
            pred: zeros.clone(),
            track_effort: fam == Family::Axial && has_friction,
            geo,
            has_friction,
            fric,
            down: zeros.clone(),
            up: zeros.clone(),
            down_next: zeros.clone(),
            up_next: zeros.clone(),
            vel: zeros.clone(),
            effort: zeros.clone(),
            cap: zeros,
        }
    }

    /// Set a state that is uniform inside each cell: effort `e[i]` and speed `v[i]` of cell i.
    pub(crate) fn set_cells(&mut self, e: &[f64], v: &[f64]) {
        let k = self.cells;
        for i in 0..k {
            self.down[i + 1] = e[i] + self.z[i] * v[i];
            self.up[i] = e[i] - self.z[i] * v[i];
        }
        for j in 0..=k {
            let below = j.min(k - 1);
            let above = j.saturating_sub(1);
            self.vel[j] = 0.5 * (v[above] + v[below]);
            self.effort[j] = 0.5 * (e[above] + e[below]);
        }
    }

    /// Solve every interior node except `skip` (a node a boundary-like element owns).
    pub(crate) fn sweep(&mut self, skip: Option<usize>) {
        match (self.damped, self.track_effort) {
            (false, false) => self.sweep_with::<false, false>(skip),
            (false, true) => self.sweep_with::<false, true>(skip),
            (true, false) => self.sweep_with::<true, false>(skip),
            (true, true) => self.sweep_with::<true, true>(skip),
        }
    }

    /// The sweep, monomorphised on internal damping `D` and effort tracking `E`.
    fn sweep_with<const D: bool, const E: bool>(&mut self, skip: Option<usize>) {
        let k = self.cells;
        if D {
            // Predictor: the node solve without the dashpots; the boundary and skipped nodes
            // keep last step's speed.
            let it = self.pred[1..k].iter_mut().zip(
                self.down[1..k]
                    .iter()
                    .zip(&self.up[1..k])
                    .zip(self.cap[1..k].iter().zip(&self.coef[1..k])),
            );
            for (p, ((a, b), (cap, c))) in it {
                *p = coulomb_speed(a - b + c.src, *cap, c.inv_k0);
            }
            self.pred[0] = self.vel[0];
            self.pred[k] = self.vel[k];
            if let Some(j) = skip.filter(|&j| j < k) {
                self.pred[j] = self.vel[j];
            }
        }
        let (lo, hi) = match skip {
            Some(j) if (1..k).contains(&j) => ((1, j), (j + 1, k)),
            _ => ((1, k), (k, k)),
        };
        for (a, b) in [lo, hi] {
            if a < b {
                segment::<D, E>(
                    &self.down[a..b],
                    &self.up[a..b],
                    &self.cap[a..b],
                    &self.coef[a..b],
                    &self.pred[a - 1..b - 1],
                    &self.pred[a + 1..b + 1],
                    &mut self.down_next[a + 1..b + 1],
                    &mut self.up_next[a - 1..b - 1],
                    &mut self.vel[a..b],
                    &mut self.effort[a..b],
                );
            }
        }
    }

    /// The top node's load law `e = b + k·v`: (b, k) with b the arriving invariant less the
    /// internal dashpot's pull of node 1, k = Z₀ + D₀ + c₀. The effort e is what the top must
    /// apply (torque at the quill, or compression at the hook).
    pub(crate) fn top_law(&self) -> (f64, f64) {
        (
            self.up[0] - self.visc[0] * self.vel[1],
            self.z[0] + self.drag[0] + self.visc[0],
        )
    }

    /// The bottom node's law `k·v + (bottom load) = a`: (a, k) with a the arriving invariant plus
    /// the internal dashpot's drive from node K−1, k = Z_{K−1} + D_K + c_{K−1}.
    pub(crate) fn bottom_law(&self) -> (f64, f64) {
        let k = self.cells;
        (
            self.down[k] + self.visc[k - 1] * self.vel[k - 1],
            self.z[k - 1] + self.drag[k] + self.visc[k - 1],
        )
    }

    /// The top node moves at `v`: send the down-going wave; returns the effort just below it.
    pub(crate) fn emit_top(&mut self, v: f64) -> f64 {
        let b = self.up[0];
        let e = b + self.z[0] * v;
        self.down_next[1] = e + self.z[0] * v;
        self.vel[0] = v;
        self.effort[0] = e;
        e
    }

    /// The bottom node moves at `v`: send the up-going wave; returns the effort just above it.
    pub(crate) fn emit_bottom(&mut self, v: f64) -> f64 {
        let k = self.cells;
        let a = self.down[k];
        let e = a - self.z[k - 1] * v;
        self.up_next[k - 1] = e - self.z[k - 1] * v;
        self.vel[k] = v;
        self.effort[k] = e;
        e
    }

    /// Incoming invariants (from above, from below) of interior node `j`.
    pub(crate) fn incoming(&self, j: usize) -> (f64, f64) {
        (self.down[j], self.up[j])
    }

    /// Interior node `j` is split: the side above moves at `v_above`, the side below at
    /// `v_below` (a mud motor); `e` is the effort both sides carry.
    pub(crate) fn emit_split(&mut self, j: usize, v_above: f64, v_below: f64, e: f64) {
        self.up_next[j - 1] = e - self.z[j - 1] * v_above;
        self.down_next[j + 1] = e + self.z[j] * v_below;
        self.vel[j] = v_below;
        self.effort[j] = e;
    }

    /// End the step: the outgoing invariants become next step's incoming ones.
    pub(crate) fn commit(&mut self) {
        std::mem::swap(&mut self.down, &mut self.down_next);
        std::mem::swap(&mut self.up, &mut self.up_next);
    }

    /// Point the friction nodes' interpolation at the nodes of `other` (the other motion).
    pub(crate) fn link(&mut self, other: &Line) {
        let itp = Interp::new(other, &self.depth_m);
        self.fric.idx = itp.idx;
        self.fric.w = itp.w;
    }

    /// Set this step's wall-friction capacities (see `crate::sim`: the Coulomb force μ·n·ℓ split
    /// along the sliding velocity). `other` is the other motion's line: for the torsional line it
    /// gives the tension and the axial speed, for the axial line the angular speed.
    pub(crate) fn update_caps(&mut self, other: &Line, fam: Family) {
        let n = self.cells + 1;
        let f = &mut self.fric;
        let lo = f.lo.min(n);
        // The other line's values at this line's nodes (tension positive: −effort).
        let (ov, oe) = (&other.vel[..], &other.effort[..]);
        let gather = f.x[lo..n]
            .iter_mut()
            .zip(f.t[lo..n].iter_mut())
            .zip(f.idx[lo..n].iter().zip(&f.w[lo..n]));
        match fam {
            Family::Torsion => {
                for ((x, t), (&i, &w)) in gather {
                    if let (Some(&[v0, v1]), Some(&[e0, e1])) = (ov.get(i..i + 2), oe.get(i..i + 2))
                    {
                        *x = v0 + w * (v1 - v0);
                        *t = -(e0 + w * (e1 - e0));
                    }
                }
            }
            Family::Axial => {
                for (((x, t), (&i, &w)), e) in gather.zip(&self.effort[lo..n]) {
                    if let Some(&[v0, v1]) = ov.get(i..i + 2) {
                        *x = v0 + w * (v1 - v0);
                    }
                    *t = -e;
                }
            }
        }
        let it = self.cap[lo..n].iter_mut().zip(
            self.vel[lo..n]
                .iter()
                .zip(f.t[lo..n].iter().zip(&f.x[lo..n]))
                .zip(f.geo[lo..n].iter()),
        );
        let torsion = fam == Family::Torsion;
        for (cap, ((vel, (t, x)), g)) in it {
            // Torsion: own sliding speed r·ω, other the axial speed, capacity × r (a torque);
            // axial: own u̇, other r·ω.
            let (own, oth, scale) = if torsion {
                (g.radius_m * vel, *x, g.radius_m)
            } else {
                (*vel, g.radius_m * x, 1.0)
            };
            let (a, b) = (t * g.g1, g.g0 - t * g.g2);
            let nn = a * a + b * b;
            let ss = own * own + oth * oth;
            // At rest (both below 10 µm/s) each direction may hold the full capacity.
            let q = if ss < 1e-10 { nn } else { own * own * nn / ss };
            *cap = scale * g.mu * q.sqrt();
        }
    }

    /// Index of the node nearest to measured depth `md_m`.
    pub(crate) fn node_at(&self, md_m: f64) -> usize {
        let h = self.depth_m[1];
        ((md_m / h).round().max(0.0) as usize).min(self.cells)
    }
}

/// The node speed of `k·v + F = p`, F ∈ cap·Sgn(v) (branch-free form of
/// `crate::node::coulomb`), with `inv_k` = 1/k.
#[inline(always)]
fn coulomb_speed(p: f64, cap: f64, inv_k: f64) -> f64 {
    let m = p.abs() - cap;
    let m = if m > 0.0 { m } else { 0.0 };
    m.copysign(p) * inv_k
}

/// The interior node solve over one run of nodes (slices aligned on the node: `p_above` /
/// `p_below` are the predicted speeds of the neighbours, `dn` / `un` the outgoing invariants).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn segment<const D: bool, const E: bool>(
    down: &[f64],
    up: &[f64],
    cap: &[f64],
    coef: &[Coef],
    p_above: &[f64],
    p_below: &[f64],
    dn: &mut [f64],
    un: &mut [f64],
    vel: &mut [f64],
    eff: &mut [f64],
) {
    let n = down.len();
    let (up, cap, coef) = (&up[..n], &cap[..n], &coef[..n]);
    let (p_above, p_below) = (&p_above[..n], &p_below[..n]);
    let (dn, un, vel, eff) = (&mut dn[..n], &mut un[..n], &mut vel[..n], &mut eff[..n]);
    for i in 0..n {
        let c = &coef[i];
        let (a, b) = (down[i], up[i]);
        let mut p = a - b + c.src;
        if D {
            p += c.cu * p_above[i] + c.cd * p_below[i];
        }
        let v = coulomb_speed(p, cap[i], c.inv_k);
        dn[i] = b + c.z2d * v;
        un[i] = a - c.z2u * v;
        vel[i] = v;
        if E {
            eff[i] = 0.5 * (a + b + 0.5 * (c.z2d - c.z2u) * v);
        }
    }
}

/// Coefficients of an interior node (see the module head).
#[derive(Debug, Clone, Copy, Default)]
struct Coef {
    /// 1 / (Z_up + Z_down + D_j + c_{j−1} + c_j).
    inv_k: f64,
    /// 1 / (Z_up + Z_down + D_j): the predictor's (without the dashpots).
    inv_k0: f64,
    /// 2·Z_up.
    z2u: f64,
    /// 2·Z_down.
    z2d: f64,
    /// Lumped source S_j.
    src: f64,
    /// Dashpot of the cell above, c_{j−1}.
    cu: f64,
    /// Dashpot of the cell below, c_j.
    cd: f64,
}

/// Wall-friction data of a line, per node from `lo` to the bottom (nodes without friction have
/// μ = 0 or no normal force and get a zero capacity).
#[derive(Debug, Clone)]
struct Friction {
    lo: usize,
    geo: Vec<NodeGeo>,
    idx: Vec<usize>,
    w: Vec<f64>,
    /// Scratch: tension at the nodes this step, N.
    t: Vec<f64>,
    /// Scratch: the other motion's speed at the nodes this step.
    x: Vec<f64>,
}

impl Friction {
    fn new(geo: &[NodeGeo], lo: usize) -> Self {
        let n = geo.len();
        Self {
            lo,
            geo: geo.to_vec(),
            idx: vec![0; n],
            w: vec![0.0; n],
            t: vec![0.0; n],
            x: vec![0.0; n],
        }
    }
}

/// Linear interpolation from the nodes of one line to the depths of another's nodes.
#[derive(Debug, Clone)]
pub(crate) struct Interp {
    idx: Vec<usize>,
    w: Vec<f64>,
}

impl Interp {
    /// Weights from `from`'s nodes to the node depths `to_depth_m`.
    pub(crate) fn new(from: &Line, to_depth_m: &[f64]) -> Self {
        let h = from.depth_m[1];
        let last = from.cells - 1;
        let (mut idx, mut w) = (Vec::new(), Vec::new());
        for &x in to_depth_m {
            let f = (x / h).max(0.0);
            let i = (f.floor() as usize).min(last);
            idx.push(i);
            w.push((f - i as f64).clamp(0.0, 1.0));
        }
        Self { idx, w }
    }

    /// The interpolated value of `values` (one per `from` node) at target node `j`.
    #[inline]
    pub(crate) fn at(&self, values: &[f64], j: usize) -> f64 {
        let (i, w) = (self.idx[j], self.w[j]);
        values[i] + w * (values[i + 1] - values[i])
    }
}
