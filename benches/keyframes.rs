//! Criterion benches: one fitness evaluation, one GWO iteration, the exact
//! solver (fitness, fixed count, tolerance, levels), over joint positions
//! one segment's cost and the exact solver's minimum fitness, and
//! per-channel keys (a points budget, one price).
//!
//! Real clips come from ../shared/mocap when it is there; otherwise a
//! generated clip of the same shape stands in, so `cargo bench` always runs.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use gwo_keys::clip::motion::Motion;
use gwo_keys::cost::objective::Objective;
use gwo_keys::method::gwo::{Gwo, GwoState};
use gwo_keys::method::search::Step;
use gwo_keys::solve::optimal;
use gwo_keys::solve::tolerance::fewest_keys_within;
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;

/// The dance clip (1124 x 96) or a synthetic stand-in of that size.
fn dance() -> Motion {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu_05_02_dance_pirouette.bvh");
    match gwo_keys::io::bvh::load(&path) {
        Ok(clip) => clip.motion,
        Err(_) => {
            eprintln!("../shared/mocap absent: benchmarking a generated 1124 x 96 clip");
            let (frames, channels) = (1124, 96);
            let values = (0..frames * channels)
                .map(|k| {
                    let (n, c) = ((k / channels) as f64, (k % channels) as f64);
                    (n * 0.01 * (1.0 + c * 0.1)).sin() * (10.0 + c)
                })
                .collect();
            Motion::from_rows(frames, channels, values)
        }
    }
}

fn benches(c: &mut Criterion) {
    let motion = dance();
    let objective = Objective::new(&motion, 0.3);
    let n = motion.frames();
    let optimum = optimal::minimum_fitness_keys(&objective);

    c.bench_function("fitness/optimal keys (dance)", |b| {
        b.iter(|| objective.fitness(black_box(&optimum)))
    });
    c.bench_function("segment cost/one 40-frame segment (dance)", |b| {
        b.iter(|| objective.costs().cost(black_box(100), black_box(140)))
    });
    let dense: Vec<usize> = (0..n).step_by(2).chain([n - 1]).collect();
    c.bench_function("fitness/every other frame (dance)", |b| {
        b.iter(|| objective.fitness(black_box(&dense)))
    });

    for (name, config) in [
        ("gwo iteration/default (dance)", Gwo::default()),
        ("gwo iteration/paper bgwo2 (dance)", Gwo::paper()),
    ] {
        let config = config.with_search(|s| s.iterations = 500);
        let mut state = GwoState::new(&config, &objective);
        for _ in 0..50 {
            state.step(&objective);
        }
        c.bench_function(name, |b| {
            b.iter_batched(
                || state.clone(),
                |mut s| s.step(&objective),
                criterion::BatchSize::SmallInput,
            )
        });
    }

    let mut group = c.benchmark_group("exact solver");
    group.sample_size(10);
    group.bench_function("minimum fitness (dance)", |b| {
        b.iter(|| optimal::minimum_fitness_keys(black_box(&objective)))
    });
    group.bench_function("minimum error, 10 keys (dance)", |b| {
        b.iter(|| optimal::minimum_error_keys(black_box(&objective), 10))
    });
    group.bench_function("fewest keys within tolerance 40 (dance)", |b| {
        b.iter(|| fewest_keys_within(black_box(&objective), 40.0))
    });
    group.bench_function("levels, 2 to 50 keys (dance)", |b| {
        b.iter(|| optimal::minimum_errors_up_to(black_box(&objective), 50))
    });
    group.finish();
    positions(c);
}

/// Joint positions on the dance clip with continuous Euler angles, as
/// `extract` prepares it: one segment rebuilt frame by frame, and the
/// exact solver over segments of any length. Skipped without ../shared.
fn positions(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/mocap/cmu_05_02_dance_pirouette.bvh");
    let Ok(clip) = gwo_keys::io::bvh::load(&path) else {
        eprintln!(
            "../shared/mocap absent: the joint-position benches need the dance clip; skipped"
        );
        return;
    };
    let clip = gwo_keys::clip::euler::continuous_clip(&clip);
    let objective = Objective::build(
        &clip.motion,
        &clip.skeleton,
        0.3,
        Metric::Positions,
        Interpolation::Linear,
        None,
    );
    c.bench_function(
        "segment cost/one 40-frame segment, joint positions (dance)",
        |b| b.iter(|| objective.costs().cost(black_box(100), black_box(140))),
    );
    let mut group = c.benchmark_group("exact solver, joint positions");
    group.sample_size(10);
    group.bench_function("minimum fitness (dance)", |b| {
        b.iter(|| optimal::minimum_fitness_keys(black_box(&objective)))
    });
    group.finish();
    per_channel(c, &clip);
}

/// `--per-channel` keys on the dance clip: a points budget of a tenth of the
/// frames (the bisected price, as `--ratio 0.1`) and one price alone (the
/// fitness's one shortest path per group).
fn per_channel(c: &mut Criterion, clip: &gwo_keys::clip::Clip) {
    use gwo_keys::cost::per_channel::{Budget, choose, weights};
    let (motion, skeleton) = (&clip.motion, &clip.skeleton);
    let w = weights(motion, skeleton, Metric::Positions);
    let points = motion.frames() * motion.channels() / 10;
    let run = |budget: Budget, interp: Interpolation| {
        choose(motion, skeleton, interp, &w, budget, None, usize::MAX)
    };
    let price = run(Budget::Points(points), Interpolation::Linear).price;
    let mut group = c.benchmark_group("per-channel keys");
    group.sample_size(10);
    for (name, interp) in [
        ("linear", Interpolation::Linear),
        ("slerp", Interpolation::Slerp),
    ] {
        group.bench_function(format!("a tenth of the points, {name} (dance)"), |b| {
            b.iter(|| run(black_box(Budget::Points(points)), interp))
        });
    }
    group.bench_function("one price, linear (dance)", |b| {
        b.iter(|| run(black_box(Budget::Price(price)), Interpolation::Linear))
    });
    group.finish();
}

criterion_group!(keyframes, benches);
criterion_main!(keyframes);
