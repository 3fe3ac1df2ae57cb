//! Numerical faults (issue 7): forced divergence is detected, flagged in the health bits, the
//! twin recovers, and no NaN or infinity reaches any estimate.
//!
//! * an absurd lateral perturbation (1e150 m, 1e150 m/s) of a pipe node against the stiffest
//!   Hertz wall `validate` allows (1e15 N/m^1.5): the contact force overflows, the state goes
//!   non-finite, is reset (`STATE_RECOVERED`) and the twin is back to clean health and the
//!   static hook load within the stated bound;
//! * a time step 1000× the default (dt = 0.1 s, the largest `validate` allows) with the node
//!   iteration held to 2 sweeps: steps that do not converge are flagged `NOT_CONVERGED`, every
//!   estimate stays finite;
//! * both at once on the lateral-live (eccentric) string.

use crate::common;

use common::{OMEGA, big_stack, twin};
use drilltwin::kernel::{Config, Estimate, Health, SurfaceInput, Twin};
use drilltwin::shared::config::{Initial, Solver};
use drilltwin::shared::wire::Channels;

fn finite(e: &Estimate) -> bool {
    e.f64_fields().iter().all(|x| x.is_finite())
}

/// Step with good input on every channel (so clean health is `0`, contact aside).
fn step<const N: usize>(t: &mut Twin<N>) -> Estimate {
    let mut input = SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, false);
    input.valid = Channels::all();
    input.surface_torque_nm = 5e3;
    input.hook_load_n = 1.4e6;
    let e = t.step(&input);
    assert!(finite(&e), "non-finite estimate escaped: {e:?}");
    e
}

/// Steps after the fault within which health must be clean again (0.2 s at dt = 1e-4 s).
const RECOVERY_STEPS: u64 = 2_000;

#[test]
fn overflowing_contact_is_detected_reset_and_recovered_from() {
    big_stack(|| {
        let mut cfg = Config::paper(false);
        cfg.sim.elements = 32;
        cfg.sim.initial = Initial::Steady;
        cfg.contact.hertz_stiffness_n_m1_5 = 1e15;
        let mut t = twin::<32>(&cfg);
        for _ in 0..500 {
            step(&mut t);
        }
        let hook_before = t.estimate().hook_load_n;
        t.perturb_lateral(5, [1e150, -1e150], [1e150, 1e150]);
        let mut recovered_at = None;
        let mut clean_at = None;
        for k in 1..=RECOVERY_STEPS * 5 {
            let e = step(&mut t);
            if e.health.has(Health::STATE_RECOVERED) {
                // the recovery restarts the severity window
                assert!(e.health.has(Health::SEVERITY_WINDOW_FILLING));
                recovered_at.get_or_insert(k);
                clean_at = None;
            } else if recovered_at.is_some()
                && e.health.0 & !(Health::CONTACT | Health::SEVERITY_WINDOW_FILLING) == 0
            {
                clean_at.get_or_insert(k);
            }
        }
        let r = recovered_at.expect("the divergence was not detected");
        let c = clean_at.unwrap_or_else(|| {
            panic!(
                "health never came back clean: {:#x} (diverged first at step {r})",
                t.estimate().health.0
            )
        });
        println!("divergence flagged at step {r}, health clean from step {c}");
        assert!(r <= 2, "detected only at step {r}");
        assert!(c <= r + RECOVERY_STEPS, "clean only at step {c}");
        let hook = t.estimate().hook_load_n;
        assert!(
            (hook - hook_before).abs() < 0.02 * hook_before,
            "hook load {hook} N vs {hook_before} N before the fault"
        );
    });
}

#[test]
fn huge_time_step_is_flagged_not_converged_and_stays_finite() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        cfg.sim.dt_s = 0.1;
        cfg.sim.output_hz = 1.0;
        cfg.sim.severity_window_s = 20.0;
        cfg.sim.solver = Solver::NodeIteration;
        cfg.sim.max_sweeps = 2;
        let mut t = twin::<32>(&cfg);
        let mut flagged = 0;
        for _ in 0..2_000 {
            let e = t.step(&SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, true));
            assert!(finite(&e), "non-finite estimate escaped: {e:?}");
            if e.health.has(Health::NOT_CONVERGED) {
                flagged += 1;
                assert_eq!(e.sweeps, 2);
            }
        }
        println!("dt = 0.1 s, 2 sweeps: {flagged} of 2000 steps flagged NOT_CONVERGED");
        assert!(
            flagged > 0,
            "an unconverged step at dt = 0.1 s was not flagged"
        );
        // The direct solver with a generous bound on the same absurd step: still finite.
        t.set_solver(Solver::Direct, 50, 1e-6)
            .expect("valid solver settings");
        for _ in 0..200 {
            let e = t.step(&SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, true));
            assert!(finite(&e), "non-finite estimate escaped: {e:?}");
        }
    });
}

#[test]
fn overflow_on_a_live_lateral_string_with_a_huge_step() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        cfg.sim.dt_s = 0.01;
        cfg.sim.output_hz = 10.0;
        cfg.contact.hertz_stiffness_n_m1_5 = 1e15;
        cfg.string.sections[3].eccentricity_mm = 50.0;
        let mut t = twin::<32>(&cfg);
        let mut recovered = 0;
        for k in 0..600u64 {
            if k % 100 == 50 {
                t.perturb_lateral(8, [1e200, 1e200], [-1e200, 1e200]);
            }
            let e = t.step(&SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, true));
            assert!(finite(&e), "step {k}: non-finite estimate escaped: {e:?}");
            if e.health.has(Health::STATE_RECOVERED) {
                recovered += 1;
            }
        }
        println!("eccentric string, dt = 0.01 s: {recovered} resets for 6 injected overflows");
        assert!(recovered >= 6, "only {recovered} of 6 overflows detected");
    });
}
