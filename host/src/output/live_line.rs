//! The live status line on stderr (`drilltwin host`, `run`): time, the operating state and
//! pumps (names from `drilltwin_shared::wire::OperatingState`), bit rpm, stick state,
//! severity, the kernel's link state and the health bits seen since the last line (the rig
//! channels' holds and contradictions among them and the drives' missing input or limit,
//! [`super::states::RIG_HEALTH`]; the one list: [`flag_names`]), and, when
//! the estimator is out of reach, what [`super::reach`] says of it ("estimator out of reach:
//! torque +15.0 kN·m above model, open loop"), throttled to every 250 ms on a terminal
//! (rewritten in place) and every 5 s otherwise (one line each).

use std::time::{Duration, Instant};

use drilltwin_shared::Health;
use drilltwin_shared::units::rad_s_to_rpm;
use drilltwin_shared::wire::EstimateMsg;

/// The kernel's own health bits a person must see (live line, live view; the severity shown is
/// over a window that is still filling at the start and after a recovery), before the
/// rig-channel and drive bits of [`super::states::RIG_HEALTH`]. Names from the one table,
/// [`Health::NAMES`].
pub const KERNEL_HEALTH: [u32; 5] = [
    Health::NOT_CONVERGED,
    Health::STATE_RECOVERED,
    Health::INPUT_REJECTED,
    Health::HELD_SPEED,
    Health::SEVERITY_WINDOW_FILLING,
];

/// The names of the flags set in `health`, in table order: [`KERNEL_HEALTH`], then
/// [`super::states::RIG_HEALTH`] (the one list the live line and the live view show).
pub fn flag_names(health: u32) -> impl Iterator<Item = &'static str> {
    KERNEL_HEALTH
        .into_iter()
        .chain(super::states::RIG_HEALTH)
        .filter(move |bit| health & bit != 0)
        .map(Health::name)
}

/// The throttled status line.
#[derive(Debug)]
pub struct LiveLine {
    tty: bool,
    next: Instant,
    kernel: &'static str,
    health: u32,
    estimator: Option<String>,
}

impl LiveLine {
    /// A line for a terminal (`tty`) or a log.
    pub fn new(tty: bool) -> Self {
        Self {
            tty,
            next: Instant::now(),
            kernel: "connecting",
            health: 0,
            estimator: None,
        }
    }

    /// Is it written to a terminal (rewritten in place)?
    pub fn tty(&self) -> bool {
        self.tty
    }

    /// The kernel's link state shown (`ok`, `LOST`, `STOPPED`).
    pub fn set_kernel(&mut self, state: &'static str) {
        self.kernel = state;
    }

    /// Note an estimate's health bits for the next line.
    pub fn note(&mut self, health: u32) {
        self.health |= health;
    }

    /// The estimator's out-of-reach text for the next lines (`None`: in reach, nothing shown).
    pub fn set_estimator(&mut self, text: Option<String>) {
        self.estimator = text;
    }

    /// Show `e` if the throttle allows it (or `force`).
    pub fn show(&mut self, e: &EstimateMsg, force: bool) {
        let now = Instant::now();
        if !force && now < self.next {
            return;
        }
        self.next = now
            + if self.tty {
                Duration::from_millis(250)
            } else {
                Duration::from_secs(5)
            };
        let est = &e.estimate;
        let mut health = String::new();
        for name in flag_names(self.health) {
            health.push(' ');
            health.push_str(name);
        }
        let mut text = format!(
            "t {:8.2} s | {} | bit {:6.1} rpm | {} | severity {:5.2} | kernel {}{} | est {}",
            est.input_time_s,
            super::states::StateTally::live_text(est),
            rad_s_to_rpm(est.bit_speed_rad_s),
            if est.stuck != 0 { "STUCK" } else { "slip " },
            est.severity,
            self.kernel,
            health,
            e.seq + 1
        );
        if let Some(x) = &self.estimator {
            text.push_str(" | ");
            text.push_str(x);
        }
        self.health = 0;
        if self.tty {
            eprint!("\r{text:<100}");
        } else {
            eprintln!("{text}");
        }
    }
}
