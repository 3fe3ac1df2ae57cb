//! [`Config::validate`]: every field checked up front, the first error wins, so that a validated
//! config can never produce a non-finite or unstable model.

use super::*;

pub(super) fn check(key: Key, value: f64, min: f64, max: f64) -> Result<(), ConfigError> {
    if !value.is_finite() {
        return Err(ConfigError::NonFinite {
            key,
            value,
            min,
            max,
        });
    }
    if value < min || value > max {
        return Err(ConfigError::OutOfRange {
            key,
            value,
            min,
            max,
        });
    }
    Ok(())
}

/// Smallest positive value used as an exclusive lower bound in range checks.
const TINY: f64 = f64::MIN_POSITIVE;

impl Config {
    /// Check every field; the first error found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = Key::top;
        check(
            k("well.mud_density_g_cm3"),
            self.well.mud_density_g_cm3,
            0.0,
            3.0,
        )?;
        if let Some(h) = self.well.hole_diameter_mm {
            check(k("well.hole_diameter_mm"), h, TINY, 2000.0)?;
        }
        let m = &self.material;
        check(
            k("material.youngs_modulus_gpa"),
            m.youngs_modulus_gpa,
            1.0,
            1000.0,
        )?;
        check(k("material.poisson_ratio"), m.poisson_ratio, 0.0, 0.499)?;
        // The string must not be lighter than the mud (buoyed weight ≥ 0): a lighter one is a
        // unit mistake, and it used to be accepted (a string that floats, in compression).
        let mud_kg_m3 = self.well.mud_density_g_cm3 * crate::units::G_CM3;
        check(
            k("material.density_kg_m3"),
            m.density_kg_m3,
            mud_kg_m3.max(100.0),
            30000.0,
        )?;
        check(
            k("string.bha_refinement"),
            self.string.bha_refinement,
            1.0,
            1000.0,
        )?;

        let secs = &self.string.sections;
        match secs.last() {
            Some(s) if s.kind == SectionKind::Bit => {}
            _ => return Err(ConfigError::NoBit),
        }
        for (i, s) in secs.iter().enumerate() {
            if s.kind == SectionKind::Bit && i + 1 != secs.len() {
                return Err(ConfigError::BitNotLast { section: i });
            }
            check(Key::sec(i, "od_mm"), s.od_mm, TINY, 2000.0)?;
            check(Key::sec(i, "id_mm"), s.id_mm, 0.0, 2000.0)?;
            if s.id_mm >= s.od_mm {
                return Err(ConfigError::IdNotLessThanOd {
                    section: i,
                    id_mm: s.id_mm,
                    od_mm: s.od_mm,
                });
            }
            check(Key::sec(i, "length_m"), s.length_m, TINY, 20000.0)?;
            check(
                Key::sec(i, "eccentricity_mm"),
                s.eccentricity_mm,
                0.0,
                100.0,
            )?;
            if let Some(m) = s.linear_mass_kg_m {
                check(Key::sec(i, "linear_mass_kg_m"), m, TINY, 10000.0)?;
            }
            let contact = s.contact_diameter_mm.unwrap_or(s.od_mm);
            check(Key::sec(i, "contact_diameter_mm"), contact, TINY, 2000.0)?;
            if let Some(h) = s.hole_diameter_mm {
                check(Key::sec(i, "hole_diameter_mm"), h, TINY, 2000.0)?;
            }
            let hole = self.hole_diameter_mm(i);
            check(
                k("bit_rock.bit_diameter_mm"),
                self.bit_rock.bit_diameter_mm,
                TINY,
                2000.0,
            )?;
            // The bit itself is the hole-maker: it is laterally restrained, not a contact node.
            if s.kind != SectionKind::Bit && hole <= contact {
                return Err(ConfigError::HoleTooSmall {
                    section: i,
                    hole_mm: hole,
                    component_mm: contact,
                });
            }
        }
        let total = self.string_length_m();
        check(k("string.sections (total length_m)"), total, 1.0, 20000.0)?;
        self.validate_well()?;

        let o = &self.operation;
        check(
            k("operation.surface_rpm"),
            o.surface_rpm,
            0.0,
            self.input.max_surface_rpm,
        )?;
        check(k("operation.wob_kn"), o.wob_kn, 0.0, self.input.max_wob_kn)?;
        check(
            k("operation.wob_amplitude_kn"),
            o.wob_amplitude_kn,
            0.0,
            self.input.max_wob_kn,
        )?;
        check(k("operation.bit_factor"), o.bit_factor as f64, 1.0, 12.0)?;
        // Below 1 s (two stages of 0.5 s, |H| ≈ 0.5 each at 0.5 Hz) the set-point would reach the
        // axial modes nearly unattenuated (PHYSICS-REVIEW §C1); a feed slower than 10 min no
        // longer follows a driller.
        check(
            k("operation.wob_feed_time_constant_s"),
            o.wob_feed_time_constant_s,
            1.0,
            600.0,
        )?;
        check(
            k("operation.wob_feed_rate_kn_s"),
            o.wob_feed_rate_kn_s,
            0.01,
            100.0,
        )?;

        let b = &self.bit_rock;
        check(k("bit_rock.mu_c"), b.mu_c, 0.0, 2.0)?;
        check(k("bit_rock.mu_s"), b.mu_s, 0.0, 2.0)?;
        if b.mu_s < b.mu_c {
            return Err(ConfigError::StaticBelowDynamic {
                mu_s: b.mu_s,
                mu_c: b.mu_c,
            });
        }
        check(k("bit_rock.gamma_s_rad"), b.gamma_s_rad, 0.0, 100.0)?;
        check(
            k("bit_rock.rock_stiffness_n_m"),
            b.rock_stiffness_n_m,
            1.0e3,
            1.0e12,
        )?;
        check(
            k("bit_rock.rock_damping_n_s_m"),
            b.rock_damping_n_s_m,
            0.0,
            1.0e9,
        )?;
        check(
            k("bit_rock.stick_band_rad_s"),
            b.stick_band_rad_s,
            1.0e-9,
            1.0,
        )?;
        if b.law == BitLawKind::DepthOfCut {
            let d = &b.depth_of_cut;
            check(
                k("bit_rock.depth_of_cut.blades"),
                d.blades as f64,
                1.0,
                16.0,
            )?;
            check(
                k("bit_rock.depth_of_cut.specific_energy_mpa"),
                d.specific_energy_mpa,
                1.0,
                2000.0,
            )?;
            check(k("bit_rock.depth_of_cut.zeta"), d.zeta, 0.1, 5.0)?;
            check(
                k("bit_rock.depth_of_cut.contact_strength_mn_m"),
                d.contact_strength_mn_m,
                0.0,
                100.0,
            )?;
            check(
                k("bit_rock.depth_of_cut.contact_friction"),
                d.contact_friction,
                0.0,
                5.0,
            )?;
            // The law is the axial boundary itself (it replaces the rock spring and makes its
            // own axial excitation): the applied-force bit and the WOB harmonic do not combine
            // with it.
            if b.axial_model != BitAxial::RockSpring {
                return Err(ConfigError::NotWithDepthOfCut {
                    key: k("bit_rock.axial_model"),
                    value: 0.0,
                });
            }
            if o.wob_amplitude_kn != 0.0 {
                return Err(ConfigError::NotWithDepthOfCut {
                    key: k("operation.wob_amplitude_kn"),
                    value: o.wob_amplitude_kn,
                });
            }
        }

        let t = &self.tool;
        check(k("tool.axial_force_kn"), t.axial_force_kn, 0.0, 10000.0)?;
        check(k("tool.torque_knm"), t.torque_knm, 0.0, 1000.0)?;
        check(k("tool.frequency_hz"), t.frequency_hz, 0.01, 1000.0)?;
        check(k("tool.min_flow_l_min"), t.min_flow_l_min, 0.0, 30000.0)?;
        if t.preset == ToolPreset::Custom {
            check(k("tool.axial_contact_s"), t.axial_contact_s, 0.0, 100.0)?;
            check(k("tool.fluid_transit_s"), t.fluid_transit_s, 0.0, 100.0)?;
            check(
                k("tool.torsional_contact_s"),
                t.torsional_contact_s,
                0.0,
                100.0,
            )?;
            let busy = t.axial_contact_s + t.fluid_transit_s + t.torsional_contact_s;
            let period = 1.0 / t.frequency_hz;
            if busy > period * (1.0 + 1e-9) {
                return Err(ConfigError::ToolTimingExceedsPeriod {
                    busy_s: busy,
                    period_s: period,
                });
            }
        }

        let d = &self.damping;
        check(
            k("damping.rayleigh_alpha_per_s"),
            d.rayleigh_alpha_per_s,
            0.0,
            1.0e3,
        )?;
        check(k("damping.rayleigh_beta_s"), d.rayleigh_beta_s, 0.0, 1.0)?;
        check(
            k("damping.mud_plastic_viscosity_pa_s"),
            d.mud_plastic_viscosity_pa_s,
            0.0,
            10.0,
        )?;
        check(
            k("damping.lateral_drag_coefficient"),
            d.lateral_drag_coefficient,
            0.0,
            10.0,
        )?;
        check(
            k("damping.lateral_drag_ref_speed_m_s"),
            d.lateral_drag_ref_speed_m_s,
            0.0,
            100.0,
        )?;

        let c = &self.contact;
        check(k("contact.friction"), c.friction, 0.0, 2.0)?;
        check(
            k("contact.hertz_stiffness_n_m1_5"),
            c.hertz_stiffness_n_m1_5,
            1.0e3,
            1.0e15,
        )?;
        check(
            k("contact.linear_stiffness_n_m"),
            c.linear_stiffness_n_m,
            1.0e3,
            1.0e13,
        )?;
        check(k("contact.damping_n_s_m"), c.damping_n_s_m, 0.0, 1.0e9)?;
        check(
            k("contact.friction_reg_speed_m_s"),
            c.friction_reg_speed_m_s,
            1.0e-9,
            10.0,
        )?;

        let s = &self.sim;
        check(k("sim.dt_s"), s.dt_s, 1.0e-7, 0.1)?;
        check(k("sim.duration_s"), s.duration_s, 0.0, 1.0e7)?;
        check(k("sim.max_sweeps"), s.max_sweeps as f64, 1.0, 1000.0)?;
        check(k("sim.tolerance"), s.tolerance, 1.0e-15, 1.0)?;
        check(k("sim.output_hz"), s.output_hz, 1.0e-3, 1.0 / s.dt_s)?;
        check(k("sim.spinup_s"), s.spinup_s, 0.0, 1.0e5)?;
        check(
            k("sim.severity_window_s"),
            s.severity_window_s,
            10.0 * s.dt_s,
            3600.0,
        )?;
        check(k("sim.newmark_gamma"), s.newmark_gamma, 0.0, 1.5)?;
        check(k("sim.newmark_beta"), s.newmark_beta, 0.0, 1.5)?;
        let beta_min = 0.25 * (0.5 + s.newmark_gamma) * (0.5 + s.newmark_gamma);
        if s.newmark_gamma < 0.5 || s.newmark_beta < beta_min * (1.0 - 1e-12) {
            return Err(ConfigError::UnstableNewmark {
                gamma: s.newmark_gamma,
                beta: s.newmark_beta,
                beta_min,
            });
        }
        if (s.elements as usize) < secs.len() {
            return Err(ConfigError::TooFewElements {
                elements: s.elements,
                sections: secs.len(),
            });
        }

        let l = &self.input;
        check(k("input.max_surface_rpm"), l.max_surface_rpm, 1.0, 10000.0)?;
        check(k("input.max_wob_kn"), l.max_wob_kn, 1.0, 1.0e5)?;
        check(
            k("input.max_surface_torque_knm"),
            l.max_surface_torque_knm,
            1.0,
            1.0e4,
        )?;
        check(k("input.max_hook_load_kn"), l.max_hook_load_kn, 1.0, 1.0e6)?;

        let x = &self.estimator;
        check(
            k("estimator.impedance_scale"),
            x.impedance_scale,
            0.01,
            100.0,
        )?;
        check(
            k("estimator.injection_time_constant_s"),
            x.injection_time_constant_s,
            1.0e-3,
            100.0,
        )?;
        check(
            k("estimator.max_speed_correction_rpm"),
            x.max_speed_correction_rpm,
            0.0,
            self.input.max_surface_rpm,
        )?;
        check(
            k("estimator.angle_restore_time_s"),
            x.angle_restore_time_s,
            1.0,
            1.0e6,
        )?;
        check(
            k("estimator.innovation_window_s"),
            x.innovation_window_s,
            0.01,
            3600.0,
        )?;
        check(
            k("estimator.quality_threshold_knm"),
            x.quality_threshold_knm,
            TINY,
            1.0e4,
        )?;
        check(
            k("estimator.max_torque_innovation_knm"),
            x.max_torque_innovation_knm,
            TINY,
            1.0e4,
        )?;
        check(
            k("estimator.friction_time_constant_s"),
            x.friction_time_constant_s,
            0.0,
            1.0e6,
        )?;
        check(
            k("estimator.friction_scale_min"),
            x.friction_scale_min,
            0.01,
            1.0,
        )?;
        check(
            k("estimator.friction_scale_max"),
            x.friction_scale_max,
            1.0,
            100.0,
        )?;
        check(
            k("estimator.wall_friction_scale_min"),
            x.wall_friction_scale_min,
            0.01,
            1.0,
        )?;
        check(
            k("estimator.wall_friction_scale_max"),
            x.wall_friction_scale_max,
            1.0,
            100.0,
        )?;
        check(
            k("estimator.wob_time_constant_s"),
            x.wob_time_constant_s,
            0.0,
            1.0e6,
        )?;
        check(
            k("estimator.max_wob_offset_kn"),
            x.max_wob_offset_kn,
            0.0,
            self.input.max_wob_kn,
        )?;
        check(
            k("estimator.max_hook_innovation_kn"),
            x.max_hook_innovation_kn,
            TINY,
            1.0e6,
        )?;
        check(
            k("estimator.reach_margin_knm"),
            x.reach_margin_knm,
            0.0,
            1.0e4,
        )?;
        check(
            k("estimator.return_time_constant_s"),
            x.return_time_constant_s,
            1.0e-3,
            3600.0,
        )?;
        // The identification's bounds (physical ranges; the twin widens them to hold the
        // configured law's own values, where it starts).
        for (key, v, lo, hi) in [
            (
                "estimator.coulomb_friction_min",
                x.coulomb_friction_min,
                1.0e-4,
                5.0,
            ),
            (
                "estimator.coulomb_friction_max",
                x.coulomb_friction_max,
                x.coulomb_friction_min,
                5.0,
            ),
            (
                "estimator.static_friction_min",
                x.static_friction_min,
                1.0e-4,
                5.0,
            ),
            (
                "estimator.static_friction_max",
                x.static_friction_max,
                x.static_friction_min,
                5.0,
            ),
            (
                "estimator.torque_energy_min_mpa",
                x.torque_energy_min_mpa,
                0.01,
                1.0e4,
            ),
            (
                "estimator.torque_energy_max_mpa",
                x.torque_energy_max_mpa,
                x.torque_energy_min_mpa,
                1.0e4,
            ),
            (
                "estimator.contact_friction_min",
                x.contact_friction_min,
                1.0e-4,
                5.0,
            ),
            (
                "estimator.contact_friction_max",
                x.contact_friction_max,
                x.contact_friction_min,
                5.0,
            ),
        ] {
            check(k(key), v, lo, hi)?;
        }
        check(
            k("estimator.breakout_swing_knm"),
            x.breakout_swing_knm,
            TINY,
            1.0e4,
        )?;
        let d = &self.top_drive;
        check(
            k("top_drive.rated_torque_knm"),
            d.rated_torque_knm,
            0.1,
            1.0e3,
        )?;
        check(k("top_drive.max_speed_rpm"), d.max_speed_rpm, 1.0, 1.0e3)?;
        check(
            k("top_drive.motor_inertia_kg_m2"),
            d.motor_inertia_kg_m2,
            0.0,
            1.0e4,
        )?;
        check(k("top_drive.gear_ratio"), d.gear_ratio, 0.1, 100.0)?;
        check(
            k("top_drive.quill_inertia_kg_m2"),
            d.quill_inertia_kg_m2,
            0.0,
            1.0e5,
        )?;
        // J_TD > 0: a massless drive would make the drive equation algebraic.
        check(
            k("top_drive.motor_inertia_kg_m2"),
            d.inertia_kg_m2(),
            1.0,
            1.0e6,
        )?;
        check(
            k("top_drive.speed_bandwidth_hz"),
            d.speed_bandwidth_hz,
            0.01,
            100.0,
        )?;
        check(
            k("top_drive.integral_corner_hz"),
            d.integral_corner_hz,
            0.0,
            100.0,
        )?;
        check(
            k("top_drive.soft_torque_frequency_hz"),
            d.soft_torque_frequency_hz,
            0.001,
            10.0,
        )?;
        check(
            k("top_drive.soft_torque_impedance_scale"),
            d.soft_torque_impedance_scale,
            0.01,
            100.0,
        )?;
        let m = &self.motor;
        if m.enabled {
            // Inside the string, below its top element and at most at the bit.
            check(
                k("motor.height_above_bit_m"),
                m.height_above_bit_m,
                0.0,
                0.5 * self.string_length_m(),
            )?;
            check(k("motor.rev_per_l"), m.rev_per_l, 1e-4, 10.0)?;
            check(
                k("motor.torque_per_pressure_nm_bar"),
                m.torque_per_pressure_nm_bar,
                1.0,
                1e5,
            )?;
            check(k("motor.leakage_l_min_bar"), m.leakage_l_min_bar, 1e-3, 1e4)?;
            check(
                k("motor.max_differential_pressure_bar"),
                m.max_differential_pressure_bar,
                1.0,
                1000.0,
            )?;
        }
        self.rig.validate()
    }
}
