//! Pictures: the SVG parses, holds one labelled figure per pose drawn, its
//! error curve is the report's (whole-pose and per-channel), its axes read
//! real values, it stays within its size bound, and it renders to PNG. The
//! rendered PNGs are left in target/plots/ for a look.

mod common;

use std::path::Path;

use assert_cmd::Command;
use common::fixture;
use gwo_keys::clip::Clip;
use gwo_keys::clip::kinematics;
use gwo_keys::clip::units::{UnitChoice, Units};
use gwo_keys::export::plot::layout::MAX_HEIGHT;

fn render(svg: &str, name: &str) -> (u32, u32, usize) {
    let mut options = resvg::usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_system_fonts();
    // Debian's usual sans-serif face, when installed (text is then visible in the PNGs).
    fonts.set_sans_serif_family("DejaVu Sans");
    let tree = resvg::usvg::Tree::from_str(svg, &options).expect("valid SVG");
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/plots");
    std::fs::create_dir_all(&dir).unwrap();
    pixmap.save_png(dir.join(format!("{name}.png"))).unwrap();
    (size.width(), size.height(), inked(&pixmap))
}

/// Pixels that are not white: something was drawn.
fn inked(pixmap: &resvg::tiny_skia::Pixmap) -> usize {
    pixmap
        .pixels()
        .iter()
        .filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255))
        .count()
}

/// The text lines of the SVG (plotters writes each text on its own line).
fn texts(svg: &str) -> Vec<&str> {
    svg.lines()
        .map(str::trim)
        .filter(|l| !l.starts_with('<'))
        .collect()
}

/// The frames of the figure labels ("frame N", with "T s" on the next line).
fn labels(svg: &str) -> Vec<usize> {
    texts(svg)
        .iter()
        .filter_map(|l| l.strip_prefix("frame ")?.parse().ok())
        .collect()
}

/// The label under each figure: "frame N", then "T.TT s".
fn label_pairs(svg: &str) -> Vec<(String, String)> {
    let t = texts(svg);
    t.windows(2)
        .filter(|w| {
            w[0].strip_prefix("frame ")
                .is_some_and(|n| n.parse::<usize>().is_ok())
        })
        .map(|w| (w[0].to_string(), w[1].to_string()))
        .collect()
}

/// The SVG's `height` attribute.
fn height(svg: &str) -> u32 {
    attr(svg.lines().next().unwrap(), "height").parse().unwrap()
}

fn attr<'a>(element: &'a str, name: &str) -> &'a str {
    let start = element
        .find(&format!(" {name}=\""))
        .unwrap_or_else(|| panic!("no {name} in {element}"))
        + name.len()
        + 3;
    let len = element[start..].find('"').unwrap();
    &element[start..start + len]
}

/// The points of every polyline drawn in `stroke` (`#RRGGBB`).
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(i32, i32)>> {
    svg.lines()
        .filter(|l| l.contains("<polyline") && l.contains(&format!("stroke=\"{stroke}\"")))
        .map(|l| {
            attr(l, "points")
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// The error curve: the one red polyline of more than two points (the
/// legend's sample is two).
fn error_curve(svg: &str) -> Vec<(i32, i32)> {
    let mut curves: Vec<Vec<(i32, i32)>> = polylines(svg, "#C81E1E")
        .into_iter()
        .filter(|l| l.len() > 2)
        .collect();
    assert_eq!(curves.len(), 1, "one error curve");
    curves.pop().unwrap()
}

/// The y of the key strip's frame (its grey outline), from the top of the sheet.
fn strip_top(svg: &str) -> u32 {
    let frame = svg
        .lines()
        .find(|l| l.contains("<rect") && l.contains("stroke=\"#969696\""))
        .expect("the key strip");
    attr(frame, "y").parse().unwrap()
}

/// The y of the first text line equal to `text`.
fn text_y(svg: &str, text: &str) -> i32 {
    let lines: Vec<&str> = svg.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.trim() == text)
        .unwrap_or_else(|| panic!("no text {text:?}"));
    attr(lines[at - 1], "y").parse().unwrap()
}

/// Tick labels ending in ` unit` (the number before it).
fn tick_labels(svg: &str, unit: &str) -> Vec<String> {
    texts(svg)
        .into_iter()
        .filter_map(|l| {
            let number = l.strip_suffix(&format!(" {unit}"))?;
            number.parse::<f64>().ok().map(|_| number.to_string())
        })
        .collect()
}

fn keys_of(report: &serde_json::Value) -> Vec<usize> {
    serde_json::from_value(report["keyframes"].clone()).unwrap()
}

/// `extract CLIP FLAGS --plot plot.EXT`: the report and the picture's bytes.
fn extract_with_plot(clip: &Path, flags: &[&str], ext: &str) -> (serde_json::Value, Vec<u8>) {
    let dir = tempfile::tempdir().unwrap();
    let picture = dir.path().join(format!("plot.{ext}"));
    let out = Command::cargo_bin("gwo-keys")
        .unwrap()
        .arg("extract")
        .arg(clip)
        .args(flags)
        .args(["--stable", "--plot"])
        .arg(&picture)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = serde_json::from_slice(&out.stdout).unwrap();
    (report, std::fs::read(&picture).unwrap())
}

fn extract_svg(clip: &Path, flags: &[&str]) -> (serde_json::Value, String) {
    let (report, bytes) = extract_with_plot(clip, flags, "svg");
    (report, String::from_utf8(bytes).unwrap())
}

#[test]
fn extract_plot_draws_one_labelled_figure_per_key() {
    let (report, svg) = extract_svg(&fixture("wave.bvh"), &[]);
    let keys = keys_of(&report);
    let expected: Vec<(String, String)> = keys
        .iter()
        .map(|&k| (format!("frame {k}"), format!("{:.2} s", k as f64 / 30.0)))
        .collect();
    assert_eq!(label_pairs(&svg), expected);
    let (w, h, inked) = render(&svg, "wave");
    assert!(
        w > 0 && h > 0 && inked > 1000,
        "{w}x{h}, {inked} inked pixels"
    );
}

#[test]
fn plot_command_reads_a_report_and_views_differ() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    std::fs::write(&keys, "[0, 60, 120, 180, 240, 299]").unwrap();
    let mut shapes = Vec::new();
    for view in ["side", "front", "top"] {
        let out = Command::cargo_bin("gwo-keys")
            .unwrap()
            .args([
                "plot",
                fixture("wave.bvh").to_str().unwrap(),
                "--keys",
                keys.to_str().unwrap(),
                "--view",
                view,
            ])
            .output()
            .unwrap();
        assert!(out.status.success());
        let svg = String::from_utf8(out.stdout).unwrap();
        assert_eq!(labels(&svg), [0, 60, 120, 180, 240, 299]);
        render(&svg, &format!("wave_{view}"));
        shapes.push(svg);
    }
    assert_ne!(shapes[0], shapes[1]);
    assert_ne!(shapes[0], shapes[2]);
}

#[test]
fn compare_plot_has_a_row_per_method() {
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("cmp.svg");
    let out = Command::cargo_bin("gwo-keys")
        .unwrap()
        .args([
            "compare",
            fixture("wave.bvh").to_str().unwrap(),
            "--seeds",
            "1",
            "--plot",
            svg_path.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    for m in gwo_keys::method::MethodKind::names() {
        assert!(svg.lines().any(|l| l.trim() == m), "{m} row missing");
    }
    render(&svg, "wave_compare");
}

/// The clip as extract measures it: continuous angles, over `range` (file frames).
fn measured_clip(path: &Path, range: (usize, usize)) -> Clip {
    let file = gwo_keys::io::bvh::load(path).unwrap();
    let clip = gwo_keys::clip::euler::continuous_clip(&file).into_owned();
    clip.with_motion(clip.motion.between(range.0, range.1))
}

/// Per frame, the largest displacement of any joint or End Site between
/// `clip` and `rebuilt` (rows), in file units; worked out point by point.
fn naive_frame_errors(clip: &Clip, rebuilt: &[Vec<f64>]) -> Vec<f64> {
    (0..clip.motion.frames())
        .map(|f| {
            let a = kinematics::pose(&clip.skeleton, clip.motion.frame(f));
            let b = kinematics::pose(&clip.skeleton, &rebuilt[f]);
            let mut largest = 0.0f64;
            for (p, q) in a.iter().zip(&b) {
                let d = ((p.x - q.x).powi(2) + (p.y - q.y).powi(2) + (p.z - q.z).powi(2)).sqrt();
                largest = largest.max(d);
            }
            largest
        })
        .collect()
}

/// The report's per-channel keys rebuilt with straight lines, group by
/// group and column by column, written out here from the report's JSON
/// (keys are file frames; `first` is the clip's frame 0).
fn naive_channel_rebuild(clip: &Clip, report: &serde_json::Value, first: usize) -> Vec<Vec<f64>> {
    let mut rows: Vec<Vec<f64>> = clip.motion.rows().map(<[f64]>::to_vec).collect();
    for group in report["channel_keys"]["groups"].as_array().unwrap() {
        let keys: Vec<usize> = serde_json::from_value(group["keys"].clone()).unwrap();
        let columns: Vec<usize> = serde_json::from_value(group["columns"].clone()).unwrap();
        for pair in keys.windows(2) {
            let (i, j) = (pair[0] - first, pair[1] - first);
            for (n, row) in rows.iter_mut().enumerate().take(j).skip(i + 1) {
                let t = (n - i) as f64 / (j - i) as f64;
                for &c in &columns {
                    let (a, b) = (clip.motion.frame(i)[c], clip.motion.frame(j)[c]);
                    row[c] = a * (1.0 - t) + b * t;
                }
            }
        }
    }
    rows
}

/// The index and value of the largest entry (the first of equal ones).
fn arg_max(v: &[f64]) -> (usize, f64) {
    v.iter().enumerate().fold(
        (0, 0.0),
        |best, (i, &x)| if x > best.1 { (i, x) } else { best },
    )
}

/// What every per-channel sheet must show: the poses of the library's
/// rule, the error curve of the per-channel rebuild peaking where and as
/// high as the report says, axes that read real, different values, and a
/// bounded size.
fn check_per_channel_sheet(path: &Path, name: &str) {
    let (report, svg) = extract_svg(path, &["--per-channel", "--ratio", "0.1"]);
    let range: Vec<usize> = match report.get("range") {
        Some(r) => serde_json::from_value(r.clone()).unwrap(),
        None => vec![0, report["frames"].as_u64().unwrap() as usize - 1],
    };
    let clip = measured_clip(path, (range[0], range[1]));
    let units = Units::resolve(UnitChoice::Auto, &clip.skeleton, clip.unit);
    // The curve, recomputed here, peaks at the report's worst frame and value.
    let rebuilt = naive_channel_rebuild(&clip, &report, range[0]);
    let naive_cm: Vec<f64> = naive_frame_errors(&clip, &rebuilt)
        .into_iter()
        .map(|e| units.cm(e))
        .collect();
    let (at, peak) = arg_max(&naive_cm);
    let worst = &report["position_max"];
    let report_cm = worst["distance_cm"].as_f64().unwrap();
    assert!(
        (peak - report_cm).abs() <= 1e-9 * report_cm.max(1.0),
        "{name}: {peak} against {report_cm}"
    );
    assert_eq!(
        range[0] + at,
        worst["frame"].as_u64().unwrap() as usize,
        "{name}"
    );
    // The library's curve (the one drawn) is that curve.
    let ck: gwo_keys::cost::per_channel::ChannelKeys =
        serde_json::from_value(report["channel_keys"].clone()).unwrap();
    let local = ck.relative_to(range[0]);
    let curves = gwo_keys::export::plot::curves(
        &clip,
        gwo_keys::export::plot::Keys::Channels(&local),
        gwo_keys::vocabulary::Interpolation::Linear,
        &units,
    );
    assert_eq!(curves.error_cm.len(), naive_cm.len());
    for (f, (a, b)) in curves.error_cm.iter().zip(&naive_cm).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * b.max(1.0),
            "{name} frame {f}: {a} against {b}"
        );
    }
    assert_eq!(
        (curves.worst.frame, curves.worst.point.as_str()),
        (at, worst["joint"].as_str().unwrap())
    );
    // The sheet names it, and the drawn curve's highest point is at that frame.
    let joint = worst["joint"].as_str().unwrap();
    let mark = format!(
        "worst: {report_cm:.2} cm at frame {} ({joint})",
        range[0] + at
    );
    assert!(texts(&svg).contains(&mark.as_str()), "{name}: no {mark:?}");
    let line = error_curve(&svg);
    assert_eq!(line.len(), naive_cm.len(), "{name}");
    let top = line.iter().map(|p| p.1).min().unwrap();
    assert_eq!(
        line[at].1, top,
        "{name}: the curve's top is not at the worst frame"
    );
    // The poses drawn are the library's rule for 24 poses.
    assert_eq!(labels(&svg), ck.key_poses(24), "{name}");
    // Axis ticks: real values in cm (and cm/s), each reading differently,
    // the highest not below half the peak nor above the axis.
    for unit in ["cm", "cm/s"] {
        let ticks = tick_labels(&svg, unit);
        let mut distinct = ticks.clone();
        distinct.sort();
        distinct.dedup();
        assert!(
            ticks.len() >= 3 && distinct.len() == ticks.len(),
            "{name} {unit}: {ticks:?}"
        );
    }
    let highest: f64 = tick_labels(&svg, "cm")
        .iter()
        .map(|t| t.parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(
        highest >= peak / 2.0 && highest <= peak * 1.08,
        "{name}: {highest} for a peak of {peak}"
    );
    assert!(height(&svg) <= MAX_HEIGHT, "{name}: {}", height(&svg));
    render(&svg, name);
}

#[test]
fn per_channel_sheet_shows_the_per_channel_rebuild() {
    check_per_channel_sheet(&fixture("wave.bvh"), "wave_per_channel");
}

#[test]
fn per_channel_sheets_of_real_clips() {
    let Some(dir) = common::shared_mocap("per_channel_sheets_of_real_clips") else {
        return;
    };
    for name in [
        "cmu_05_02_dance_pirouette.bvh",
        "bandai_walk_normal_001.bvh",
    ] {
        check_per_channel_sheet(
            &dir.join(name),
            &format!("{}_per_channel", name.trim_end_matches(".bvh")),
        );
    }
}

/// A whole-pose sheet's curve peaks at the report's worst frame, at its value.
#[test]
fn whole_pose_sheet_peaks_where_the_report_says() {
    let (report, svg) = extract_svg(&fixture("wave.bvh"), &[]);
    let keys = keys_of(&report);
    let clip = measured_clip(&fixture("wave.bvh"), (0, 299));
    let units = Units::resolve(UnitChoice::Auto, &clip.skeleton, clip.unit);
    let rebuilt = gwo_keys::cost::interpolate::reconstruct_with(
        &clip.motion,
        &clip.skeleton,
        &keys,
        gwo_keys::vocabulary::Interpolation::Linear,
    );
    let rows: Vec<Vec<f64>> = rebuilt.rows().map(<[f64]>::to_vec).collect();
    let naive: Vec<f64> = naive_frame_errors(&clip, &rows)
        .into_iter()
        .map(|e| units.cm(e))
        .collect();
    let (at, peak) = arg_max(&naive);
    let worst = &report["position_max"];
    assert!((peak - worst["distance_cm"].as_f64().unwrap()).abs() < 1e-9);
    assert_eq!(at, worst["frame"].as_u64().unwrap() as usize);
    let line = error_curve(&svg);
    assert_eq!(line[at].1, line.iter().map(|p| p.1).min().unwrap());
    let mark = format!(
        "worst: {peak:.2} cm at frame {at} ({})",
        worst["joint"].as_str().unwrap()
    );
    assert!(texts(&svg).contains(&mark.as_str()), "no {mark:?}");
}

/// The legend sits above the key strip and the chart, off the curves.
#[test]
fn the_legend_is_above_the_curves() {
    let (_, svg) = extract_svg(&fixture("wave.bvh"), &[]);
    let strip = strip_top(&svg) as i32;
    for text in [
        "worst joint error per frame (left axis)",
        "pose speed (right axis)",
        "frames drawn above",
        "strip: every key",
    ] {
        assert!(
            text_y(&svg, text) < strip,
            "{text} at {} below the strip at {strip}",
            text_y(&svg, text)
        );
    }
    let curve_top = error_curve(&svg).iter().map(|p| p.1).min().unwrap();
    assert!(curve_top > strip, "{curve_top} {strip}");
}

/// However many keys, a sheet is at most 1,200 px tall, and everything
/// from the key strip down keeps its height; past 60 keys the figures are
/// 60 keys evenly spread, the first and last among them.
#[test]
fn sheets_of_many_keys_stay_bounded_with_a_fixed_timeline() {
    let mut below_strip = Vec::new();
    for count in ["6", "43", "60", "120"] {
        let (report, svg) = extract_svg(
            &fixture("wave.bvh"),
            &["--method", "optimal", "--count", count],
        );
        let keys = keys_of(&report);
        assert_eq!(keys.len(), count.parse::<usize>().unwrap());
        let h = height(&svg);
        assert!(h <= MAX_HEIGHT, "{count} keys: {h} px");
        below_strip.push(h - strip_top(&svg));
        let drawn = labels(&svg);
        assert_eq!(drawn.len(), keys.len().min(60), "{count}");
        assert_eq!(
            (drawn[0], *drawn.last().unwrap()),
            (keys[0], *keys.last().unwrap())
        );
        assert!(drawn.iter().all(|k| keys.contains(k)));
        render(&svg, &format!("wave_{count}_keys"));
    }
    assert!(
        below_strip.windows(2).all(|w| w[0] == w[1]),
        "{below_strip:?}"
    );
}

#[test]
fn many_keys_on_a_real_clip_stay_bounded() {
    let Some(dir) = common::shared_mocap("many_keys_on_a_real_clip_stay_bounded") else {
        return;
    };
    let (report, svg) = extract_svg(
        &dir.join("cmu_05_02_dance_pirouette.bvh"),
        &["--count", "60"],
    );
    assert_eq!(keys_of(&report).len(), 60);
    assert_eq!(labels(&svg).len(), 60);
    assert!(height(&svg) <= MAX_HEIGHT, "{}", height(&svg));
    render(&svg, "cmu_05_02_dance_pirouette_60_keys");
}

/// PNG header fields: width and height.
fn png_size(png: &[u8]) -> (u32, u32) {
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().unwrap());
    (be(16), be(20))
}

/// `--plot x.png` is the SVG's picture at twice its size, the same bytes on
/// every run, and not blank; `plot -o x.png` writes the same file.
#[test]
fn png_plots_are_the_svg_at_twice_the_size() {
    let (_, svg) = extract_svg(&fixture("wave.bvh"), &[]);
    let (_, png) = extract_with_plot(&fixture("wave.bvh"), &[], "png");
    let (w, h) = png_size(&png);
    assert_eq!((w, h), (2040, 2 * height(&svg)));
    let image = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
    let red = image
        .pixels()
        .iter()
        .filter(|p| p.red() > 150 && p.green() < 80 && p.blue() < 80)
        .count();
    let blue = image
        .pixels()
        .iter()
        .filter(|p| p.blue() > 100 && p.red() < 80)
        .count();
    assert!(
        inked(&image) > 50_000 && red > 1_000 && blue > 5_000,
        "{} {red} {blue}",
        inked(&image)
    );
    assert_eq!(png, gwo_keys::export::plot::to_png(&svg).unwrap());
    let (_, again) = extract_with_plot(&fixture("wave.bvh"), &[], "png");
    assert!(again == png, "two runs gave different PNGs");

    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("k.json");
    let out = dir.path().join("p.PNG");
    Command::cargo_bin("gwo-keys")
        .unwrap()
        .args([
            "extract",
            fixture("wave.bvh").to_str().unwrap(),
            "--stable",
            "-o",
        ])
        .arg(&report)
        .assert()
        .success();
    Command::cargo_bin("gwo-keys")
        .unwrap()
        .args(["plot", fixture("wave.bvh").to_str().unwrap(), "--keys"])
        .arg(&report)
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    assert!(
        std::fs::read(&out).unwrap() == png,
        "plot -o x.png differs from extract --plot x.png"
    );
}

/// Names that are neither .svg nor .png are refused in one line, before
/// any work, by `plot` and `extract --plot` alike.
#[test]
fn other_picture_names_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("k.json");
    std::fs::write(&keys, "[0, 299]").unwrap();
    for name in ["p.jpg", "p", "p.svgz"] {
        let picture = dir.path().join(name);
        let refused = |args: Vec<String>, flag: &str| {
            let out = Command::cargo_bin("gwo-keys")
                .unwrap()
                .args(&args)
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(2), "{args:?}");
            assert_eq!(
                String::from_utf8(out.stderr).unwrap(),
                format!(
                    "error: {flag} {}: a picture is SVG or PNG; give the file a .svg or .png name\n",
                    picture.display()
                )
            );
            assert!(out.stdout.is_empty());
        };
        let clip = fixture("wave.bvh").to_str().unwrap().to_string();
        let path = picture.to_str().unwrap().to_string();
        refused(
            vec![
                "extract".into(),
                clip.clone(),
                "--plot".into(),
                path.clone(),
            ],
            "--plot",
        );
        refused(
            vec![
                "plot".into(),
                clip,
                "--keys".into(),
                keys.to_str().unwrap().into(),
                "-o".into(),
                path,
            ],
            "-o",
        );
        assert!(!picture.exists());
    }
}

#[test]
fn real_clips_render() {
    let Some(dir) = common::shared_mocap("real_clips_render") else {
        return;
    };
    for name in [
        "cmu_02_01_walk.bvh",
        "cmu_05_02_dance_pirouette.bvh",
        "cmu_10_01_kick_ball_daz.bvh",
        "assimp_boxing_toes.bvh",
    ] {
        let (report, svg) = extract_svg(&dir.join(name), &[]);
        let keys = keys_of(&report);
        let drawn = labels(&svg);
        assert_eq!(drawn.len(), keys.len().min(60), "{name}");
        assert!(height(&svg) <= MAX_HEIGHT, "{name}");
        let (_, _, inked) = render(&svg, name.trim_end_matches(".bvh"));
        assert!(inked > 1000, "{name}");
    }
}

/// The README's picture (and the guide's): `gwo-keys extract fixtures/wave.bvh --plot tests/golden/wave.svg`,
/// kept as a golden file (`GWO_KEYS_BLESS=1 cargo test --release --test plot` regenerates it).
#[test]
fn readme_picture_is_current() {
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("wave.svg");
    Command::cargo_bin("gwo-keys")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "extract",
            "fixtures/wave.bvh",
            "--plot",
            svg_path.to_str().unwrap(),
            "-o",
            dir.path().join("k.json").to_str().unwrap(),
        ])
        .assert()
        .success();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/wave.svg");
    if common::blessing() {
        std::fs::write(&golden, &svg).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&golden)
        .expect("tests/golden/wave.svg (GWO_KEYS_BLESS=1 creates it)");
    assert!(
        expected == svg,
        "the picture changed; GWO_KEYS_BLESS=1 cargo test --release --test plot rewrites it"
    );
}
