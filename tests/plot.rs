//! Pictures: the SVG parses, holds one labelled figure per key, and renders
//! to PNG. The rendered PNGs are left in target/plots/ for a look.

mod common;

use assert_cmd::Command;
use common::fixture;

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
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/plots");
    std::fs::create_dir_all(&dir).unwrap();
    pixmap.save_png(dir.join(format!("{name}.png"))).unwrap();
    // Pixels that are not white: something was drawn.
    let inked = pixmap
        .pixels()
        .iter()
        .filter(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255))
        .count();
    (size.width(), size.height(), inked)
}

/// Text lines of the SVG that are key labels ("frame N · T s").
fn labels(svg: &str) -> Vec<&str> {
    svg.lines()
        .map(str::trim)
        .filter(|l| l.starts_with("frame ") && l.contains('\u{b7}'))
        .collect()
}

fn keys_of(report: &serde_json::Value) -> Vec<usize> {
    serde_json::from_value(report["keyframes"].clone()).unwrap()
}

/// `extract CLIP --plot`: the report and the SVG.
fn extract_with_plot(clip: &std::path::Path) -> (serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let svg_path = dir.path().join("plot.svg");
    let out = Command::cargo_bin("gwo-keys")
        .unwrap()
        .args([
            "extract",
            clip.to_str().unwrap(),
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
    let report = serde_json::from_slice(&out.stdout).unwrap();
    (report, std::fs::read_to_string(&svg_path).unwrap())
}

#[test]
fn extract_plot_draws_one_labelled_figure_per_key() {
    let (report, svg) = extract_with_plot(&fixture("wave.bvh"));
    let keys = keys_of(&report);
    let expected: Vec<String> = keys
        .iter()
        .map(|&k| format!("frame {k} \u{b7} {:.2} s", k as f64 / 30.0))
        .collect();
    assert_eq!(labels(&svg), expected);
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
        assert_eq!(labels(&svg).len(), 6);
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

#[test]
fn real_clips_render() {
    let Some(dir) = common::shared_mocap("real_clips_render") else {
        return;
    };
    for name in [
        "cmu_02_01_walk.bvh",
        "cmu_05_02_dance_pirouette.bvh",
        "cmu_10_01_kick_ball_daz.bvh",
    ] {
        let (report, svg) = extract_with_plot(&dir.join(name));
        assert_eq!(labels(&svg).len(), keys_of(&report).len(), "{name}");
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
    let golden = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/wave.svg");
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
