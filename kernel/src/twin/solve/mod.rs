//! Stage 5 of [`Twin::step`]: solve the Newmark-effective system `K̂ u = R̂` with the bit and
//! wall loads inside (MODEL.md §8), by the configured solver — the paper's bounded node iteration
//! ([`node_iteration`], §8, symmetric block Gauss–Seidel with the local nonlinearities inside
//! the sweep) or the block-tridiagonal direct solve ([`direct`], §8.4, block Thomas with the
//! local nonlinearities linearised at the current iterate). Both stop at the configured sweep
//! bound and report the final increment ε (§8.2); both converge to the same fixed point. A step
//! left above the tolerance is flagged `NOT_CONVERGED` and its last iterate accepted (§8.4).
//!
//! The helpers below are what both solvers share: the node-local bit solves (rock spring /
//! applied WOB, §3.2; stick/slip, §4, [`crate::loads::bit`]; or the depth-of-cut law,
//! [`crate::loads::cutting`], exact on both rows) on a row of the system, the
//! Newmark-consistent velocities of a trial iterate, and the increment scales of ε. The linear
//! algebra itself (chains, blocks, factorisations) is [`crate::solver`], which knows nothing of
//! the twin.

pub(super) mod direct;
pub(super) mod node_iteration;

use drilltwin_shared::config::{ConfigError, Key, Solver};
use drilltwin_shared::wire::Health;

use super::Twin;
use crate::loads::bit::{self, History};
use crate::loads::cutting;
use crate::solver::V4;

/// Relative floor of the convergence measure (MODEL.md §8.2: absolute floors ≈ 1e-12).
pub(super) const INC_FLOOR: f64 = 1e-12;

impl<const N: usize> Twin<N> {
    /// Stage 5: run the configured solver from the predictor; flag a step left above the
    /// tolerance. Returns (sweeps or iterations, final ε; `f64::MAX` for a non-finite one).
    #[inline]
    pub(super) fn solve(&mut self, health: &mut Health) -> (u32, f64) {
        let (sweeps, residual) = match self.solver {
            Solver::NodeIteration => self.solve_node_iteration(),
            Solver::Direct => self.solve_direct(),
        };
        // A non-finite convergence measure is as unconverged as it gets (and must not reach
        // the estimate).
        let residual = if residual.is_finite() {
            residual
        } else {
            f64::MAX
        };
        if residual > self.tolerance {
            health.0 |= Health::NOT_CONVERGED;
        }
        (sweeps, residual)
    }

    /// Switch the solver, its sweep bound and tolerance at run time (e.g. to degrade gracefully,
    /// or to compare solvers from the same state). Out-of-range values are rejected.
    pub fn set_solver(
        &mut self,
        solver: Solver,
        max_sweeps: u32,
        tolerance: f64,
    ) -> Result<(), ConfigError> {
        if !(1..=1000).contains(&max_sweeps) {
            return Err(ConfigError::OutOfRange {
                key: Key {
                    path: "sim.max_sweeps",
                    section: None,
                },
                value: max_sweeps as f64,
                min: 1.0,
                max: 1000.0,
            });
        }
        if !tolerance.is_finite() || !(1e-15..=1.0).contains(&tolerance) {
            return Err(ConfigError::OutOfRange {
                key: Key {
                    path: "sim.tolerance",
                    section: None,
                },
                value: tolerance,
                min: 1e-15,
                max: 1.0,
            });
        }
        self.solver = solver;
        self.max_sweeps = max_sweeps;
        self.tolerance = tolerance;
        self.work.factored_step = u64::MAX;
        self.refresh_lateral();
        Ok(())
    }

    // ---------------------------------------------------------------------------------------
    // Helpers shared by both solvers

    /// History of node i's axial DOF.
    pub(super) fn ax_hist(&self, i: usize) -> History {
        self.ax.history(i)
    }

    /// History of node i's torsional DOF.
    pub(super) fn to_hist(&self, i: usize) -> History {
        self.to.history(i)
    }

    /// Node-local axial solve of the bit (rock spring / applied force) for the displacement
    /// `above` of the node above it. Returns (displacement, bit force).
    pub(super) fn bit_axial_local(&self, above: f64) -> (f64, f64) {
        let b = N - 1;
        let rhs = self.work.ax_r[b] - self.sys.ax_hat.o[b] * above;
        self.bit_axial_row(self.sys.ax_hat.d[b], rhs)
    }

    /// Solve the bit's axial row `k̂ u = rhs − F_bit(u)` (a node-local row, or the chain
    /// condensed onto the bit). Returns (u, bit force).
    pub(super) fn bit_axial_row(&self, khat: f64, rhs: f64) -> (f64, f64) {
        let b = N - 1;
        if let Some(law) = &self.model.cut {
            let r = self.cut_axial_row(law, khat, rhs);
            return (r.u, r.force);
        }
        let l = self.loads;
        bit::solve_axial(
            self.model.bit_axial,
            &self.nm,
            khat,
            rhs,
            self.ax_hist(b),
            l.rock_u,
            l.rock_v,
            l.harmonic,
            l.w_applied,
        )
    }

    /// The bit force used in the bit torque: dynamic (current iterate) or the applied W(t).
    pub(super) fn torque_wob(&self) -> f64 {
        if self.model.dynamic_wob {
            self.work.bit_force
        } else {
            self.loads.w_applied
        }
    }

    /// Node-local stick/slip solve of the bit (MODEL.md §4) for the twist `above` of the node
    /// above it and bit force `w`.
    pub(super) fn bit_torsion_local(&self, above: f64, w: f64) -> bit::TorsionResult {
        let b = N - 1;
        let rhs = self.work.to_r[b] - self.sys.to_hat.o[b] * above;
        self.bit_torsion_row(self.sys.to_hat.d[b], rhs, w)
    }

    /// Stick/slip solve of the bit's torsional row `k̂ φ = rhs − T_bit(φ)` (a node-local row, or
    /// the chain condensed onto the bit) for bit force `w`.
    pub(super) fn bit_torsion_row(&self, khat: f64, rhs: f64, w: f64) -> bit::TorsionResult {
        let b = N - 1;
        if let Some(law) = &self.model.cut {
            // The depth-of-cut law takes the depth of cut and wear-flat force of the axial
            // solve of this iterate (`w` is that solve's bit force).
            let (d_n, w_f) = self.cut_state(law);
            return cutting::solve_torsion(
                law,
                &self.nm,
                khat,
                rhs,
                self.to_hist(b),
                self.loads.omega,
                d_n,
                w_f,
            );
        }
        bit::solve_torsion(
            &self.model.bit,
            &self.nm,
            khat,
            rhs,
            self.to_hist(b),
            self.loads.omega,
            w,
            self.stuck,
        )
    }

    /// Lateral velocity at node i for a trial displacement.
    pub(super) fn la_velocity(&self, i: usize, x: &V4) -> V4 {
        self.nm
            .velocity(*x, self.la.x[i], self.la.v[i], self.la.a[i])
    }

    /// Absolute speed of node i for a trial twist.
    pub(super) fn spin(&self, i: usize, phi: f64) -> f64 {
        self.loads.omega
            + self
                .nm
                .velocity(phi, self.to.x[i], self.to.v[i], self.to.a[i])
    }

    /// Absolute axial speed of node i for a trial displacement: the stored (relative to the
    /// top) speed plus the top's feed speed (the stretch formulation; the wall friction acts on
    /// the absolute sliding).
    pub(super) fn axial_speed(&self, i: usize, u: f64) -> f64 {
        self.loads.top_v
            + self
                .nm
                .velocity(u, self.ax.x[i], self.ax.v[i], self.ax.a[i])
    }

    /// Magnitudes max|x| of the current iterate for translations and rotations.
    pub(super) fn state_scales(&self) -> (f64, f64) {
        let (mut tr, mut rot) = (0.0f64, 0.0f64);
        for i in 0..N {
            tr = tr.max(libm::fabs(self.work.ax_x[i]));
            rot = rot.max(libm::fabs(self.work.to_x[i]));
            let x = self.work.la_x[i];
            tr = tr.max(libm::fabs(x[0])).max(libm::fabs(x[1]));
            rot = rot.max(libm::fabs(x[2])).max(libm::fabs(x[3]));
        }
        (tr, rot)
    }

    /// Increment scales max|x − x_t| for translations and rotations at the current iterate.
    pub(super) fn increment_scales(&self) -> (f64, f64) {
        let (mut tr, mut rot) = (0.0f64, 0.0f64);
        for i in 0..N {
            tr = tr.max(libm::fabs(self.work.ax_x[i] - self.ax.x[i]));
            rot = rot.max(libm::fabs(self.work.to_x[i] - self.to.x[i]));
        }
        if self.lateral_live {
            for i in 0..N {
                let d = self.work.la_x[i] - self.la.x[i];
                tr = tr.max(libm::fabs(d[0])).max(libm::fabs(d[1]));
                rot = rot.max(libm::fabs(d[2])).max(libm::fabs(d[3]));
            }
        }
        (tr.max(INC_FLOOR), rot.max(INC_FLOOR))
    }

    /// Lateral (v̇, ẇ) of node i for a trial lateral displacement.
    pub(super) fn la_pos_vel(&self, i: usize, x: &V4) -> [f64; 2] {
        let v = self.la_velocity(i, x);
        [v[0], v[1]]
    }
}
