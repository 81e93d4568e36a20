//! The lines a person reads on stderr after a single-clip command: how many
//! keys, how well they hold the motion (joint RMSE and worst, in cm, with
//! the scale they are in), and, when they hold it loosely, the tolerance
//! that would bound it. Only on a terminal, never with `--quiet`; stdout
//! keeps the JSON.

use gwo_keys::report::Report;
use gwo_keys::report::advice::{Advice, LOOSE_SHARE, SUGGESTED_SHARE};

/// One line: the keys and how well they hold, with the scale stated.
pub(crate) fn keys_line(report: &Report) -> String {
    let name = std::path::Path::new(&report.file)
        .file_name()
        .map_or(report.file.clone(), |n| n.to_string_lossy().into_owned());
    let keys = match &report.channel_keys {
        Some(groups) => format!(
            "{} key points on {} curves ({:.1}% of frames x channels, {} frames keyed)",
            report.key_points,
            groups.groups.len(),
            100.0 * report.compression,
            groups.union().len()
        ),
        None => format!(
            "{} keys of {} frames ({:.1}%)",
            report.count,
            report.range_frames,
            100.0 * report.compression
        ),
    };
    let worst = &report.position_max;
    format!(
        "{name}: {keys}; joint RMSE {} cm, worst {} cm ({} at frame {}); unit {}{}, height {:.0} cm",
        cm(report.position_rmse_cm),
        cm(worst.distance_cm),
        worst.joint,
        worst.frame,
        report.units,
        if report.units_guessed {
            " (guessed)"
        } else {
            ""
        },
        report.height_m * 100.0
    )
}

/// The line for keys that hold the motion loosely.
pub(crate) fn advice_line(advice: &Advice) -> String {
    let cost = match advice.keys_at_most {
        Some(k) => {
            format!(" with at most {k} keys (a greedy bound; --method optimal gives the fewest)")
        }
        None => String::new(),
    };
    format!(
        "the worst joint is off by {:.0}% of the figure's height (over {:.0}%): \
         --tolerance {}cm ({:.0}% of it) keeps every joint within that{cost}",
        100.0 * advice.worst_share,
        100.0 * LOOSE_SHARE,
        advice.tolerance_cm,
        100.0 * SUGGESTED_SHARE
    )
}

/// A length in cm with three significant figures (at least one decimal).
fn cm(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}
