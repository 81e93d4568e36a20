//! Golden regression: the keys every method picks on every fixture for a
//! fixed seed, and the full JSON report of one run, stored under
//! tests/golden/. A change in any of them is a change in behaviour users will
//! see; if it is intended, `GWO_KEYS_BLESS=1 cargo test --release --test golden`
//! rewrites the files and the diff goes into the commit.

mod common;

use assert_cmd::Command;
use common::{blessing, fixture};
use gwo_keys::cost::objective::Objective;
use gwo_keys::io::bvh;
use gwo_keys::method::gwo::{Gwo, Variant};
use gwo_keys::method::optimal::Optimal;
use gwo_keys::method::{Problem, Selector};

/// (label, method) pairs covering the defaults and the paper-faithful forms.
fn methods() -> Vec<(&'static str, Box<dyn Selector>)> {
    vec![
        ("gwo", Box::new(Gwo::default())),
        (
            "gwo seed=7",
            Box::new(Gwo::default().with_search(|s| s.seed = 7)),
        ),
        ("gwo paper bgwo2", Box::new(Gwo::paper())),
        (
            "gwo paper bgwo1",
            Box::new(Gwo {
                variant: Variant::Bgwo1,
                ..Gwo::paper().with_search(|s| s.iterations = 40)
            }),
        ),
        ("optimal", Box::new(Optimal { count: None })),
        ("optimal count=5", Box::new(Optimal { count: Some(5) })),
    ]
}

fn compare_or_bless(name: &str, actual: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    if blessing() {
        std::fs::write(&path, actual).unwrap();
        return;
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (GWO_KEYS_BLESS=1 creates it)", path.display()));
    if expected != actual {
        let diff: Vec<String> = expected
            .lines()
            .zip(actual.lines())
            .filter(|(e, a)| e != a)
            .take(5)
            .map(|(e, a)| format!("- {e}\n+ {a}"))
            .collect();
        panic!("{name} changed:\n{}", diff.join("\n"));
    }
}

#[test]
fn keyframes_of_every_method_on_every_fixture() {
    let mut table = String::from("fixture\tmethod\tkeyframes\n");
    for name in common::VALID_FIXTURES {
        let clip = bvh::load(&fixture(name)).unwrap();
        let obj = Objective::new(&clip.motion, 0.3);
        for (label, method) in methods() {
            let keys =
                match method.select(&Problem::with_skeleton(&clip.motion, &clip.skeleton, &obj)) {
                    Ok(sel) => sel
                        .keys
                        .iter()
                        .map(usize::to_string)
                        .collect::<Vec<_>>()
                        .join(","),
                    Err(e) => format!("error: {e}"),
                };
            table.push_str(&format!("{name}\t{label}\t{keys}\n"));
        }
    }
    compare_or_bless("keyframes.tsv", &table);
}

#[test]
fn json_report_of_the_default_run() {
    let out = Command::cargo_bin("gwo-keys")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["extract", "fixtures/wave.bvh", "--gap"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let elapsed = v.as_object_mut().unwrap().remove("elapsed_ms").unwrap();
    assert!(elapsed.as_f64().unwrap() >= 0.0);
    v["version"] = "VERSION".into();
    compare_or_bless(
        "wave.gwo.json",
        &format!("{}\n", serde_json::to_string_pretty(&v).unwrap()),
    );
}
