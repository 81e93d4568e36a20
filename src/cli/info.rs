//! `gwo-keys info`: what a clip file holds, and what `extract` will warn about.

use std::path::PathBuf;

use clap::Args;

use super::args::choice;
use super::emit;
use gwo_keys::clip::Clip;
use gwo_keys::clip::kinematics;
use gwo_keys::clip::prepare::{Preparation, Prepared};
use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::io::escape::{path_text, terminal};
use gwo_keys::{Error, Result};

#[derive(Debug, Args)]
pub(crate) struct InfoArgs {
    /// Clip to read (BVH, ASF/AMC, glTF; - reads standard input).
    input: PathBuf,

    #[command(flatten)]
    pub(super) read: super::args::ReadArgs,

    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,

    /// Also give the world position of every joint and End Site at this frame.
    #[arg(long, value_name = "N")]
    frame: Option<usize>,

    /// The file's unit of length.
    #[arg(long, value_parser = choice::<UnitChoice>(), default_value = "auto")]
    units: UnitChoice,
}

pub(crate) fn run(args: InfoArgs) -> Result<()> {
    let bytes = gwo_keys::io::read_clip_bytes(&args.input)?;
    let clip = gwo_keys::io::parse_clip(&bytes, &args.input, &args.read.options()?)?;
    let animations = gwo_keys::io::animations(&bytes, &args.input)?;
    // The warnings extract gives with its default preparation.
    let prepared = Prepared::new(&clip, &Preparation::default())?;
    let units = Units::resolve(args.units, &clip.skeleton, clip.unit);
    let mut warnings = clip.warnings.clone();
    warnings.extend(prepared.warnings.iter().cloned());
    warnings.extend(units.doubt.clone());
    let positions = match args.frame {
        Some(frame) if frame >= clip.motion.frames() => {
            return Err(Error::Config(format!(
                "--frame must be below {} (the clip's frame count), got {frame}",
                clip.motion.frames()
            )));
        }
        Some(frame) => {
            let pose = kinematics::pose(&clip.skeleton, clip.motion.frame(frame));
            let names = kinematics::point_names(&clip.skeleton);
            Some((frame, names.into_iter().zip(pose).collect::<Vec<_>>()))
        }
        None => None,
    };
    let text = if args.json {
        let mut v = info_json(&clip, &warnings);
        v["units"] = serde_json::json!(units.unit.name());
        v["metres_per_unit"] = serde_json::json!(units.metres_per_unit());
        v["units_guessed"] = serde_json::json!(units.guessed);
        v["height_m"] = serde_json::json!(units.height_m());
        if let Some(list) = &animations {
            v["animations"] = list
                .iter()
                .map(|(name, seconds, channels)| {
                    serde_json::json!({"name": name, "seconds": seconds, "channels": channels})
                })
                .collect();
        }
        if let Some((frame, points)) = positions {
            let points: serde_json::Map<String, serde_json::Value> = points
                .into_iter()
                .map(|(n, p)| (n, serde_json::json!([p.x, p.y, p.z])))
                .collect();
            v["frame"] = serde_json::json!(frame);
            v["positions"] = serde_json::Value::Object(points);
        }
        super::json_line(&v)
    } else {
        let mut text = info_text(&clip, &warnings);
        if let Some(list) = &animations {
            let names: Vec<String> = list
                .iter()
                .enumerate()
                .map(|(k, (name, seconds, _))| format!("{k}: {} ({seconds:.3} s)", terminal(name)))
                .collect();
            text.push_str(&format!("animations:  {}\n", names.join(", ")));
        }
        text.push_str(&format!(
            "units:       {} ({}; standing height {:.2} m)\n",
            units.unit.name(),
            if units.guessed { "guessed" } else { "given" },
            units.height_m()
        ));
        if let Some((frame, points)) = positions {
            text.push_str(&format!("positions at frame {frame} (file units):\n"));
            for (name, p) in points {
                text.push_str(&format!(
                    "  {:<24} {:>12.4} {:>12.4} {:>12.4}\n",
                    terminal(&name),
                    p.x,
                    p.y,
                    p.z
                ));
            }
        }
        text
    };
    emit(None, text.as_bytes())
}

fn rotation_orders(clip: &Clip) -> Vec<(String, usize)> {
    let mut orders: std::collections::BTreeMap<String, usize> = Default::default();
    for j in 0..clip.skeleton.joints.len() {
        let order = clip.skeleton.rotation_order(j);
        if !order.is_empty() {
            *orders.entry(order).or_default() += 1;
        }
    }
    orders.into_iter().collect()
}

fn info_json(clip: &Clip, warnings: &[String]) -> serde_json::Value {
    let joints: Vec<serde_json::Value> = clip
        .skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            serde_json::json!({
                "name": joint.name,
                "parent": joint.parent.map(|p| clip.skeleton.joints[p].name.clone()),
                "channels": joint.channels.iter().map(|c| c.name()).collect::<Vec<_>>(),
                "rotation_order": clip.skeleton.rotation_order(j),
                "end_site": joint.end_site.is_some(),
            })
        })
        .collect();
    let orders: serde_json::Map<String, serde_json::Value> = rotation_orders(clip)
        .into_iter()
        .map(|(o, n)| (o, serde_json::json!(n)))
        .collect();
    let (file, file_escaped) = path_text(clip.path.as_os_str());
    let mut info = serde_json::json!({
        "file": file,
        "joints": clip.skeleton.joints.len(),
        "end_sites": clip.skeleton.end_site_count(),
        "channels": clip.motion.channels(),
        "frames": clip.motion.frames(),
        "header_frames": clip.header_frames,
        "frame_time": clip.frame_time,
        "duration_s": clip.frame_time * clip.motion.frames() as f64,
        "rotation_orders": orders,
        "joint_list": joints,
        "warnings": warnings,
        "version": gwo_keys::VERSION,
    });
    if file_escaped {
        info["file_escaped"] = serde_json::json!(true);
    }
    info
}

/// What `info` prints: every name and warning as [`terminal`] shows it, so
/// none reaches the terminal raw.
fn info_text(clip: &Clip, warnings: &[String]) -> String {
    let s = &clip.skeleton;
    let roots: Vec<_> = s.roots().map(|j| terminal(&j.name)).collect();
    let orders: Vec<String> = rotation_orders(clip)
        .into_iter()
        .map(|(o, n)| format!("{o} x{n}"))
        .collect();
    let mut out = String::new();
    let frames = clip.motion.frames();
    out.push_str(&format!(
        "file:        {}\n",
        terminal(&path_text(clip.path.as_os_str()).0)
    ));
    out.push_str(&format!(
        "joints:      {} ({} with End Site), root {}\n",
        s.joints.len(),
        s.end_site_count(),
        roots.join(", ")
    ));
    out.push_str(&format!("channels:    {}\n", clip.motion.channels()));
    out.push_str(&format!("rotations:   {}\n", orders.join(", ")));
    out.push_str(&format!("frames:      {frames}"));
    if clip.header_frames != frames as u64 {
        out.push_str(&format!(" (header says {})", clip.header_frames));
    }
    out.push('\n');
    out.push_str(&format!(
        "frame time:  {} s ({:.3} fps), duration {:.3} s\n",
        clip.frame_time,
        1.0 / clip.frame_time,
        clip.frame_time * frames as f64
    ));
    if warnings.is_empty() {
        out.push_str("warnings:    none\n");
    } else {
        for w in warnings {
            out.push_str(&format!("warning:     {}\n", terminal(w)));
        }
    }
    out
}
