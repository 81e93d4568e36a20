//! What the selection stage of an extraction produced, before the report
//! writes it down: the keys with the method's statistics, per-channel keys,
//! and the optional exact figures (`--gap`, `--levels`).

use serde::{Deserialize, Serialize};

use crate::cost::per_channel::ChannelKeys;
use crate::method::{MethodKind, Selection};

/// Who chose the keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chooser {
    /// A selection method, on whole poses.
    Method(MethodKind),
    /// The per-channel selector (`--per-channel`).
    PerChannel,
    /// Nobody here: keys read from a file (`score`).
    Stored,
}

/// What selection produced, before it is written down.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Who chose the keys.
    pub chooser: Chooser,
    /// The keys (range indices) and the method's statistics and notes.
    pub selection: Selection,
    /// The exact optimum's fitness, with `--gap`.
    pub optimum: Option<f64>,
    /// The exact least error for every count, with `--levels`.
    pub levels: Option<Levels>,
    /// Wall time of building the search objective and selecting, ms.
    pub elapsed_ms: f64,
    /// With `--per-channel`: every group's keys (`selection.keys` is their union).
    pub channel_keys: Option<ChannelKeys>,
    /// With `--per-channel`, the channel metric, straight lines and a count: a
    /// lower bound on the least E of any key set of that many points.
    pub error_bound: Option<f64>,
}

/// The `--levels` table and its knee.
#[derive(Debug, Clone)]
pub struct Levels {
    /// One row per count, from the fewest allowed keys to MAX.
    pub rows: Vec<Level>,
    /// The suggested count (see [`crate::pipeline::levels::knee`]).
    pub knee: Option<usize>,
    /// What the user should know about the table.
    pub notes: Vec<String>,
}

/// One row of `--levels`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Level {
    /// Number of keys.
    pub count: usize,
    /// The least E with that many keys (exact).
    pub error: f64,
    /// f of eq. (9) for that count and error.
    pub fitness: f64,
    /// With the positions metric: that error as an RMS joint displacement, cm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rmse_cm: Option<f64>,
}
