//! The kernel's contract under bad and odd input: its properties ([`kernel_properties`]), the
//! input edge under arbitrary streams, against the shared acceptance oracle
//! ([`kernel_input_props`]), numerical faults and recovery ([`numerical_faults`]), and every
//! configuration error ([`config_validation`]). One test binary; each file is a module.

#[path = "../common/mod.rs"]
mod common;

mod config_validation;
mod kernel_input_props;
mod kernel_properties;
mod numerical_faults;
