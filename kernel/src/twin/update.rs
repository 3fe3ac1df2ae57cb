//! Stage 6 of [`Twin::step`]: the Newmark update (MODEL.md §7, eqs. 11–12) of every DOF group
//! from the solved displacements, `ü' = a0 (u' − u) − a2 u̇ − a3 ü`, `u̇' = u̇ + a6 ü + a7 ü'`,
//! and the bit's stick state for the next step (before it, the depth-of-cut law's rock is cut
//! by the solved step, `cut.rs`): the same generic [`Newmark::update`] for the
//! scalar groups and the lateral 4-vectors; the lateral group only while it is live (it is
//! exactly zero otherwise).

use super::Twin;
#[cfg(doc)]
use crate::newmark::Newmark;

impl<const N: usize> Twin<N> {
    /// Stage 6: end-of-step displacements, velocities and accelerations.
    #[inline]
    pub(super) fn update(&mut self) {
        // The depth-of-cut law's profile is cut by the solved step (start and end positions).
        self.cut_rock();
        let nm = self.nm;
        for i in 0..N {
            (self.ax.x[i], self.ax.v[i], self.ax.a[i]) =
                nm.update(self.work.ax_x[i], self.ax.x[i], self.ax.v[i], self.ax.a[i]);
            (self.to.x[i], self.to.v[i], self.to.a[i]) =
                nm.update(self.work.to_x[i], self.to.x[i], self.to.v[i], self.to.a[i]);
        }
        if self.lateral_live {
            for i in 0..N {
                (self.la.x[i], self.la.v[i], self.la.a[i]) =
                    nm.update(self.work.la_x[i], self.la.x[i], self.la.v[i], self.la.a[i]);
            }
        }
        self.stuck = self.work.bit_stuck;
    }
}
