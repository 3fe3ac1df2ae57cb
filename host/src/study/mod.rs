//! Studies of runs, for people: the twin against the truth of a synthetic run
//! ([`truth_compare`], `drilltwin run`'s summary).

pub mod truth_compare;
