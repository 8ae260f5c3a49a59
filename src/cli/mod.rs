//! The `traco` command line: `render`, `check`, `info`, `bench`, `compare` and `merge`, each in
//! its own file. It lives in the binary; the library has no CLI. The longer measurements (run time
//! against error, against scene size) are the `traco-harness` crate's.

mod bench;
mod check;
mod compare;
mod info;
mod merge;
mod progress;
mod render;
mod settings;

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use traco::flags::whole;
use traco::options::Backend;

#[derive(Parser)]
#[command(
    name = "traco",
    version,
    about = "A Whitted-style ray tracer: WGSL on wgpu, checked by an f64 CPU reference"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to PNG (8-bit sRGB) or EXR (linear f32).
    Render(RenderArgs),
    /// Validate a scene and summarise what it contains, with the worst-case work of a render.
    Check {
        /// The scene file (TOML), or a glTF file (.glb, .gltf).
        scene: PathBuf,
        // The settings a render's command line would change, checked as it would be.
        #[command(flatten)]
        settings: settings::SettingArgs,
    },
    /// List the GPU adapters wgpu can see.
    Info,
    /// Time renders on each backend: medians of warm runs, as a Markdown table.
    Bench(bench::BenchArgs),
    /// Compare two images as the CPU-versus-GPU tests do: exit 0 when at least 99.9 % of the
    /// pixels are within 1/255 and the mean FLIP is at most 0.005, 1 when not, 2 when an image
    /// cannot be read or the diff or the summary written.
    Compare(compare::CompareArgs),
    /// Merge the EXR pieces of a frame (`render --tile` or `--crop`) into the frame.
    Merge(merge::MergeArgs),
}

/// The most CPU worker threads `--threads` takes: more only cost their start (100,000 took
/// minutes for a tiny image).
pub const MAX_THREADS: u32 = 1024;

#[derive(clap::Args)]
// Numbers take a sign (`--seed -1`): a negative value is then refused as a value, with the
// rule it breaks, not as an unknown flag.
pub struct RenderArgs {
    /// The scene file (TOML; see docs/scene-format.md), or a glTF file (.glb, .gltf).
    pub scene: PathBuf,
    /// Output image, .png or .exr (default: next to the scene, with its name and .png).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    // The scene's settings the command line changes (flattened: clap shows their own help).
    #[command(flatten)]
    pub settings: settings::SettingArgs,
    /// CPU worker threads, 1..=1024 (default: one per core): the CPU path's, and on the GPU
    /// path those of the coarse pass that weighs rows for `--tile` and the progress.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<usize>(1, MAX_THREADS))]
    pub threads: Option<usize>,
    /// cpu, gpu or auto (a hardware GPU when there is one; else Mesa 25's lavapipe from 4 M pixel
    /// samples on, and the CPU path below; the GPU path on any adapter for --adapter,
    /// --traversal or the scene's traversal other than auto, or --no-specialize).
    #[arg(long, default_value = "auto")]
    pub backend: Backend,
    /// Use the GPU adapter whose name contains this text (case-insensitive).
    #[arg(long)]
    pub adapter: Option<String>,
    /// How the GPU path traces meshes: auto, software (its own BVH walks) or hardware (the
    /// adapter's ray queries).
    #[arg(long)]
    pub traversal: Option<traco::scene::Traversal>,
    /// Use the generic GPU kernel instead of one specialised to the scene's features.
    #[arg(long)]
    pub no_specialize: bool,
    /// Test every triangle and instance instead of traversing the BVHs (the brute-force baseline).
    #[arg(long)]
    pub no_bvh: bool,
    /// Render only the pixels X0..X1, Y0..Y1 of the full image (half-open); each keeps its bits.
    #[arg(
        long,
        value_name = "X0,Y0,X1,Y1",
        conflicts_with = "tile",
        allow_hyphen_values = true
    )]
    pub crop: Option<String>,
    /// Render the I-th (0-based) of N pieces of about equal cost: bands of whole rows.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    pub tile: Option<String>,
    /// auto (a bar on a terminal, else a line every 5 s), plain, json or none.
    #[arg(long, default_value = "auto")]
    pub progress: progress::Mode,
    /// No progress, tile line or summary: only warnings, notices and errors, as lines (whatever
    /// `--progress` says) or, with `--progress json`, as JSON events.
    #[arg(long)]
    pub quiet: bool,
}

/// The first of the GPU path's own flags given, which the CPU path would ignore unseen (an
/// adapter aside: each command words its own refusal of that). `backend::gpu_asked` is the
/// same list, read from the scene and options once loaded.
fn gpu_flag(traversal: bool, no_specialize: bool) -> Option<&'static str> {
    [
        (traversal, "--traversal"),
        (no_specialize, "--no-specialize"),
    ]
    .into_iter()
    .find_map(|(given, flag)| given.then_some(flag))
}

/// Exit status 2: the input was wrong (usage or scene); 1: anything else failed.
pub enum Failure {
    Input(String),
    Other(anyhow::Error),
}

impl Failure {
    /// A setting of the command line that the scene's rules refuse (the scene's own passed when
    /// it loaded).
    pub fn of_command_line(scene: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Failure::Input(format!(
            "{} with the command line's settings: {e}",
            scene.display()
        ))
    }

    /// A render of `scene` that failed: beyond the adapter, the input's fault, said at the
    /// scene file with `cpu`, the command's way to the CPU path; too large for this machine, said
    /// of the scene.
    pub fn of_render(scene: &std::path::Path, e: anyhow::Error, cpu: &str) -> Self {
        if let Some(limit) = e.downcast_ref::<traco::gpu::binding::BeyondAdapter>() {
            return Failure::Input(limit.in_file(scene, cpu));
        }
        if let Some(m) = e.downcast_ref::<traco::files::Unaffordable>() {
            return Failure::Other(anyhow::anyhow!("{}: {m}", scene.display()));
        }
        Failure::Other(e)
    }
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Other(e)
    }
}

pub fn main() -> ExitCode {
    // Mesa's Wayland probe prints an error per adapter when this is unset; any directory quiets it.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version: their text is the output, so losing it is a failure (a
            // reader that went away is not, as for `print_out`).
            return match e.print() {
                Err(lost) if lost.kind() != std::io::ErrorKind::BrokenPipe => {
                    progress::say(
                        progress::Mode::Plain,
                        "error",
                        &format!("cannot write the output to stdout: {lost}"),
                    );
                    ExitCode::from(1)
                }
                _ => ExitCode::SUCCESS,
            };
        }
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // Bare `traco`: the help, which lists the commands.
            let _ = e.print();
            return ExitCode::from(2);
        }
        Err(e) => {
            let line = usage_error_line(&e.render().to_string());
            // Asked for a JSON log, the caller gets one even when the rest of the line is wrong.
            let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
            let mode = if json_log_asked(&args) {
                progress::Mode::Json
            } else {
                progress::Mode::Plain
            };
            progress::say(mode, "error", line.strip_prefix("error: ").unwrap_or(&line));
            return ExitCode::from(2);
        }
    };
    // A JSON log stays JSON to its last line, the error included.
    let mode = match &cli.command {
        Command::Render(a) if render::log_mode(a).json() => progress::Mode::Json,
        _ => progress::Mode::Plain,
    };
    let error = move |message: &str| progress::say(mode, "error", message);
    traco::outputs::say_on_signal(move |name| {
        // On a terminal the line a progress bar was drawn on is cleared first.
        if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
            eprint!("\r\x1b[2K");
        }
        error(&format!("ended by {name}"));
    });
    // `compare`'s 1 says the images differ: its other failures are 2.
    let failed = match cli.command {
        Command::Compare(_) => 2,
        _ => 1,
    };
    let result = match cli.command {
        Command::Render(args) => render::run(args),
        Command::Check { scene, settings } => check::run(&scene, &settings),
        Command::Info => info::run(),
        Command::Bench(args) => bench::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Merge(args) => merge::run(args),
    };
    let lost = LOST_OUTPUT.lock().map(|l| l.clone()).unwrap_or_default();
    match (result, lost) {
        (Ok(()), Some(lost)) => {
            error(&format!("cannot write the output to stdout: {lost}"));
            ExitCode::from(failed)
        }
        (Ok(()), None) => ExitCode::SUCCESS,
        (Err(Failure::Input(message)), _) => {
            error(&message);
            ExitCode::from(2)
        }
        (Err(Failure::Other(e)), _) => {
            error(&one_line(&e));
            ExitCode::from(1)
        }
    }
}

/// "1 sample", "4 samples": a count and its noun, in the plural unless it is one.
pub(crate) fn counted(n: u64, noun: &str) -> String {
    match n {
        1 => format!("1 {noun}"),
        n => format!("{n} {noun}s"),
    }
}

/// An error and its causes on one line, each once (some errors repeat their source's text).
pub fn one_line(e: &anyhow::Error) -> String {
    let mut chain: Vec<String> = Vec::new();
    for cause in e.chain().map(|c| c.to_string().replace('\n', " ")) {
        if !chain.last().is_some_and(|l| l.contains(&cause)) {
            chain.push(cause);
        }
    }
    chain.join(": ")
}

/// An image output: its format is known and it can be written (`check_writable`).
pub fn check_writable_image(output: &Path) -> Result<(), Failure> {
    // A directory is named so, even as `out/`, which has no extension to be unknown.
    if output.is_dir() || output.as_os_str().as_encoded_bytes().ends_with(b"/") {
        return check_writable(output);
    }
    traco::film::OutputFormat::of(output).map_err(|e| Failure::Input(e.to_string()))?;
    check_writable(output)
}

/// `output` names none of `inputs` (`what` they are, for the message): writing over one would
/// lose it. `flag` is the option that named the output.
pub fn not_over<'p>(
    flag: &str,
    output: &Path,
    inputs: impl IntoIterator<Item = &'p Path>,
    what: &str,
) -> Result<(), Failure> {
    match inputs
        .into_iter()
        .find(|p| traco::files::same_file(p, output))
    {
        Some(p) => Err(Failure::Input(format!(
            "{flag} {} is one of {what} ({}): name another output",
            output.display(),
            p.display()
        ))),
        None => Ok(()),
    }
}

/// `output`'s directory exists and a file can be made there (`traco::files::writable`).
pub fn check_writable(output: &Path) -> Result<(), Failure> {
    traco::files::writable(output).map_err(Failure::Input)
}

/// clap's message in one line: its first paragraph (the error, then the arguments it names on
/// the lines below, joined by commas), its tips (a similar command, say) and its usage line.
fn usage_error_line(text: &str) -> String {
    let mut first = text
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .map(str::trim);
    let mut line = first
        .next()
        .map_or_else(|| "error: bad arguments".to_string(), str::to_string);
    let named: Vec<&str> = first.collect();
    if !named.is_empty() {
        line += &format!(" {}", named.join(", "));
    }
    for tip in text.lines().filter_map(|l| l.trim().strip_prefix("tip: ")) {
        line += &format!("; {tip}");
    }
    if let Some(usage) = text.lines().find_map(|l| l.trim().strip_prefix("Usage: ")) {
        line += &format!(" (usage: {usage})");
    }
    line
}

/// Whether a command line clap refused asked for a JSON log: `render` with `--progress json`
/// (or `=json`) before any `--`, as `render::log_mode` reads a parsed one.
fn json_log_asked(args: &[std::ffi::OsString]) -> bool {
    let args: Vec<&std::ffi::OsStr> = args
        .iter()
        .skip(1)
        .map(|a| a.as_os_str())
        .take_while(|a| *a != "--")
        .collect();
    args.first().is_some_and(|a| *a == "render")
        && (args
            .windows(2)
            .any(|w| w[0] == "--progress" && w[1] == "json")
            || args.iter().any(|a| *a == "--progress=json"))
}

/// The first failure to write stdout other than a reader that went away: the command's
/// output is lost, so it ends with status 1 (`main`).
static LOST_OUTPUT: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// One line of output on stdout. A reader that went away (`traco check … | head`) is not an
/// error of traco's: the write is dropped instead of panicking like `println!`. Any other
/// failure (a full disk) is kept for `main` to report.
pub fn print_out(text: &str) {
    use std::io::Write;
    if let Err(e) = writeln!(std::io::stdout().lock(), "{text}") {
        let mut lost = LOST_OUTPUT.lock().unwrap_or_else(|p| p.into_inner());
        if e.kind() != std::io::ErrorKind::BrokenPipe && lost.is_none() {
            *lost = Some(e.to_string());
        }
    }
}

/// One line of the log on stderr (progress, warnings, notices, summaries, errors). A log that
/// cannot be written (a closed pipe, a full disk) is dropped: it must not cost a render its
/// image, nor change the exit status, as `eprintln!`'s panic did.
pub fn print_log(text: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

#[cfg(test)]
mod tests {
    use super::{json_log_asked, usage_error_line};
    use std::ffi::OsString;

    fn args(line: &str) -> Vec<OsString> {
        line.split(' ').map(OsString::from).collect()
    }

    /// `render --help` names the range of each count its parser and the scene's rules take.
    #[test]
    fn render_help_states_the_ranges_the_rules_take() {
        use clap::CommandFactory;
        use traco::scene::{MAX_IMAGE_SIDE, MAX_RAY_DEPTH, MAX_SAMPLES};
        let cli = super::Cli::command();
        let help_of = |command: &str, id: &str| {
            let c = cli.find_subcommand(command).unwrap();
            let arg = c.get_arguments().find(|a| a.get_id() == id).unwrap();
            arg.get_help().unwrap().to_string()
        };
        let help = |id: &str| help_of("render", id);
        // `check` takes the scene's settings as `render` does, in the same words; `bench` gives
        // its own ranges too.
        for id in ["width", "samples", "max_depth", "min_weight", "exposure"] {
            assert_eq!(help_of("check", id), help(id), "--{id}");
        }
        let side = MAX_IMAGE_SIDE;
        for (id, rule) in [
            ("width", format!("1..={side}")),
            ("height", format!("1..={side}")),
            ("samples", format!("1..={MAX_SAMPLES}")),
            ("runs", format!("1..={}", traco::flags::MAX_RUNS)),
        ] {
            assert!(help_of("bench", id).contains(&rule), "bench --{id}");
        }
        for (id, lo, hi) in [
            ("width", 1, side),
            ("height", 1, side),
            ("samples", 1, MAX_SAMPLES),
            ("max_depth", 0, MAX_RAY_DEPTH),
            ("seed", 0, u32::MAX),
            ("threads", 1, super::MAX_THREADS),
        ] {
            assert!(
                help(id).contains(&format!("{lo}..={hi}")),
                "--{id}: {}",
                help(id)
            );
        }
        // The numbers' ranges, which the scene's rules check: in their own words.
        assert!(
            help("min_weight").contains("in 0..=1"),
            "{}",
            help("min_weight")
        );
        assert!(
            help("exposure").contains("from 1e-18 to 1e18"),
            "{}",
            help("exposure")
        );
        // Negative control: a flag without a range gives none.
        assert!(!help("adapter").contains("..="), "{}", help("adapter"));
    }

    #[test]
    fn a_json_log_is_asked_for_by_render_alone_quiet_or_not() {
        assert!(json_log_asked(&args(
            "traco render s.toml --progress json --bad"
        )));
        assert!(json_log_asked(&args("traco render --progress=json")));
        assert!(json_log_asked(&args(
            "traco render s.toml --quiet --progress json"
        )));
        // Negative controls: other commands have no log, `--` ends the flags.
        assert!(!json_log_asked(&args("traco check s.toml --progress json")));
        assert!(!json_log_asked(&args("traco render -- --progress json")));
        assert!(!json_log_asked(&args(
            "traco render s.toml --progress plain"
        )));
    }

    #[test]
    fn clap_errors_become_one_line_with_their_arguments_tips_and_usage() {
        let missing = "error: the following required arguments were not provided:\n  \
                       --output <OUTPUT>\n  <PIECES>...\n\nUsage: traco merge --output <OUTPUT> \
                       <PIECES>...\n\nFor more information, try '--help'.\n";
        assert_eq!(
            usage_error_line(missing),
            "error: the following required arguments were not provided: --output <OUTPUT>, \
             <PIECES>... (usage: traco merge --output <OUTPUT> <PIECES>...)"
        );
        let typo = "error: unrecognized subcommand 'rendr'\n\n  tip: a similar subcommand \
                    exists: 'render'\n\nUsage: traco <COMMAND>\n";
        assert_eq!(
            usage_error_line(typo),
            "error: unrecognized subcommand 'rendr'; a similar subcommand exists: 'render' \
             (usage: traco <COMMAND>)"
        );
        assert_eq!(usage_error_line(""), "error: bad arguments");
    }
}
