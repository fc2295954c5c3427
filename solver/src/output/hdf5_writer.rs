//! The HDF5 result file (layout in docs/case-format.md, "Result file").
//!
//! Time series go into chunked, extensible datasets that grow as samples arrive; samples are
//! buffered and written, and the file flushed, at the first sample and then with the first
//! sample after each [`FLUSH_EVERY`] of wall time, so a run that is killed (even by `kill -9`)
//! keeps everything up to its last flush: about a second of computation is lost. The root `status`
//! attribute says `running` until the writer is finished with `completed`, `failed` or
//! `interrupted`; a killed run's file keeps `running`.
//!
//! Readers can watch a running result: once the datasets exist the file is switched to HDF5
//! single-writer/multiple-reader mode (SWMR, file format of HDF5 1.10), so
//! `h5py.File(path, "r", libver="latest", swmr=True)` opens it while the run writes it (call
//! `dataset.refresh()` to see new rows), and after a `kill -9` too. Within a flush every
//! series is extended before `/time`, so the first `len(/time)` rows of every series are always
//! complete. SWMR forbids new objects and attributes while it is on, so the summary, the final
//! status and any whole dataset ([`ResultWriter::write_dataset`]) are written when the run
//! ends, after the file has been closed and reopened normally.
//!
//! A run writes `result.h5.partial` and renames it when it ends: to `result.h5` when it
//! completed (replacing an earlier result), to `result.failed.h5` when it failed or was
//! interrupted, so that a failing run never replaces a good result.

use super::channels::Channel;
use super::recorder::{OutputError, Recorder, SurfaceMesh};
use super::summary::{Status, Summary};
use super::xdmf::{leaf, level_path, surface_xdmf, FieldRef};
use super::{RunMeta, FAILED_RESULT_FILE, RESULT_FILE};
use hdf5::types::VarLenUnicode;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const PARTIAL_RESULT_FILE: &str = "result.h5.partial";
/// An earlier result being continued (`resume`) is moved here while its rows are copied.
const RESUME_SOURCE_FILE: &str = "result.h5.resume-source";
/// Longest wall time between flushes of a running result.
pub const FLUSH_EVERY: Duration = Duration::from_secs(1);

/// Opens a result file for reading, also one left by a run that was killed while it wrote in
/// SWMR mode (its superblock still marks a writer, which only SWMR readers accept).
pub fn open_result(path: &Path) -> hdf5::Result<hdf5::File> {
    hdf5::File::open(path)
        .or_else(|e| hdf5::File::open_as(path, hdf5::file::OpenMode::ReadSWMR).map_err(|_| e))
}

struct Series {
    dataset: hdf5::Dataset,
    width: usize,
    flag: bool,
    field: Option<[usize; 2]>,
    pending: Vec<f64>,
}

/// A run's surface mesh and what its XDMF sidecar needs: the fields' shapes and every
/// sample's time label, kept as the samples arrive.
struct Surface {
    mesh: SurfaceMesh,
    fields: Vec<FieldRef>,
    /// Offset of the label series in a sample.
    label_offset: usize,
    labels: Vec<f64>,
}

struct Snapshots {
    times: hdf5::Dataset,
    nodes: hdf5::Dataset,
    n_nodes: usize,
    pending_times: Vec<f64>,
    pending_nodes: Vec<f64>,
    rows: usize,
}

/// Writes one run's result file incrementally.
pub struct ResultWriter {
    file: hdf5::File,
    dir: PathBuf,
    partial: PathBuf,
    time: hdf5::Dataset,
    pending_time: Vec<f64>,
    series: Vec<Series>,
    rows: usize,
    snapshots: Option<Snapshots>,
    last_flush: Instant,
    flush_every: Duration,
    /// Whole datasets, written when the run ends (SWMR allows no new objects before).
    pending_datasets: Vec<PendingDataset>,
    /// The surface wall of a shell run (`None` for the others).
    surface: Option<Surface>,
}

/// A dataset that is not a time series, kept until the run ends.
struct PendingDataset {
    path: String,
    units: String,
    description: String,
    values: Vec<f64>,
    shape: Vec<usize>,
}

const CHUNK_ROWS: usize = 1024;

impl ResultWriter {
    /// Creates `dir/result.h5.partial` with the metadata, the case and empty time series for
    /// `channels`; with `reference_outline`, also the `/wall` group for outline snapshots.
    pub fn create(
        dir: &Path,
        meta: &RunMeta,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
    ) -> Result<Self, OutputError> {
        Self::create_with(dir, meta, channels, reference_outline, None)
    }

    /// As [`ResultWriter::create`] for a run with a surface wall: the mesh's reference nodes
    /// and connectivity are written at once under its group, and the run's end writes the
    /// XDMF sidecar (module `xdmf`) next to the result.
    pub fn create_surface(
        dir: &Path,
        meta: &RunMeta,
        channels: &[Channel],
        mesh: &SurfaceMesh,
    ) -> Result<Self, OutputError> {
        Self::create_with(dir, meta, channels, None, Some(mesh))
    }

    fn create_with(
        dir: &Path,
        meta: &RunMeta,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
        surface_mesh: Option<&SurfaceMesh>,
    ) -> Result<Self, OutputError> {
        let partial = dir.join(PARTIAL_RESULT_FILE);
        let err = |what: &str| {
            let partial = partial.clone();
            let what = what.to_string();
            move |source: hdf5::Error| OutputError {
                path: partial,
                what,
                source: source.into(),
            }
        };
        let file = hdf5::File::with_options()
            .with_fapl(|p| p.libver_latest())
            .create(&partial)
            .map_err(err("create"))?;
        for (name, value) in [
            ("softjet_version", meta.softjet_version.as_str()),
            ("git_commit", meta.git_commit.as_str()),
            ("created_utc", &utc_now()),
            ("case_name", meta.case_name.as_str()),
            ("model", meta.model.as_str()),
            ("analysis", meta.analysis.as_str()),
            ("status", Status::Running.as_str()),
            ("message", ""),
        ] {
            set_str_attr(&file, name, value).map_err(err("write root attributes"))?;
        }
        let case = file.create_group("case").map_err(err("create /case"))?;
        set_str_attr(&case, "toml", &meta.case_toml).map_err(err("write /case"))?;
        set_str_attr(&case, "resolved_toml", &meta.resolved_toml).map_err(err("write /case"))?;
        set_str_attr(&case, "overrides", &meta.overrides.join("\n")).map_err(err("write /case"))?;

        let time = new_series(&file, "time", 1, false).map_err(err("create /time"))?;
        set_str_attr(&time, "units", "s").map_err(err("write /time"))?;
        set_str_attr(&time, "description", "simulated time of each sample")
            .map_err(err("write /time"))?;
        let mut series = Vec::with_capacity(channels.len());
        for c in channels {
            let (group, name) = c.path.rsplit_once('/').unwrap_or(("", c.path));
            let g = if group.is_empty() {
                file.group("/")
            } else {
                file.group(group).or_else(|_| file.create_group(group))
            }
            .map_err(err(&format!("create group {group}")))?;
            let dataset = match c.field {
                None => new_series(&g, name, c.width, c.flag),
                Some(dims) => new_field_series(&g, name, dims),
            }
            .map_err(err(&format!("create {}", c.path)))?;
            set_str_attr(&dataset, "units", c.units).map_err(err(c.path))?;
            set_str_attr(&dataset, "description", c.description).map_err(err(c.path))?;
            series.push(Series {
                dataset,
                width: c.width,
                flag: c.flag,
                field: c.field,
                pending: Vec::new(),
            });
        }
        let surface = match surface_mesh {
            None => None,
            Some(mesh) => {
                create_surface(&file, mesh).map_err(err("create the surface mesh"))?;
                let mut label_offset = None;
                let mut offset = 0;
                let mut fields = Vec::new();
                for c in channels {
                    if c.path == mesh.time_label {
                        label_offset = Some(offset);
                    }
                    if let Some([count, components]) = c.field {
                        fields.push(FieldRef {
                            path: c.path.to_string(),
                            count,
                            components,
                        });
                    }
                    offset += c.width;
                }
                Some(Surface {
                    mesh: mesh.clone(),
                    fields,
                    label_offset: label_offset
                        .expect("the surface's time label is one of the run's channels"),
                    labels: Vec::new(),
                })
            }
        };
        let snapshots = match reference_outline {
            None => None,
            Some(nodes) => Some(create_wall(&file, nodes).map_err(err("create /wall"))?),
        };
        file.flush().map_err(err("flush"))?;
        // Every object exists: readers may watch from now on.
        file.start_swmr().map_err(err("start SWMR mode"))?;
        Ok(ResultWriter {
            file,
            dir: dir.to_path_buf(),
            partial,
            time,
            pending_time: Vec::new(),
            series,
            rows: 0,
            snapshots,
            last_flush: Instant::now(),
            flush_every: FLUSH_EVERY,
            pending_datasets: Vec::new(),
            surface,
        })
    }

    /// Creates the result file of a resumed run in `dir`: as [`ResultWriter::create`], then
    /// the earlier result's (`result.h5.partial` of a killed run, else `result.failed.h5`)
    /// first `rows` samples and `snapshot_rows` wall snapshots copied over exactly.
    pub fn resume(
        dir: &Path,
        meta: &RunMeta,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
        rows: usize,
        snapshot_rows: usize,
    ) -> Result<Self, OutputError> {
        let source = dir.join(RESUME_SOURCE_FILE);
        // A resume that was itself killed while copying left its source here.
        if !source.exists() {
            let earlier = [PARTIAL_RESULT_FILE, FAILED_RESULT_FILE]
                .map(|f| dir.join(f))
                .into_iter()
                .find(|p| p.exists())
                .ok_or_else(|| OutputError {
                    path: dir.join(PARTIAL_RESULT_FILE),
                    what: "resume".into(),
                    source: format!(
                        "no earlier result to continue in {} (neither {PARTIAL_RESULT_FILE} \
                         nor {FAILED_RESULT_FILE})",
                        dir.display()
                    )
                    .into(),
                })?;
            std::fs::rename(&earlier, &source).map_err(|e| OutputError {
                path: earlier.clone(),
                what: format!("move to {}", source.display()),
                source: e.into(),
            })?;
        }
        let fail = |what: &str| {
            let (path, what) = (source.clone(), what.to_string());
            move |e: hdf5::Error| OutputError {
                path,
                what,
                source: e.into(),
            }
        };
        let old = open_result(&source).map_err(fail("open"))?;
        let mut writer = ResultWriter::create(dir, meta, channels, reference_outline)?;
        let read_rows =
            |path: &str, n: usize, width: usize, flag: bool| -> hdf5::Result<Vec<f64>> {
                let ds = old.dataset(path)?;
                let have = ds.shape().first().copied().unwrap_or(0);
                if have < n {
                    return Err(
                        format!("{path} holds {have} rows, the checkpoint counts {n}").into(),
                    );
                }
                let all: Vec<f64> = if flag {
                    ds.read_raw::<u8>()?.into_iter().map(f64::from).collect()
                } else {
                    ds.read_raw::<f64>()?
                };
                Ok(all[..n * width].to_vec())
            };
        writer.pending_time = read_rows("time", rows, 1, false).map_err(fail("read /time"))?;
        for s in &mut writer.series {
            let path = s.dataset.name();
            s.pending = read_rows(&path, rows, s.width, s.flag).map_err(fail(&path))?;
        }
        if let Some(s) = &mut writer.snapshots {
            s.pending_times = read_rows("wall/snapshot_time", snapshot_rows, 1, false)
                .map_err(fail("read /wall/snapshot_time"))?;
            s.pending_nodes = read_rows("wall/nodes", snapshot_rows, 2 * s.n_nodes, false)
                .map_err(fail("read /wall/nodes"))?;
        }
        drop(old);
        writer.flush()?;
        std::fs::remove_file(&source).map_err(|e| OutputError {
            path: source.clone(),
            what: "remove".into(),
            source: e.into(),
        })?;
        Ok(writer)
    }

    fn err(&self, what: &str) -> impl FnOnce(hdf5::Error) -> OutputError {
        let path = self.partial.clone();
        let what = what.to_string();
        move |source: hdf5::Error| OutputError {
            path,
            what,
            source: source.into(),
        }
    }

    /// Appends a sample: `values` holds the channels' values in order.
    pub fn append(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        let expected: usize = self.series.iter().map(|s| s.width).sum();
        assert_eq!(values.len(), expected, "a sample must fill every channel");
        self.pending_time.push(time);
        if let Some(s) = &mut self.surface {
            s.labels.push(values[s.label_offset]);
        }
        let mut offset = 0;
        for s in &mut self.series {
            s.pending
                .extend_from_slice(&values[offset..offset + s.width]);
            offset += s.width;
        }
        // The first sample at once (a run killed in its first second keeps it), then on the
        // wall-clock schedule.
        if self.rows == 0 || self.last_flush.elapsed() >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    /// Appends a wall outline snapshot (as many nodes as the reference outline).
    pub fn append_snapshot(&mut self, time: f64, nodes: &[[f64; 2]]) -> Result<(), OutputError> {
        let s = self
            .snapshots
            .as_mut()
            .expect("snapshots need a reference outline at creation");
        assert_eq!(nodes.len(), s.n_nodes, "a snapshot must have every node");
        s.pending_times.push(time);
        s.pending_nodes.extend(nodes.iter().flatten());
        Ok(())
    }

    /// Writes a whole dataset at once (results that are not time series, e.g. a static
    /// sweep): `values` in row-major order with `shape`.
    pub fn write_dataset(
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
        self.pending_datasets.push(PendingDataset {
            path: path.to_string(),
            units: units.to_string(),
            description: description.to_string(),
            values: values.to_vec(),
            shape: shape.to_vec(),
        });
        Ok(())
    }

    /// Writes what is buffered and flushes the file.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        let k = self.pending_time.len();
        if k > 0 {
            let (r0, r1) = (self.rows, self.rows + k);
            // Every series before /time: a reader that trusts len(/time) never sees a row that
            // is not there yet.
            for s in &mut self.series {
                let path = s.dataset.name();
                let wrap = |what: &str| {
                    let p = self.partial.clone();
                    let what = format!("{what} {path}");
                    move |source: hdf5::Error| OutputError {
                        path: p,
                        what,
                        source: source.into(),
                    }
                };
                if let Some([count, components]) = s.field {
                    s.dataset
                        .resize((r1, count, components))
                        .map_err(wrap("resize"))?;
                    let view = ndarray::ArrayView3::from_shape((k, count, components), &s.pending)
                        .expect("whole field rows");
                    s.dataset
                        .write_slice(view, (r0..r1, .., ..))
                        .map_err(wrap("write"))?;
                } else {
                    if s.width == 1 {
                        s.dataset.resize(r1).map_err(wrap("resize"))?;
                    } else {
                        s.dataset.resize((r1, s.width)).map_err(wrap("resize"))?;
                    }
                    write_rows(&s.dataset, &s.pending, r0, k, s.width, s.flag)
                        .map_err(wrap("write"))?;
                }
                s.pending.clear();
            }
            self.time.resize(r1).map_err(self.err("resize /time"))?;
            self.time
                .write_slice(&self.pending_time[..], r0..r1)
                .map_err(self.err("write /time"))?;
            self.rows = r1;
            self.pending_time.clear();
        }
        if let Some(s) = &mut self.snapshots {
            let m = s.pending_times.len();
            if m > 0 {
                let (r0, r1) = (s.rows, s.rows + m);
                let partial = self.partial.clone();
                let wrap = move |source: hdf5::Error| OutputError {
                    path: partial,
                    what: "write /wall snapshots".into(),
                    source: source.into(),
                };
                s.times.resize(r1).map_err(wrap)?;
                let partial = self.partial.clone();
                let wrap = move |source: hdf5::Error| OutputError {
                    path: partial,
                    what: "write /wall snapshots".into(),
                    source: source.into(),
                };
                (|| -> hdf5::Result<()> {
                    s.times.write_slice(&s.pending_times[..], r0..r1)?;
                    s.nodes.resize((r1, s.n_nodes, 2))?;
                    let view = ndarray::ArrayView3::from_shape((m, s.n_nodes, 2), &s.pending_nodes)
                        .expect("snapshot buffer holds whole snapshots");
                    s.nodes.write_slice(view, (r0..r1, .., ..))
                })()
                .map_err(wrap)?;
                s.rows = r1;
                s.pending_times.clear();
                s.pending_nodes.clear();
            }
        }
        self.file.flush().map_err(self.err("flush"))?;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Writes the rest, the summary attributes and the final status, closes the file and gives
    /// it its final name; returns that path.
    pub fn finish(
        mut self,
        status: Status,
        message: &str,
        summary: &serde_json::Value,
    ) -> Result<PathBuf, OutputError> {
        self.flush()?;
        let ResultWriter {
            file,
            dir,
            partial,
            time,
            series,
            snapshots,
            pending_datasets,
            surface,
            ..
        } = self;
        let err = |what: &str| {
            let (path, what) = (partial.clone(), what.to_string());
            move |source: hdf5::Error| OutputError {
                path,
                what,
                source: source.into(),
            }
        };
        // Out of SWMR mode: every handle closed, the file reopened normally, so that objects
        // and attributes may be added.
        drop((time, series, snapshots));
        file.close().map_err(err("close"))?;
        let file = hdf5::File::open_rw(&partial).map_err(err("reopen"))?;
        for d in &pending_datasets {
            write_whole_dataset(&file, d).map_err(err(&format!("write {}", d.path)))?;
        }
        if let Some(surface) = &surface {
            split_levels(&file, surface).map_err(err("write the per-level copies"))?;
        }
        let group = file
            .create_group("summary")
            .map_err(err("create /summary"))?;
        if let Some(map) = summary.as_object() {
            for (key, value) in map {
                write_json_attr(&group, key, value).map_err(err(&format!("summary {key}")))?;
            }
        }
        if let Some(stages) = summary.get("timings_s").and_then(|t| t.as_object()) {
            let group = file
                .create_group("timings")
                .map_err(err("create /timings"))?;
            set_str_attr(&group, "units", "s").map_err(err("write /timings"))?;
            for (stage, seconds) in stages {
                write_json_attr(&group, stage, seconds)
                    .map_err(err(&format!("timings {stage}")))?;
            }
        }
        set_str_attr(&file, "status", status.as_str()).map_err(err("write status"))?;
        set_str_attr(&file, "message", message).map_err(err("write message"))?;
        file.flush().map_err(err("flush"))?;
        drop(group);
        file.close().map_err(err("close"))?;
        let target = match status {
            Status::Completed => dir.join(RESULT_FILE),
            _ => dir.join(FAILED_RESULT_FILE),
        };
        let renamed = std::fs::rename(&partial, &target);
        if let Err(e) = renamed {
            return Err(OutputError {
                path: partial,
                what: format!("rename to {}", target.display()),
                source: e.into(),
            });
        }
        if let Some(surface) = &surface {
            let name = target
                .file_name()
                .and_then(|n| n.to_str())
                .expect("the result's own name");
            let sidecar = target.with_extension("xdmf");
            let text = surface_xdmf(name, &surface.mesh, &surface.fields, &surface.labels);
            std::fs::write(&sidecar, text).map_err(|e| OutputError {
                path: sidecar.clone(),
                what: "write the XDMF sidecar".into(),
                source: e.into(),
            })?;
        }
        if status == Status::Completed {
            // A stale failure from an earlier attempt no longer describes this folder.
            let _ = std::fs::remove_file(dir.join(FAILED_RESULT_FILE));
            let _ = std::fs::remove_file(dir.join(FAILED_RESULT_FILE).with_extension("xdmf"));
        }
        Ok(target)
    }
}

/// Writes a whole dataset (not a time series) at `path`, row-major `values` with `shape`.
fn write_whole_dataset(file: &hdf5::File, d: &PendingDataset) -> hdf5::Result<()> {
    let (path, shape, values) = (d.path.as_str(), &d.shape[..], &d.values[..]);
    let (group, name) = path.rsplit_once('/').unwrap_or(("", path));
    let g = if group.is_empty() {
        file.group("/")?
    } else {
        file.group(group).or_else(|_| file.create_group(group))?
    };
    let view = ndarray::ArrayViewD::from_shape(shape, values)
        .map_err(|e| hdf5::Error::from(e.to_string()))?;
    let ds = g.new_dataset_builder().with_data(view).create(name)?;
    set_str_attr(&ds, "units", &d.units)?;
    set_str_attr(&ds, "description", &d.description)
}

fn new_series(
    group: &hdf5::Group,
    name: &str,
    width: usize,
    flag: bool,
) -> hdf5::Result<hdf5::Dataset> {
    let builder = group.new_dataset_builder();
    match (width, flag) {
        (1, false) => builder
            .empty::<f64>()
            .chunk(CHUNK_ROWS)
            .shape(0..)
            .create(name),
        (1, true) => builder
            .empty::<u8>()
            .chunk(CHUNK_ROWS)
            .shape(0..)
            .create(name),
        (w, false) => builder
            .empty::<f64>()
            .chunk((CHUNK_ROWS, w))
            .shape((0.., w))
            .create(name),
        (w, true) => builder
            .empty::<u8>()
            .chunk((CHUNK_ROWS, w))
            .shape((0.., w))
            .create(name),
    }
}

fn write_rows(
    ds: &hdf5::Dataset,
    values: &[f64],
    r0: usize,
    k: usize,
    width: usize,
    flag: bool,
) -> hdf5::Result<()> {
    let r1 = r0 + k;
    if flag {
        let bytes: Vec<u8> = values.iter().map(|&v| u8::from(v != 0.0)).collect();
        if width == 1 {
            ds.write_slice(&bytes[..], r0..r1)
        } else {
            let view = ndarray::ArrayView2::from_shape((k, width), &bytes[..]).expect("whole rows");
            ds.write_slice(view, (r0..r1, ..))
        }
    } else if width == 1 {
        ds.write_slice(values, r0..r1)
    } else {
        let view = ndarray::ArrayView2::from_shape((k, width), values).expect("whole rows");
        ds.write_slice(view, (r0..r1, ..))
    }
}

/// Copies sample `k` of every stacked field of `surface` into its own dataset
/// ([`level_path`]), with the units and description, for the XDMF sidecar.
fn split_levels(file: &hdf5::File, surface: &Surface) -> hdf5::Result<()> {
    for f in &surface.fields {
        let ds = file.dataset(&f.path)?;
        let values: Vec<f64> = ds.read_raw()?;
        let (units, description) = (
            ds.attr("units")?.read_scalar::<VarLenUnicode>()?,
            ds.attr("description")?.read_scalar::<VarLenUnicode>()?,
        );
        let per = f.count * f.components;
        for (k, level) in values.chunks_exact(per).enumerate() {
            let path = level_path(surface.mesh.group, k, leaf(&f.path));
            let (group, name) = path.rsplit_once('/').expect("a level path has groups");
            let g = file.group(group).or_else(|_| file.create_group(group))?;
            let out = if f.components == 1 {
                g.new_dataset_builder().with_data(level).create(name)?
            } else {
                let view = ndarray::ArrayView2::from_shape((f.count, f.components), level)
                    .expect("whole rows");
                g.new_dataset_builder().with_data(view).create(name)?
            };
            set_str_attr(&out, "units", units.as_str())?;
            set_str_attr(&out, "description", description.as_str())?;
        }
    }
    Ok(())
}

/// An `[0.., count, components]` dataset of f64, one sample a chunk.
fn new_field_series(
    group: &hdf5::Group,
    name: &str,
    dims: [usize; 2],
) -> hdf5::Result<hdf5::Dataset> {
    group
        .new_dataset_builder()
        .empty::<f64>()
        .chunk((1, dims[0], dims[1]))
        .shape((0.., dims[0], dims[1]))
        .create(name)
}

/// The surface mesh's group: `reference_nodes` `[N, 3]` (m) and `connectivity` `[E, 4]`
/// (int32, node indices from 0).
fn create_surface(file: &hdf5::File, mesh: &SurfaceMesh) -> hdf5::Result<()> {
    let group = file
        .group(mesh.group)
        .or_else(|_| file.create_group(mesh.group))?;
    let n = mesh.nodes.len();
    let flat: Vec<f64> = mesh.nodes.iter().flatten().copied().collect();
    let view = ndarray::ArrayView2::from_shape((n, 3), &flat[..]).expect("n x 3 nodes");
    let nodes = group
        .new_dataset_builder()
        .with_data(view)
        .create("reference_nodes")?;
    set_str_attr(&nodes, "units", "m")?;
    set_str_attr(
        &nodes,
        "description",
        "undeformed mid-surface nodes (x, y, z); x along the axis towards the nose",
    )?;
    let e = mesh.quads.len();
    let flat: Vec<i32> = mesh
        .quads
        .iter()
        .flatten()
        .map(|&i| i32::try_from(i).expect("node indices fit in int32"))
        .collect();
    let view = ndarray::ArrayView2::from_shape((e, 4), &flat[..]).expect("e x 4 quads");
    let quads = group
        .new_dataset_builder()
        .with_data(view)
        .create("connectivity")?;
    set_str_attr(&quads, "units", "1")?;
    set_str_attr(
        &quads,
        "description",
        "4-node quadrilaterals, node indices from 0 into reference_nodes, counter-clockwise \
         seen from outside",
    )
}

fn create_wall(file: &hdf5::File, reference: &[[f64; 2]]) -> hdf5::Result<Snapshots> {
    let wall = file.create_group("wall")?;
    let n = reference.len();
    let flat: Vec<f64> = reference.iter().flatten().copied().collect();
    let view = ndarray::ArrayView2::from_shape((n, 2), &flat[..]).expect("n x 2 nodes");
    let reference_nodes = wall
        .new_dataset_builder()
        .with_data(view)
        .create("reference_nodes")?;
    set_str_attr(&reference_nodes, "units", "m")?;
    set_str_attr(
        &reference_nodes,
        "description",
        "undeformed wall outline in the cross-section (y, z), closed implicitly",
    )?;
    let times = wall
        .new_dataset_builder()
        .empty::<f64>()
        .chunk(256)
        .shape(0..)
        .create("snapshot_time")?;
    set_str_attr(&times, "units", "s")?;
    set_str_attr(&times, "description", "time of each wall snapshot")?;
    let nodes = wall
        .new_dataset_builder()
        .empty::<f64>()
        .chunk((16, n, 2))
        .shape((0.., n, 2))
        .create("nodes")?;
    set_str_attr(&nodes, "units", "m")?;
    set_str_attr(
        &nodes,
        "description",
        "deformed wall outline (y, z) at each snapshot time",
    )?;
    Ok(Snapshots {
        times,
        nodes,
        n_nodes: n,
        pending_times: Vec::new(),
        pending_nodes: Vec::new(),
        rows: 0,
    })
}

/// Sets (or replaces) a scalar UTF-8 string attribute.
pub(crate) fn set_str_attr(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    let v: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}").as_str()))?;
    // Asked by name instead of by a failing open, whose HDF5 error stack cost 0.1 ms per
    // attribute of a fresh file (a fifth of the damped-ring case's output time).
    if loc.attr_names()?.iter().any(|n| n == name) {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&v)
}

fn write_json_attr(loc: &hdf5::Location, key: &str, value: &serde_json::Value) -> hdf5::Result<()> {
    use serde_json::Value;
    match value {
        Value::Null => loc
            .new_attr::<f64>()
            .shape(())
            .create(key)?
            .write_scalar(&f64::NAN),
        Value::Bool(b) => loc
            .new_attr::<u8>()
            .shape(())
            .create(key)?
            .write_scalar(&u8::from(*b)),
        Value::Number(n) => {
            if let Some(i) = n.as_u64() {
                loc.new_attr::<u64>()
                    .shape(())
                    .create(key)?
                    .write_scalar(&i)
            } else {
                let x = n.as_f64().unwrap_or(f64::NAN);
                loc.new_attr::<f64>()
                    .shape(())
                    .create(key)?
                    .write_scalar(&x)
            }
        }
        Value::String(s) => set_str_attr(loc, key, s),
        // A list of strings (the overrides) as one string, one item a line.
        Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_string) => {
            let lines: Vec<&str> = items.iter().filter_map(Value::as_str).collect();
            set_str_attr(loc, key, &lines.join("\n"))
        }
        Value::Array(items) => {
            let xs: Vec<f64> = items
                .iter()
                .map(|v| v.as_f64().unwrap_or(f64::NAN))
                .collect();
            loc.new_attr::<f64>()
                .shape(xs.len())
                .create(key)?
                .write_raw(&xs)
        }
        Value::Object(_) => set_str_attr(loc, key, &value.to_string()),
    }
}

/// Now as ISO 8601 UTC, e.g. `2026-12-12T19:42:00Z`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The result file as a [`Recorder`]: `begin` creates `dir/result.h5.partial`, `finish` gives
/// it its final name (see [`ResultWriter`]).
pub struct Hdf5Recorder {
    dir: PathBuf,
    meta: RunMeta,
    writer: Option<ResultWriter>,
    result_path: Option<PathBuf>,
}

impl Hdf5Recorder {
    /// A recorder that will write into `dir` (which must exist) with `meta`.
    pub fn new(dir: &Path, meta: RunMeta) -> Self {
        Hdf5Recorder {
            dir: dir.to_path_buf(),
            meta,
            writer: None,
            result_path: None,
        }
    }

    /// Where the finished result file is (`None` before `finish`).
    pub fn result_path(&self) -> Option<&Path> {
        self.result_path.as_deref()
    }

    fn writer(&mut self) -> &mut ResultWriter {
        self.writer
            .as_mut()
            .expect("a recorder is begun before it records and not used after it finished")
    }
}

impl Recorder for Hdf5Recorder {
    fn begin(
        &mut self,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
    ) -> Result<(), OutputError> {
        assert!(self.writer.is_none(), "a recorder is begun once");
        self.writer = Some(ResultWriter::create(
            &self.dir,
            &self.meta,
            channels,
            reference_outline,
        )?);
        Ok(())
    }

    fn begin_surface(
        &mut self,
        channels: &[Channel],
        mesh: &SurfaceMesh,
    ) -> Result<(), OutputError> {
        assert!(self.writer.is_none(), "a recorder is begun once");
        self.writer = Some(ResultWriter::create_surface(
            &self.dir, &self.meta, channels, mesh,
        )?);
        Ok(())
    }

    fn append(&mut self, time: f64, values: &[f64]) -> Result<(), OutputError> {
        self.writer().append(time, values)
    }

    fn append_snapshot(&mut self, time: f64, nodes: &[[f64; 2]]) -> Result<(), OutputError> {
        self.writer().append_snapshot(time, nodes)
    }

    fn write_dataset(
        &mut self,
        path: &str,
        units: &str,
        description: &str,
        values: &[f64],
        shape: &[usize],
    ) -> Result<(), OutputError> {
        self.writer()
            .write_dataset(path, units, description, values, shape)
    }

    fn finish(
        &mut self,
        status: Status,
        message: &str,
        summary: &Summary,
    ) -> Result<(), OutputError> {
        let writer = self
            .writer
            .take()
            .expect("a recorder is begun before it finishes, and finishes once");
        self.result_path = Some(writer.finish(status, message, &summary.to_json())?);
        Ok(())
    }

    fn flush(&mut self) -> Result<(), OutputError> {
        self.writer().flush()
    }

    fn resume(
        &mut self,
        channels: &[Channel],
        reference_outline: Option<&[[f64; 2]]>,
        rows: usize,
        snapshot_rows: usize,
    ) -> Result<(), OutputError> {
        assert!(
            self.writer.is_none(),
            "a recorder is begun (or resumed) once"
        );
        self.writer = Some(ResultWriter::resume(
            &self.dir,
            &self.meta,
            channels,
            reference_outline,
            rows,
            snapshot_rows,
        )?);
        Ok(())
    }
}
