//! `drilltwin config`: print the embedded default configuration (the paper's case) as
//! commented TOML ([`crate::config_file::DEFAULT_TOML`]).

/// Print it.
pub fn run() -> anyhow::Result<()> {
    print!("{}", crate::config_file::DEFAULT_TOML);
    Ok(())
}
