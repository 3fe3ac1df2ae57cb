//! What a run writes for people and tools: the one `Estimate` → display-column table
//! ([`columns`]: `timeseries.csv` = `host --out` = `export --csv`) and the CSV writers
//! ([`csv`]: estimate rows, `timeseries.csv`, `truth.csv`), the live status line
//! ([`live_line`]) and what it and the session summary say of the estimator's out-of-reach
//! state ([`reach`]) and of the rig's operating state ([`states`]: time per state, held and
//! contradicting rig channels). The only place where the kernel's
//! SI estimate becomes rpm / kN / kN·m.

pub mod columns;
pub mod csv;
pub mod flags;
pub mod live_line;
pub mod reach;
pub mod states;

pub use columns::Row;
