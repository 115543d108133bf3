//! The command line: one subcommand per pipeline entry point. Commands return their output as
//! text so that tests can read it; only `main` prints, except `repl`, which is interactive and
//! reads and writes the terminal itself, and `lsp`, whose stdin and stdout are the protocol's.

mod analyze;
mod compile;
mod demo;
mod example;
pub mod repl;
mod run;
mod serve_sim;
mod skill;
mod source;
mod world;

use std::io::Write;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "apo",
    version,
    about = "Robot assembly programming by demonstration"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Contacts, corrected pose and DOF indices of one frame of a demonstration.
    Analyze {
        /// A scene file (.toml) or an APO pose list (.list).
        demo: PathBuf,
        /// The frame to analyse, numbered from 1.
        #[arg(long)]
        frame: usize,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
    /// Compile a demonstration into a checked sub-skill program (and a JSON report).
    Compile {
        /// A scene file (.toml) or an APO pose list (.list).
        demo: PathBuf,
        /// The program to write (`*.skill`).
        #[arg(short, long)]
        output: PathBuf,
        /// Where to write the recognition report (JSON).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
    /// Draw the DOF timeline of a demonstration (SVG).
    Plot {
        /// A scene file (.toml) or an APO pose list (.list).
        demo: PathBuf,
        /// The SVG file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
    /// Write a shipped example task (models, noisy trajectory, scene file) into a directory.
    Example {
        /// One of: t-slot, box-corner, square-peg, tight-square-peg.
        name: String,
        /// The directory to write into (created if missing).
        dir: PathBuf,
        /// Tracking noise as `POSITION_MM,ANGLE_DEG` standard deviations (default: the
        /// shipped recording's, 0.15,0.15; 0.03,0.03 for tight-square-peg).
        #[arg(long)]
        noise: Option<String>,
        /// Seed of the noise.
        #[arg(long, default_value_t = 7)]
        seed: u64,
        /// Resample the motion to this many frames over the same duration (long streams).
        #[arg(long)]
        frames: Option<usize>,
    },
    /// Print a program in canonical form (`--check` only verifies it is).
    Fmt {
        /// The program file (`*.skill`).
        program: PathBuf,
        /// Only verify that the file is in canonical form; exit 1 if it is not.
        #[arg(long)]
        check: bool,
    },
    /// Run a program's task on an arm (the simulator) and report each statement's outcome.
    Run {
        /// The program file (`*.skill`).
        program: PathBuf,
        /// The task to run (default: the first).
        #[arg(long)]
        task: Option<String>,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Replay a demonstration open-loop under position control (the baseline for `run`).
    Replay {
        /// A scene file (.toml) or an APO pose list (.list).
        demo: PathBuf,
        /// The contact force (N) at which the replay fails.
        #[arg(long, default_value_t = 30.0)]
        guard: f64,
        #[command(flatten)]
        common: RunArgs,
    },
    /// Serve the simulator on the remote-arm protocol (docs/protocol.md), one client at a time,
    /// until killed. The first line printed is `listening on HOST:PORT`.
    ServeSim {
        /// A program (`*.skill`: its scene, and its task's start state as the default start
        /// pose) or a demonstration (.toml or .list: its scene and first pose).
        source: PathBuf,
        /// The task whose start state is the default start pose (default: the first).
        #[arg(long)]
        task: Option<String>,
        /// The address to listen on.
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
        /// The TCP port (0: any free port, printed on the first line).
        #[arg(long, default_value_t = 7070)]
        port: u16,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
        #[command(flatten)]
        world: WorldArgs,
    },
    /// Step through a program's task on an arm, looking at contacts, DOFs and the wrench; typed
    /// statements are checked from the current state and run at once (docs/repl.md).
    Repl {
        /// The program file (`*.skill`) to load; `load PROGRAM` loads one later.
        program: Option<PathBuf>,
        /// The arm: `sim`.
        #[arg(long, default_value = "sim")]
        arm: String,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
    /// The whole pipeline on a shipped example: write its demonstration, compile it into a
    /// checked program, run it in the simulator, and plot the force against time.
    Demo {
        /// The shipped example (see `apo example`).
        #[arg(long, default_value = "t-slot")]
        example: String,
        /// The directory the demonstration, program, report, trace and plots go to.
        #[arg(long, short, default_value = "apo-demo")]
        out: PathBuf,
    },
    /// Write the parts a program runs on as convex pieces (JSON), for an external physics
    /// engine's arm driver (docs/world.md).
    World {
        /// A program (`*.skill`: its scene, and its task's start state as the start pose) or a
        /// demonstration (.toml or .list: its scene and first pose).
        source: PathBuf,
        /// The JSON file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// The task whose start state is the start pose (default: the first).
        #[arg(long)]
        task: Option<String>,
        /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
        #[command(flatten)]
        world: WorldArgs,
    },
    /// Serve the language server for `*.skill` files on stdin and stdout (docs/editor.md):
    /// `apo check`'s diagnostics as you type, hover, navigation, completion, formatting.
    Lsp {
        /// Contact distance tolerance for the replay, in scene units (default: the scene's,
        /// else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
    /// Check a program: names, types, units, and the DOF replay against its scene.
    Check {
        /// The program file (`*.skill`).
        program: PathBuf,
        /// Contact distance tolerance for the replay, in scene units (default: the scene's,
        /// else estimated from the recording).
        #[arg(long, allow_hyphen_values = true)]
        tolerance: Option<f64>,
    },
}

/// How the simulated world differs from the program's scene (`run`, `replay`, `serve-sim`,
/// `world`).
#[derive(Debug, clap::Args)]
pub struct WorldArgs {
    /// Coulomb friction between the parts (default: the scene's `friction`, else 0).
    #[arg(long, value_name = "MU", allow_hyphen_values = true)]
    friction: Option<f64>,
    /// Make the held part this many mm smaller across every pair of faces (half on each side),
    /// so that the models' exact fits have this clearance.
    #[arg(
        long,
        value_name = "MM",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    clearance: f64,
    /// Take the parts from this scene (or pose list) instead of the program's.
    #[arg(long, value_name = "SCENE")]
    parts: Option<PathBuf>,
}

impl WorldArgs {
    fn options(&self) -> crate::arm::world::WorldOptions {
        crate::arm::world::WorldOptions {
            friction: self.friction,
            clearance: self.clearance,
            parts: self.parts.clone(),
        }
    }
}

/// Options shared by `run` and `replay`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The arm: `sim` (in-process) or `remote:HOST:PORT` (docs/protocol.md, e.g. `apo serve-sim`).
    #[arg(long, default_value = "sim")]
    arm: String,
    /// The remote arm's reply deadline in ms (default: 10 control periods, at least 100 ms).
    #[arg(long, value_name = "MS")]
    arm_timeout: Option<u64>,
    /// Write the per-period trace (CSV) here.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Displace the start pose by a random offset within `POSITION,ANGLE`, e.g. `2mm,2deg`.
    #[arg(long)]
    perturb: Option<String>,
    /// Seed of the perturbation.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Contact distance tolerance in scene units (default: the scene's, else estimated from the recording).
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    #[command(flatten)]
    world: WorldArgs,
}

impl RunArgs {
    fn common(&self) -> run::Common<'_> {
        run::Common {
            world: self.world.options(),
            arm: &self.arm,
            trace: self.trace.as_deref(),
            perturb: self.perturb.as_deref(),
            seed: self.seed,
            json: self.json,
            tolerance: self.tolerance,
            arm_timeout: self.arm_timeout,
        }
    }
}

/// What a command prints and its exit status.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Output {
    pub stdout: String,
    /// Already rendered diagnostics (warnings, or the errors of a failed check).
    pub stderr: String,
    pub status: u8,
}

impl Output {
    fn success(stdout: String) -> Output {
        Output {
            stdout,
            stderr: String::new(),
            status: 0,
        }
    }

    fn failure(stderr: String) -> Output {
        Output {
            stdout: String::new(),
            stderr,
            status: 1,
        }
    }
}

/// Runs a command. A diagnosed error that the command did not render itself is returned for
/// the caller to render (exit status 1).
pub fn run(cli: Cli) -> miette::Result<Output> {
    execute(cli, &mut std::io::sink())
}

/// [`run`], with `live` receiving what a long-running command reports while it runs
/// (`serve-sim`: its address, then one line per session); `main` passes stdout.
pub fn execute(cli: Cli, live: &mut dyn Write) -> miette::Result<Output> {
    Ok(match cli.command {
        Command::Analyze {
            demo,
            frame,
            json,
            tolerance,
        } => analyze::run(&demo, frame, json, tolerance)?,
        Command::Compile {
            demo,
            output,
            report,
            tolerance,
        } => compile::compile(&demo, &output, report.as_deref(), tolerance)?,
        Command::Plot {
            demo,
            output,
            tolerance,
        } => compile::plot(&demo, &output, tolerance)?,
        Command::Example {
            name,
            dir,
            noise,
            seed,
            frames,
        } => Output::success(example::run(&name, &dir, noise.as_deref(), seed, frames)?),
        Command::Fmt { program, check } => skill::fmt(&program, check),
        Command::Check { program, tolerance } => skill::check(&program, tolerance),
        Command::Lsp { tolerance } => {
            crate::lsp::run_stdio(tolerance)?;
            Output::success(String::new())
        }
        Command::Run {
            program,
            task,
            common,
        } => run::run(&program, task.as_deref(), &common.common())?,
        Command::Replay {
            demo,
            guard,
            common,
        } => run::replay(&demo, guard, &common.common())?,
        Command::ServeSim {
            source,
            task,
            host,
            port,
            tolerance,
            world,
        } => serve_sim::serve(
            &source,
            task.as_deref(),
            &serve_sim::Listen { host: &host, port },
            tolerance,
            &world.options(),
            live,
        )?,
        Command::Demo { example, out } => demo::run(&example, &out)?,
        Command::World {
            source,
            output,
            task,
            tolerance,
            world,
        } => world::run(
            &source,
            &output,
            task.as_deref(),
            tolerance,
            &world.options(),
        )?,
        Command::Repl {
            program,
            arm,
            tolerance,
        } => repl::run(program.as_deref(), &arm, tolerance),
    })
}
