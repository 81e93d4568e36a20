//! Pages to look at keys with: one clip playing in 3D with its rebuild as a
//! ghost (`gwo-keys view`), and an index of a whole folder (`gwo-keys
//! gallery`, [`crate::batch::gallery`]).
//!
//! A page works offline from `file://`: everything it needs is in it, or
//! (for the many pages of a gallery) in one shared script beside them. The
//! 3D view is three.js (vendored in `assets/vendor/three`, MIT), loaded
//! from gzip'd text through Blob URLs and an import map (`boot.js`); the
//! viewer itself is `viewer.js`; the clip travels as a gzip'd binary payload
//! ([`payload`]) that the page's own forward kinematics draws.

pub mod payload;
pub mod thumbnail;

use std::sync::OnceLock;

use base64::Engine;
use serde_json::json;

use crate::clip::Clip;
use crate::clip::kinematics;
use crate::clip::units::{Unit, UnitChoice, Units};
use crate::cost::interpolate::spanning;
use crate::cost::per_channel::ChannelKeys;
use crate::cost::per_channel::rebuild_stored;
use crate::error::Result;
use crate::io::escape::html;
use crate::report::Report;
use crate::vocabulary::Interpolation;
use payload::Figures;

const TEMPLATE: &str = include_str!("page.html");
const VIEWER: &str = include_str!("viewer.js");
const BOOT: &str = include_str!("boot.js");
const THREE_CORE: &str = include_str!("../../../../../assets/vendor/three/three.core.min.js");
const THREE_MODULE: &str = include_str!("../../../../../assets/vendor/three/three.module.min.js");
const THREE_ORBIT: &str = include_str!("../../../../../assets/vendor/three/OrbitControls.min.js");

/// Key poses a page's strip shows at the most, whatever the number of keys.
pub const STRIP_POSES: usize = 24;

/// The frames a report's pose strip shows (file frames, sorted) and the
/// rule that chose them, in words for the page. Per-channel keys take
/// [`ChannelKeys::key_poses`] of [`STRIP_POSES`]; whole-pose keys are all
/// shown up to [`STRIP_POSES`], and past that [`thumbnail::evenly`] picks
/// them (the first, the last, and the rest evenly spread in key order).
pub fn strip_poses(report: &Report) -> (Vec<usize>, String) {
    let max = STRIP_POSES;
    match &report.channel_keys {
        Some(groups) => {
            let union = groups.union();
            let poses = groups.key_poses(max);
            let rule = if union.len() <= max {
                format!(
                    "every one of the {} frames where some group has a key",
                    union.len()
                )
            } else {
                let span = union[union.len() - 1] - union[0];
                format!(
                    "{} poses standing for the {} frames where some group has a key: the first and the last of them, \
                     then the frames where the most groups have a key (the earlier on a tie), each more than {} frames \
                     (the span of {span} frames over {}) from every pose already taken",
                    poses.len(),
                    union.len(),
                    span / (2 * max),
                    2 * max
                )
            };
            (poses, rule)
        }
        None => {
            let keys = report.key_indices();
            let poses = thumbnail::evenly(&keys, max);
            let rule = if keys.len() <= max {
                format!("every key ({})", keys.len())
            } else {
                format!(
                    "{max} of the {} keys: the first, the last, and {} between spread evenly in key order \
                     (key number i x (keys - 1) / {})",
                    keys.len(),
                    max - 2,
                    max - 1
                )
            };
            (poses, rule)
        }
    }
}

/// The key groups as the page draws them, one lane each.
fn lanes_json(groups: &ChannelKeys) -> serde_json::Value {
    groups
        .groups
        .iter()
        .map(|g| json!({"joint": g.joint, "channels": g.channels.join(" "), "keys": g.keys}))
        .collect()
}

/// Where a page finds three.js and the viewer.
#[derive(Debug, Clone, PartialEq)]
pub enum Assets {
    /// In the page itself: one self-contained file.
    Inline,
    /// In a shared script at this URL, relative to the page ([`bundle`]).
    Shared(String),
}

/// The script that boots a page: three.js gzip'd and base64'd, the viewer,
/// and the boot code. Built once per process.
pub fn bundle() -> &'static str {
    static BUNDLE: OnceLock<String> = OnceLock::new();
    BUNDLE.get_or_init(|| {
        let packed = |text: &str| {
            base64::engine::general_purpose::STANDARD.encode(payload::gzip(text.as_bytes()))
        };
        let app = serde_json::to_string(VIEWER).expect("strings serialise");
        format!(
            "window.GWO_THREE={{core:\"{}\",module:\"{}\",orbit:\"{}\"}};\nwindow.GWO_APP={};\n{}",
            packed(THREE_CORE),
            packed(THREE_MODULE),
            packed(THREE_ORBIT),
            // Safe inside an inline <script>: no "<" can close or derail it.
            crate::io::escape::script_json(&app),
            BOOT
        )
    })
}

/// The viewer page of `clip` and its `report` (from `extract`, or `score`
/// of stored keys): the original and the rebuild from the report's keys,
/// with the report's interpolation, angles and units.
pub fn page(clip: &Clip, report: &Report, assets: &Assets) -> Result<String> {
    let continuous = !report.raw_angles();
    let angles = if continuous {
        crate::clip::euler::continuous_clip(clip)
    } else {
        std::borrow::Cow::Borrowed(clip)
    };
    let clip: &Clip = &angles;
    let interp = report.interpolation();
    let keys = report.key_indices();
    let n = clip.motion.frames();
    // Frames outside the keys' range (a T-pose lead-in) are kept as they are.
    let spanning = spanning(&keys, n);
    let rebuilt = rebuild_stored(
        &clip.motion,
        &clip.skeleton,
        &keys,
        report.channel_keys.as_ref(),
        interp,
    );
    let units = report_units(clip, report);
    let error_cm: Vec<f64> = clip
        .motion
        .rows()
        .zip(rebuilt.rows())
        .map(|(a, b)| {
            let (pa, pb) = (
                kinematics::pose(&clip.skeleton, a),
                kinematics::pose(&clip.skeleton, b),
            );
            units.cm(pa
                .iter()
                .zip(&pb)
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f64::max))
        })
        .collect();
    let mut header = payload::clip_header(clip, &units);
    // The frames the report measured: the page opens on the first.
    let (first, last) = match report.range {
        Some([a, b]) => (a.0, b.0),
        None => (0, n.saturating_sub(1)),
    };
    let (poses, rule) = strip_poses(report);
    let extra = json!({
        "first_frame": first,
        "last_frame": last,
        "key_poses": poses,
        "key_poses_rule": rule,
        "groups": report.channel_keys.as_ref().map(lanes_json),
        "keys": keys,
        "spanning": spanning,
        "count": report.count,
        "compression": report.compression,
        "method": report.method,
        "metric": report.metric,
        "interp": report.interp,
        "range": report.range,
        "position_rmse_cm": report.position_rmse_cm,
        "position_max": report.position_max,
        "warnings": report.warnings,
    });
    for (k, v) in extra.as_object().expect("an object") {
        header[k] = v.clone();
    }
    let rows =
        (interp != Interpolation::Linear || report.channel_keys.is_some()).then_some(&rebuilt);
    let data = payload::encode(clip, rows, &Figures { error_cm }, header);
    let name = crate::io::escape::path_text(clip.path.file_name().unwrap_or(clip.path.as_os_str()))
        .0
        .into_owned();
    let duration = n as f64 * clip.frame_time;
    let stats = format!(
        "<span class=\"stat\">{} · {duration:.1} s · {} · joint RMSE {:.2} cm, worst {:.1} cm · {} units{}</span>",
        html(&keyed(report)),
        html(&report.method),
        report.position_rmse_cm,
        report.position_max.distance_cm,
        html(&report.units),
        if report.units_guessed {
            " (guessed)"
        } else {
            ""
        },
    );
    let warnings = if report.warnings.is_empty() {
        String::new()
    } else {
        report
            .warnings
            .iter()
            .map(|w| format!("<p class=\"warn\">{}</p>", html(w)))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let lanes = match &report.channel_keys {
        Some(groups) => format!(
            "<p class=\"caption\">Where each group's keys fall: one lane per group of channels sharing a key set \
             ({} groups, by joint; point at a lane for its name), and on top how many groups have a key on each frame (bar height the square root of their share).</p>\n\
             <canvas id=\"lanes\" data-lanes=\"{}\"></canvas>",
            groups.groups.len(),
            groups.groups.len()
        ),
        None => String::new(),
    };
    let assets = match assets {
        Assets::Inline => format!("<script>\n{}\n</script>", bundle()),
        Assets::Shared(url) => format!("<script src=\"{}\"></script>", html(url)),
    };
    Ok(TEMPLATE
        .replace("{{TITLE}}", &html(&name))
        .replace("{{STATS}}", &stats)
        .replace("{{INTERP}}", &html(&report.interp))
        .replace("{{WARNINGS}}", &warnings)
        .replace("{{LANES}}", &lanes)
        .replace("{{POSES}}", &poses.len().to_string())
        .replace("{{POSE_RULE}}", &html(&rule))
        .replace("{{DATA}}", &data)
        .replace("{{ASSETS}}", &assets))
}

/// How many keys a report has, as a page's header says it.
fn keyed(report: &Report) -> String {
    let n = report.frames;
    match report.channel_keys {
        Some(_) => format!(
            "{} key points on {} of {n} frames ({:.1}% of frames x channels)",
            report.key_points,
            report.count,
            100.0 * report.compression
        ),
        None => format!(
            "{} keys of {n} frames ({:.1}%)",
            report.count,
            100.0 * report.compression
        ),
    }
}

/// A page's summary in one line, for the command that wrote it: the keys
/// and the joint errors in cm, as the page's header gives them, and where
/// the worst is.
pub fn summary(report: &Report) -> String {
    format!(
        "{}, joint RMSE {:.2} cm, worst {:.1} cm at frame {} ({})",
        keyed(report),
        report.position_rmse_cm,
        report.position_max.distance_cm,
        report.position_max.frame,
        report.position_max.joint
    )
}

/// The units a report used (its unit name and whether it was guessed).
fn report_units(clip: &Clip, report: &Report) -> Units {
    let choice = Unit::ALL
        .iter()
        .find(|u| u.name() == report.units)
        .map_or(UnitChoice::Auto, |&u| UnitChoice::Fixed(u));
    let mut units = Units::resolve(choice, &clip.skeleton, clip.unit);
    units.guessed = report.units_guessed;
    units
}
