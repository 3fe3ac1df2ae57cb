//! The `drilltwin` binary: a thin wrapper over `drilltwin_host::cli`.
fn main() {
    std::process::exit(drilltwin_host::cli::main());
}
