//! WITS item codes → channels with the unit the feed sends ([`ItemMap`], default
//! [`ItemMap::record01_metric`]).

use thiserror::Error;

use super::super::Channel;
use super::super::units::{Unit, UnitError, parse_unit_for};

/// One entry of an [`ItemMap`]: WITS item code → channel, with the unit the feed sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ItemMapping {
    /// Item code `RRII` as a number (`0108` → 108).
    pub code: u16,
    /// The channel the item feeds.
    pub channel: Channel,
    /// The unit of the value on the wire.
    pub unit: Unit,
}

/// Error building an [`ItemMap`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ItemMapError {
    /// The item code is not a 4-digit code (0000–9999).
    #[error("item code {code} is not a 4-digit WITS code")]
    BadCode {
        /// The code given.
        code: u16,
    },
    /// The unit string is unknown or measures another quantity than the channel.
    #[error("item {code:04} ({channel}): {source}")]
    Unit {
        /// The item code.
        code: u16,
        /// The channel it was mapped to.
        channel: Channel,
        /// The unit problem.
        source: UnitError,
    },
}

/// Mapping from WITS item code to channel and unit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ItemMap {
    entries: Vec<ItemMapping>,
}

impl ItemMap {
    /// A map with no entries.
    pub fn empty() -> Self {
        Self::default()
    }

    fn preset(table: &[(u16, Channel, &str)]) -> Self {
        let mut m = Self::empty();
        for &(code, channel, unit) in table {
            // The preset tables are constant and covered by tests; a failure here is a bug in
            // the table, reported by leaving the entry out rather than panicking.
            if let Err(e) = m.insert(code, channel, unit) {
                log::error!("WITS0 preset table: {e}");
            }
        }
        m
    }

    /// Record 01 (general time-based), metric units: 0108 bit depth `M`, 0110 hole depth `M`,
    /// 0113 ROP `M/HR`, 0114 hook load `KDN`, 0116 WOB `KDN`, 0118 torque `KNM`, 0120 speed `RPM`,
    /// 0121 standpipe pressure `KPA`, 0130 flow in `L/M`.
    pub fn record01_metric() -> Self {
        Self::preset(&[
            (108, Channel::BitDepth, "M"),
            (110, Channel::HoleDepth, "M"),
            (113, Channel::Rop, "M/HR"),
            (114, Channel::HookLoad, "KDN"),
            (116, Channel::Wob, "KDN"),
            (118, Channel::SurfaceTorque, "KNM"),
            (120, Channel::SurfaceSpeed, "RPM"),
            (121, Channel::StandpipePressure, "KPA"),
            (130, Channel::FlowIn, "L/M"),
        ])
    }

    /// Record 01, FPS units: the same items in `F`, `F/HR`, `KLB`, `KFLB`, `RPM`, `PSI`, `GPM`.
    pub fn record01_fps() -> Self {
        Self::preset(&[
            (108, Channel::BitDepth, "F"),
            (110, Channel::HoleDepth, "F"),
            (113, Channel::Rop, "F/HR"),
            (114, Channel::HookLoad, "KLB"),
            (116, Channel::Wob, "KLB"),
            (118, Channel::SurfaceTorque, "KFLB"),
            (120, Channel::SurfaceSpeed, "RPM"),
            (121, Channel::StandpipePressure, "PSI"),
            (130, Channel::FlowIn, "GPM"),
        ])
    }

    /// Map `code` to `channel` in `unit` (replacing any earlier mapping of `code`). The unit
    /// must measure the channel's quantity.
    pub fn insert(&mut self, code: u16, channel: Channel, unit: &str) -> Result<(), ItemMapError> {
        if code > 9999 {
            return Err(ItemMapError::BadCode { code });
        }
        let unit =
            parse_unit_for(unit, channel.quantity()).map_err(|source| ItemMapError::Unit {
                code,
                channel,
                source,
            })?;
        let m = ItemMapping {
            code,
            channel,
            unit,
        };
        match self.entries.iter_mut().find(|e| e.code == code) {
            Some(e) => *e = m,
            None => self.entries.push(m),
        }
        Ok(())
    }

    /// The mapping of `code`, if any.
    pub fn get(&self, code: u16) -> Option<&ItemMapping> {
        self.entries.iter().find(|e| e.code == code)
    }

    /// All entries, in insertion order.
    pub fn entries(&self) -> &[ItemMapping] {
        &self.entries
    }
}
