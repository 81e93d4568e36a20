//! `gwo_keys._native`: the library's clips and extraction for Python, on
//! numpy arrays. A thin layer, as the CLI is: arguments become the same
//! `ExtractConfig` the CLI builds (the same defaults), the work runs with
//! the GIL released, and errors become the exceptions of `gwo_keys`
//! (`BadInput` for what the CLI exits 2 on, `Error` for the rest) with the
//! CLI's one-line messages. The Python side (`python/gwo_keys/`) wraps the
//! report's JSON as a `Report`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray3};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use gwo_keys::clip::Clip as LibClip;
use gwo_keys::clip::kinematics;
use gwo_keys::clip::motion::Motion;
use gwo_keys::clip::skeleton::{Channel, Joint, Skeleton};
use gwo_keys::clip::units::{Length, Unit, UnitChoice, Units};
use gwo_keys::io::ReadOptions;
use gwo_keys::io::format::Format;
use gwo_keys::method::MethodKind;
use gwo_keys::pipeline::ExtractConfig;
use gwo_keys::report::Report;
use gwo_keys::report::score::Thresholds;
use gwo_keys::report::stored::StoredKeys;
use gwo_keys::vocabulary::{Interpolation, Metric, Storage, Target};

create_exception!(_native, Error, PyException, "Any gwo-keys failure.");
create_exception!(
    _native,
    BadInput,
    Error,
    "A malformed or unreadable clip, or a bad argument (what the CLI exits 2 on)."
);

/// The library's error as the exception of its kind, with its one-line message.
fn raise(e: gwo_keys::Error) -> PyErr {
    if e.is_bad_input() {
        BadInput::new_err(e.to_string())
    } else {
        Error::new_err(e.to_string())
    }
}

fn bad(message: impl Into<String>) -> PyErr {
    BadInput::new_err(message.into())
}

/// A motion clip: a skeleton and one row of channel values per frame.
#[pyclass(module = "gwo_keys._native", frozen)]
struct Clip {
    clip: Arc<LibClip>,
    units: Units,
}

#[pymethods]
impl Clip {
    /// Frames in the clip.
    #[getter]
    fn frames(&self) -> usize {
        self.clip.motion.frames()
    }

    /// Seconds per frame.
    #[getter]
    fn frame_time(&self) -> f64 {
        self.clip.frame_time
    }

    /// The file the clip was read from (`<bytes>` or `<positions>` when none).
    #[getter]
    fn path(&self) -> String {
        self.clip.path.display().to_string()
    }

    /// Joint names, parents first.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.clip
            .skeleton
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }

    /// Each joint's parent index (`None` for a root).
    #[getter]
    fn parents(&self) -> Vec<Option<usize>> {
        self.clip.skeleton.joints.iter().map(|j| j.parent).collect()
    }

    /// Channel names, `<joint>.<channel>`, in column order.
    #[getter]
    fn channel_names(&self) -> Vec<String> {
        self.clip
            .skeleton
            .joints
            .iter()
            .flat_map(|j| {
                j.channels
                    .iter()
                    .map(move |c| format!("{}.{}", j.name, c.name()))
            })
            .collect()
    }

    /// The channel values, `[frames, channels]`, float64, C order (a copy).
    #[getter]
    fn channels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = &self.clip.motion;
        Array2::from_shape_vec((m.frames(), m.channels()), m.values().to_vec())
            .expect("a motion is frames x channels")
            .into_pyarray(py)
    }

    /// Metres in one of the clip's units (declared by the file, or guessed
    /// from the standing height as the CLI's `--units auto` does).
    #[getter]
    fn metres_per_unit(&self) -> f64 {
        self.units.metres_per_unit()
    }

    /// The unit's name (`m`, `cm`, `mm`, `in`, `cmu`).
    #[getter]
    fn unit(&self) -> &'static str {
        self.units.unit.name()
    }

    /// Every joint's world position at every frame, `[frames, joints, 3]`,
    /// float64, in `units` (`m`, `cm`, `mm`, `in`, `cmu`, or `file` for the
    /// clip's own).
    #[pyo3(signature = (units = "m"))]
    fn positions<'py>(&self, py: Python<'py>, units: &str) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let scale = if units == "file" {
            1.0
        } else {
            self.units.metres_per_unit() / unit_named(units)?.metres()
        };
        let skeleton = &self.clip.skeleton;
        let motion = &self.clip.motion;
        let joints = skeleton.joints.len();
        let values = py.detach(|| {
            let mut out = Vec::with_capacity(motion.frames() * joints * 3);
            for f in 0..motion.frames() {
                let pose = kinematics::pose(skeleton, motion.frame(f));
                for p in &pose[..joints] {
                    out.extend([p.x * scale, p.y * scale, p.z * scale]);
                }
            }
            out
        });
        Ok(Array3::from_shape_vec((motion.frames(), joints, 3), values)
            .expect("frames x joints x 3")
            .into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Clip('{}', frames={}, joints={}, channels={}, frame_time={})",
            self.clip.path.display(),
            self.clip.motion.frames(),
            self.clip.skeleton.joints.len(),
            self.clip.motion.channels(),
            self.clip.frame_time
        )
    }
}

impl Clip {
    fn new(clip: LibClip, units: UnitChoice) -> Clip {
        let resolved = Units::resolve(units, &clip.skeleton, clip.unit);
        Clip {
            clip: Arc::new(clip),
            units: resolved,
        }
    }
}

/// The unit named `name` (`m`, `cm`, `mm`, `in`, `cmu`).
fn unit_named(name: &str) -> PyResult<Unit> {
    Unit::ALL
        .into_iter()
        .find(|u| u.name() == name)
        .ok_or_else(|| bad(format!("units must be m, cm, mm, in or cmu, got '{name}'")))
}

fn unit_choice(units: Option<&str>) -> PyResult<UnitChoice> {
    UnitChoice::parse(units.unwrap_or("auto")).map_err(raise)
}

/// Reads a clip: a path (any format the CLI reads) or the file's bytes.
#[pyfunction]
#[pyo3(signature = (source, format = None, *, skeleton = None, fps = None, animation = None, units = None))]
fn load(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    format: Option<&str>,
    skeleton: Option<PathBuf>,
    fps: Option<f64>,
    animation: Option<String>,
    units: Option<&str>,
) -> PyResult<Clip> {
    let format = match format {
        None => None,
        Some(name) => Some(Format::parse(name).ok_or_else(|| {
            bad(format!(
                "format must be one of {}, got '{name}'",
                Format::NAMES.join(", ")
            ))
        })?),
    };
    let options = ReadOptions {
        format,
        skeleton,
        fps,
        animation,
    };
    let units = unit_choice(units)?;
    let clip = if let Ok(bytes) = source.extract::<Vec<u8>>() {
        if source.is_instance_of::<pyo3::types::PyString>() {
            return Err(bad("give a path (str or os.PathLike) or the file's bytes"));
        }
        py.detach(|| gwo_keys::io::parse_clip(&bytes, Path::new("<bytes>"), &options))
    } else {
        let path: PathBuf = source
            .extract()
            .map_err(|_| bad("give a path (str or os.PathLike) or the file's bytes"))?;
        py.detach(|| gwo_keys::io::load_clip(&path, &options))
    }
    .map_err(raise)?;
    Ok(Clip::new(clip, units))
}

/// Everything `extract` takes besides the clip, as the CLI's flags.
#[derive(Clone)]
struct Asked {
    method: String,
    metric: Option<String>,
    interp: Option<String>,
    count: Option<usize>,
    ratio: Option<f64>,
    tolerance: Option<String>,
    per_channel: bool,
    weight: f64,
    seed: u64,
    max_gap: Option<usize>,
    keep_tpose: bool,
    raw_angles: bool,
    units: Option<String>,
}

impl Asked {
    fn config(&self) -> PyResult<ExtractConfig> {
        let method = MethodKind::ALL
            .into_iter()
            .find(|m| m.name() == self.method)
            .ok_or_else(|| {
                bad(format!(
                    "method must be one of {}, got '{}'",
                    MethodKind::names().join(", "),
                    self.method
                ))
            })?;
        let mut config = ExtractConfig::new(method);
        config.settings = config.settings.with_seed(self.seed);
        config.weight = self.weight;
        config.stable = true;
        if let Some(m) = &self.metric {
            config.metric = [Metric::Channels, Metric::Positions]
                .into_iter()
                .find(|x| x.name() == m)
                .ok_or_else(|| bad(format!("metric must be channels or positions, got '{m}'")))?;
        }
        if let Some(i) = &self.interp {
            config.interp = Interpolation::parse(i)
                .ok_or_else(|| bad(format!("interp must be linear, slerp or cubic, got '{i}'")))?;
        }
        config.target = match (self.count, self.ratio, &self.tolerance) {
            (Some(k), None, None) => Target::Count(k),
            (None, Some(r), None) => Target::Ratio(r),
            (None, None, Some(t)) => {
                Target::Tolerance(Length::parse(t, "tolerance").map_err(raise)?)
            }
            (None, None, None) => Target::Fitness,
            _ => return Err(bad("give at most one of count, ratio and tolerance")),
        };
        if self.per_channel {
            config.storage = Storage::PerChannel;
        }
        config.max_gap = self.max_gap;
        config.prepare.keep_tpose = self.keep_tpose;
        config.prepare.raw_angles = self.raw_angles;
        config.units = unit_choice(self.units.as_deref())?;
        config.validate().map_err(raise)?;
        Ok(config)
    }
}

/// One extraction's report JSON, key frames and per-frame error in cm.
type Outcome = (String, Vec<usize>, Vec<f64>);

/// What `extract` hands to Python: the report's JSON, its key frames, and
/// the largest joint displacement of each frame, in cm.
type Extracted<'py> = (
    String,
    Bound<'py, PyArray1<usize>>,
    Bound<'py, PyArray1<f64>>,
);

/// Runs `work` on a thread of its own while this thread waits with the GIL
/// released, looking for Ctrl-C (Python's signal handlers) every 50 ms: an
/// interrupt raises `KeyboardInterrupt` at once and sets `cancel`, which
/// `work` may watch. What `work` has not finished then is dropped.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    cancel: Arc<AtomicBool>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(work());
    });
    let rx = std::sync::Mutex::new(rx);
    loop {
        match py.detach(|| wait(&rx)) {
            Ok(value) => return Ok(value),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(Error::new_err("the worker thread stopped without a result"));
            }
        }
    }
}

/// The next value of `rx`, or a timeout after 50 ms.
fn wait<T>(rx: &std::sync::Mutex<mpsc::Receiver<T>>) -> Result<T, mpsc::RecvTimeoutError> {
    rx.lock()
        .expect("one waiter")
        .recv_timeout(Duration::from_millis(50))
}

/// One extraction: the report's JSON (as the CLI's `--stable` writes it),
/// the key frames, and the largest joint displacement of each frame, in cm.
fn run(clip: &LibClip, config: &ExtractConfig) -> gwo_keys::Result<Outcome> {
    run_with(clip, config, true)
}

/// [`run`], the per-frame errors left empty unless `errors` (they cost a
/// rebuild and two poses a frame, a tenth of a batch's time).
fn run_with(clip: &LibClip, config: &ExtractConfig, errors: bool) -> gwo_keys::Result<Outcome> {
    let extraction = gwo_keys::pipeline::run(clip, config)?;
    let json = serde_json::to_string(&Report::new(&extraction)).expect("reports serialise");
    let keys = extraction.key_indices();
    if !errors {
        return Ok((json, keys, Vec::new()));
    }
    let angles = if config.prepare.raw_angles {
        std::borrow::Cow::Borrowed(clip)
    } else {
        gwo_keys::clip::euler::continuous_clip(clip)
    };
    let rebuilt = gwo_keys::cost::per_channel::rebuild_stored(
        &angles.motion,
        &angles.skeleton,
        &keys,
        extraction.channel_keys.as_ref(),
        config.interp,
    );
    let errors = frame_errors(&angles, &rebuilt, extraction.units.cm(1.0));
    Ok((json, keys, errors))
}

/// The largest joint displacement of each frame of `rebuilt` against
/// `clip`, times `cm` (centimetres per file unit).
fn frame_errors(clip: &LibClip, rebuilt: &Motion, cm: f64) -> Vec<f64> {
    (0..clip.motion.frames())
        .map(|f| {
            let a = kinematics::pose(&clip.skeleton, clip.motion.frame(f));
            let b = kinematics::pose(&clip.skeleton, rebuilt.frame(f));
            a.iter()
                .zip(&b)
                .map(|(x, y)| x.distance(*y))
                .fold(0.0, f64::max)
                * cm
        })
        .collect()
}

/// [`run`] on its own thread, Ctrl-C interrupting the wait.
fn run_interruptible(
    py: Python<'_>,
    clip: Arc<LibClip>,
    config: ExtractConfig,
) -> PyResult<Outcome> {
    interruptible(py, Arc::new(AtomicBool::new(false)), move || {
        run(&clip, &config)
    })?
    .map_err(raise)
}

/// Extracts keys from a clip (a `Clip`, or a path read as `load` reads it);
/// returns the report's JSON, its key frames and its per-frame error in cm.
#[pyfunction]
#[pyo3(signature = (
    clip, *, method = "gwo".to_string(), metric = None, interp = None, count = None, ratio = None,
    tolerance = None, per_channel = false, weight = 0.3, seed = 0, max_gap = None,
    keep_tpose = false, raw_angles = false, units = None
))]
#[allow(clippy::too_many_arguments)]
fn extract<'py>(
    py: Python<'py>,
    clip: &Bound<'py, PyAny>,
    method: String,
    metric: Option<String>,
    interp: Option<String>,
    count: Option<usize>,
    ratio: Option<f64>,
    tolerance: Option<&Bound<'py, PyAny>>,
    per_channel: bool,
    weight: f64,
    seed: u64,
    max_gap: Option<usize>,
    keep_tpose: bool,
    raw_angles: bool,
    units: Option<String>,
) -> PyResult<Extracted<'py>> {
    let asked = Asked {
        method,
        metric,
        interp,
        count,
        ratio,
        tolerance: tolerance.map(tolerance_text).transpose()?,
        per_channel,
        weight,
        seed,
        max_gap,
        keep_tpose,
        raw_angles,
        units,
    };
    let config = asked.config()?;
    let clip = clip_of(py, clip, &config.read)?;
    let (json, keys, errors) = run_interruptible(py, clip, config)?;
    Ok((json, keys.into_pyarray(py), errors.into_pyarray(py)))
}

/// The clip a `Clip` holds, or the one at a path (read as `load` reads it).
fn clip_of(py: Python<'_>, clip: &Bound<'_, PyAny>, read: &ReadOptions) -> PyResult<Arc<LibClip>> {
    if let Ok(c) = clip.cast::<Clip>() {
        return Ok(c.get().clip.clone());
    }
    let path: PathBuf = clip.extract().map_err(|_| bad("give a Clip or a path"))?;
    py.detach(|| gwo_keys::io::load_clip(&path, read))
        .map(Arc::new)
        .map_err(raise)
}

/// Keys as stored: a report's JSON text (a `Report`'s `to_json()`) or a
/// list of frames, checked against `clip` as the CLI checks a keys file.
fn stored_keys(keys: &Bound<'_, PyAny>, clip: &LibClip) -> PyResult<StoredKeys> {
    let text = if let Ok(text) = keys.extract::<String>() {
        text
    } else if let Ok(frames) = keys.extract::<Vec<usize>>() {
        serde_json::to_string(&frames).expect("frames serialise")
    } else {
        return Err(bad("keys are a report's JSON text or a list of frames"));
    };
    let here = Path::new("<keys>");
    let stored = StoredKeys::parse(text.as_bytes(), here, clip.motion.frames()).map_err(raise)?;
    stored.check(here, clip).map_err(raise)?;
    Ok(stored)
}

/// The clip rebuilt from stored keys, every frame (as `gwo-keys
/// reconstruct` writes it): straight lines, slerp or the cubic between keys.
#[pyfunction]
#[pyo3(signature = (clip, keys, *, interp = None, raw_angles = false))]
fn reconstruct(
    py: Python<'_>,
    clip: &Bound<'_, PyAny>,
    keys: &Bound<'_, PyAny>,
    interp: Option<String>,
    raw_angles: bool,
) -> PyResult<Clip> {
    let file = clip_of(py, clip, &ReadOptions::default())?;
    let units = Units::resolve(UnitChoice::Auto, &file.skeleton, file.unit);
    let angles = if raw_angles {
        std::borrow::Cow::Borrowed(file.as_ref())
    } else {
        gwo_keys::clip::euler::continuous_clip(&file)
    };
    let stored = stored_keys(keys, &angles)?;
    let interp = match interp {
        Some(i) => Interpolation::parse(&i)
            .ok_or_else(|| bad(format!("interp must be linear, slerp or cubic, got '{i}'")))?,
        None => stored.interp.unwrap_or(Interpolation::Linear),
    };
    let rebuilt = py.detach(|| {
        gwo_keys::cost::per_channel::rebuild_stored(
            &angles.motion,
            &angles.skeleton,
            &stored.keys,
            stored.channels.as_ref(),
            interp,
        )
    });
    Ok(Clip {
        clip: Arc::new(angles.with_motion(rebuilt)),
        units,
    })
}

/// Stored keys measured on a clip, as `gwo-keys score` does: its report's
/// JSON, and why it is over `max_rmse` or `max_error` (`None` when within).
#[pyfunction]
#[pyo3(signature = (clip, keys, *, max_rmse = None, max_error = None, interp = None, metric = None, weight = 0.3, units = None))]
#[allow(clippy::too_many_arguments)]
fn score(
    py: Python<'_>,
    clip: &Bound<'_, PyAny>,
    keys: &Bound<'_, PyAny>,
    max_rmse: Option<&Bound<'_, PyAny>>,
    max_error: Option<&Bound<'_, PyAny>>,
    interp: Option<String>,
    metric: Option<String>,
    weight: f64,
    units: Option<String>,
) -> PyResult<(String, Option<String>)> {
    let file = clip_of(py, clip, &ReadOptions::default())?;
    let stored = stored_keys(keys, &file)?;
    let made = stored.interp;
    let interp = match (interp.as_deref().map(Interpolation::parse), made) {
        (Some(None), _) => return Err(bad("interp must be linear, slerp or cubic")),
        (Some(Some(asked)), Some(m)) if asked != m => {
            return Err(bad(format!(
                "interp {}: the keys were made with {}, and score measures keys as they were made",
                asked.name(),
                m.name()
            )));
        }
        (Some(Some(asked)), _) => asked,
        (None, m) => m.unwrap_or(Interpolation::Linear),
    };
    let limit = |v: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<Option<Length>> {
        v.map(|v| Length::parse(&tolerance_text(v)?, name).map_err(raise))
            .transpose()
    };
    let limits = Thresholds {
        rmse: limit(max_rmse, "max_rmse")?,
        max_error: limit(max_error, "max_error")?,
    };
    let range = stored
        .range
        .map_or((None, None), |(a, b)| (Some(a), Some(b)));
    let how = gwo_keys::clip::prepare::Preparation {
        range,
        raw_angles: true,
        keep_tpose: false,
    };
    let span = gwo_keys::clip::prepare::Prepared::new(&file, &how)
        .map_err(raise)?
        .span;
    stored
        .check_span(Path::new("<keys>"), span.start.0, span.end.0)
        .map_err(raise)?;
    let mut config = ExtractConfig::new(MethodKind::Optimal);
    config.interp = interp;
    config.weight = weight;
    config.stable = true;
    config.units = unit_choice(units.as_deref())?;
    if let Some(m) = metric {
        config.metric = [Metric::Channels, Metric::Positions]
            .into_iter()
            .find(|x| x.name() == m)
            .ok_or_else(|| bad(format!("metric must be channels or positions, got '{m}'")))?;
    }
    let report = py
        .detach(|| gwo_keys::report::score::score(&file, &stored, &config))
        .map_err(raise)?;
    let resolved = Units::resolve(config.units, &file.skeleton, file.unit);
    let over = limits.broken(&report, &resolved);
    Ok((
        serde_json::to_string(&report).expect("reports serialise"),
        over,
    ))
}

/// What `extract_many` hands to Python for one clip: its path, and its
/// outcome or its failure.
type ManyItem = (String, Option<Outcome>, Option<(String, bool)>);

/// One clip of `extract_many`: its report (JSON, keys, per-frame error) or
/// its failure (message, and whether it is bad input).
type Item = Result<Outcome, (String, bool)>;

/// Extracts keys from many clips in parallel (`jobs` threads, every core
/// when `None`), in input order; `progress(done, total, path)` is called as
/// each finishes. A clip that fails is a failure value, not an exception;
/// Ctrl-C stops the run (clips not started are not started).
#[pyfunction]
#[pyo3(signature = (
    paths, *, jobs = None, progress = None, frame_errors = false, method = "gwo".to_string(), metric = None,
    interp = None, count = None, ratio = None, tolerance = None, per_channel = false,
    weight = 0.3, seed = 0, max_gap = None, keep_tpose = false, raw_angles = false, units = None
))]
#[allow(clippy::too_many_arguments)]
fn extract_many(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    jobs: Option<usize>,
    progress: Option<Py<PyAny>>,
    frame_errors: bool,
    method: String,
    metric: Option<String>,
    interp: Option<String>,
    count: Option<usize>,
    ratio: Option<f64>,
    tolerance: Option<&Bound<'_, PyAny>>,
    per_channel: bool,
    weight: f64,
    seed: u64,
    max_gap: Option<usize>,
    keep_tpose: bool,
    raw_angles: bool,
    units: Option<String>,
) -> PyResult<Vec<ManyItem>> {
    let asked = Asked {
        method,
        metric,
        interp,
        count,
        ratio,
        tolerance: tolerance.map(tolerance_text).transpose()?,
        per_channel,
        weight,
        seed,
        max_gap,
        keep_tpose,
        raw_angles,
        units,
    };
    let config = asked.config()?;
    let total = paths.len();
    let pool = Arc::new(rayon_pool(jobs.unwrap_or(0)).map_err(|e| bad(format!("jobs: {e}")))?);
    let cancel = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel::<(usize, Item)>();
    {
        let (paths, cancel, pool) = (paths.clone(), cancel.clone(), pool.clone());
        std::thread::spawn(move || {
            use rayon::prelude::*;
            pool.install(|| {
                paths
                    .par_iter()
                    .enumerate()
                    .for_each_with(tx, |tx, (i, path)| {
                        if cancel.load(Ordering::Relaxed) {
                            return;
                        }
                        let item = gwo_keys::io::load_clip(path, &config.read)
                            .and_then(|clip| run_with(&clip, &config, frame_errors))
                            .map_err(|e| (e.to_string(), e.is_bad_input()));
                        let _ = tx.send((i, item));
                    });
            });
        });
    }
    let mut results: Vec<Option<Item>> = (0..total).map(|_| None).collect();
    let mut done = 0;
    let rx = std::sync::Mutex::new(rx);
    while done < total {
        match py.detach(|| wait(&rx)) {
            Ok((i, item)) => {
                results[i] = Some(item);
                done += 1;
                if let Some(callback) = &progress
                    && let Err(e) =
                        callback.call1(py, (done, total, paths[i].display().to_string()))
                {
                    cancel.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    Ok(paths
        .iter()
        .zip(results)
        .map(|(p, r)| {
            let p = p.display().to_string();
            match r {
                Some(Ok(outcome)) => (p, Some(outcome), None),
                Some(Err(failure)) => (p, None, Some(failure)),
                None => (
                    p,
                    None,
                    Some(("the worker stopped before this clip".into(), false)),
                ),
            }
        })
        .collect())
}

fn rayon_pool(threads: usize) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build()
}

/// A tolerance given as a length (`"1cm"`) or a number (file units).
fn tolerance_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(text) = value.extract::<String>() {
        return Ok(text);
    }
    value
        .extract::<f64>()
        .map(|v| v.to_string())
        .map_err(|_| bad("tolerance is a length such as '1cm' or a number in file units"))
}

/// The clip of joint positions from any source: one root joint per point
/// with three position channels, so the joint-position metric measures the
/// points as given, lerped between keys (no skeleton needed). `parents`
/// only names the bones to draw; it does not change the metric.
fn points_clip(
    positions: &numpy::ndarray::ArrayView3<'_, f64>,
    parents: Option<&[Option<usize>]>,
    fps: f64,
    unit: Unit,
) -> PyResult<LibClip> {
    let (n, j, d) = positions.dim();
    if d != 3 {
        return Err(bad(format!(
            "positions must be [frames, joints, 3], got [{n}, {j}, {d}]"
        )));
    }
    if n == 0 || j == 0 {
        return Err(bad(format!(
            "positions must have frames and joints, got [{n}, {j}, 3]"
        )));
    }
    if !(fps.is_finite() && fps > 0.0) {
        return Err(bad(format!("fps must be a positive number, got {fps}")));
    }
    if let Some(p) = parents
        && p.len() != j
    {
        return Err(bad(format!(
            "parents has {} entries for {j} joints",
            p.len()
        )));
    }
    let values: Vec<f64> = positions.iter().copied().collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(bad(format!(
            "positions[{}, {}, {}] is {}, not a finite number",
            i / (3 * j),
            (i / 3) % j,
            i % 3,
            values[i]
        )));
    }
    let joints = (0..j)
        .map(|k| Joint {
            name: format!("point{k}"),
            parent: None,
            offset: [0.0; 3],
            channels: vec![Channel::Xposition, Channel::Yposition, Channel::Zposition],
            first_column: 3 * k,
            end_site: None,
            line: 0,
        })
        .collect();
    Ok(LibClip {
        path: PathBuf::from("<positions>"),
        skeleton: Skeleton { joints },
        motion: Motion::from_rows(n, 3 * j, values),
        frame_time: 1.0 / fps,
        header_frames: n as u64,
        warnings: Vec::new(),
        unit: Some(unit),
    })
}

/// Keys for a `[frames, joints, 3]` array of joint positions from any
/// source; returns what `extract` returns.
#[pyfunction]
#[pyo3(signature = (
    positions, *, fps, parents = None, units = "m".to_string(), method = "gwo".to_string(),
    interp = None, count = None, ratio = None, tolerance = None, weight = 0.3, seed = 0,
    max_gap = None
))]
#[allow(clippy::too_many_arguments)]
fn extract_positions<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray3<'py, f64>,
    fps: f64,
    parents: Option<Vec<Option<usize>>>,
    units: String,
    method: String,
    interp: Option<String>,
    count: Option<usize>,
    ratio: Option<f64>,
    tolerance: Option<&Bound<'py, PyAny>>,
    weight: f64,
    seed: u64,
    max_gap: Option<usize>,
) -> PyResult<Extracted<'py>> {
    let unit = unit_named(&units)?;
    let clip = points_clip(&positions.as_array(), parents.as_deref(), fps, unit)?;
    let asked = Asked {
        method,
        metric: Some("positions".into()),
        interp: interp.or(Some("linear".into())),
        count,
        ratio,
        tolerance: tolerance.map(tolerance_text).transpose()?,
        per_channel: false,
        weight,
        seed,
        max_gap,
        keep_tpose: true,
        raw_angles: true,
        units: Some(units),
    };
    let config = asked.config()?;
    let (json, keys, errors) = run_interruptible(py, Arc::new(clip), config)?;
    Ok((json, keys.into_pyarray(py), errors.into_pyarray(py)))
}

/// Every method on clips, as `gwo-keys compare --stable` runs them: the
/// comparison as JSON, as CSV rows and as the Markdown tables.
#[pyfunction]
#[pyo3(signature = (
    clips, *, methods = None, seeds = 3, weight = 0.3, metric = None, interp = None,
    keep_tpose = false, raw_angles = false, units = None
))]
#[allow(clippy::too_many_arguments)]
fn compare(
    py: Python<'_>,
    clips: Vec<Bound<'_, PyAny>>,
    methods: Option<Vec<String>>,
    seeds: u64,
    weight: f64,
    metric: Option<String>,
    interp: Option<String>,
    keep_tpose: bool,
    raw_angles: bool,
    units: Option<String>,
) -> PyResult<(String, String, String)> {
    use gwo_keys::study::{compare as study, table};
    let mut config = study::CompareConfig::new();
    if let Some(names) = methods {
        config.methods = names
            .iter()
            .map(|m| MethodKind::parse(m).map_err(|e| bad(format!("methods: {e}"))))
            .collect::<PyResult<_>>()?;
    }
    config.seeds = seeds;
    config.weight = weight;
    if let Some(m) = metric {
        config.metric = [Metric::Channels, Metric::Positions]
            .into_iter()
            .find(|x| x.name() == m)
            .ok_or_else(|| bad(format!("metric must be channels or positions, got '{m}'")))?;
    }
    if let Some(i) = interp {
        config.interp = Interpolation::parse(&i)
            .ok_or_else(|| bad(format!("interp must be linear, slerp or cubic, got '{i}'")))?;
    }
    config.prepare.keep_tpose = keep_tpose;
    config.prepare.raw_angles = raw_angles;
    config.units = unit_choice(units.as_deref())?;
    config.validate().map_err(raise)?;
    let loaded: Vec<Arc<LibClip>> = clips
        .iter()
        .map(|c| clip_of(py, c, &ReadOptions::default()))
        .collect::<PyResult<_>>()?;
    interruptible(py, Arc::new(AtomicBool::new(false)), move || {
        let owned: Vec<LibClip> = loaded.iter().map(|c| (**c).clone()).collect();
        let mut comparison = study::compare(&owned, &config)?;
        comparison.leave_out_timings();
        Ok::<_, gwo_keys::Error>((
            serde_json::to_string(&comparison).expect("comparisons serialise"),
            table::csv(&comparison),
            table::markdown_with(&comparison, false),
        ))
    })?
    .map_err(raise)
}

/// The crate version, as reports record it.
#[pyfunction]
fn version() -> &'static str {
    gwo_keys::VERSION
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Clip>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(extract, m)?)?;
    m.add_function(wrap_pyfunction!(extract_positions, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(score, m)?)?;
    m.add_function(wrap_pyfunction!(extract_many, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("BadInput", m.py().get_type::<BadInput>())?;
    Ok(())
}
