//! The rig-day scenario: its parameters ([`RigDayScenario`], a `[rig_day]` TOML table with
//! defaults) and the program of operations it expands to ([`Op`], [`RigDayScenario::day`]).
//! The operating-state labels are not scripted here: the stream labels each sample by a
//! physical definition on the truth (`super::truth_label`), in the shared code table.
//!
//! Why parameters and not a free list of segments: every connection and every trip stand is a
//! fixed sequence of the same dozen operations (pick up, stop rotating, pumps off, slips, block
//! up a stand, pick up, pumps on, rotate, zero the WOB, tag). A hand-written segment list would
//! let a file set slips while rotating or tag bottom with the pumps off, and would be a hundred
//! lines long; the parameters (stands, stand length, WOB and RPM before and after the steps,
//! flow, trip length and speed …) keep each connection complete and the program checked.

use serde::Deserialize;

/// The parameters of a rig day (the `[rig_day]` table of a scenario file; every key optional,
/// the defaults are the built-in `rig-day`). Lengths m, speeds m/s, times s, forces kN, rpm,
/// L/min, kPa.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RigDayScenario {
    /// Stands drilled per day (≥ 3 for the "three stands with connections between").
    pub stands: u32,
    /// Stand length, m.
    pub stand_m: f64,
    /// Travelling block + top drive weight (the hook load in slips), kN.
    pub block_weight_kn: f64,
    /// Block height at which a stand is drilled down, m (above the rig floor).
    pub block_low_m: f64,
    /// Pick-up distance before a connection, m (the slips are set this much above
    /// `block_low_m`; the bit is off bottom by this minus the string's compression at the WOB).
    pub pick_up_m: f64,
    /// Bit off bottom at the start of the day, m (the string hanging, block at
    /// `block_low_m + pick_up_m + stand_m`).
    pub start_off_bottom_m: f64,
    /// WOB before the WOB step (first half of stand 1, and the tag target), kN.
    pub wob_kn: f64,
    /// WOB after the step (the rest of the day), kN.
    pub wob_step_to_kn: f64,
    /// Surface speed before the RPM step (up to half of stand 2), rpm.
    pub rpm: f64,
    /// Surface speed after the step, rpm.
    pub rpm_step_to: f64,
    /// Pump rate while circulating, L/min.
    pub flow_l_min: f64,
    /// Standpipe pressure at `flow_l_min`, kPa (∝ flow²).
    pub standpipe_kpa: f64,
    /// Rotating off bottom before each tag (the WOB is zeroed over its last 10 s), s.
    pub off_bottom_rotate_s: f64,
    /// The pump-off while rotating off bottom before stand 2 (pumps stopped this long), s.
    pub pump_off_s: f64,
    /// Time in slips at a connection, s.
    pub connection_s: f64,
    /// Stands pulled and run back in on the short trip after the last stand.
    pub trip_stands: u32,
    /// Block speed while tripping, m/s.
    pub trip_speed_m_s: f64,
    /// Time in slips per trip stand, s.
    pub trip_slips_s: f64,
    /// Block speed while tagging bottom, m/s.
    pub tag_speed_m_s: f64,
}

impl Default for RigDayScenario {
    fn default() -> Self {
        Self {
            stands: 3,
            stand_m: 28.5,
            block_weight_kn: 350.0,
            block_low_m: 2.5,
            pick_up_m: 3.0,
            start_off_bottom_m: 3.0,
            wob_kn: 160.0,
            wob_step_to_kn: 180.0,
            rpm: 120.0,
            rpm_step_to: 150.0,
            flow_l_min: 2500.0,
            standpipe_kpa: 18_000.0,
            off_bottom_rotate_s: 60.0,
            pump_off_s: 60.0,
            connection_s: 150.0,
            trip_stands: 2,
            trip_speed_m_s: 0.5,
            trip_slips_s: 60.0,
            tag_speed_m_s: 0.05,
        }
    }
}

/// A scenario parameter out of range: names the key and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("rig_day.{key} = {value} is out of range: {allowed}")]
pub struct ScenarioError {
    /// The key.
    pub key: &'static str,
    /// Its value.
    pub value: f64,
    /// What is allowed.
    pub allowed: &'static str,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    rig_day: RigDayScenario,
}

/// One operation of the day's program (see the module docs of [`super`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Op {
    /// Hold every control for `s`; with `zero_wob`, the driller zeros the WOB on the mean
    /// measured hook load of the last 10 s.
    Wait {
        /// Duration, s.
        s: f64,
        /// Take the off-bottom hook-load reference at the end.
        zero_wob: bool,
    },
    /// Ramp the pumps linearly to `to_m3_s` over `s`.
    Pumps {
        /// Target flow, m³/s.
        to_m3_s: f64,
        /// Ramp time, s.
        s: f64,
    },
    /// Ramp the speed set-point linearly to `to_rad_s` over `s`.
    Rotate {
        /// Target, rad/s.
        to_rad_s: f64,
        /// Ramp time, s.
        s: f64,
    },
    /// Move the block with the string on the hook by `dist_m` (+ down), trapezoidal at up to
    /// `v_m_s` with [`BLOCK_ACCEL_M_S2`].
    Move {
        /// Distance, m (+ down).
        dist_m: f64,
        /// Largest block speed, m/s.
        v_m_s: f64,
        /// A trip stand (labelled tripping in/out) or a pick-up/slack-off.
        trip: bool,
    },
    /// Lower the block at `v_m_s` until the WOB at the bit reaches `until_wob_n` (truth), at most
    /// `max_m`.
    Tag {
        /// Block speed, m/s.
        v_m_s: f64,
        /// WOB at the bit that ends the tag, N.
        until_wob_n: f64,
        /// Longest travel, m.
        max_m: f64,
    },
    /// Drill: block speed = the steady rate of penetration of the depth-of-cut law at `wob_n`
    /// and the speed set-point (which ramps to `rad_s` at [`RPM_RATE_RPM_S`]), until the block
    /// is at `until_block_m`.
    Drill {
        /// WOB the block speed is set for, N.
        wob_n: f64,
        /// Speed set-point, rad/s.
        rad_s: f64,
        /// Block height that ends the op, m.
        until_block_m: f64,
    },
    /// In slips for `s`: set slips (the string's weight leaves the hook in 3 s), the block moves
    /// `block_up_m` empty, the string changes by `length_m` (a stand added or laid down), the
    /// string is picked up (its weight back on the hook in the last 3 s).
    Slips {
        /// Duration, s.
        s: f64,
        /// Block travel, m (+ up).
        block_up_m: f64,
        /// String length change, m.
        length_m: f64,
    },
}

/// Block acceleration of every trapezoidal move, m/s².
pub const BLOCK_ACCEL_M_S2: f64 = 0.1;
/// Rate of the speed set-point's change inside [`Op::Drill`], rpm/s.
pub const RPM_RATE_RPM_S: f64 = 5.0;
/// Hook-load ramp when setting or leaving the slips, s.
pub const SLIPS_RAMP_S: f64 = 3.0;

impl RigDayScenario {
    /// Read a scenario file (`[rig_day]` table); errors name the key and value.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        let f: ScenarioFile = toml::from_str(text).map_err(|e| e.to_string())?;
        f.rig_day.validate().map_err(|e| e.to_string())?;
        Ok(f.rig_day)
    }

    /// Check every parameter.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let check = |key: &'static str, v: f64, lo: f64, hi: f64, allowed: &'static str| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(ScenarioError {
                    key,
                    value: v,
                    allowed,
                })
            }
        };
        check("stands", f64::from(self.stands), 1.0, 1000.0, "1 ..= 1000")?;
        check("stand_m", self.stand_m, 5.0, 45.0, "5 ..= 45 m")?;
        check(
            "block_weight_kn",
            self.block_weight_kn,
            50.0,
            1000.0,
            "50 ..= 1000 kN",
        )?;
        check("block_low_m", self.block_low_m, 0.5, 10.0, "0.5 ..= 10 m")?;
        check("pick_up_m", self.pick_up_m, 0.5, 10.0, "0.5 ..= 10 m")?;
        check(
            "start_off_bottom_m",
            self.start_off_bottom_m,
            0.1,
            30.0,
            "0.1 ..= 30 m",
        )?;
        check(
            "wob_kn",
            self.wob_kn,
            115.0,
            400.0,
            "115 ..= 400 kN (above the bit's 110 kN wear-flat force)",
        )?;
        check(
            "wob_step_to_kn",
            self.wob_step_to_kn,
            115.0,
            400.0,
            "115 ..= 400 kN",
        )?;
        check("rpm", self.rpm, 20.0, 250.0, "20 ..= 250 rpm")?;
        check(
            "rpm_step_to",
            self.rpm_step_to,
            20.0,
            250.0,
            "20 ..= 250 rpm",
        )?;
        check(
            "flow_l_min",
            self.flow_l_min,
            500.0,
            6000.0,
            "500 ..= 6000 L/min",
        )?;
        check(
            "standpipe_kpa",
            self.standpipe_kpa,
            1000.0,
            50_000.0,
            "1000 ..= 50000 kPa",
        )?;
        check(
            "off_bottom_rotate_s",
            self.off_bottom_rotate_s,
            10.0,
            3600.0,
            "10 ..= 3600 s",
        )?;
        check("pump_off_s", self.pump_off_s, 0.0, 3600.0, "0 ..= 3600 s")?;
        check(
            "connection_s",
            self.connection_s,
            20.0,
            3600.0,
            "20 ..= 3600 s",
        )?;
        check(
            "trip_stands",
            f64::from(self.trip_stands),
            0.0,
            100.0,
            "0 ..= 100",
        )?;
        check(
            "trip_speed_m_s",
            self.trip_speed_m_s,
            0.05,
            2.0,
            "0.05 ..= 2 m/s",
        )?;
        check(
            "trip_slips_s",
            self.trip_slips_s,
            20.0,
            3600.0,
            "20 ..= 3600 s",
        )?;
        check(
            "tag_speed_m_s",
            self.tag_speed_m_s,
            0.005,
            0.5,
            "0.005 ..= 0.5 m/s",
        )?;
        Ok(())
    }

    /// Block height at which the slips are set, m.
    pub fn slips_block_m(&self) -> f64 {
        self.block_low_m + self.pick_up_m
    }

    /// Block height at the start of the day and after every connection, m.
    pub fn start_block_m(&self) -> f64 {
        self.slips_block_m() + self.stand_m
    }

    /// The operations of one day: per stand pumps on, rotate, zero the WOB, tag, drill (the WOB
    /// step half-way down stand 1, a pump-off before stand 2 is tagged, the RPM step half-way
    /// down stand 2), a connection after each stand but the last; after the last, the short
    /// trip out and back in, circulate and tag bottom, and a connection (so that the next day
    /// starts like this one).
    pub fn day(&self) -> Vec<Op> {
        use drilltwin_shared::units::{L_MIN, kn_to_n, rpm_to_rad_s};
        let flow = self.flow_l_min * L_MIN;
        let (w1, w2) = (kn_to_n(self.wob_kn), kn_to_n(self.wob_step_to_kn));
        let (r1, r2) = (rpm_to_rad_s(self.rpm), rpm_to_rad_s(self.rpm_step_to));
        let low = self.block_low_m;
        let mid = low + 0.5 * self.stand_m;
        let mut ops = Vec::new();
        let circulate_and_tag = |ops: &mut Vec<Op>, rad_s: f64, pump_off: bool| {
            ops.push(Op::Pumps {
                to_m3_s: flow,
                s: 30.0,
            });
            ops.push(Op::Rotate {
                to_rad_s: rad_s,
                s: 10.0,
            });
            if pump_off && self.pump_off_s > 0.0 {
                ops.push(Op::Wait {
                    s: 20.0,
                    zero_wob: false,
                });
                ops.push(Op::Pumps {
                    to_m3_s: 0.0,
                    s: 10.0,
                });
                ops.push(Op::Wait {
                    s: self.pump_off_s,
                    zero_wob: false,
                });
                ops.push(Op::Pumps {
                    to_m3_s: flow,
                    s: 30.0,
                });
            }
            ops.push(Op::Wait {
                s: self.off_bottom_rotate_s,
                zero_wob: true,
            });
            ops.push(Op::Tag {
                v_m_s: self.tag_speed_m_s,
                until_wob_n: 0.7 * w1,
                max_m: self.start_off_bottom_m.max(self.pick_up_m) + 5.0,
            });
        };
        let pick_up_and_stop = |ops: &mut Vec<Op>| {
            ops.push(Op::Move {
                dist_m: -self.pick_up_m,
                v_m_s: 0.1,
                trip: false,
            });
            ops.push(Op::Rotate {
                to_rad_s: 0.0,
                s: 10.0,
            });
            ops.push(Op::Pumps {
                to_m3_s: 0.0,
                s: 20.0,
            });
            ops.push(Op::Wait {
                s: 10.0,
                zero_wob: false,
            });
        };
        let connection = |ops: &mut Vec<Op>| {
            ops.push(Op::Slips {
                s: self.connection_s,
                block_up_m: self.stand_m,
                length_m: self.stand_m,
            });
        };
        for k in 0..self.stands {
            let (rad_s, pump_off) = match k {
                0 => (r1, false),
                1 => (r1, true),
                _ => (r2, false),
            };
            circulate_and_tag(&mut ops, rad_s, pump_off);
            match k {
                0 => {
                    ops.push(Op::Drill {
                        wob_n: w1,
                        rad_s: r1,
                        until_block_m: mid,
                    });
                    ops.push(Op::Drill {
                        wob_n: w2,
                        rad_s: r1,
                        until_block_m: low,
                    });
                }
                1 => {
                    ops.push(Op::Drill {
                        wob_n: w2,
                        rad_s: r1,
                        until_block_m: mid,
                    });
                    ops.push(Op::Drill {
                        wob_n: w2,
                        rad_s: r2,
                        until_block_m: low,
                    });
                }
                _ => ops.push(Op::Drill {
                    wob_n: w2,
                    rad_s: r2,
                    until_block_m: low,
                }),
            }
            pick_up_and_stop(&mut ops);
            if k + 1 < self.stands {
                connection(&mut ops);
            }
        }
        // The short trip: pull `trip_stands` out, laying each down but the last, and run them
        // back in.
        let n = self.trip_stands;
        let stand = |trip_out: bool| Op::Move {
            dist_m: if trip_out {
                -self.stand_m
            } else {
                self.stand_m
            },
            v_m_s: self.trip_speed_m_s,
            trip: true,
        };
        for i in 0..n {
            ops.push(stand(true));
            if i + 1 < n {
                ops.push(Op::Slips {
                    s: self.trip_slips_s,
                    block_up_m: -self.stand_m,
                    length_m: -self.stand_m,
                });
            }
        }
        if n > 0 {
            ops.push(Op::Wait {
                s: 30.0,
                zero_wob: false,
            });
        }
        for i in 0..n {
            if i > 0 {
                ops.push(Op::Slips {
                    s: self.trip_slips_s,
                    block_up_m: self.stand_m,
                    length_m: self.stand_m,
                });
            }
            ops.push(stand(false));
        }
        // Back on bottom: circulate, tag (the stand is drilled down already: the block is at
        // the floor end), pick up, connection for the next day.
        ops.push(Op::Pumps {
            to_m3_s: flow,
            s: 30.0,
        });
        ops.push(Op::Rotate {
            to_rad_s: r2,
            s: 10.0,
        });
        ops.push(Op::Wait {
            s: self.off_bottom_rotate_s,
            zero_wob: true,
        });
        ops.push(Op::Tag {
            v_m_s: self.tag_speed_m_s,
            until_wob_n: 0.7 * w1,
            max_m: self.pick_up_m + 5.0,
        });
        pick_up_and_stop(&mut ops);
        connection(&mut ops);
        // Out of the slips, hanging: where the next day starts.
        ops.push(Op::Wait {
            s: 5.0,
            zero_wob: false,
        });
        ops
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_file_errors_name_key_and_value() {
        let e = RigDayScenario::from_toml_str("[rig_day]\nstand_m = 2.0\n").unwrap_err();
        assert!(e.contains("rig_day.stand_m = 2"), "{e}");
        let e = RigDayScenario::from_toml_str("[rig_day]\nstandz = 2\n").unwrap_err();
        assert!(e.contains("standz"), "{e}");
        let s = RigDayScenario::from_toml_str("[rig_day]\nstands = 4\n").unwrap();
        assert_eq!(s.stands, 4);
        assert_eq!(s.stand_m, 28.5);
    }

    #[test]
    fn the_day_has_the_connections_and_the_trip() {
        let s = RigDayScenario::default();
        let ops = s.day();
        let slips: Vec<f64> = ops
            .iter()
            .filter_map(|o| match o {
                Op::Slips { length_m, .. } => Some(*length_m),
                _ => None,
            })
            .collect();
        // 2 connections between 3 stands, 1 stand laid down and 1 picked up on the trip, the
        // connection that ends the day.
        assert_eq!(slips, vec![28.5, 28.5, -28.5, 28.5, 28.5]);
        let trips = ops
            .iter()
            .filter(|o| matches!(o, Op::Move { trip: true, .. }))
            .count();
        assert_eq!(trips, 4);
    }
}
