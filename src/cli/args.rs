//! Arguments several subcommands share, and how the library's enums become
//! command-line choices (named by the library, described here).

use std::path::PathBuf;

use clap::Args;
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};

use gwo_keys::Result;
use gwo_keys::clip::prepare::Preparation;
use gwo_keys::clip::units::{Unit, UnitChoice};
use gwo_keys::export::plot::View;
use gwo_keys::method::ga::{Crossover, Operators};
use gwo_keys::method::gwo::Variant;
use gwo_keys::method::pso::Coefficients;
use gwo_keys::method::search::{InitDensity, Refine, SearchSettings};
use gwo_keys::method::{MethodKind, MethodSettings};
use gwo_keys::vocabulary::Interpolation;
use gwo_keys::vocabulary::Metric;

/// A library enum offered as a command-line choice.
pub(crate) trait Choice: Copy + Send + Sync + 'static {
    /// Every value, in the order `--help` lists them.
    fn all() -> &'static [Self];
    /// The value on the command line.
    fn name(self) -> &'static str;
    /// One line for `--help`.
    fn help(self) -> &'static str;
}

/// A clap parser accepting the names of `T`'s values.
pub(crate) fn choice<T: Choice>() -> impl TypedValueParser<Value = T> {
    let values = T::all()
        .iter()
        .map(|v| PossibleValue::new(v.name()).help(v.help()));
    PossibleValuesParser::new(values).map(|name: String| {
        *T::all()
            .iter()
            .find(|v| v.name() == name)
            .expect("clap only passes listed names")
    })
}

impl Choice for MethodKind {
    fn all() -> &'static [Self] {
        &MethodKind::ALL
    }
    fn name(self) -> &'static str {
        MethodKind::name(self)
    }
    fn help(self) -> &'static str {
        self.summary()
    }
}

impl Choice for Metric {
    fn all() -> &'static [Self] {
        &[Metric::Channels, Metric::Positions]
    }
    fn name(self) -> &'static str {
        Metric::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Metric::Channels => "Squared channel-space interpolation error (the paper's E)",
            Metric::Positions => "Squared joint-position error, world space, file units",
        }
    }
}

impl Choice for Interpolation {
    fn all() -> &'static [Self] {
        &[
            Interpolation::Linear,
            Interpolation::Slerp,
            Interpolation::Cubic,
        ]
    }
    fn name(self) -> &'static str {
        Interpolation::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Interpolation::Linear => "Every channel linearly (the paper)",
            Interpolation::Slerp => {
                "Positions linearly, joint rotations by quaternion slerp on the shorter arc"
            }
            Interpolation::Cubic => {
                "Every channel by a Catmull-Rom cubic through the keys (slopes from the neighbouring keys), keys polished for it"
            }
        }
    }
}

impl Choice for UnitChoice {
    fn all() -> &'static [Self] {
        const ALL: [UnitChoice; 6] = [
            UnitChoice::Auto,
            UnitChoice::Fixed(Unit::Metre),
            UnitChoice::Fixed(Unit::Centimetre),
            UnitChoice::Fixed(Unit::Millimetre),
            UnitChoice::Fixed(Unit::Inch),
            UnitChoice::Fixed(Unit::Cmu),
        ];
        &ALL
    }
    fn name(self) -> &'static str {
        match self {
            UnitChoice::Auto => "auto",
            UnitChoice::Fixed(u) => u.name(),
        }
    }
    fn help(self) -> &'static str {
        match self {
            UnitChoice::Auto => "The unit that makes the skeleton's standing height a person's",
            UnitChoice::Fixed(Unit::Metre) => "Metres",
            UnitChoice::Fixed(Unit::Centimetre) => "Centimetres",
            UnitChoice::Fixed(Unit::Millimetre) => "Millimetres",
            UnitChoice::Fixed(Unit::Inch) => "Inches",
            UnitChoice::Fixed(Unit::Cmu) => "The CMU ASF unit, 1/0.45 inch (about 5.64 cm)",
        }
    }
}

/// Help headings, in the order `extract --help` shows them: what decides
/// the count first, then how keys are chosen, the clip, what is written,
/// and the batch flags last.
pub(crate) mod heading {
    pub(crate) const TARGET: &str = "Target: how many keys";
    pub(crate) const METHOD: &str = "Method";
    pub(crate) const CLIP: &str = "Clip: frames, angles, units and format";
    pub(crate) const OUTPUT: &str = "Output";
    pub(crate) const BATCH: &str = "Many clips";
    pub(crate) const KNOBS: &str = "Optimizer knobs (GWO, PSO, GA, QPSO)";
}

/// How a clip is prepared and how its error is measured: the flags
/// `extract`, `score` and `compare` share, with one set of defaults.
#[derive(Debug, Args)]
pub(crate) struct ClipArgs {
    /// Error to measure and minimise: joint positions after forward kinematics, or channel
    /// space (the paper's E) [default: positions].
    #[arg(long, value_parser = choice::<Metric>(), help_heading = heading::METHOD)]
    metric: Option<Metric>,

    /// How frames between keys are rebuilt: for the position figures, and for --metric positions
    /// [default: linear; score: the keys file's own].
    #[arg(long, value_parser = choice::<Interpolation>(), help_heading = heading::METHOD)]
    pub(crate) interp: Option<Interpolation>,

    /// The paper's form: its channel error E on the Euler angles as the file writes them
    /// (--metric channels --raw-angles). The T-pose lead-in stays left out: the paper's frame
    /// counts are those without it; add --keep-tpose for it.
    #[arg(long, conflicts_with_all = ["metric", "raw_angles"], help_heading = heading::METHOD)]
    paper: bool,

    /// The file's unit of length, for the figures in centimetres and lengths such as 1cm.
    #[arg(long, value_parser = choice::<UnitChoice>(), default_value = "auto", help_heading = heading::CLIP)]
    pub(crate) units: UnitChoice,

    /// Keep the file's Euler angles as written. By default each joint's angles are made
    /// continuous along time (no 179 to -179 wraps, no gimbal flips), every pose unchanged.
    #[arg(long, conflicts_with = "unwrap", help_heading = heading::CLIP)]
    raw_angles: bool,

    /// Keep a T-pose lead-in frame 0 (all rotations zero, a sharp jump into frame 1), which is
    /// left out by default.
    #[arg(long, conflicts_with = "skip_tpose", help_heading = heading::CLIP)]
    keep_tpose: bool,

    /// Accepted for scripts written before continuous angles became the default; does nothing.
    #[arg(long, hide = true)]
    unwrap: bool,

    /// Accepted for scripts written before T-pose lead-ins were left out by default; does nothing.
    #[arg(long, hide = true)]
    skip_tpose: bool,
}

impl ClipArgs {
    /// The metric asked for: channels with `--paper`, else joint positions
    /// unless `--metric` says otherwise (every command's default).
    pub(crate) fn metric(&self) -> Metric {
        if self.paper {
            Metric::Channels
        } else {
            self.metric.unwrap_or(Metric::Positions)
        }
    }

    /// The interpolation asked for, or linear.
    pub(crate) fn interp(&self) -> Interpolation {
        self.interp.unwrap_or(Interpolation::Linear)
    }

    /// The preparation these flags ask for, over `range`.
    pub(crate) fn preparation(&self, range: (Option<usize>, Option<usize>)) -> Preparation {
        Preparation {
            range,
            keep_tpose: self.keep_tpose,
            raw_angles: self.raw_angles || self.paper,
        }
    }
}

impl Choice for View {
    fn all() -> &'static [Self] {
        &[View::Auto, View::Side, View::Front, View::Top]
    }
    fn name(self) -> &'static str {
        match self {
            View::Auto => "auto",
            View::Side => "side",
            View::Front => "front",
            View::Top => "top",
        }
    }
    fn help(self) -> &'static str {
        match self {
            View::Auto => "The side, front or top plane, whichever holds the most joint motion",
            View::Side => "Looking along X (Z right, Y up)",
            View::Front => "Looking along Z (X right, Y up)",
            View::Top => "Looking down Y (X right, Z up)",
        }
    }
}

impl Choice for Variant {
    fn all() -> &'static [Self] {
        &Variant::ALL
    }
    fn name(self) -> &'static str {
        Variant::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Variant::Bgwo2 => "Sigmoid of the averaged position (Emary et al. bGWO2)",
            Variant::Bgwo1 => {
                "Per-leader sigmoid step, then stochastic crossover (Emary et al. bGWO1)"
            }
        }
    }
}

impl Choice for Refine {
    fn all() -> &'static [Self] {
        &Refine::ALL
    }
    fn name(self) -> &'static str {
        Refine::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Refine::Alpha => "Refine every new best during the run, and the final one",
            Refine::Final => "Refine only the final best",
            Refine::None => "No refinement (the paper)",
        }
    }
}

impl Choice for Crossover {
    fn all() -> &'static [Self] {
        &Crossover::ALL
    }
    fn name(self) -> &'static str {
        Crossover::name(self)
    }
    fn help(self) -> &'static str {
        match self {
            Crossover::Uniform => "Each differing key from either parent with probability 1/2",
            Crossover::OnePoint => "One random cut",
        }
    }
}

/// Knobs of the optimizers (GWO, and PSO/GA where they apply).
#[derive(Debug, Args)]
pub(crate) struct SearchArgs {
    /// GWO/PSO/GA: pack, swarm or population size.
    #[arg(long, default_value_t = 30, value_name = "K", help_heading = heading::KNOBS)]
    wolves: usize,

    /// GWO/PSO/GA: iterations or generations M (GWO: a falls linearly from 2 to 0 over them).
    #[arg(long, default_value_t = 100, value_name = "M", help_heading = heading::KNOBS)]
    iterations: usize,

    /// GWO/PSO/GA: seed of the ChaCha8 random generator.
    #[arg(long, default_value_t = 0, help_heading = heading::KNOBS)]
    seed: u64,

    /// GWO: binary form of the position update.
    #[arg(long, value_parser = choice::<Variant>(), default_value = "bgwo2", help_heading = heading::KNOBS)]
    variant: Variant,

    /// GWO/PSO/GA: key density of the initial population, in (0, 1], or 'auto' (wolves spread from 1/2 to 1/64).
    #[arg(
        long,
        default_value = "auto",
        value_name = "D|auto",
        allow_negative_numbers = true
    , help_heading = heading::KNOBS)]
    init_density: String,

    /// GWO/PSO/GA: local refinement of the best key set.
    #[arg(long, value_parser = choice::<Refine>(), default_value = "alpha", help_heading = heading::KNOBS)]
    refine: Refine,

    /// GWO/PSO/GA: segments per window of the final exact re-solve of the best (0 or 1: single-key moves only).
    #[arg(long, default_value_t = 4, value_name = "W", help_heading = heading::KNOBS)]
    refine_window: usize,

    /// PSO: inertia w.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    inertia: f64,

    /// PSO: cognitive coefficient c1.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    c1: f64,

    /// PSO: social coefficient c2.
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    c2: f64,

    /// PSO: velocity clamp vmax.
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    vmax: f64,

    /// GA: crossover operator.
    #[arg(long, value_parser = choice::<Crossover>(), default_value = "uniform", help_heading = heading::KNOBS)]
    crossover: Crossover,

    /// GA: probability that a child is a crossover rather than a copy.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    crossover_rate: f64,

    /// GA: per-frame bit-flip probability [default: 1/N].
    #[arg(long, allow_negative_numbers = true, help_heading = heading::KNOBS)]
    mutation_rate: Option<f64>,

    /// GA: tournament size.
    #[arg(long, default_value_t = 2, help_heading = heading::KNOBS)]
    tournament: usize,

    /// GA: individuals copied unchanged into the next generation.
    #[arg(long, default_value_t = 2, help_heading = heading::KNOBS)]
    elitism: usize,
}

impl SearchArgs {
    /// The methods' settings these flags give (`plain`: the optimizers as
    /// published, keeping size, iterations, seed and variant).
    pub(crate) fn settings(&self, plain: bool) -> Result<MethodSettings> {
        let mut search = SearchSettings {
            population: self.wolves,
            iterations: self.iterations,
            seed: self.seed,
            init_density: InitDensity::parse(&self.init_density)?,
            refine: self.refine,
            refine_window: self.refine_window,
        };
        if plain {
            search = SearchSettings {
                population: search.population,
                iterations: search.iterations,
                seed: search.seed,
                ..SearchSettings::paper()
            };
        }
        Ok(MethodSettings {
            search,
            variant: self.variant,
            pso: Coefficients {
                inertia: self.inertia,
                c1: self.c1,
                c2: self.c2,
                vmax: self.vmax,
            },
            ga: Operators {
                crossover: self.crossover,
                crossover_rate: self.crossover_rate,
                mutation_rate: self.mutation_rate,
                tournament: self.tournament,
                elitism: self.elitism,
            },
            // QPSO's schedule has no flags: Sun et al.'s 1.0 to 0.5.
            qpso: gwo_keys::method::qpso::Contraction::default(),
        })
    }
}

/// How the input clip is read: the flags every command that takes a clip shares.
#[derive(Debug, Args, Default)]
pub(crate) struct ReadArgs {
    /// The input's format, where its bytes and name do not tell (standard input, `-`):
    /// bvh, amc, glb or gltf. Files are recognised by their content.
    #[arg(long, value_name = "FORMAT", value_parser = gwo_keys::io::format::Format::NAMES, help_heading = heading::CLIP)]
    format: Option<String>,

    #[command(flatten)]
    files: FileReadArgs,
}

/// How clip files are read (`compare`, whose `--format` is its output's,
/// takes these alone: it reads named files, whose bytes tell their format).
#[derive(Debug, Args, Default)]
pub(crate) struct FileReadArgs {
    /// The ASF skeleton of an AMC motion, when it is not the AMC's namesake or its subject's
    /// NN.asf beside it.
    #[arg(long, value_name = "ASF", help_heading = heading::CLIP)]
    skeleton: Option<PathBuf>,

    /// Frames per second: of a motion that does not store its rate (AMC) [default: 120, the
    /// CMU rate], or to sample a glTF animation at [default: its own key spacing when even,
    /// else 30].
    #[arg(long, value_name = "FPS", help_heading = heading::CLIP)]
    fps: Option<f64>,

    /// The glTF animation to read, by name or index [default: the first; `info` lists them].
    #[arg(long, value_name = "NAME|INDEX", help_heading = heading::CLIP)]
    animation: Option<String>,
}

impl ReadArgs {
    /// `inputs` and the `--skeleton` file, for the check that no output is an input.
    pub(crate) fn with_skeleton<'a>(
        &'a self,
        inputs: &[(&'a str, &'a std::path::Path)],
    ) -> Vec<(&'a str, &'a std::path::Path)> {
        let mut all = inputs.to_vec();
        if let Some(asf) = &self.files.skeleton {
            all.push(("--skeleton", asf.as_path()));
        }
        all
    }

    /// The reading options these flags ask for.
    pub(crate) fn options(&self) -> gwo_keys::Result<gwo_keys::io::ReadOptions> {
        Ok(gwo_keys::io::ReadOptions {
            format: self
                .format
                .as_deref()
                .and_then(gwo_keys::io::format::Format::parse),
            ..self.files.options()?
        })
    }
}

impl FileReadArgs {
    /// The reading options these flags ask for (the format told by each file).
    pub(crate) fn options(&self) -> gwo_keys::Result<gwo_keys::io::ReadOptions> {
        if let Some(fps) = self.fps
            && !(fps.is_finite() && fps > 0.0 && fps <= 100_000.0)
        {
            return Err(gwo_keys::Error::Config(format!(
                "--fps must be a positive rate up to 100000, got {fps}"
            )));
        }
        Ok(gwo_keys::io::ReadOptions {
            format: None,
            skeleton: self.skeleton.clone(),
            fps: self.fps,
            animation: self.animation.clone(),
        })
    }
}
