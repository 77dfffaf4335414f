//! `mst`: the engine without a server, for artists, debugging and benchmarks.
//!
//! - `mst run`: candidates for one word and shape, written to a folder;
//! - `mst shapes` / `mst fonts`: what is built in and installed (`--search WORD` finds shapes);
//! - `mst eval`: the benchmark suite through the whole pipeline, read back, reported;
//! - `mst ablate`: the local level with and without each constraint, read back;
//! - `mst bench`: speed figures (medians over repeated runs).

mod ablate;
mod bench;
mod eval;
mod run;
mod shapes;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "mst", version, about = "Semantic typography: shape a word like what it means.")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fit a word to a shape: every candidate's SVG and PNG, a contact sheet and report.json.
    Run(run::RunArgs),
    /// List the built-in silhouettes, or search them by name or keyword (`--search fox`, `--search 狐狸`).
    Shapes(shapes::ShapesArgs),
    /// List the fonts the engine can use.
    Fonts,
    /// Run the evaluation suite: eval/report.md, report.json and a contact sheet per language.
    Eval(eval::EvalArgs),
    /// Refine with every local term and without each: read-back, IoU and crossings per variant.
    Ablate(ablate::AblateArgs),
    /// Print speed figures (medians of repeated runs).
    Bench(bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Shapes(a) => shapes::shapes(a),
        Command::Fonts => {
            for f in mst::text::available_fonts() {
                let scripts: Vec<String> = f.scripts.iter().map(|s| s.to_string()).collect();
                let at = f.path.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "(embedded)".into());
                println!("{:<34} {:<28} {}", f.name, scripts.join(","), at);
            }
            Ok(())
        }
        Command::Eval(a) => eval::eval(a),
        Command::Ablate(a) => ablate::ablate(a),
        Command::Bench(a) => bench::bench(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
