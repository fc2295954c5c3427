//! Where a run's results go: the [`Recorder`] trait, implemented by the HDF5 result file
//! (`Hdf5Recorder`, feature `hdf5`) and by [`MemoryRecorder`], which keeps everything in
//! `Vec<f64>`s so that a Rust caller can run a case and read its series without a file.
//!
//! A run calls `begin` once with its channels (and, for the wall, the reference outline), then
//! `append` per sample and `append_snapshot` per outline, `write_dataset` for results that are
//! not time series, and `finish` once with the outcome and the summary.

use super::channels::Channel;
use super::summary::{Status, Summary};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A result could not be recorded.
#[derive(Debug, thiserror::Error)]
#[error("result file {}: {what}: {source}", path.display())]
pub struct OutputError {
    /// The file (empty for an in-memory recorder).
    pub path: PathBuf,
    /// What was being done.
    pub what: String,
    /// The storage library's error.
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

/// A sink for one run's results.
pub trait Recorder {
    /// Starts the run: one time series per channel; with `reference_outline`, wall snapshots of
    /// that many nodes follow.
    fn begin(
        &mut self,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
    ) -> Result<(), OutputError>;

    /// Starts a run whose wall is a surface mesh instead of an outline (the shell): as
    /// [`Recorder::begin`] without outline snapshots, and the mesh's reference nodes and
    /// connectivity stored at once, so that even a run killed early keeps them.
    fn begin_surface(
        &mut self,
        channels: &[Channel],
        mesh: &SurfaceMesh,
    ) -> Result<(), OutputError>;

    /// Appends a sample at `time`: `values` holds the channels' values in order.
    fn append(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError>;

    /// Appends a wall outline snapshot (as many nodes as the reference outline).
    fn append_snapshot(&mut self, time: f64, nodes: &[[f64; 2]]) -> Result<(), OutputError>;

    /// Stores a whole dataset at once (not a time series): `values` row-major with `shape`.
    fn write_dataset(
        &mut self,
        path: &str,
        units: &str,
        description: &str,
        values: &[f64],
        shape: &[usize],
    ) -> Result<(), OutputError>;

    /// Ends the run with its status, message and summary.
    fn finish(
        &mut self,
        status: Status,
        message: &str,
        summary: &Summary,
    ) -> Result<(), OutputError>;

    /// Makes everything appended so far durable (before a checkpoint refers to it).
    fn flush(&mut self) -> Result<(), OutputError> {
        Ok(())
    }

    /// Starts a resumed run instead of [`Recorder::begin`]: the earlier run's first `rows`
    /// samples and `snapshot_rows` wall snapshots are kept (what its checkpoint refers to),
    /// anything it recorded after them is dropped, and appends continue from there.
    fn resume(
        &mut self,
        _channels: &[Channel],
        _reference_outline: Option<&[[f64; 2]]>,
        _rows: usize,
        _snapshot_rows: usize,
    ) -> Result<(), OutputError> {
        Err(OutputError {
            path: PathBuf::new(),
            what: "resume".into(),
            source: "this recorder cannot continue an earlier run".into(),
        })
    }
}

/// The reference mesh of a surface wall (the shell), as stored under `group`.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMesh {
    /// Group of the result file holding the mesh and its fields, e.g. `shell`.
    pub group: &'static str,
    /// Reference (undeformed) node coordinates, m.
    pub nodes: Vec<[f64; 3]>,
    /// Quadrilaterals (node indices from 0, counter-clockwise seen from outside).
    pub quads: Vec<[usize; 4]>,
    /// Channels (paths) that ParaView should show as the deformed geometry (`[n, nodes, 3]`
    /// positions), as node vectors and as element scalars, for the XDMF sidecar.
    pub geometry: &'static str,
    pub node_fields: Vec<&'static str>,
    pub element_fields: Vec<&'static str>,
    /// The series whose value labels each sample in ParaView's time (e.g. the contraction).
    pub time_label: &'static str,
}

/// One time series in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct MemorySeries {
    /// The channel it records (path, units, width, description).
    pub channel: Channel,
    /// Values, row-major: `width` per sample (flags as 0.0 / 1.0).
    pub values: Vec<f64>,
}

/// A dataset that is not a time series.
#[derive(Debug, Clone, PartialEq)]
pub struct MemoryDataset {
    /// Units.
    pub units: String,
    /// One sentence.
    pub description: String,
    /// Values, row-major.
    pub values: Vec<f64>,
    /// Shape.
    pub shape: Vec<usize>,
}

/// Everything a run recorded, in memory.
#[derive(Debug, Clone, Default)]
pub struct MemoryRecorder {
    /// Sample times, s.
    pub time: Vec<f64>,
    /// One series per channel, in the model's order.
    pub series: Vec<MemorySeries>,
    /// Undeformed wall outline, if the run stores snapshots.
    pub reference_outline: Option<Vec<[f64; 2]>>,
    /// The surface mesh of a shell run.
    pub surface: Option<SurfaceMesh>,
    /// Wall snapshots: (time, outline).
    pub snapshots: Vec<(f64, Vec<[f64; 2]>)>,
    /// Datasets that are not time series, by path.
    pub datasets: BTreeMap<String, MemoryDataset>,
    /// How the run ended (`None` until finished).
    pub status: Option<Status>,
    /// The summary (`None` until finished).
    pub summary: Option<Summary>,
}

impl MemoryRecorder {
    /// An empty recorder.
    pub fn new() -> Self {
        MemoryRecorder::default()
    }

    /// The series stored under `path` (e.g. `body/velocity`).
    pub fn series(&self, path: &str) -> Option<&MemorySeries> {
        self.series.iter().find(|s| s.channel.path == path)
    }

    /// The values of a scalar series (width 1).
    pub fn scalar(&self, path: &str) -> Option<&[f64]> {
        self.series(path)
            .filter(|s| s.channel.width == 1)
            .map(|s| &s.values[..])
    }
}

impl Recorder for MemoryRecorder {
    fn begin(
        &mut self,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
    ) -> Result<(), OutputError> {
        self.series = channels
            .iter()
            .map(|c| MemorySeries {
                channel: c.clone(),
                values: Vec::new(),
            })
            .collect();
        self.reference_outline = reference_outline.map(<[_]>::to_vec);
        Ok(())
    }

    fn begin_surface(
        &mut self,
        channels: &[Channel],
        mesh: &SurfaceMesh,
    ) -> Result<(), OutputError> {
        self.begin(channels, None)?;
        self.surface = Some(mesh.clone());
        Ok(())
    }

    fn append(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        let expected: usize = self.series.iter().map(|s| s.channel.width).sum();
        assert_eq!(values.len(), expected, "a sample must fill every channel");
        self.time.push(time);
        let mut offset = 0;
        for s in &mut self.series {
            let w = s.channel.width;
            let row = &values[offset..offset + w];
            if s.channel.flag {
                // As the result file stores them: 0 or 1.
                s.values
                    .extend(row.iter().map(|&v| f64::from(u8::from(v != 0.0))));
            } else {
                s.values.extend_from_slice(row);
            }
            offset += w;
        }
        Ok(())
    }

    fn append_snapshot(&mut self, time: f64, nodes: &[[f64; 2]]) -> Result<(), OutputError> {
        let n = self
            .reference_outline
            .as_ref()
            .expect("snapshots need a reference outline at creation")
            .len();
        assert_eq!(nodes.len(), n, "a snapshot must have every node");
        self.snapshots.push((time, nodes.to_vec()));
        Ok(())
    }

    fn write_dataset(
        &mut self,
        path: &str,
        units: &str,
        description: &str,
        values: &[f64],
        shape: &[usize],
    ) -> Result<(), OutputError> {
        assert_eq!(
            values.len(),
            shape.iter().product::<usize>(),
            "dataset {path}: values must fill the shape"
        );
        self.datasets.insert(
            path.to_string(),
            MemoryDataset {
                units: units.into(),
                description: description.into(),
                values: values.to_vec(),
                shape: shape.to_vec(),
            },
        );
        Ok(())
    }

    fn finish(
        &mut self,
        status: Status,
        _message: &str,
        summary: &Summary,
    ) -> Result<(), OutputError> {
        self.status = Some(status);
        self.summary = Some(summary.clone());
        Ok(())
    }

    /// Continues the run this recorder holds (the same recorder, as a test does in memory).
    fn resume(
        &mut self,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
        rows: usize,
        snapshot_rows: usize,
    ) -> Result<(), OutputError> {
        let same = self.series.len() == channels.len()
            && self
                .series
                .iter()
                .zip(channels)
                .all(|(s, c)| s.channel == *c)
            && self.reference_outline.as_deref() == reference_outline;
        if !same || self.time.len() < rows || self.snapshots.len() < snapshot_rows {
            return Err(OutputError {
                path: PathBuf::new(),
                what: "resume".into(),
                source: format!(
                    "the recorder holds another run or fewer rows ({} samples, {} snapshots) \
                     than the checkpoint ({rows}, {snapshot_rows})",
                    self.time.len(),
                    self.snapshots.len()
                )
                .into(),
            });
        }
        self.time.truncate(rows);
        for s in &mut self.series {
            s.values.truncate(rows * s.channel.width);
        }
        self.snapshots.truncate(snapshot_rows);
        self.status = None;
        self.summary = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_recorder_splits_samples_into_channels_and_stores_flags_as_zero_or_one() {
        let mut r = MemoryRecorder::new();
        let channels = [
            Channel::new("body/position", "m", 1, "x"),
            Channel::new("cables/tension", "N", 2, "T"),
            Channel::flags("cables/taut", 2, "taut"),
        ];
        r.begin(&channels, None).unwrap();
        r.append(0.0, &[0.0, 1.0, 2.0, 1.0, 0.0]).unwrap();
        r.append(0.5, &[0.1, 3.0, 4.0, 0.0, 7.0]).unwrap();
        assert_eq!(r.time, vec![0.0, 0.5]);
        assert_eq!(r.scalar("body/position").unwrap(), &[0.0, 0.1]);
        assert_eq!(
            r.series("cables/tension").unwrap().values,
            [1.0, 2.0, 3.0, 4.0]
        );
        assert_eq!(
            r.series("cables/taut").unwrap().values,
            [1.0, 0.0, 0.0, 1.0]
        );
        assert!(r.scalar("cables/tension").is_none(), "not a scalar");
    }
}
