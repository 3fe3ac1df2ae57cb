//! Kernel properties from the test list (items 3, 5, 6, 8, 9) at the twin level:
//! node iteration vs direct solve, the sweep bound, contact, stick/slip at the bit,
//! determinism, bad input and recovery from a non-finite state.

use crate::common;

use common::{OMEGA, big_stack, run, twin};
use drilltwin::kernel::{Config, Health, Probe, SurfaceInput};
use drilltwin::shared::config::{BitAxial, Solver};
use drilltwin::shared::wire::Channels;

fn state_vec<const N: usize>(t: &drilltwin::kernel::Twin<N>) -> (Vec<f64>, Vec<f64>) {
    let tr = t
        .nodes()
        .flat_map(|n| [n.u_m, n.lateral_m[0], n.lateral_m[1]])
        .collect();
    let rot = t
        .nodes()
        .flat_map(|n| [n.twist_rad, n.bending_rad[0], n.bending_rad[1]])
        .collect();
    (tr, rot)
}

/// Largest |x_i − y_i|.
fn max_abs_diff(x: &[f64], y: &[f64]) -> f64 {
    x.iter()
        .zip(y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// The paper case at 64 elements and `dt_s`, started from the steady state, with a 20 mm
/// eccentric mass on every BHA section (live lateral DOFs, wall contact).
fn eccentric_bha_case(dt_s: f64) -> Config {
    let mut c = Config::paper(true);
    c.sim.elements = 64;
    c.sim.dt_s = dt_s;
    c.sim.initial = drilltwin::shared::config::Initial::Steady;
    for s in c.string.sections.iter_mut() {
        if s.kind.is_bha() {
            s.eccentricity_mm = 20.0;
        }
    }
    c
}

/// Put the node at the top of the BHA 1 mm into the wall, moving outward at 0.5 m/s.
fn throw_bha_top_into_wall(t: &mut drilltwin::kernel::Twin<64>) {
    let i = t.model().bha_top.expect("paper BHA");
    let r = t.model().wall[i].expect("wall").clearance + 1e-3;
    t.perturb_lateral(i, [r, 0.0], [0.5, 0.0]);
}

/// Item 3: converged node iteration equals the direct block-tridiagonal solve to 1e-6 relative
/// (on the step increment), both on the linear system and with the bit nonlinearities active.
#[test]
fn node_iteration_converged_equals_direct_solve() {
    big_stack(|| {
        for linear in [true, false] {
            let mut base = Config::paper(true);
            base.sim.elements = 64;
            base.sim.tolerance = 1e-13;
            base.sim.max_sweeps = 400;
            if linear {
                // No friction, force-controlled bit: the step is a linear solve.
                base.bit_rock.mu_c = 0.0;
                base.bit_rock.mu_s = 0.0;
                base.bit_rock.axial_model = BitAxial::Force;
            }
            // Warm up with the direct solver into a rotating, tool-loaded state.
            let mut warm = base.clone();
            warm.sim.solver = Solver::Direct;
            let mut a = twin::<64>(&warm);
            run(&mut a, 25_000, OMEGA, 140e3, true, 1000);
            let mut b = a.clone();
            let before = state_vec(&a);
            let input = SurfaceInput::new(a.time() + a.dt(), OMEGA, 140e3, true);
            let ea = a.step(&input);
            b.set_solver(Solver::NodeIteration, 400, 1e-13).unwrap();
            let eb = b.step(&input);
            assert!(
                !eb.health.has(Health::NOT_CONVERGED),
                "node iteration did not converge: {eb:?}"
            );
            let (ta, ra) = state_vec(&a);
            let (tb, rb) = state_vec(&b);
            let (inc_t, inc_r) = (max_abs_diff(&ta, &before.0), max_abs_diff(&ra, &before.1));
            let err_t = max_abs_diff(&ta, &tb) / inc_t;
            let err_r = max_abs_diff(&ra, &rb) / inc_r;
            println!(
                "linear {linear}: sweeps {} vs iterations {}; rel. diff translations {err_t:.2e} rotations {err_r:.2e}",
                eb.sweeps, ea.sweeps
            );
            assert!(
                err_t < 1e-6 && err_r < 1e-6,
                "node iteration differs from direct: {err_t:e} {err_r:e}"
            );
            assert!(
                (ea.bit_torque_nm - eb.bit_torque_nm).abs()
                    <= 1e-6 * ea.bit_torque_nm.abs().max(1.0)
            );
        }
    });
}

/// Item 3 with wall contact live: eccentric BHA sections and the node at the top of the BHA
/// thrown into the wall, then 0.2 s of settling (as `drilltwin bench step`'s contact case), so
/// the direct solver linearises the contact loads and refactors the lateral and torsional
/// chains from the first contact row down on every iteration. Its converged steps equal
/// converged node iteration, step after step. (The impact step itself is not compared: there
/// the direct iteration can fail to converge — see benches/README.md.)
#[test]
fn direct_with_contact_equals_node_iteration() {
    big_stack(|| {
        let mut base = eccentric_bha_case(1e-4);
        base.sim.tolerance = 1e-12;
        base.sim.max_sweeps = 400;
        let mut a = twin::<64>(&base);
        throw_bha_top_into_wall(&mut a);
        run(&mut a, 2_000, OMEGA, 140e3, true, 1000);
        let mut contact_steps = 0;
        for _ in 0..300 {
            let mut b = a.clone();
            b.set_solver(Solver::NodeIteration, 400, 1e-12).unwrap();
            let input = SurfaceInput::new(a.time() + a.dt(), OMEGA, 140e3, true);
            let before = state_vec(&a);
            let ea = a.step(&input);
            let eb = b.step(&input);
            assert!(!ea.health.has(Health::NOT_CONVERGED), "direct: {ea:?}");
            assert!(
                !eb.health.has(Health::NOT_CONVERGED),
                "node iteration: {eb:?}"
            );
            contact_steps += usize::from(ea.health.has(Health::CONTACT));
            let (ta, ra) = state_vec(&a);
            let (tb, rb) = state_vec(&b);
            let err_t = max_abs_diff(&ta, &tb) / max_abs_diff(&ta, &before.0).max(1e-12);
            let err_r = max_abs_diff(&ra, &rb) / max_abs_diff(&ra, &before.1).max(1e-12);
            assert!(
                err_t < 1e-6 && err_r < 1e-6,
                "t = {}: direct differs from node iteration: {err_t:e} {err_r:e}",
                a.time()
            );
        }
        assert!(
            contact_steps > 100,
            "contact on only {contact_steps} of 300 steps"
        );
    });
}

/// Item 3: with a tight bound the node iteration stops exactly at the bound and flags the step.
#[test]
fn node_iteration_stops_at_the_bound_and_flags() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 64;
        cfg.sim.solver = Solver::NodeIteration;
        // The node iteration's operating point (README: defaults): at the default 1 ms the
        // Gauss–Seidel sweeps do not converge within a practical bound.
        cfg.sim.dt_s = 1e-4;
        cfg.sim.max_sweeps = 2;
        cfg.sim.tolerance = 1e-12;
        let mut t = twin::<64>(&cfg);
        let es = run(&mut t, 2000, OMEGA, 140e3, true, 1);
        assert!(es.iter().all(|e| e.sweeps <= 2));
        let flagged: Vec<_> = es
            .iter()
            .filter(|e| e.health.has(Health::NOT_CONVERGED))
            .collect();
        assert!(!flagged.is_empty());
        for e in &flagged {
            assert_eq!(
                e.sweeps, 2,
                "a flagged step must have used exactly the bound"
            );
            assert!(e.residual > 1e-12);
            assert!(e.bit_speed_rad_s.is_finite() && e.bit_torque_nm.is_finite());
        }
        // A generous bound converges on the same steps.
        let mut cfg2 = cfg.clone();
        cfg2.sim.max_sweeps = 100;
        cfg2.sim.tolerance = 1e-6;
        let mut t2 = twin::<64>(&cfg2);
        let es2 = run(&mut t2, 2000, OMEGA, 140e3, true, 1);
        assert!(es2.iter().all(|e| !e.health.has(Health::NOT_CONVERGED)));
    });
}

/// Item 3 in the harshest contact regime we know: a 20 mm eccentric BHA started from the
/// steady state with its top node thrown into the wall settles into heavy, partly rolling
/// contact (up to ≈ 1 MN, contact points inside the friction band, nodes arriving at the wall
/// with the dashpot active). Solving torsion and lateral one after the other, the direct
/// solver left 69 % of these steps unconverged at 1 ms and 58 % at 0.1 ms, even with 30
/// iterations (the friction flipped sign from pass to pass); the coupled 5×5 contact chain with its two safeguards
/// (kernel/src/solver/direct.rs) must converge on every step at dt = 0.1 ms and on all but a
/// handful at the default 1 ms (≤ 0.2 %; 10 of 10^4 measured when this test was written),
/// within the default bound of 8 iterations.
#[test]
fn direct_converges_in_heavy_rolling_contact() {
    big_stack(|| {
        for (dt, steps, max_unconverged) in [(1e-4, 60_000u64, 0usize), (1e-3, 10_000, 20)] {
            let mut t = twin::<64>(&eccentric_bha_case(dt));
            throw_bha_top_into_wall(&mut t);
            let es = run(&mut t, steps, OMEGA, 140e3, true, 1);
            let unconverged = es
                .iter()
                .filter(|e| e.health.has(Health::NOT_CONVERGED))
                .count();
            let heavy = es.iter().filter(|e| e.max_contact_force_n > 300e3).count();
            let mean_iterations =
                es.iter().map(|e| f64::from(e.sweeps)).sum::<f64>() / es.len() as f64;
            println!(
                "dt {dt}: {unconverged} of {steps} steps unconverged, {heavy} with > 300 kN \
                 contact, mean iterations {mean_iterations:.2}"
            );
            assert!(
                heavy > es.len() / 4,
                "the regime must be heavy contact: {heavy} of {}",
                es.len()
            );
            assert!(
                unconverged <= max_unconverged,
                "dt {dt}: {unconverged} of {steps} steps unconverged"
            );
        }
    });
}

/// Item 5: a node pushed past its clearance gets the Hertz force, friction opposes sliding, and
/// the node does not tunnel through the wall.
#[test]
fn contact_pushes_back_and_does_not_tunnel() {
    big_stack(|| {
        for solver in [Solver::Direct, Solver::NodeIteration] {
            let mut cfg = Config::paper(false);
            cfg.sim.elements = 64;
            cfg.sim.solver = solver;
            cfg.sim.max_sweeps = 30;
            cfg.sim.initial = drilltwin::shared::config::Initial::Steady;
            let mut t = twin::<64>(&cfg);
            // A drill-pipe node in the middle of the pipe: clearance (333.4 − 139.7)/2 mm.
            let i = 10;
            let clearance = (333.4 - 139.7) / 2.0 * 1e-3;
            t.perturb_lateral(i, [clearance - 0.002, 0.0], [0.3, 0.0]);
            let mut max_pen: f64 = 0.0;
            let mut max_force: f64 = 0.0;
            let mut saw_friction = false;
            for k in 1..=4000u64 {
                let e = t.step(&SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, false));
                let n = t.node(i).unwrap();
                let r = (n.lateral_m[0].powi(2) + n.lateral_m[1].powi(2)).sqrt();
                max_pen = max_pen.max(r - clearance);
                max_force = max_force.max(e.max_contact_force_n);
                if n.contact_n > 0.0 {
                    // Hertz: F = K_h·pen^1.5 (+ dashpot while pressing in).
                    let pen = r - clearance;
                    assert!(pen > 0.0, "contact force without penetration at step {k}");
                    let hertz = 1.0e10 * pen.powf(1.5);
                    assert!(
                        n.contact_n >= hertz * (1.0 - 1e-6) - 1.0,
                        "step {k}: F_n {} < Hertz {hertz}",
                        n.contact_n
                    );
                    assert!(e.health.has(Health::CONTACT));
                    saw_friction = true;
                }
                assert!(e.bit_speed_rad_s.is_finite());
            }
            println!(
                "{solver:?}: max penetration {:.3} mm, max contact force {:.1} kN",
                max_pen * 1e3,
                max_force / 1e3
            );
            assert!(saw_friction, "the node never reached the wall");
            assert!(max_force > 1e3);
            // 0.3 m/s into a 1e10 N/m^1.5 wall with a ~100 m pipe node (≈ 9 t with mud and added
            // mass): the Hertz energy balance ½mv² = (2/5)K_h·pen^2.5 gives ≈ 2 mm; never through.
            assert!(max_pen > 0.0 && max_pen < 0.004, "penetration {max_pen} m");
        }
    });
}

/// Friction opposes sliding at the twin level: a node thrown against the wall is braked, so it
/// spins slower than the same node in a twin without contact.
#[test]
fn wall_friction_brakes_rotation() {
    big_stack(|| {
        let mut cfg = Config::paper(false);
        cfg.sim.elements = 64;
        cfg.sim.initial = drilltwin::shared::config::Initial::Steady;
        let mut free = twin::<64>(&cfg);
        let mut touched = free.clone();
        let i = 20;
        let clearance = free.model().wall[i].unwrap().clearance;
        let (mut spin_free, mut spin_touch, mut contact_steps) = (0.0, 0.0, 0);
        for k in 0..3000 {
            if k % 200 == 0 {
                touched.perturb_lateral(i, [clearance + 0.0005, 0.0], [0.2, 0.0]);
            }
            let inp = SurfaceInput::new(free.time() + free.dt(), OMEGA, 140e3, false);
            free.step(&inp);
            touched.step(&inp);
            spin_free += free.node(i).unwrap().speed_rad_s;
            let n = touched.node(i).unwrap();
            spin_touch += n.speed_rad_s;
            if n.contact_n > 0.0 {
                contact_steps += 1;
            }
        }
        println!(
            "node {i}: mean spin free {:.4} rad/s, with wall contact {:.4} rad/s ({contact_steps} contact steps)",
            spin_free / 3000.0,
            spin_touch / 3000.0
        );
        assert!(contact_steps > 0);
        assert!(
            spin_touch < spin_free - 1e-3,
            "wall friction must brake the spinning node"
        );
    });
}

/// Item 6: the bit stays stuck while the torque on it is below T_s and breaks free above it.
#[test]
fn bit_sticks_below_static_limit_and_breaks_free_above() {
    big_stack(|| {
        let mut cfg = Config::paper(false);
        cfg.sim.elements = 64;
        cfg.sim.dt_s = 1e-3;
        let t_s = cfg.bit_rock.mu_s * 140e3 * cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
        let mut t = twin::<64>(&cfg);
        // Slow top speed (5 rpm): the string winds up quasi-statically until the bit breaks free.
        let w = 5.0 * std::f64::consts::PI / 30.0;
        let es = run(&mut t, 20_000, w, 140e3, false, 1);
        let first_slip = es
            .iter()
            .position(|e| e.stuck == 0)
            .expect("the bit never broke free");
        assert!(first_slip > 100, "broke free at once");
        for e in &es[..first_slip] {
            assert!(
                e.bit_torque_nm.abs() <= t_s * (1.0 + 1e-9),
                "stuck bit carried {} > T_s {t_s}",
                e.bit_torque_nm
            );
            assert!(e.bit_speed_rad_s.abs() < 1e-6);
        }
        // It breaks loose when the holding torque reaches T_s (bit force ≈ W0 here).
        let before = es[first_slip - 1].bit_torque_nm;
        let bf = es[first_slip - 1].bit_force_n;
        let t_s_dyn = cfg.bit_rock.mu_s * bf * cfg.bit_rock.bit_diameter_mm * 1e-3 / 2.0;
        println!(
            "breaks free at t = {:.3} s with holding torque {before:.1} N·m (T_s = {t_s_dyn:.1})",
            es[first_slip].time_s
        );
        assert!((before - t_s_dyn).abs() < 0.02 * t_s_dyn);
        assert!(es[first_slip].bit_speed_rad_s > 0.0);
    });
}

/// Item 8: the same config and input sequence give bit-identical outputs.
#[test]
fn deterministic_bit_identical() {
    big_stack(|| {
        for solver in [Solver::Direct, Solver::NodeIteration] {
            let mut cfg = Config::paper(true);
            cfg.sim.elements = 64;
            cfg.sim.solver = solver;
            let mut a = twin::<64>(&cfg);
            let mut b = twin::<64>(&cfg);
            a.perturb_lateral(30, [0.01, 0.0], [0.3, 0.1]);
            b.perturb_lateral(30, [0.01, 0.0], [0.3, 0.1]);
            for k in 1..=15_000u64 {
                let x = k as f64 * 1e-4;
                let inp = SurfaceInput::new(
                    x,
                    OMEGA * (1.0 + 0.1 * (x * 3.0).sin()),
                    140e3,
                    k % 7000 < 5000,
                );
                let ea = a.step(&inp);
                let eb = b.step(&inp);
                assert_eq!(bytes(&ea), bytes(&eb), "diverged at step {k}");
            }
        }
    });
}

fn bytes(e: &drilltwin::kernel::Estimate) -> Vec<u8> {
    let mut v = Vec::new();
    for x in [
        e.time_s,
        e.bit_speed_rad_s,
        e.bit_torque_nm,
        e.bit_force_n,
        e.surface_torque_nm,
        e.hook_load_n,
        e.max_contact_force_n,
        e.severity,
        e.residual,
        e.bit_twist_rad,
        e.bit_angular_accel_rad_s2,
    ] {
        v.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    v.extend_from_slice(&e.health.0.to_le_bytes());
    v.extend_from_slice(&e.sweeps.to_le_bytes());
    v.push(e.stuck);
    v
}

fn all_finite(e: &drilltwin::kernel::Estimate) -> bool {
    e.f64_fields().iter().all(|x| x.is_finite())
}

/// Item 9: a stream with NaN, ±inf, negative and absurd values never panics, never yields a
/// non-finite output, and each rejected field is flagged (and its last good value held).
#[test]
fn bad_input_is_flagged_held_and_never_escapes() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        let mut t = twin::<32>(&cfg);
        let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 1e300];
        let mut k = 0u64;
        let mut time = 0.0;
        for round in 0..200 {
            for &v in &bad {
                k += 1;
                time += 1e-4;
                let good = SurfaceInput::new(time, OMEGA, 140e3, true);
                // one bad field at a time, cycling through the fields
                let mut inp = good;
                let field = (round + k as usize) % 5;
                let expect = match field {
                    0 => {
                        inp.surface_speed_rad_s = v;
                        Health::HELD_SPEED
                    }
                    1 => {
                        inp.wob_setpoint_n = v;
                        Health::HELD_WOB
                    }
                    2 => {
                        inp.surface_torque_nm = if v == -1.0 { -1e12 } else { v };
                        inp.valid = Channels(inp.valid.0 | Channels::TORQUE);
                        Health::HELD_TORQUE
                    }
                    3 => {
                        inp.hook_load_n = v;
                        inp.valid = Channels(inp.valid.0 | Channels::HOOK_LOAD);
                        Health::HELD_HOOK_LOAD
                    }
                    _ => {
                        inp.time_s = if v == -1.0 || v == 1e300 { -5.0 } else { v };
                        Health::HELD_TIME
                    }
                };
                let e = t.step(&inp);
                assert!(
                    all_finite(&e),
                    "non-finite output for field {field} = {v}: {e:?}"
                );
                assert!(
                    e.health.has(expect),
                    "field {field} = {v} not flagged: {:#x}",
                    e.health.0
                );
                assert!(e.health.has(Health::INPUT_REJECTED));
                if field == 0 {
                    assert_eq!(e.surface_speed_rad_s, OMEGA, "speed not held");
                }
            }
            // and a good sample clears the flags
            time += 1e-4;
            let mut g = SurfaceInput::new(time, OMEGA, 140e3, true);
            g.valid = Channels::all();
            g.hook_load_n = 1.4e6;
            g.surface_torque_nm = 5e3;
            let e = t.step(&g);
            assert!(!e.health.has(Health::INPUT_REJECTED), "{:#x}", e.health.0);
        }
        // Every channel invalid: all held, none rejected, still finite.
        let mut none = SurfaceInput::new(time + 1e-4, f64::NAN, f64::NAN, true);
        none.valid = Channels(0);
        let e = t.step(&none);
        assert!(all_finite(&e));
        assert!(
            e.health.has(Health::HELD_SPEED)
                && e.health.has(Health::HELD_WOB)
                && !e.health.has(Health::INPUT_REJECTED)
        );
    });
}

/// A non-finite state (forced by an absurd perturbation) is detected, flagged, and the twin
/// recovers to its defined steady state; NaN never reaches an output.
#[test]
fn non_finite_state_recovers() {
    big_stack(|| {
        let mut cfg = Config::paper(false);
        cfg.sim.elements = 32;
        let mut t = twin::<32>(&cfg);
        run(&mut t, 1000, OMEGA, 140e3, false, 1000);
        t.perturb_lateral(5, [1e300, 1e300], [1e300, -1e300]);
        let mut recovered = false;
        for _ in 0..2000 {
            let e = t.step(&SurfaceInput::new(t.time() + t.dt(), OMEGA, 140e3, false));
            assert!(all_finite(&e), "{e:?}");
            recovered |= e.health.has(Health::STATE_RECOVERED);
        }
        assert!(recovered, "the non-finite state was not flagged");
        let e = t.estimate();
        assert!(
            (e.hook_load_n / 1e3 - 1422.3).abs() < 20.0,
            "not back to a sane state: {e:?}"
        );
        let bit = t.probe(Probe::Bit);
        assert!(bit.speed_rad_s.is_finite());
    });
}

/// A single far-future time stamp (a glitch) is rejected, and once the rig clock has stayed
/// behind it for `TIME_REANCHOR_STEPS` steps the clock is accepted again: before, the glitch was
/// held forever and every later input was flagged HELD_TIME | INPUT_REJECTED (found by the input
/// property test, tests/robustness/kernel_input_props.rs).
#[test]
fn far_future_time_glitch_is_not_held_forever() {
    use drilltwin::kernel::twin::TIME_REANCHOR_STEPS;
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        let mut t = twin::<32>(&cfg);
        let dt = t.dt();
        run(&mut t, 10, OMEGA, 140e3, true, 10);
        let clock = |k: u64| 10.0 * dt + k as f64 * dt;
        // The glitch itself is finite and ahead: accepted (nothing tells it from a feed gap).
        let e = t.step(&SurfaceInput::new(1e300, OMEGA, 140e3, true));
        assert!(!e.health.has(Health::HELD_TIME));
        assert_eq!(e.input_time_s, 1e300);
        for k in 1..=u64::from(TIME_REANCHOR_STEPS) + 5 {
            let e = t.step(&SurfaceInput::new(clock(k), OMEGA, 140e3, true));
            assert!(all_finite(&e));
            if k < u64::from(TIME_REANCHOR_STEPS) {
                assert!(
                    e.health.has(Health::HELD_TIME) && e.health.has(Health::INPUT_REJECTED),
                    "step {k}: {:#x}",
                    e.health.0
                );
                assert_eq!(e.input_time_s, 1e300, "held time");
            } else {
                assert!(!e.health.has(Health::HELD_TIME), "step {k}: still held");
                assert!(!e.health.has(Health::INPUT_REJECTED));
                assert_eq!(e.input_time_s, clock(k), "re-anchored on the rig clock");
            }
        }
        // An isolated backwards glitch is still rejected, and the run count restarts after it.
        let k = u64::from(TIME_REANCHOR_STEPS) + 6;
        let e = t.step(&SurfaceInput::new(clock(k) - 1.0, OMEGA, 140e3, true));
        assert!(e.health.has(Health::HELD_TIME) && e.input_time_s == clock(k - 1));
        let e = t.step(&SurfaceInput::new(clock(k + 1), OMEGA, 140e3, true));
        assert!(!e.health.has(Health::HELD_TIME) && e.input_time_s == clock(k + 1));
    });
}

/// `input.max_wob_kn` (default 1000 kN, shared/src/config.rs): a WOB set-point 1 N above it
/// is rejected — flagged `HELD_WOB | INPUT_REJECTED` and nothing else, the last good set-point
/// held, so the twin's estimate is bit for bit that of a twin fed the good set-point — while
/// one exactly at the limit is accepted. The paper case's W0 is far inside the limit.
#[test]
fn wob_just_above_the_limit_is_rejected_and_held() {
    big_stack(|| {
        let mut cfg = Config::paper(true);
        cfg.sim.elements = 32;
        assert_eq!(cfg.input.max_wob_kn, 1000.0);
        assert!(cfg.operation.wob_kn <= 0.2 * cfg.input.max_wob_kn);
        let limit_n = cfg.input.max_wob_kn * 1e3;
        let w0 = cfg.operation.wob_kn * 1e3;
        let mut t = twin::<32>(&cfg);
        run(&mut t, 500, OMEGA, w0, true, 500);
        let mut reference = t.clone();
        let input_flags = Health::INPUT_MASK;
        // Every channel valid, so that only the WOB can raise an input flag.
        let input = |time: f64, wob_n: f64| {
            let mut i = SurfaceInput::new(time, OMEGA, wob_n, true);
            i.valid = Channels::all();
            i.surface_torque_nm = 5e3;
            i.hook_load_n = 1.4e6;
            i
        };
        let dt = t.dt();
        let t0 = t.time();
        for k in 1..=200u64 {
            let time = t0 + k as f64 * dt;
            let e = t.step(&input(time, limit_n + 1.0));
            let r = reference.step(&input(time, w0));
            assert_eq!(
                e.health.0 & input_flags,
                Health::HELD_WOB | Health::INPUT_REJECTED,
                "step {k}: health {:#x}",
                e.health.0
            );
            assert_eq!(e.health.0 & !input_flags, r.health.0 & !input_flags);
            assert_eq!(
                bytes_without_health(&e),
                bytes_without_health(&r),
                "step {k}"
            );
        }
        // At the limit: accepted (no input flag), and it changes the physics.
        let time = t0 + 201.0 * dt;
        let e = t.step(&input(time, limit_n));
        let r = reference.step(&input(time, w0));
        assert_eq!(e.health.0 & input_flags, 0, "health {:#x}", e.health.0);
        assert_ne!(bytes_without_health(&e), bytes_without_health(&r));
    });
}

fn bytes_without_health(e: &drilltwin::kernel::Estimate) -> Vec<u64> {
    e.f64_fields().iter().map(|x| x.to_bits()).collect()
}
