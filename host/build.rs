//! Build script of drilltwin-host: stamps the git commit into the version string
//! (`drilltwin --version`: `0.1.0 (git 64b366f0a1b2, release)`), as `DRILLTWIN_GIT_HASH`
//! ("unknown" outside a git checkout) and `DRILLTWIN_BUILD_PROFILE` (cargo's `PROFILE`:
//! `debug` or `release`, which every optimised profile inherits). Re-run when HEAD moves.

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
}

fn main() {
    let hash = git(&["rev-parse", "--short=12", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=DRILLTWIN_GIT_HASH={hash}");
    let profile = std::env::var("PROFILE").unwrap_or_else(|_| "unknown".into());
    println!("cargo:rustc-env=DRILLTWIN_BUILD_PROFILE={profile}");
    // HEAD, the branch it points at, and packed refs (a worktree keeps them in the common dir).
    for p in ["HEAD", "packed-refs"] {
        if let Some(path) = git(&["rev-parse", "--git-path", p]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"])
        && let Some(path) = git(&["rev-parse", "--git-path", &r])
    {
        println!("cargo:rerun-if-changed={path}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
