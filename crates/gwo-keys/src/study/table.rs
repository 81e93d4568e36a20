//! Rendering a [`Comparison`] as Markdown tables or CSV (JSON is the
//! serialised struct itself).

use std::borrow::Cow;
use std::fmt::Write;

use crate::io::escape::{csv_field, markdown_cell};
use crate::method::MethodKind;
use crate::study::compare::{Comparison, MethodResult, Stat};

/// Four significant digits, plain notation where it reads well.
fn sig(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "n/a".into()
        } else {
            "inf".into()
        };
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (3 - mag).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn pct(x: f64) -> String {
    if !x.is_finite() {
        return sig(x);
    }
    // Rounding noise below the shown precision is not a sign.
    let shown = (x * 10.0).round() / 10.0;
    if shown == 0.0 {
        "+0.0%".into()
    } else {
        format!("{shown:+.1}%")
    }
}

/// A key count: whole numbers as such, means with one decimal.
fn count(x: f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.1}")
    }
}

fn with_sd(s: Stat, runs: usize, f: impl Fn(f64) -> String) -> String {
    if runs > 1 && s.sd > 0.0 {
        format!("{} ± {}", f(s.mean), f(s.sd).trim_start_matches('+'))
    } else {
        f(s.mean)
    }
}

/// A method's excess over the exact minimum at its own count, with that
/// count when it is not K.
fn excess_cell(m: &MethodResult, k: usize) -> String {
    let mut cell = with_sd(m.excess_percent, m.runs.len(), pct);
    if (m.count.mean - k as f64).abs() > 1e-9 {
        let _ = write!(cell, " [{}]", count(m.count.mean));
    }
    cell
}

/// Mean excesses this close count as a tie.
const TIE: f64 = 1e-9;

/// The methods (not `optimal`) with the lowest mean excess on a file: one
/// name, or several that tie.
fn winners(methods: &[MethodResult]) -> Vec<&str> {
    let candidates: Vec<&MethodResult> = methods.iter().filter(|m| m.method != "optimal").collect();
    let Some(best) = candidates
        .iter()
        .map(|m| m.excess_percent.mean)
        .filter(|e| e.is_finite())
        .min_by(f64::total_cmp)
    else {
        return Vec::new();
    };
    candidates
        .iter()
        .filter(|m| m.excess_percent.mean - best <= TIE * (1.0 + best.abs()))
        .map(|m| m.method.as_str())
        .collect()
}

/// A table's heading row and its alignment row, numbers right-aligned.
fn header(out: &mut String, first: &[&str], columns: &[String]) {
    let _ = write!(out, "|");
    for c in first
        .iter()
        .copied()
        .chain(columns.iter().map(String::as_str))
    {
        let _ = write!(out, " {c} |");
    }
    let _ = write!(out, "\n|---|");
    for _ in 1..first.len() + columns.len() {
        let _ = write!(out, "---:|");
    }
    out.push('\n');
}

/// The Markdown tables and a one-line tally of who wins Table 2.
pub fn markdown(c: &Comparison) -> String {
    markdown_with(c, true)
}

/// [`markdown`], optionally without the evaluation and time table (which
/// varies from run to run), for golden files and `--stable`.
pub fn markdown_with(c: &Comparison, timings: bool) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Table 1: key count found by GWO\n");
    header(
        &mut out,
        &["file", "frames", "keys (K)", "compression"],
        &[],
    );
    for f in &c.files {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.2}% |",
            short(&f.file),
            f.frames,
            f.count,
            100.0 * f.compression
        );
    }
    // `optimal` at K is the exact minimum column itself.
    let shown: Vec<String> = c
        .methods
        .iter()
        .filter(|m| *m != "optimal")
        .cloned()
        .collect();
    let unit = if c.metric == "channels" {
        "E is eq. 12's mean over frames of the squared channel error summed over channels\n\
         (degrees squared for rotations, the file's unit squared for positions)."
    } else {
        "E is the mean over frames of the squared joint displacement summed over joints and\n\
         End Sites, in the file's unit squared (Table 3 names the unit)."
    };
    let _ = writeln!(
        out,
        "\n## Table 2: reconstruction error E at GWO's key count\n\n\
         {unit}\n\
         Count-driven methods run with K keys; the optimizers choose their own count\n\
         (Table 2b gives it when it is not K). Stochastic methods: mean over {} seeds.\n",
        c.seeds
    );
    header(&mut out, &["file", "K", "exact min E"], &shown);
    for f in &c.files {
        let _ = write!(
            out,
            "| {} | {} | {} |",
            short(&f.file),
            f.count,
            sig(f.optimal_error_at_count)
        );
        for m in f.methods.iter().filter(|m| m.method != "optimal") {
            let _ = write!(out, " {} |", sig(m.error.mean));
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "\n## Table 2b: excess of E over the exact minimum error with as many keys\n\n\
         In brackets: the method's key count, when it is not K. Stochastic methods: mean ± sd.\n"
    );
    header(&mut out, &["file"], &shown);
    let mut wins: Vec<(String, usize)> = Vec::new();
    for f in &c.files {
        let _ = write!(out, "| {} |", short(&f.file));
        for m in f.methods.iter().filter(|m| m.method != "optimal") {
            let _ = write!(out, " {} |", excess_cell(m, f.count));
        }
        out.push('\n');
        let best = winners(&f.methods);
        if !best.is_empty() {
            let key = match best.as_slice() {
                [one] => one.to_string(),
                many => format!("tie of {}", many.join(", ")),
            };
            match wins.iter_mut().find(|w| w.0 == key) {
                Some(w) => w.1 += 1,
                None => wins.push((key, 1)),
            }
        }
    }
    if !wins.is_empty() {
        wins.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let tally: Vec<String> = wins.iter().map(|(m, n)| format!("{m}: {n}")).collect();
        let _ = writeln!(
            out,
            "\nLowest excess (excluding optimal), files won: {}",
            tally.join("; ")
        );
    }
    let _ = writeln!(
        out,
        "\n## Table 3: joint error of the same keys (RMS joint displacement, cm)\n\n\
         Every method's keys rebuilt as the report rebuilds them; the unit is the clip's\n\
         (guessed from the skeleton unless --units gives it). Metric searched: {}.\n",
        c.metric
    );
    let all: Vec<String> = c.methods.to_vec();
    header(&mut out, &["file", "unit"], &all);
    for f in &c.files {
        let _ = write!(out, "| {} | {} |", short(&f.file), f.units);
        for m in &f.methods {
            let _ = write!(out, " {} |", sig(m.position_rmse_cm.mean));
        }
        out.push('\n');
    }
    let optimizers: Vec<&String> = c
        .methods
        .iter()
        .filter(|m| MethodKind::parse(m).is_ok_and(MethodKind::is_optimizer))
        .collect();
    if optimizers.is_empty() {
        consistency(&mut out, c);
        fastest_third(&mut out, c);
        return out;
    }
    let _ = writeln!(
        out,
        "\n## Fitness of the optimizers (eq. 9, lower is better)\n\n\
         f has no unit (E over Emax, keys over frames). Each optimizer's cell: the gap of\n\
         its fitness to the exact minimum fitness, in percent.\n"
    );
    let gaps: Vec<String> = optimizers.iter().map(|m| format!("{m} gap")).collect();
    header(&mut out, &["file", "exact min f"], &gaps);
    for f in &c.files {
        let _ = write!(out, "| {} | {} |", short(&f.file), sig(f.optimal_fitness));
        for m in f.methods.iter().filter(|m| m.chooses_count) {
            let _ = write!(out, " {} |", with_sd(m.gap_percent, m.runs.len(), pct));
        }
        out.push('\n');
    }
    if timings {
        let _ = writeln!(
            out,
            "\n## Cost of the optimizers: fitness evaluations and milliseconds per run\n"
        );
        let costs: Vec<String> = optimizers
            .iter()
            .flat_map(|m| [format!("{m} evals"), format!("{m} ms")])
            .collect();
        header(&mut out, &["file"], &costs);
        for f in &c.files {
            let _ = write!(out, "| {} |", short(&f.file));
            for m in f.methods.iter().filter(|m| m.chooses_count) {
                let _ = write!(out, " {} | {} |", m.evaluations, sig(m.elapsed_ms));
            }
            out.push('\n');
        }
    }
    consistency(&mut out, c);
    fastest_third(&mut out, c);
    out
}

/// The consistency section, when the comparison carries one.
fn consistency(out: &mut String, c: &Comparison) {
    let Some(cons) = &c.consistency else {
        return;
    };
    let _ = writeln!(
        out,
        "\n## Consistency: gait cycles found\n\n\
         A cycle runs from one heel strike of the foot named to the next (src/gait.rs).\n"
    );
    header(
        out,
        &["file", "foot", "strikes", "cycles", "mean cycle (frames)"],
        &[],
    );
    for g in &cons.clips {
        match &g.no_gait {
            Some(why) => {
                let _ = writeln!(
                    out,
                    "| {} | - | - | 0 | {} |",
                    short(&g.file),
                    markdown_cell(why)
                );
            }
            None => {
                let _ = writeln!(
                    out,
                    "| {} | {} | {} | {} | {:.1} |",
                    short(&g.file),
                    markdown_cell(g.foot.as_deref().unwrap_or("-")),
                    g.strikes,
                    g.cycles,
                    g.mean_cycle_frames
                );
            }
        }
    }
    if cons.methods.is_empty() {
        let _ = writeln!(
            out,
            "\nNo consistency measured: it needs at least two clips with a gait cycle."
        );
        return;
    }
    let _ = writeln!(
        out,
        "\n## Consistency of key phases across clips (Figure 1)\n\n\
         Spread: for each key of one clip, the distance (in cycles, at most 0.5) to the\n\
         nearest key phase of another clip, averaged over keys and ordered clip pairs;\n\
         0 = the same phases everywhere. Over chance: each pair's mean over what the other\n\
         clip's keys give a phase drawn at random (1 = no consistency, 0 = full).\n\
         Stochastic methods and random keys: mean over {} seeds.\n",
        c.seeds
    );
    header(
        out,
        &[
            "method",
            "phased keys",
            "spread (% of cycle)",
            "over chance",
        ],
        &[],
    );
    for m in &cons.methods {
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} | {:.3} |",
            m.method,
            count(m.phased_keys),
            100.0 * m.spread,
            m.vs_chance
        );
    }
}

/// The keys in the fastest third, when the comparison carries them.
fn fastest_third(out: &mut String, c: &Comparison) {
    let Some(fast) = &c.fastest_third else {
        return;
    };
    let _ = writeln!(
        out,
        "\n## Keys in the fastest third (Figure 2)\n\n\
         {}: frames {}-{} ({:.0}% of the frames) hold {:.0}% of the summed pose speed.\n\
         Density: keys per frame in the stretch over keys per frame outside it (1 = even).\n\
         Stochastic methods: mean over {} seeds.\n",
        short(&fast.file),
        fast.first,
        fast.last,
        100.0 * fast.frame_share,
        100.0 * fast.speed_share,
        c.seeds
    );
    header(
        out,
        &[
            "method",
            "keys",
            "in the fastest third",
            "share",
            "density there / elsewhere",
        ],
        &[],
    );
    for m in &fast.methods {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.0}% | {:.2} |",
            m.method,
            count(m.keys),
            count(m.inside),
            100.0 * m.share,
            m.density_ratio
        );
    }
}

/// One CSV row per (file, method) carrying every summary number.
pub fn csv(c: &Comparison) -> String {
    let mut out = String::from(
        "file,frames,channels,gwo_count,compression,optimal_error_at_count,optimal_fitness,optimal_count,\
         method,chooses_count,runs,count_mean,error_mean,error_sd,excess_percent_mean,excess_percent_sd,\
         fitness_mean,fitness_sd,gap_percent_mean,gap_percent_sd,position_rmse_cm_mean,evaluations,elapsed_ms\n",
    );
    for f in &c.files {
        for m in &f.methods {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                csv_field(&f.file),
                f.frames,
                f.channels,
                f.count,
                f.compression,
                f.optimal_error_at_count,
                f.optimal_fitness,
                f.optimal_count,
                m.method,
                m.chooses_count,
                m.runs.len(),
                m.count.mean,
                m.error.mean,
                m.error.sd,
                m.excess_percent.mean,
                m.excess_percent.sd,
                m.fitness.mean,
                m.fitness.sd,
                m.gap_percent.mean,
                m.gap_percent.sd,
                m.position_rmse_cm.mean,
                m.evaluations,
                m.elapsed_ms
            );
        }
    }
    out
}

/// The file name without its folders, for narrow tables, escaped as a
/// Markdown cell.
fn short(path: &str) -> Cow<'_, str> {
    markdown_cell(path.rsplit(['/', '\\']).next().unwrap_or(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_well() {
        assert_eq!(sig(1605.949), "1606");
        assert_eq!(sig(0.0268385), "0.02684");
        assert_eq!(sig(3.2e-9), "3.200e-9");
        assert_eq!(pct(12.345), "+12.3%");
        assert_eq!(pct(-0.0001), "+0.0%");
        assert_eq!(count(9.0), "9");
        assert_eq!(count(13.666), "13.7");
        assert_eq!(short("../shared/mocap/x.bvh"), "x.bvh");
    }
}
