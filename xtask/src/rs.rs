//! `cargo xtask rs`: Reeds-Shepp lengths and paths from the command line (being built).

/// Arguments of `cargo xtask rs`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`cargo xtask rs` is not implemented yet")
}
