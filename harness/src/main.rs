//! `traco-harness`: the measurements behind docs/BENCHMARKS.md that take minutes, in a crate of
//! their own so the renderer carries none of them. `tradeoff`: run time against error, every
//! configuration against a high-quality reference. `scaling`: run time against scene size, with
//! the BVHs and by brute force. Each writes DIR/NAME.{md,csv,svg,png}. `adapter-facts`: what the
//! kernel's design assumes of a Vulkan adapter, measured.

mod acne;
mod adapter_facts;
mod plot;
mod report;
mod scaling;
mod tradeoff;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "traco-harness", version, about = "traco's long measurements")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run time against error: every configuration against a high-quality reference.
    Tradeoff(tradeoff::TradeoffArgs),
    /// Render time against scene size, with the BVHs and by brute force, on both paths.
    Scaling(scaling::ScalingArgs),
    /// What the kernel's design assumes of an adapter, each measured by a small shader.
    AdapterFacts(adapter_facts::AdapterFactsArgs),
    /// Acne: random scenes of one convex shape lit at grazing angles, with shadow rays and without.
    Acne(acne::AcneArgs),
}

/// Bad arguments or a bad scene: exit status 2, as with `traco` itself; anything else is 1.
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

pub fn input(message: impl Into<String>) -> anyhow::Error {
    InputError(message.into()).into()
}

/// One of the two paths, for `--backends`: each is a row or column of its own, which `auto`,
/// the choice of one, is not.
pub fn path(text: &str) -> Result<traco::options::Backend, String> {
    use traco::options::Backend;
    [Backend::Cpu, Backend::Gpu]
        .into_iter()
        .find(|b| b.name() == text.trim())
        .ok_or_else(|| format!("{:?} is not a path: cpu or gpu", text.trim()))
}

/// A list that names nothing twice (`traco::flags::twice`); `shown` is how the flag's value
/// writes an item.
pub fn once<T: PartialEq + Copy>(
    flag: &str,
    list: &[T],
    shown: impl Fn(&T) -> String,
) -> anyhow::Result<()> {
    match traco::flags::twice(list) {
        Some(x) => Err(input(format!("{flag} names {} twice", shown(&x)))),
        None => Ok(()),
    }
}

fn main() -> ExitCode {
    // Mesa's Wayland probe prints an error per adapter when this is unset; any directory quiets it.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // Bare `traco-harness`: the commands, as `traco` lists its own.
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprint!("{}", e.render());
            return ExitCode::from(2);
        }
        Err(e) => {
            let text = e.render().to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Tradeoff(args) => tradeoff::run(args),
        Command::Scaling(args) => scaling::run(args),
        Command::AdapterFacts(args) => adapter_facts::run_all(args),
        Command::Acne(args) => acne::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let causes: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("error: {}", causes.join(": ").replace('\n', " "));
            ExitCode::from(if e.is::<InputError>() { 2 } else { 1 })
        }
    }
}
