//! The binary Grey Wolf Optimizer of the paper, with switchable improvements.
//!
//! A wolf is a key set (sorted frames, first and last always keys). Each
//! iteration moves every wolf towards the three best key sets found so far
//! (alpha, beta, delta) with `a` falling linearly from 2 to 0 ([`update`]), then
//! scores the pack in parallel. Random numbers are drawn sequentially from one
//! seeded generator before scoring, so the result does not depend on the
//! thread count.
//!
//! The paper-faithful form is `--variant bgwo2|bgwo1 --init-density 0.5
//! --refine none`. The improvements, each a named switch recorded in the
//! report, are a sparse initial pack (`--init-density auto`) and a local
//! refinement of new alphas ([`refine`], `--refine alpha`) or of the final
//! one only (`--refine final`).

mod update;

use std::fmt;

use rayon::prelude::*;
use serde_json::{Map, Value, json};

use super::random::Uniforms;
use super::refine;
use super::{Problem, Selection, Selector, lock_in, search_params, trivial_keys};
use crate::error::{Error, Result};
use crate::objective::Objective;

/// Which binary form of the position update to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// Emary et al. 2016 bGWO1: per-leader sigmoid step, then stochastic crossover.
    Bgwo1,
    /// Emary et al. 2016 bGWO2: sigmoid of the averaged continuous position.
    Bgwo2,
}

impl Variant {
    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Bgwo1 => "bgwo1",
            Variant::Bgwo2 => "bgwo2",
        }
    }
}

/// Density of keys in the initial pack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitDensity {
    /// Every interior frame is a key with this probability (the paper: 0.5).
    Fixed(f64),
    /// Wolf w of K gets density 2^(-1 - 5w/(K-1)): from 1/2 down to 1/64, so
    /// the pack spans dense to sparse key sets.
    Auto,
}

impl InitDensity {
    pub(crate) fn for_wolf(self, wolf: usize, wolves: usize) -> f64 {
        match self {
            InitDensity::Fixed(d) => d,
            InitDensity::Auto => {
                let t = if wolves > 1 {
                    wolf as f64 / (wolves - 1) as f64
                } else {
                    0.0
                };
                0.5f64.powf(1.0 + 5.0 * t)
            }
        }
    }
}

impl fmt::Display for InitDensity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitDensity::Fixed(d) => write!(f, "{d}"),
            InitDensity::Auto => f.write_str("auto"),
        }
    }
}

/// When to apply the local refinement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refine {
    /// Never (the paper).
    None,
    /// Once, to the final alpha.
    Final,
    /// To every new alpha during the run (a memetic GWO), and the final one.
    Alpha,
}

impl Refine {
    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Refine::None => "none",
            Refine::Final => "final",
            Refine::Alpha => "alpha",
        }
    }
}

/// Settings of one GWO run.
#[derive(Debug, Clone, PartialEq)]
pub struct Gwo {
    /// Pack size K.
    pub wolves: usize,
    /// Iterations M.
    pub iterations: usize,
    /// The weight `l` the objective was built with (recorded in the report).
    pub weight: f64,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Position update.
    pub variant: Variant,
    /// Initial key density.
    pub init_density: InitDensity,
    /// When to refine alpha.
    pub refine: Refine,
    /// Segments per window of the final refinement (below 2: single-key moves only).
    pub refine_window: usize,
}

impl Default for Gwo {
    /// The tool's default: bGWO2 with a sparse initial pack, refined alphas
    /// and a final window refinement over 4 segments.
    fn default() -> Self {
        Gwo {
            wolves: 30,
            iterations: 100,
            weight: 0.3,
            seed: 0,
            variant: Variant::Bgwo2,
            init_density: InitDensity::Auto,
            refine: Refine::Alpha,
            refine_window: 4,
        }
    }
}

impl Gwo {
    /// The paper-faithful form: bGWO2, half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Gwo {
            init_density: InitDensity::Fixed(0.5),
            refine: Refine::None,
            refine_window: 0,
            ..Gwo::default()
        }
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        if self.wolves < 3 {
            return Err(Error::Config(format!(
                "--wolves must be at least 3 (alpha, beta and delta), got {}",
                self.wolves
            )));
        }
        if let InitDensity::Fixed(d) = self.init_density
            && !(d > 0.0 && d <= 1.0)
        {
            return Err(Error::Config(format!(
                "--init-density must be in (0, 1] or 'auto', got {d}"
            )));
        }
        Ok(())
    }

    /// Runs the optimizer, telling `observer` the alpha fitness after each iteration.
    pub fn run(&self, objective: &Objective, observer: &mut dyn FnMut(usize, f64)) -> Selection {
        if let Some(keys) = trivial_keys(objective.frames()) {
            return Selection::direct(keys);
        }
        let mut state = GwoState::new(self, objective);
        for t in 0..self.iterations {
            state.step(objective);
            observer(t, state.alpha_fitness());
        }
        state.finish(objective)
    }
}

impl Selector for Gwo {
    fn name(&self) -> &'static str {
        "gwo"
    }

    fn params(&self) -> Map<String, Value> {
        let mut params = Map::new();
        params.insert("variant".into(), json!(self.variant.name()));
        params.insert("wolves".into(), json!(self.wolves));
        params.insert("iterations".into(), json!(self.iterations));
        search_params(
            &mut params,
            self.seed,
            self.weight,
            self.init_density,
            self.refine,
            self.refine_window,
        );
        params
    }

    fn select(&self, problem: &Problem<'_>) -> Result<Selection> {
        self.validate()?;
        Ok(self.run(problem.objective, &mut |_, _| {}))
    }
}

/// One member of the pack: its key set, its own random stream, and scratch space.
#[derive(Clone)]
struct Wolf {
    keys: Vec<usize>,
    random: Uniforms,
    scratch: Vec<usize>,
    fitness: f64,
}

/// The pack between iterations: the optimizer's whole state.
#[derive(Clone)]
pub struct GwoState {
    config: Gwo,
    pack: Vec<Wolf>,
    leaders: Leaders,
    iteration: usize,
    evaluations: u64,
}

impl GwoState {
    /// Draws and scores the initial pack. The clip must have at least 3 frames.
    pub fn new(config: &Gwo, objective: &Objective) -> Self {
        let frames = objective.frames();
        assert!(frames >= 3, "GwoState needs at least 3 frames");
        let pack: Vec<Wolf> = (0..config.wolves)
            .map(|w| {
                let mut random = Uniforms::stream(config.seed, w as u64 + 1);
                let density = config.init_density.for_wolf(w, config.wolves);
                let keys = random.key_set(frames, density);
                Wolf {
                    keys,
                    random,
                    scratch: Vec::new(),
                    fitness: f64::INFINITY,
                }
            })
            .collect();
        let mut state = GwoState {
            config: config.clone(),
            pack,
            leaders: Leaders::default(),
            iteration: 0,
            evaluations: 0,
        };
        state.pack.par_iter_mut().for_each(|wolf| {
            lock_in(objective, &mut wolf.keys);
            wolf.fitness = objective.fitness(&wolf.keys);
        });
        state.offer_pack();
        if config.refine == Refine::Alpha {
            state.refine_alpha(objective, 0);
        }
        state
    }

    /// One iteration: every wolf moves towards the leaders (drawing from its
    /// own stream) and is scored, in parallel; then the leaders are updated in
    /// pack order and a new alpha is refined.
    pub fn step(&mut self, objective: &Objective) {
        let m = self.config.iterations;
        // a falls linearly from 2 (first iteration) to 0 (last).
        let a = if m > 1 {
            2.0 * (1.0 - (self.iteration.min(m - 1)) as f64 / (m - 1) as f64)
        } else {
            0.0
        };
        let [alpha, beta, delta] = self.leaders.keys();
        let lead = [&alpha[..], &beta[..], &delta[..]];
        let variant = self.config.variant;
        let frames = objective.frames();
        self.pack.par_iter_mut().for_each(|wolf| {
            update::step(
                variant,
                &wolf.keys,
                lead,
                a,
                frames,
                &mut wolf.random,
                &mut wolf.scratch,
            );
            std::mem::swap(&mut wolf.keys, &mut wolf.scratch);
            lock_in(objective, &mut wolf.keys);
            wolf.fitness = objective.fitness(&wolf.keys);
        });
        let before = self.leaders.alpha_fitness();
        self.offer_pack();
        if self.config.refine == Refine::Alpha && self.leaders.alpha_fitness() < before {
            self.refine_alpha(objective, 0);
        }
        self.iteration += 1;
    }

    /// Fitness of the best key set found so far.
    pub fn alpha_fitness(&self) -> f64 {
        self.leaders.alpha_fitness()
    }

    /// Applies the final refinement and returns alpha.
    pub fn finish(mut self, objective: &Objective) -> Selection {
        if self.config.refine != Refine::None {
            let window = self.config.refine_window;
            self.refine_alpha(objective, window);
        }
        Selection {
            keys: self.leaders.alpha().to_vec(),
            evaluations: self.evaluations,
            iterations: self.iteration as u64,
            notes: Vec::new(),
        }
    }

    /// Offers every wolf to the leaders, in pack order (so ties resolve the same way always).
    fn offer_pack(&mut self) {
        self.evaluations += self.pack.len() as u64;
        for wolf in &self.pack {
            self.leaders.offer(&wolf.keys, wolf.fitness);
        }
    }

    /// Offers alpha's refinement (windows of `window` segments) as a leader.
    fn refine_alpha(&mut self, objective: &Objective, window: usize) {
        let keys = refine::polish(objective, self.leaders.alpha(), window);
        let f = objective.fitness(&keys);
        self.leaders.offer(&keys, f);
    }
}

/// The three best distinct key sets seen so far, best first.
#[derive(Debug, Default, Clone)]
struct Leaders {
    best: Vec<(f64, Vec<usize>)>,
}

impl Leaders {
    fn offer(&mut self, keys: &[usize], fitness: f64) {
        if self.best.iter().any(|(_, k)| k == keys) {
            return;
        }
        if self.best.len() == 3 && fitness >= self.best[2].0 {
            return;
        }
        let at = self.best.partition_point(|(f, _)| *f <= fitness);
        self.best.insert(at, (fitness, keys.to_vec()));
        self.best.truncate(3);
    }

    fn alpha(&self) -> &[usize] {
        &self.best[0].1
    }

    fn alpha_fitness(&self) -> f64 {
        self.best[0].0
    }

    /// Alpha, beta, delta (repeating the last when fewer than three are known).
    fn keys(&self) -> [Vec<usize>; 3] {
        let get = |i: usize| self.best[i.min(self.best.len() - 1)].1.clone();
        [get(0), get(1), get(2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::Motion;

    fn wavy(frames: usize) -> Motion {
        let values = (0..frames * 3)
            .map(|k| {
                let (n, c) = ((k / 3) as f64, (k % 3) as f64);
                (n * 0.11 * (c + 1.0)).sin() * 10.0 + n * 0.05
            })
            .collect();
        Motion::from_rows(frames, 3, values)
    }

    #[test]
    fn alpha_fitness_never_rises() {
        let obj = Objective::new(&wavy(120), 0.3);
        for refine in [Refine::None, Refine::Alpha] {
            let gwo = Gwo {
                iterations: 40,
                refine,
                ..Gwo::default()
            };
            let mut history = Vec::new();
            let sel = gwo.run(&obj, &mut |_, f| history.push(f));
            assert_eq!(history.len(), 40);
            assert!(history.windows(2).all(|w| w[1] <= w[0]));
            // The final refinement may only improve on the last alpha.
            let last = *history.last().unwrap();
            match refine {
                Refine::None => assert_eq!(last, obj.fitness(&sel.keys)),
                _ => assert!(obj.fitness(&sel.keys) <= last),
            }
            assert_eq!(sel.evaluations, 30 * 41);
        }
    }

    #[test]
    fn leaders_stay_sorted_and_distinct() {
        let mut l = Leaders::default();
        l.offer(&[0, 9], 0.5);
        l.offer(&[0, 9], 0.5);
        l.offer(&[0, 3, 9], 0.2);
        l.offer(&[0, 4, 9], 0.9);
        l.offer(&[0, 5, 9], 0.1);
        let f: Vec<f64> = l.best.iter().map(|b| b.0).collect();
        assert_eq!(f, vec![0.1, 0.2, 0.5]);
    }

    #[test]
    fn too_few_wolves_is_a_config_error() {
        let gwo = Gwo {
            wolves: 2,
            ..Gwo::default()
        };
        assert_eq!(
            gwo.validate().unwrap_err().to_string(),
            "--wolves must be at least 3 (alpha, beta and delta), got 2"
        );
    }
}
