//! `lumivol`: the viewer, and headless rendering on the CPU reference or the GPU,
//! benchmarks, volume inspection and image comparison.

mod bench_cmd;
mod compare_cmd;
mod info_cmd;
mod inputs;
mod render_cmd;
mod scale_cmd;
mod study_cmd;
mod view;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Multi-volume rendering with shadows and scattered light (Phong, L1, L2) and a
/// path-traced ground truth.
#[derive(Parser)]
#[command(name = "lumivol", version, about)]
struct Cli {
    /// Without a subcommand, the viewer opens on the built-in `pair` scene.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Open the viewer: a scene file, a built-in demo or volume files (default: demo mni).
    View(view::ViewArgs),
    /// Render a scene file, a built-in demo or volume files to PNG (sRGB) or EXR (linear).
    Render(render_cmd::RenderArgs),
    /// Print one JSON object per volume file: dims, datatype, spacing, range, affine, bounds.
    Info(info_cmd::InfoArgs),
    /// Time Phong, L1 and L2 frames: one JSON line per method (GPU timestamps when available).
    Bench(bench_cmd::BenchArgs),
    /// Speed against accuracy: every method and setting against path-traced ground truth.
    Study(study_cmd::StudyArgs),
    /// Compare an EXR against a reference EXR: one JSON line of error measures.
    Compare(compare_cmd::CompareArgs),
    /// Frame time against the number of volumes (the tiles-N demo): JSON lines and a chart.
    Scale(scale_cmd::ScaleArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            // Help and version are not errors; everything else is bad input.
            return if e.use_stderr() {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        None => view::run(view::ViewArgs::default()),
        Some(Command::View(a)) => view::run(a),
        Some(Command::Render(a)) => render_cmd::run(a),
        Some(Command::Info(a)) => info_cmd::run(a),
        Some(Command::Compare(a)) => compare_cmd::run(a),
        Some(Command::Scale(a)) => scale_cmd::run(a),
        Some(Command::Bench(a)) => bench_cmd::run(a),
        Some(Command::Study(a)) => study_cmd::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
