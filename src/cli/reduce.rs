//! `gwo-keys reduce`: a glTF file's animations key-reduced per track
//! ([`gwo_keys::reduce`]), the rest of the file kept, with one JSON line per
//! animation on stdout; a folder of them in batch mode.

use std::path::{Path, PathBuf};

use clap::Args;
use serde::Serialize;

use super::{EXIT_SOME_FAILED, check_paths, json_line, say};
use gwo_keys::clip::units::Length;
use gwo_keys::io::input::{self, Kind};
use gwo_keys::io::output::Staged;
use gwo_keys::reduce::{self, Goal, Options};
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct ReduceArgs {
    /// The glTF file to reduce (.glb, or .gltf with its buffers), - for standard input, or a
    /// folder of them (then -o is a folder, made if missing).
    input: PathBuf,

    /// The file to write, of the input's container (.glb for .glb, .gltf for .gltf; a .gltf's
    /// buffer files are written beside it as NAME.bin), or - for standard output (the JSON lines
    /// then go to stderr).
    #[arg(short, long, value_name = "FILE", required_unless_present = "measure")]
    output: Option<PathBuf>,

    /// Write nothing: measure FILE, made from the input by any tool, as reduce measures its own
    /// output (its keys, bytes, joint RMSE and worst in cm at the input's frames), one JSON line
    /// per animation of the input.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["output", "count", "ratio", "tolerance", "rotation_bits", "animation"])]
    measure: Option<PathBuf>,

    /// The largest joint displacement allowed at any frame, such as 1cm, 5mm, 0.02m or 0.5% (of
    /// the standing height). The default when no --count or --ratio is given: 1cm.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    tolerance: Option<String>,

    /// Keys in all, over the rotation and translation tracks rewritten (each track keeps at
    /// least its two ends).
    #[arg(long, value_name = "K")]
    count: Option<usize>,

    /// This share of the keys those tracks hold now, as --count.
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    ratio: Option<f64>,

    /// Reduce only this animation (its name, or its index from 0); the others are kept as they
    /// are.
    #[arg(long, value_name = "NAME|INDEX")]
    animation: Option<String>,

    /// Sample and key each animation at this frame rate [default: its own key spacing when
    /// uniform, else its finest key spacing].
    #[arg(long, value_name = "FPS", allow_negative_numbers = true)]
    fps: Option<f64>,

    /// Bits per rotation component: 32 (floats) or 16 (normalised integers, which core glTF
    /// allows for animation rotations; about 3e-5 of a unit quaternion's step).
    #[arg(long, default_value_t = 32, value_name = "BITS", value_parser = clap::builder::TypedValueParser::map(clap::builder::PossibleValuesParser::new(["16", "32"]), |s| s.parse::<u8>().expect("listed")))]
    rotation_bits: u8,
}

/// What a batch prints for a file it could not reduce.
#[derive(Debug, Serialize)]
struct Failure {
    file: String,
    error: String,
}

impl ReduceArgs {
    fn options(&self) -> Result<Options> {
        let goal = match (self.count, self.ratio, self.tolerance.as_deref()) {
            (Some(k), None, None) => Goal::Keys(k),
            (None, Some(r), None) => Goal::Ratio(r),
            (None, None, Some(t)) => Goal::Tolerance(Length::parse(t, "--tolerance")?),
            (None, None, None) => Goal::Tolerance(Length::Metres(0.01)),
            _ => {
                return Err(Error::Config(
                    "give at most one of --count, --ratio and --tolerance".into(),
                ));
            }
        };
        if let Some(f) = self.fps
            && !(f.is_finite() && f > 0.0)
        {
            return Err(Error::Config(format!(
                "--fps must be a positive number, got {f}"
            )));
        }
        Ok(Options {
            animation: self.animation.clone(),
            goal,
            fps: self.fps,
            short_rotations: self.rotation_bits == 16,
        })
    }
}

pub(crate) fn run(args: ReduceArgs) -> Result<u8> {
    let options = args.options()?;
    if let Some(other) = &args.measure {
        let original = input::read(&args.input, Kind::Clip, None)?;
        let theirs = input::read(other, Kind::Clip, None)?;
        let figures = reduce::measure_against(&original, &args.input, &theirs, other, args.fps)?;
        out(&figures.iter().map(json_line).collect::<String>())?;
        return Ok(0);
    }
    let output = args
        .output
        .clone()
        .expect("clap requires -o without --measure");
    if args.input.is_dir() {
        return run_folder(&args, &output, &options);
    }
    check_paths(
        &[("the input file", args.input.as_path())],
        &[("-o", Some(&output))],
    )?;
    let reduced = reduce_file(&args.input, &output, &options)?;
    let lines: String = reduced.animations.iter().map(json_line).collect();
    if output.as_os_str() == "-" {
        eprint!("{lines}");
    } else {
        out(&lines)?;
    }
    Ok(0)
}

/// Writes `text` to standard output now (a closed pipe is an error that ends the run quietly).
fn out(text: &str) -> Result<()> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| Error::write(Path::new("-"), &e))
}

/// Reduces one file and writes it (with its buffer files) atomically.
fn reduce_file(input: &Path, output: &Path, options: &Options) -> Result<reduce::Reduced> {
    let bytes = input::read(input, Kind::Clip, None)?;
    let reduced = reduce::reduce(&bytes, input, output, options)?;
    let to_stdout = output.as_os_str() == "-";
    if to_stdout && !reduced.side_files.is_empty() {
        return Err(Error::Config(format!(
            "-o -: {} keeps its buffers in files beside it, which standard output cannot hold; write to a file",
            input.display()
        )));
    }
    let mut staged = Staged::new();
    staged.add((!to_stdout).then_some(output), reduced.document.clone())?;
    let folder = gwo_keys::io::output::folder_of(output);
    for (name, data) in &reduced.side_files {
        let side = folder.join(name);
        if side == input || same_file(&side, input) {
            return Err(Error::Config(format!(
                "{}: writing its buffer file {} would overwrite the input's; write elsewhere",
                output.display(),
                side.display()
            )));
        }
        staged.add(Some(&side), data.clone())?;
    }
    staged.commit()?;
    Ok(reduced)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Every .glb and .gltf of a folder into the folder -o, one JSON line per
/// animation, a failure line per file that could not be reduced.
fn run_folder(args: &ReduceArgs, output: &Path, options: &Options) -> Result<u8> {
    let files = reduce::files_in(&args.input)?;
    if files.is_empty() {
        return Err(Error::Config(format!(
            "{}: the folder holds no .glb or .gltf file",
            args.input.display()
        )));
    }
    if output.exists() && !output.is_dir() {
        return Err(Error::Config(format!(
            "-o {}: with a folder to reduce, -o is a folder, and this is a file",
            output.display()
        )));
    }
    if same_file(output, &args.input) {
        return Err(Error::Config(format!(
            "-o {}: the output folder is the input folder, whose files would be overwritten",
            output.display()
        )));
    }
    std::fs::create_dir_all(output).map_err(|e| Error::write(output, &e))?;
    let mut failed = 0;
    for file in &files {
        let name = file.file_name().expect("listed files have names");
        let output = output.join(name);
        match reduce_file(file, &output, options) {
            Ok(reduced) => {
                for a in &reduced.animations {
                    out(&json_line(a))?;
                }
            }
            Err(e) => {
                failed += 1;
                say(&format!("error: {e}"));
                out(&json_line(&Failure {
                    file: file.display().to_string(),
                    error: e.to_string(),
                }))?;
            }
        }
    }
    if failed > 0 {
        say(&format!(
            "reduce: {failed} of {} files could not be reduced",
            files.len()
        ));
        return Ok(EXIT_SOME_FAILED);
    }
    Ok(0)
}
