//! What a run writes for people and tools: the one `Estimate` → display-column table
//! ([`columns`]: `timeseries.csv` = `host --out` = `export --csv`) and the CSV writers
//! ([`csv`]: estimate rows, `timeseries.csv`, `truth.csv`), the live status line
//! ([`live_line`]) and what it and the session summary say of the estimator's out-of-reach
//! state ([`reach`]) and of the rig's operating state ([`states`]: time per state, held and
//! contradicting rig channels); and the estimates back to the rig: the quality code
//! ([`quality`]), a WITS0 record for the EDR ([`wits0_record`], sent by [`wits0_out`]) and a
//! live web page ([`live_view`]). The only place where the kernel's SI estimate becomes
//! rpm / kN / kN·m (the WITS0 record's units go through the ingest unit table, whose factors
//! are `drilltwin_shared::units`).

pub mod columns;
pub mod csv;
pub mod flags;
pub mod live_line;
pub mod live_view;
pub mod quality;
pub mod reach;
pub mod states;
pub mod wits0_out;
pub mod wits0_record;

pub use columns::Row;
