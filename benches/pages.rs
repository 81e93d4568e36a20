//! Criterion benches of the pages: one viewer page (the payload's forward
//! kinematics for the error curve, packing and gzip), and one gallery
//! thumbnail, on the dance clip, or on fixtures/wave.bvh when
//! ../shared/mocap is absent.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use gwo_keys::export::view::{Assets, page, thumbnail};
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::extract;

fn benches(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let clip = gwo_keys::io::bvh::load(&root.join("../shared/mocap/cmu_05_02_dance_pirouette.bvh"))
        .or_else(|_| {
            eprintln!("../shared/mocap absent: benchmarking fixtures/wave.bvh");
            gwo_keys::io::bvh::load(&root.join("fixtures/wave.bvh"))
        })
        .expect("a clip to benchmark");
    let report = extract(&clip, &ExtractConfig::new(MethodKind::Gwo)).expect("keys");
    let shared = Assets::Shared("assets/gwo-viewer.js".into());
    c.bench_function("view page/gallery page, shared script (dance)", |b| {
        b.iter(|| page(black_box(&clip), black_box(&report), &shared).unwrap())
    });
    c.bench_function("view page/self-contained (dance)", |b| {
        b.iter(|| page(black_box(&clip), black_box(&report), &Assets::Inline).unwrap())
    });
    let keys = report.key_indices();
    c.bench_function("view page/thumbnail (dance)", |b| {
        b.iter(|| thumbnail::svg(black_box(&clip), black_box(&keys)))
    });
}

criterion_group!(pages, benches);
criterion_main!(pages);
