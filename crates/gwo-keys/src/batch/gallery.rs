//! A gallery of a whole folder: the batch extraction (parallel, resumable,
//! failures recorded), then one viewer page and one thumbnail per clip, and
//! an `index.html` of cards that sort and filter, thumbnails loaded lazily
//! so thousands of clips stay usable.
//!
//! The site's layout: `records.jsonl` (the batch's records),
//! `clips/<path>.html` (one viewer per clip, the input tree mirrored),
//! `thumbs/<path>.svg`, `assets/gwo-viewer.js` (three.js and the viewer,
//! shared by every page) and `index.html`.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use rayon::prelude::*;
use serde::Serialize;

use crate::batch::{self, Destination, Input, Progress, Summary};
use crate::error::{Error, Result};
use crate::export::view::{Assets, bundle, page, thumbnail};
use crate::io::escape::{html, path_text, script_json, url_segment};
use crate::io::output::write_atomic;
use crate::pipeline::config::ExtractConfig;
use crate::report::Report;

const INDEX: &str = include_str!("gallery.html");

/// One card of the index: a clip that was extracted.
#[derive(Debug, Clone, Serialize)]
struct Card {
    name: String,
    page: String,
    thumb: String,
    frames: usize,
    seconds: f64,
    keys: usize,
    compression: f64,
    rmse_cm: f64,
    worst_cm: f64,
    units: String,
    warnings: Vec<String>,
    /// Where the worst error is, for the run's summary (not on the card).
    #[serde(skip)]
    worst_at: (usize, String),
}

/// A clip that failed, and why.
#[derive(Debug, Clone, Serialize)]
struct Failure {
    name: String,
    failure: String,
}

/// What a gallery run did.
#[derive(Debug, Clone)]
pub struct Built {
    /// The batch's summary.
    pub batch: Summary,
    /// Pages written.
    pub pages: usize,
    /// The index file.
    pub index: PathBuf,
    /// The pages' figures in one line (keys, joint RMSE and the worst error
    /// in cm, and where), when there are pages.
    pub summary: Option<String>,
}

/// Extracts `inputs` into `site` and writes the gallery: see the module comment.
pub fn build(
    inputs: &[Input],
    site: &Path,
    config: &ExtractConfig,
    resume: bool,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<Built> {
    refuse_collisions(inputs)?;
    if site.exists() && !site.is_dir() {
        return Err(Error::Config(format!(
            "-o {}: is a file, not a folder for the site",
            site.display()
        )));
    }
    std::fs::create_dir_all(site).map_err(|e| Error::write(site, &e))?;
    let records = site.join("records.jsonl");
    let batch = batch::run(
        inputs,
        config,
        &Destination::JsonLines(records.clone()),
        resume,
        stop,
        progress,
    )?;
    if batch.interrupted {
        return Ok(Built {
            batch,
            pages: 0,
            index: site.join("index.html"),
            summary: None,
        });
    }
    write_in_place(&site.join("assets/gwo-viewer.js"), bundle().as_bytes())?;
    let bytes = crate::io::input::read(&records, crate::io::input::Kind::Records, None)?;
    let text = String::from_utf8_lossy(&bytes);
    // A record names its clip as the input was given; inputs recorded by
    // an earlier run (--resume) may have been spelled otherwise. Not by
    // canonical path first: links to one file are distinct clips here.
    let inputs = Lookup {
        by_path: inputs.iter().map(|i| (i.path.clone(), i)).collect(),
        by_identity: inputs.iter().map(|i| (identity(&i.path), i)).collect(),
    };
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let outcomes: Vec<Result<Either>> = lines
        .par_iter()
        .map(|line| one(site, line, &inputs, &config.read))
        .collect();
    let (mut cards, mut failures) = (Vec::new(), Vec::new());
    for outcome in outcomes {
        match outcome? {
            Either::Card(c) => cards.push(c),
            Either::Failed(f) => failures.push(f),
            Either::Gone => {}
        }
    }
    let index = site.join("index.html");
    let page_count = cards.len();
    let body = INDEX
        .replace("{{CARDS}}", &json_for_script(&cards))
        .replace("{{FAILURES}}", &json_for_script(&failures))
        .replace(
            "{{TITLE}}",
            &html(&format!("{} clips", cards.len() + failures.len())),
        );
    write_atomic(&index, body.as_bytes())?;
    Ok(Built {
        batch,
        pages: page_count,
        index,
        summary: summary(&cards),
    })
}

/// The cards' figures in one line: keys and frames in all, the median and
/// range of the joint RMSE, and the worst error of all with its clip, frame
/// and joint.
fn summary(cards: &[Card]) -> Option<String> {
    let worst = cards
        .iter()
        .max_by(|a, b| a.worst_cm.total_cmp(&b.worst_cm).then(b.name.cmp(&a.name)))?;
    let mut rmse: Vec<f64> = cards.iter().map(|c| c.rmse_cm).collect();
    rmse.sort_by(f64::total_cmp);
    let m = rmse.len();
    let median = if m % 2 == 1 {
        rmse[m / 2]
    } else {
        (rmse[m / 2 - 1] + rmse[m / 2]) / 2.0
    };
    Some(format!(
        "{} keys of {} frames in {} pages; joint RMSE median {:.2} cm ({:.2} to {:.2}); worst {:.1} cm, {} frame {} ({})",
        cards.iter().map(|c| c.keys).sum::<usize>(),
        cards.iter().map(|c| c.frames).sum::<usize>(),
        m,
        median,
        rmse[0],
        rmse[m - 1],
        worst.worst_cm,
        worst.name,
        worst.worst_at.0,
        worst.worst_at.1
    ))
}

enum Either {
    Card(Card),
    Failed(Failure),
    /// A record of a clip this run was not given.
    Gone,
}

/// The page and thumbnail of one record, or its failure.
/// The inputs by path as given, and by canonical path.
struct Lookup<'a> {
    by_path: std::collections::HashMap<PathBuf, &'a Input>,
    by_identity: std::collections::HashMap<PathBuf, &'a Input>,
}

impl Lookup<'_> {
    fn get(&self, path: &Path) -> Option<&Input> {
        self.by_path
            .get(path)
            .or_else(|| self.by_identity.get(&identity(path)))
            .copied()
    }
}

fn one(site: &Path, line: &str, inputs: &Lookup, read: &crate::io::ReadOptions) -> Result<Either> {
    let value: serde_json::Value = serde_json::from_str(line).map_err(|e| {
        Error::format(
            &site.join("records.jsonl"),
            None,
            format!("not a record ({e})"),
        )
    })?;
    let file = batch::recorded_file(&value).unwrap_or_default();
    // A clip an earlier run recorded but this run was not given (removed
    // since, with --resume) has no place in the site.
    let Some(input) = inputs.get(&file) else {
        return Ok(Either::Gone);
    };
    let relative = relative(input);
    let name = path_text(relative.as_os_str()).0.into_owned();
    let relative = safe_relative(&relative);
    if batch::is_failure(&value) {
        let failure = value
            .get("failure")
            .or_else(|| value.get("error"))
            .and_then(|f| f.as_str())
            .unwrap_or("")
            .to_string();
        return Ok(Either::Failed(Failure { name, failure }));
    }
    let report: Report = serde_json::from_value(value).map_err(|e| {
        Error::format(
            &site.join("records.jsonl"),
            None,
            format!("not a report ({e})"),
        )
    })?;
    let read = match inputs.get(&file) {
        Some(input) => input.read_options(read),
        None => read.clone(),
    };
    let clip = crate::io::load_clip(&file, &read)?;
    let page_path = site.join("clips").join(&relative).with_extension("html");
    let thumb_path = site.join("thumbs").join(&relative).with_extension("svg");
    // From clips/a/b.html the shared script is ../../assets/gwo-viewer.js.
    let depth = relative.components().count();
    let up = "../".repeat(depth);
    let text = page(
        &clip,
        &report,
        &Assets::Shared(format!("{up}assets/gwo-viewer.js")),
    )?;
    write_in_place(&page_path, text.as_bytes())?;
    let angles = if report.raw_angles() {
        std::borrow::Cow::Borrowed(&clip)
    } else {
        crate::clip::euler::continuous_clip(&clip)
    };
    // Per-channel keys are drawn as the viewer's strip draws them: the
    // library's pick of whole poses, not every frame some group keys.
    let thumbed = match &report.channel_keys {
        Some(groups) => groups.key_poses(thumbnail::MOST),
        None => report.key_indices(),
    };
    write_in_place(&thumb_path, thumbnail::svg(&angles, &thumbed).as_bytes())?;
    let url = |p: &Path| {
        p.strip_prefix(site)
            .unwrap_or(p)
            .components()
            .map(|c| url_segment(&c.as_os_str().to_string_lossy()))
            .collect::<Vec<_>>()
            .join("/")
    };
    Ok(Either::Card(Card {
        name,
        page: url(&page_path),
        thumb: url(&thumb_path),
        frames: report.frames,
        seconds: report.frames as f64 * report.frame_time,
        keys: report.count,
        compression: report.compression,
        rmse_cm: report.position_rmse_cm,
        worst_cm: report.position_max.distance_cm,
        units: report.units.clone(),
        warnings: report.warnings.clone(),
        worst_at: (
            report.position_max.frame.0,
            report.position_max.joint.clone(),
        ),
    }))
}

/// An input's path below the folder it was found in.
fn relative(input: &Input) -> PathBuf {
    input
        .path
        .strip_prefix(&input.base)
        .unwrap_or(&input.path)
        .to_path_buf()
}

/// `relative` with every component that is not UTF-8 in its escaped form
/// ([`path_text`]), for the names of a clip's page and thumbnail: a name
/// that is not UTF-8 would otherwise reach a URL only lossily, so two such
/// clips would share a link that leads to neither.
fn safe_relative(relative: &Path) -> PathBuf {
    relative
        .components()
        .map(|c| path_text(c.as_os_str()).0.into_owned())
        .collect()
}

/// Refuses inputs whose pages would be one file (the same path below two
/// folders given, or names that differ only in case).
fn refuse_collisions(inputs: &[Input]) -> Result<()> {
    let mut seen: std::collections::HashMap<String, &Path> = std::collections::HashMap::new();
    for input in inputs {
        let page = Path::new("clips")
            .join(safe_relative(&relative(input)))
            .with_extension("html");
        if let Some(other) = seen.insert(page.to_string_lossy().to_lowercase(), &input.path) {
            return Err(Error::Config(format!(
                "gallery: {} and {} would both be {}; give one folder, or rename one",
                path_text(other.as_os_str()).0,
                path_text(input.path.as_os_str()).0,
                page.display()
            )));
        }
    }
    Ok(())
}

/// JSON that is safe inside an inline `<script>`.
fn json_for_script(value: &impl Serialize) -> String {
    script_json(&serde_json::to_string(value).expect("cards serialise"))
}

/// A path made comparable however it was spelled.
fn identity(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
}

/// Writes `path` atomically, creating its folder first.
fn write_in_place(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, &e))?;
    }
    write_atomic(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colliding_pages_are_refused() {
        let input = |base: &str, path: &str| Input {
            path: PathBuf::from(path),
            base: PathBuf::from(base),
            skeleton: None,
        };
        let fine = [input("a", "a/walk.bvh"), input("a", "a/sub/walk.bvh")];
        assert!(refuse_collisions(&fine).is_ok());
        let clash = [input("a", "a/walk.bvh"), input("b", "b/Walk.bvh")];
        let message = refuse_collisions(&clash).unwrap_err().to_string();
        assert!(
            message.contains("a/walk.bvh") && message.contains("b/Walk.bvh"),
            "{message}"
        );
    }
}
