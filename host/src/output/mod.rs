//! What a run writes for people and tools: the one `Estimate` → display-column table
//! ([`columns`]: `timeseries.csv` = `host --out` = `export --csv`) and the CSV writers
//! ([`csv`]: estimate rows, `timeseries.csv`, `truth.csv`). The only place where the kernel's
//! SI estimate becomes rpm / kN / kN·m.

pub mod columns;
pub mod csv;

pub use columns::Row;
