//! `drilltwin tnd`: static soft-string torque and drag over the configured survey
//! ([`crate::study::tnd`]): the broomstick chart, its CSV and the overlay friction fit. The
//! arguments are the library's [`TndArgs`](crate::study::tnd::TndArgs) (its options struct,
//! also used by the tests), so they are listed once.

/// Arguments of `drilltwin tnd`.
pub type Args = crate::study::tnd::TndArgs;

/// Run it.
pub fn run(a: Args) -> anyhow::Result<()> {
    let r = crate::study::tnd::run(&a)?;
    print!("{}", crate::study::tnd::summary(&r, ""));
    println!("outputs in {}", a.out.display());
    Ok(())
}
