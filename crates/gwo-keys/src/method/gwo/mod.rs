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
//! refinement of new alphas (`--refine alpha`, driven by [`super::search::drive`]) or of the final
//! one only (`--refine final`).

mod update;

use rayon::prelude::*;
use serde_json::{Map, Value, json};

use super::search::{SearchSettings, Step, drive};
use super::{Problem, Selection, Selector, lock_in, trivial_keys};
use crate::cost::objective::Objective;
use crate::error::Result;
use crate::random::Uniforms;

/// Which binary form of the position update to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// Emary et al. 2016 bGWO1: per-leader sigmoid step, then stochastic crossover.
    Bgwo1,
    /// Emary et al. 2016 bGWO2: sigmoid of the averaged continuous position.
    #[default]
    Bgwo2,
}

impl Variant {
    /// Every variant, in the order `--help` lists them.
    pub const ALL: [Variant; 2] = [Variant::Bgwo2, Variant::Bgwo1];

    /// Name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Bgwo1 => "bgwo1",
            Variant::Bgwo2 => "bgwo2",
        }
    }
}

/// Settings of one GWO run.
#[derive(Debug, Clone, PartialEq)]
pub struct Gwo {
    /// Pack size K (`population`), iterations M, seed, start and refinement.
    pub search: SearchSettings,
    /// Position update.
    pub variant: Variant,
}

impl Default for Gwo {
    /// The tool's default: bGWO2 with a sparse initial pack, refined alphas
    /// and a final window refinement over 4 segments.
    fn default() -> Self {
        Gwo {
            search: SearchSettings::default(),
            variant: Variant::Bgwo2,
        }
    }
}

impl Gwo {
    /// The paper-faithful form: bGWO2, half the frames keyed at start, no refinement.
    pub fn paper() -> Self {
        Gwo {
            search: SearchSettings::paper(),
            variant: Variant::Bgwo2,
        }
    }

    /// This method with its shared settings changed by `change`.
    pub fn with_search(mut self, change: impl FnOnce(&mut SearchSettings)) -> Self {
        change(&mut self.search);
        self
    }

    /// Checks ranges; messages name the flag.
    pub fn validate(&self) -> Result<()> {
        self.search.validate(3, "alpha, beta and delta")
    }

    /// Runs the optimizer, telling `observer` the alpha fitness after each iteration.
    pub fn run(&self, objective: &Objective, observer: &mut dyn FnMut(usize, f64)) -> Selection {
        if let Some(keys) = trivial_keys(objective.frames()) {
            return Selection::direct(keys);
        }
        let mut state = GwoState::new(self, objective);
        drive(&mut state, &self.search, objective, observer)
    }
}

impl Selector for Gwo {
    fn name(&self) -> &'static str {
        "gwo"
    }

    fn params(&self) -> Map<String, Value> {
        let mut params = Map::new();
        params.insert("variant".into(), json!(self.variant.name()));
        self.search.record(&mut params, "wolves", "iterations");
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
        let size = config.search.population;
        let pack: Vec<Wolf> = (0..size)
            .map(|w| {
                let mut random = Uniforms::stream(config.search.seed, w as u64 + 1);
                let density = config.search.init_density.for_member(w, size);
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
        state
    }
}

impl Step for GwoState {
    /// One iteration: every wolf moves towards the leaders (drawing from its
    /// own stream) and is scored, in parallel; then the leaders are updated in
    /// pack order.
    fn step(&mut self, objective: &Objective) {
        let m = self.config.search.iterations;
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
        self.offer_pack();
        self.iteration += 1;
    }

    fn best(&self) -> (f64, &[usize]) {
        (self.leaders.alpha_fitness(), self.leaders.alpha())
    }

    /// A refined key set becomes a leader if it ranks among the three best.
    fn offer(&mut self, keys: Vec<usize>, fitness: f64) {
        self.leaders.offer(&keys, fitness);
    }

    fn evaluations(&self) -> u64 {
        self.evaluations
    }
}

impl GwoState {
    /// Offers every wolf to the leaders, in pack order (so ties resolve the same way always).
    fn offer_pack(&mut self) {
        self.evaluations += self.pack.len() as u64;
        for wolf in &self.pack {
            self.leaders.offer(&wolf.keys, wolf.fitness);
        }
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
    use crate::clip::motion::Motion;
    use crate::method::search::Refine;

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
                search: SearchSettings {
                    iterations: 40,
                    refine,
                    ..SearchSettings::default()
                },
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
            search: SearchSettings {
                population: 2,
                ..SearchSettings::default()
            },
            ..Gwo::default()
        };
        assert_eq!(
            gwo.validate().unwrap_err().to_string(),
            "--wolves must be at least 3 (alpha, beta and delta), got 2"
        );
    }
}
