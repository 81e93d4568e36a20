//! Scale report (not part of the default run): generates clips of 10k, 30k
//! and 100k frames x 96 channels with project code, and times `extract`
//! (default GWO) and the gap-limited exact solver, with peak memory when
//! GNU time is installed. Run with
//! `cargo test --release --test scale -- --ignored --nocapture`. Set
//! `GWO_KEYS_SCALE_DIR` to keep the generated clips there (for profiling).

use std::process::Command;

use gwo_keys::clip::motion::Motion;
use gwo_keys::clip::skeleton::{Channel, Joint, Skeleton};
use gwo_keys::io::bvh::to_bvh_string;

/// A 31-joint chain (root with six channels) and smooth motion on all 96 channels.
fn clip_text(frames: usize) -> String {
    use Channel::*;
    let mut joints = vec![Joint {
        name: "Hips".into(),
        parent: None,
        offset: [0.0; 3],
        channels: vec![
            Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation,
        ],
        first_column: 0,
        end_site: None,
        line: 0,
    }];
    for j in 1..31 {
        joints.push(Joint {
            name: format!("j{j}"),
            parent: Some(j - 1),
            offset: [0.0, 1.0, 0.0],
            channels: vec![Zrotation, Xrotation, Yrotation],
            first_column: 6 + 3 * (j - 1),
            end_site: (j == 30).then_some([0.0, 1.0, 0.0]),
            line: 0,
        });
    }
    let values = (0..frames * 96)
        .map(|k| {
            let (x, c) = ((k / 96) as f64 / 120.0, (k % 96) as f64);
            let v = 10.0 * (0.3 * x + c * 0.1).sin() * (1.0 + c % 5.0) + 0.5 * (7.0 * x + c).sin();
            (v * 1e4).round() / 1e4
        })
        .collect();
    to_bvh_string(
        &Skeleton { joints },
        &Motion::from_rows(frames, 96, values),
        1.0 / 120.0,
    )
}

fn timed(args: &[&str]) -> String {
    let bin = assert_cmd::cargo::cargo_bin("gwo-keys");
    let gnu_time = std::path::Path::new("/usr/bin/time").exists();
    let start = std::time::Instant::now();
    let out = if gnu_time {
        Command::new("/usr/bin/time")
            .arg("-f")
            .arg("%M")
            .arg(&bin)
            .args(args)
            .output()
            .unwrap()
    } else {
        Command::new(&bin).args(args).output().unwrap()
    };
    let seconds = start.elapsed().as_secs_f64();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rss = String::from_utf8_lossy(&out.stderr)
        .lines()
        .last()
        .and_then(|l| l.trim().parse::<f64>().ok());
    match rss {
        Some(kb) => format!("{seconds:.2} s, {:.0} MB", kb / 1024.0),
        None => format!("{seconds:.2} s"),
    }
}

#[test]
#[ignore = "prints a report; takes about half a minute"]
fn scale_report() {
    let temp = tempfile::tempdir().unwrap();
    let kept = std::env::var_os("GWO_KEYS_SCALE_DIR").map(std::path::PathBuf::from);
    let dir = kept.as_deref().unwrap_or(temp.path());
    println!("| frames | extract (default GWO) | optimal --max-gap 500 |\n|---|---|---|");
    for frames in [10_000, 30_000, 100_000] {
        let path = dir.join(format!("clip{frames}.bvh"));
        std::fs::write(&path, clip_text(frames)).unwrap();
        let p = path.to_str().unwrap();
        let out = dir.join("k.json");
        let o = out.to_str().unwrap();
        let gwo = timed(&["extract", p, "-o", o]);
        let exact = timed(&[
            "extract",
            p,
            "--method",
            "optimal",
            "--max-gap",
            "500",
            "-o",
            o,
        ]);
        println!("| {frames} | {gwo} | {exact} |");
    }
}
