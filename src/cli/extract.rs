//! `gwo-keys extract`: one clip to a JSON report (many clips are `batch.rs`'s).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;

use super::args::{SearchArgs, choice, heading};
use super::select::SelectArgs;
use super::{check_paths, json_line, picture_path};
use gwo_keys::clip::motion::Motion;
use gwo_keys::export::plot::View;
use gwo_keys::io::bvh;
use gwo_keys::io::output::Staged;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::pipeline::measure::Extraction;
use gwo_keys::report::Report;
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct ExtractArgs {
    /// Clips (BVH, AMC, glTF; an ASF names the skeleton of the AMC files after it; - reads
    /// standard input) or, with -r, folders. One clip prints one JSON object; more give JSON Lines.
    #[arg(required = true)]
    pub(super) inputs: Vec<PathBuf>,

    #[command(flatten)]
    pub(super) select: SelectArgs,

    /// Write the JSON (Lines) here, atomically, instead of stdout.
    #[arg(short, long, value_name = "FILE", help_heading = heading::OUTPUT)]
    pub(super) output: Option<PathBuf>,

    /// Also draw the key poses and a timeline to this .svg or .png file (as `gwo-keys plot`).
    #[arg(long, value_name = "FILE", help_heading = heading::OUTPUT)]
    plot: Option<PathBuf>,

    /// With --plot: the plane the stick figures are drawn in.
    #[arg(long, alias = "view", value_parser = choice::<View>(), default_value = "auto", help_heading = heading::OUTPUT)]
    plane: View,

    /// Also write the key poses as a glTF 2.0 animation (.glb or .gltf, as `gwo-keys export`).
    #[arg(long, value_name = "FILE", help_heading = heading::OUTPUT)]
    gltf: Option<PathBuf>,

    /// Also write a BVH holding only the key poses, in order (frame indices are in the JSON).
    #[arg(long, value_name = "FILE", help_heading = heading::OUTPUT)]
    write_keys: Option<PathBuf>,

    /// Nothing on stderr but errors: no summary line of one clip, no progress bar or summary
    /// of many.
    #[arg(short, long, help_heading = heading::OUTPUT)]
    pub(super) quiet: bool,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Extract every .bvh, .amc, .glb and .gltf below the folders given.
    #[arg(short, long, help_heading = heading::BATCH)]
    pub(super) recursive: bool,

    /// Write one <name>.keys.json per clip below this folder, mirroring the input tree.
    #[arg(long, value_name = "DIR", conflicts_with = "output", help_heading = heading::BATCH)]
    pub(super) out_dir: Option<PathBuf>,

    /// Skip clips already recorded in the output (-o file, or --out-dir files); failed clips are retried.
    #[arg(long, help_heading = heading::BATCH)]
    pub(super) resume: bool,

    /// Only shard I of N of the sorted clip list (every N-th clip from the I-th), for cluster array jobs.
    #[arg(long, value_name = "I/N", help_heading = heading::BATCH)]
    pub(super) shard: Option<String>,

    /// Clips processed in parallel (0 = one per core).
    #[arg(long, default_value_t = 0, value_name = "N", help_heading = heading::BATCH)]
    jobs: usize,

    #[command(flatten)]
    pub(super) search: SearchArgs,
}

impl ExtractArgs {
    /// The worker threads `--jobs` asks for, if it does.
    pub(crate) fn jobs(&self) -> Option<usize> {
        (self.jobs > 0).then_some(self.jobs)
    }

    /// The library config these flags give, validated.
    pub(super) fn config(&self) -> Result<ExtractConfig> {
        let mut read = self.read.options()?;
        if let Some((asf, _)) = self.skeleton_pair() {
            read.skeleton = Some(asf.clone());
        }
        Ok(ExtractConfig {
            read,
            ..self.select.config(&self.search)?
        })
    }

    /// Whether these flags name one clip to extract (not a batch).
    pub(super) fn single(&self) -> bool {
        (self.inputs.len() == 1 || self.skeleton_pair().is_some())
            && !self.clip_path().is_dir()
            && !self.recursive
            && self.out_dir.is_none()
            && !self.resume
            && self.shard.is_none()
    }

    /// `S.asf M.amc`: one motion named after its skeleton.
    fn skeleton_pair(&self) -> Option<(&PathBuf, &PathBuf)> {
        use gwo_keys::io::asfamc::{is_amc, is_asf};
        match self.inputs.as_slice() {
            [asf, amc] if is_asf(asf) && is_amc(amc) => Some((asf, amc)),
            _ => None,
        }
    }

    /// The one clip of a single run (the motion of a skeleton pair).
    fn clip_path(&self) -> &PathBuf {
        self.skeleton_pair().map_or(&self.inputs[0], |(_, amc)| amc)
    }

    /// Refuses, for a batch, the outputs only a single clip has.
    pub(super) fn refuse_single_clip_outputs(&self) -> Result<()> {
        for (flag, given) in [
            ("--write-keys", self.write_keys.is_some()),
            ("--plot", self.plot.is_some()),
            ("--gltf", self.gltf.is_some()),
        ] {
            if given {
                return Err(Error::Config(format!("{flag} takes a single input file")));
            }
        }
        Ok(())
    }
}

/// One clip's extract (a batch is [`ExtractArgs::single`]'s other case).
pub(crate) fn run(args: ExtractArgs) -> Result<u8> {
    if let Some(path) = &args.plot {
        picture_path("--plot", path)?;
    }
    if let Some(path) = &args.gltf {
        gwo_keys::export::gltf::Format::of(path, "--gltf")?;
    }
    let config = args.config()?;
    let input = args.clip_path();
    let mut inputs = vec![("the input clip", input.as_path())];
    if let Some(asf) = &config.read.skeleton {
        inputs.push(("the skeleton", asf.as_path()));
    }
    check_paths(
        &inputs,
        &[
            ("-o", args.output.as_deref()),
            ("--write-keys", args.write_keys.as_deref()),
            ("--gltf", args.gltf.as_deref()),
            ("--plot", args.plot.as_deref()),
        ],
    )?;
    let clip = gwo_keys::io::load_clip(input, &config.read)?;
    let extraction = gwo_keys::pipeline::run(&clip, &config)?;
    let keys = extraction.key_indices();
    // Every output is staged and only renamed into place once all are ready.
    let mut staged = Staged::new();
    // The angles the report measured, for the extra outputs only: the plain
    // run needs no second pass over the clip.
    let extras = args.plot.is_some() || args.write_keys.is_some() || args.gltf.is_some();
    let angles = if config.prepare.raw_angles || !extras {
        std::borrow::Cow::Borrowed(&clip)
    } else {
        gwo_keys::clip::euler::continuous_clip(&clip)
    };
    if let Some(path) = &args.plot {
        let drawn = gwo_keys::export::plot::Keys::of(&keys, extraction.channel_keys.as_ref());
        let picture = picture_path("--plot", path)?;
        let bytes = super::plot::sheet(
            &angles,
            drawn,
            config.interp,
            args.plane,
            config.units,
            picture,
        )?;
        staged.add(Some(path), bytes)?;
    }
    if let Some(path) = &args.write_keys {
        // The key poses with the angles the report measured.
        let poses = key_poses(&angles.motion, &keys);
        let text = bvh::to_bvh_string(&clip.skeleton, &poses, clip.frame_time);
        staged.add(Some(path), text.into_bytes())?;
    }
    let mut gltf = None;
    if let Some(path) = &args.gltf {
        let (written, bytes) = gltf_of(&angles, &extraction, path)?;
        staged.add(Some(path), bytes)?;
        gltf = Some(written);
    }
    let report = Report::new(&extraction).with_gltf(gltf);
    staged.add(args.output.as_deref(), json_line(&report).into_bytes())?;
    staged.commit()?;
    if !args.quiet && std::io::stderr().is_terminal() {
        super::say(&format!("gwo-keys: {}", super::summary::keys_line(&report)));
        if let Some(advice) = gwo_keys::report::advice::advise(&clip, &config, &report)? {
            super::say(&format!(
                "gwo-keys: {}",
                super::summary::advice_line(&advice)
            ));
        }
    }
    Ok(0)
}

/// The report's key poses as glTF for `path` (its extension gives the
/// container), scaled as the report's unit says, and what the report says of it.
fn gltf_of(
    angles: &gwo_keys::clip::Clip,
    extraction: &Extraction,
    path: &std::path::Path,
) -> Result<(gwo_keys::export::gltf::Written, Vec<u8>)> {
    let keys = extraction.key_indices();
    let played = gwo_keys::export::gltf::playback(
        angles,
        &keys,
        extraction.channel_keys.as_ref(),
        extraction.interp,
    );
    let metres_per_unit = extraction.units.metres_per_unit();
    let doc = gwo_keys::export::gltf::build_playback(&played, metres_per_unit)?;
    let bytes =
        gwo_keys::export::gltf::encode(&doc, gwo_keys::export::gltf::Format::of(path, "--gltf")?);
    let per_track = played.form == gwo_keys::export::gltf::Form::PerTrack;
    let written = gwo_keys::export::gltf::Written {
        path: path.display().to_string(),
        bytes: bytes.len() as u64,
        frames: played.frames().len(),
        units: extraction.units.unit.name().to_string(),
        metres_per_unit,
        resampled: played.form == gwo_keys::export::gltf::Form::Resampled,
        per_track,
        sampler_keys: per_track.then(|| doc.sampler_keys()),
    };
    Ok((written, bytes))
}

/// The rows of `keys`, in order, as a motion of their own.
fn key_poses(motion: &Motion, keys: &[usize]) -> Motion {
    let values: Vec<f64> = keys
        .iter()
        .flat_map(|&k| motion.frame(k).iter().copied())
        .collect();
    Motion::from_rows(keys.len(), motion.channels(), values)
}
