//! The rig's operating state on the wire (issue 14 item 2): the one code table of
//! [`OperatingState`] and [`Pumps`], with the names that the CSV writer, the live line, the
//! session summary and docs/operating-states.md all read from here ([`OperatingState::ALL`],
//! [`OperatingState::name`]). The kernel's classifier (`drilltwin_kernel::operation`) writes the
//! codes into [`super::Estimate::operating_state`] and [`super::Estimate::pumps`].
//!
//! Pumps on/off is a second field beside the state, not a state of its own: it combines with
//! every mechanical state (tripping with the pumps off is routine, rotating off bottom with them
//! off happens, a connection is made with them off), and the mechanical state is what sets the
//! twin's axial and torsional boundary while the pumps set only the tool. One state per
//! combination would double the table and hide the mechanics behind "pumps off".

/// What the rig is doing, classified per step from the surface channels. The code is the `u8`
/// on the estimate (`operating_state` column of the CSV); codes are never reused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum OperatingState {
    /// Not enough valid channels to tell (or the classifier has not seen them yet): no guess.
    #[default]
    Unknown = 0,
    /// On bottom (bit depth within the on-bottom tolerance of the hole depth), rotating.
    Drilling = 1,
    /// On bottom without rotation: slide drilling with a mud motor (or rotation stopped on
    /// bottom).
    Sliding = 2,
    /// Off bottom, string on the hook, not moving, rotating.
    RotatingOffBottom = 3,
    /// Off bottom, string on the hook, neither moving nor rotating.
    OffBottomStill = 4,
    /// Off bottom, string on the hook, moving down (with or without rotation).
    TrippingIn = 5,
    /// Off bottom, string on the hook, moving up (with or without rotation: back-reaming).
    TrippingOut = 6,
    /// In slips: the string hangs in the rotary table, the hook carries only the block.
    InSlips = 7,
}

impl OperatingState {
    /// Every state, in code order (index = code).
    pub const ALL: [Self; 8] = [
        Self::Unknown,
        Self::Drilling,
        Self::Sliding,
        Self::RotatingOffBottom,
        Self::OffBottomStill,
        Self::TrippingIn,
        Self::TrippingOut,
        Self::InSlips,
    ];

    /// The code on the estimate.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The state of code `c` (`Unknown` for a code this build does not know).
    pub const fn from_code(c: u8) -> Self {
        if (c as usize) < Self::ALL.len() {
            Self::ALL[c as usize]
        } else {
            Self::Unknown
        }
    }

    /// Short name (live line, summary, docs): `drilling`, `in-slips`, …
    pub const fn name(self) -> &'static str {
        match self {
            Self::Unknown => "unknown",
            Self::Drilling => "drilling",
            Self::Sliding => "sliding",
            Self::RotatingOffBottom => "rotating-off-bottom",
            Self::OffBottomStill => "off-bottom-still",
            Self::TrippingIn => "tripping-in",
            Self::TrippingOut => "tripping-out",
            Self::InSlips => "in-slips",
        }
    }

    /// Is the bit on bottom in this state?
    pub const fn on_bottom(self) -> bool {
        matches!(self, Self::Drilling | Self::Sliding)
    }

    /// Is the bit known to be off bottom (or the string in slips) in this state?
    pub const fn off_bottom(self) -> bool {
        matches!(
            self,
            Self::RotatingOffBottom
                | Self::OffBottomStill
                | Self::TrippingIn
                | Self::TrippingOut
                | Self::InSlips
        )
    }
}

/// Pumps on/off, from the flow-in channel (code on the estimate's `pumps` field).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Pumps {
    /// No valid flow-in channel: the classifier cannot tell.
    #[default]
    Unknown = 0,
    /// Flow below the pumps-on threshold.
    Off = 1,
    /// Flow at or above the pumps-on threshold.
    On = 2,
}

impl Pumps {
    /// Every code, in order.
    pub const ALL: [Self; 3] = [Self::Unknown, Self::Off, Self::On];

    /// The code on the estimate.
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The pumps state of code `c` (`Unknown` for an unknown code).
    pub const fn from_code(c: u8) -> Self {
        if (c as usize) < Self::ALL.len() {
            Self::ALL[c as usize]
        } else {
            Self::Unknown
        }
    }

    /// Short name: `pumps-unknown`, `pumps-off`, `pumps-on`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Unknown => "pumps-unknown",
            Self::Off => "pumps-off",
            Self::On => "pumps-on",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Codes are the indices of `ALL`, round-trip, and names are unique.
    #[test]
    fn codes_round_trip_and_names_are_unique() {
        for (i, s) in OperatingState::ALL.iter().enumerate() {
            assert_eq!(s.code() as usize, i);
            assert_eq!(OperatingState::from_code(s.code()), *s);
            for t in &OperatingState::ALL[i + 1..] {
                assert_ne!(s.name(), t.name());
            }
        }
        assert_eq!(OperatingState::from_code(200), OperatingState::Unknown);
        for (i, p) in Pumps::ALL.iter().enumerate() {
            assert_eq!(p.code() as usize, i);
            assert_eq!(Pumps::from_code(p.code()), *p);
        }
        assert_eq!(Pumps::from_code(9), Pumps::Unknown);
    }
}
