//! Rendering a [`Comparison`] as Markdown tables or CSV (JSON is the
//! serialised struct itself).

use std::fmt::Write;

use crate::compare::{Comparison, MethodResult, Stat};
use crate::method::registry::MethodKind;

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
    if runs > 1 {
        format!("{} ± {}", f(s.mean), f(s.sd).trim_start_matches('+'))
    } else {
        f(s.mean)
    }
}

fn error_cell(m: &MethodResult, k: usize) -> String {
    let runs = m.runs.len();
    let mut cell = format!(
        "{} ({})",
        with_sd(m.error, runs, sig),
        pct(m.excess_percent.mean)
    );
    if m.chooses_count || (m.count.mean - k as f64).abs() > 1e-9 {
        let _ = write!(cell, " [{} keys]", count(m.count.mean));
    }
    cell
}

/// The three Markdown tables and a one-line tally of who wins Table 2.
pub fn markdown(c: &Comparison) -> String {
    markdown_with(c, true)
}

/// [`markdown`], optionally without the evaluation and time columns (which
/// vary from run to run), for golden files.
pub fn markdown_with(c: &Comparison, timings: bool) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## Table 1: key count found by GWO\n");
    let _ = writeln!(
        out,
        "| file | frames | keys (K) | compression |\n|---|---:|---:|---:|"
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
    let _ = writeln!(
        out,
        "\n## Table 2: reconstruction error E at GWO's key count\n\n\
         Each cell: E, then its excess over the exact minimum error with the same number of keys. \
         Count-driven methods run with K keys; the optimizers choose their own count, shown in brackets. \
         Stochastic methods: mean ± sd over {} seeds.\n",
        c.seeds
    );
    let _ = write!(out, "| file | K | exact min E at K |");
    for m in &c.methods {
        let _ = write!(out, " {m} |");
    }
    let _ = write!(out, "\n|---|---:|---:|");
    for _ in &c.methods {
        let _ = write!(out, "---|");
    }
    out.push('\n');
    let mut wins: Vec<(String, usize)> = Vec::new();
    for f in &c.files {
        let _ = write!(
            out,
            "| {} | {} | {} |",
            short(&f.file),
            f.count,
            sig(f.optimal_error_at_count)
        );
        for m in &f.methods {
            let _ = write!(out, " {} |", error_cell(m, f.count));
        }
        out.push('\n');
        // Lowest mean excess among the non-exact methods wins the file.
        if let Some(best) = f
            .methods
            .iter()
            .filter(|m| m.method != "optimal")
            .min_by(|a, b| a.excess_percent.mean.total_cmp(&b.excess_percent.mean))
        {
            match wins.iter_mut().find(|w| w.0 == best.method) {
                Some(w) => w.1 += 1,
                None => wins.push((best.method.clone(), 1)),
            }
        }
    }
    if !wins.is_empty() {
        wins.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let tally: Vec<String> = wins.iter().map(|(m, n)| format!("{m} {n}")).collect();
        let _ = writeln!(
            out,
            "\nLowest excess (excluding optimal), files won: {}",
            tally.join(", ")
        );
    }
    let optimizers: Vec<&String> = c
        .methods
        .iter()
        .filter(|m| MethodKind::parse(m).is_ok_and(MethodKind::is_optimizer))
        .collect();
    if !optimizers.is_empty() {
        let _ = writeln!(
            out,
            "\n## Fitness of the optimizers (eq. 9, lower is better)\n"
        );
        let _ = write!(out, "| file | exact min f |");
        for m in &optimizers {
            let _ = write!(out, " {m} f | {m} gap |");
            if timings {
                let _ = write!(out, " {m} evals | {m} ms |");
            }
        }
        let _ = write!(out, "\n|---|---:|");
        for _ in &optimizers {
            let _ = write!(
                out,
                "{}",
                if timings {
                    "---:|---:|---:|---:|"
                } else {
                    "---:|---:|"
                }
            );
        }
        out.push('\n');
        for f in &c.files {
            let _ = write!(out, "| {} | {} |", short(&f.file), sig(f.optimal_fitness));
            for m in f.methods.iter().filter(|m| m.chooses_count) {
                let runs = m.runs.len();
                let _ = write!(
                    out,
                    " {} | {} |",
                    with_sd(m.fitness, runs, sig),
                    with_sd(m.gap_percent, runs, pct)
                );
                if timings {
                    let _ = write!(out, " {} | {} |", m.evaluations, sig(m.elapsed_ms));
                }
            }
            out.push('\n');
        }
    }
    out
}

/// One CSV row per (file, method) carrying every summary number.
pub fn csv(c: &Comparison) -> String {
    let mut out = String::from(
        "file,frames,channels,gwo_count,compression,optimal_error_at_count,optimal_fitness,optimal_count,\
         method,chooses_count,runs,count_mean,error_mean,error_sd,excess_percent_mean,excess_percent_sd,\
         fitness_mean,fitness_sd,gap_percent_mean,gap_percent_sd,evaluations,elapsed_ms\n",
    );
    for f in &c.files {
        for m in &f.methods {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                quote(&f.file),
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
                m.evaluations,
                m.elapsed_ms
            );
        }
    }
    out
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The file name without its folders, for narrow tables.
fn short(path: &str) -> &str {
    path.rsplit(['/', '\\']).next().unwrap_or(path)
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
        assert_eq!(quote("a,b"), "\"a,b\"");
        assert_eq!(short("../shared/mocap/x.bvh"), "x.bvh");
    }
}
