//! What a model writes: the time-series datasets it declares ([`Channel`]) and the per-step
//! quantities the swim metrics need ([`StepRecord`]). Plain data that the recorders, the metrics
//! and the driver's `Model` trait share.

/// What a model stores per sample: one entry per time-series dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Path in the result file, e.g. `body/position`.
    pub path: &'static str,
    /// Units attribute, e.g. `m/s`.
    pub units: &'static str,
    /// Values per sample (1 for a scalar, n_cables for a per-cable quantity).
    pub width: usize,
    /// Stored as flags (0/1, `u8`) rather than `f64`.
    pub flag: bool,
    /// A field on a mesh: each sample is `[count, components]` (nodes or elements by
    /// components), stored as an `[n, count, components]` dataset; `None`: `[n]` or
    /// `[n, width]`.
    pub field: Option<[usize; 2]>,
    /// One sentence for the `description` attribute.
    pub description: &'static str,
}

impl Channel {
    /// A dataset of `width` f64 values per sample.
    pub fn new(
        path: &'static str,
        units: &'static str,
        width: usize,
        description: &'static str,
    ) -> Self {
        Channel {
            path,
            units,
            width,
            flag: false,
            field: None,
            description,
        }
    }

    /// A field of `components` values at each of `count` nodes or elements per sample.
    pub fn field(
        path: &'static str,
        units: &'static str,
        count: usize,
        components: usize,
        description: &'static str,
    ) -> Self {
        Channel {
            field: Some([count, components]),
            ..Channel::new(path, units, count * components, description)
        }
    }

    /// A dataset of `width` flags (u8, 0 or 1) per sample.
    pub fn flags(path: &'static str, width: usize, description: &'static str) -> Self {
        Channel {
            flag: true,
            ..Channel::new(path, "1", width, description)
        }
    }
}

/// The quantities the swim metrics need, per step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepRecord {
    /// Time at the end of the step, s.
    pub time: f64,
    /// Body position, m.
    pub position: f64,
    /// Body velocity, m/s.
    pub velocity: f64,
    /// Total thrust over the step, N.
    pub thrust: f64,
    /// Expelled volume (chamber volume below its rest value), m³.
    pub expelled_volume: f64,
    /// Volume flow out through the nozzle over the step, m³/s.
    pub nozzle_flow_rate: f64,
    /// Volume flow in through other paths (valve), m³/s.
    pub inflow_rate: f64,
}
