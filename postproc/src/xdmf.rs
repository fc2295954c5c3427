//! XDMF sidecar for ParaView and meshio: the wall snapshots as a temporal collection of closed
//! polylines.
//!
//! Every data item references a whole HDF5 dataset of `wall-fields.h5` beside it (no
//! hyperslabs, which meshio's reader does not take): the connectivity once
//! (`/connectivity`, `[n_nodes x 2]`, the closing segments of the outline), and per snapshot k
//! `/snapshots/<k>/nodes` (`[n_nodes x 2]`, copied from the result's `/wall/nodes`) with the
//! nodal fields the result file does not store: `displacement` from `/wall/reference_nodes`, its
//! radial part, and the polyline's curvature. Every grid's topology references the one
//! connectivity dataset; its geometry is the snapshot's own, so ParaView shows the wall moving,
//! while meshio's `TimeSeriesReader` takes the mesh from the first grid and the fields of every
//! step (CI reads the file so, `postproc/python/read_xdmf.py`). The stacked fields
//! (`/displacement` `[m x n x 3]`, `/radial_displacement`, `/curvature` `[m x n]`) stay in
//! `wall-fields.h5` for Python users. The plane (y, z) of the cross-section appears as
//! ParaView's (X, Y).
//!
//! Curvature at a node is the signed Menger curvature of the node and its two neighbours,
//! κ = 2 (a × b) / (|a| |b| |a + b|) with a, b the edges before and after; positive where the
//! anticlockwise outline turns left (convex), exactly 1/R on a sampled circle.

use crate::result::{RunResult, WallSnapshots};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// File name of the sidecar.
pub const XDMF_FILE: &str = "wall.xdmf";
/// File name of the computed nodal fields.
pub const FIELDS_FILE: &str = "wall-fields.h5";

/// The sidecar could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct XdmfError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// Signed curvature at each node of a closed polyline (Menger curvature of neighbours), 1/m.
pub fn curvature(nodes: &[[f64; 2]]) -> Vec<f64> {
    let n = nodes.len();
    (0..n)
        .map(|i| {
            let p0 = nodes[(i + n - 1) % n];
            let p1 = nodes[i];
            let p2 = nodes[(i + 1) % n];
            let a = [p1[0] - p0[0], p1[1] - p0[1]];
            let b = [p2[0] - p1[0], p2[1] - p1[1]];
            let c = [p2[0] - p0[0], p2[1] - p0[1]];
            let cross = a[0] * b[1] - a[1] * b[0];
            let denom = a[0].hypot(a[1]) * b[0].hypot(b[1]) * c[0].hypot(c[1]);
            if denom > 0.0 {
                2.0 * cross / denom
            } else {
                0.0
            }
        })
        .collect()
}

/// Writes `wall-fields.h5` and `wall.xdmf` into the run folder; returns the sidecar's path.
pub fn write(r: &RunResult) -> Result<Option<PathBuf>, XdmfError> {
    write_named(r, XDMF_FILE, FIELDS_FILE)
}

/// [`write`] under other file names (e.g. those of a failed run beside a completed one).
pub fn write_named(
    r: &RunResult,
    xdmf_name: &str,
    fields_name: &str,
) -> Result<Option<PathBuf>, XdmfError> {
    let Some(wall) = &r.wall else {
        return Ok(None);
    };
    let dir = &r.run_dir;
    let fields = dir.join(fields_name);
    write_fields(wall, &fields).map_err(|e| XdmfError {
        path: fields.clone(),
        message: e.to_string(),
    })?;
    let result_name = r
        .path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let xml = xdmf_text(wall, &result_name, fields_name);
    let path = dir.join(xdmf_name);
    std::fs::write(&path, xml).map_err(|e| XdmfError {
        path: path.clone(),
        message: e.to_string(),
    })?;
    Ok(Some(path))
}

fn write_fields(wall: &WallSnapshots, path: &Path) -> hdf5::Result<()> {
    let (m, n) = (wall.times.len(), wall.n_nodes());
    let mut disp = Vec::with_capacity(m * n * 3);
    let mut radial = Vec::with_capacity(m * n);
    let mut kappa = Vec::with_capacity(m * n);
    for nodes in &wall.nodes {
        for (p, q) in nodes.iter().zip(&wall.reference) {
            let d = [p[0] - q[0], p[1] - q[1]];
            disp.extend_from_slice(&[d[0], d[1], 0.0]);
            let rq = q[0].hypot(q[1]).max(f64::MIN_POSITIVE);
            radial.push((d[0] * q[0] + d[1] * q[1]) / rq);
        }
        kappa.extend(curvature(nodes));
    }
    let file = hdf5::File::create(path)?;
    let describe = |ds: &hdf5::Dataset, units: &str, what: &str| {
        for (k, v) in [("units", units), ("description", what)] {
            let v: hdf5::types::VarLenUnicode = v.parse().expect("plain text");
            ds.new_attr::<hdf5::types::VarLenUnicode>()
                .shape(())
                .create(k)?
                .write_scalar(&v)?;
        }
        Ok::<_, hdf5::Error>(())
    };
    let put = |name: &str, shape: &[usize], data: &[f64], units: &str, what: &str| {
        let ds = file
            .new_dataset::<f64>()
            .shape(shape.to_vec())
            .create(name)?;
        ds.write_raw(data)?;
        describe(&ds, units, what)
    };
    let segments: Vec<i64> = (0..n)
        .flat_map(|i| [i as i64, ((i + 1) % n) as i64])
        .collect();
    let ds = file
        .new_dataset::<i64>()
        .shape([n, 2])
        .create("connectivity")?;
    ds.write_raw(&segments)?;
    describe(&ds, "1", "node indices of the outline's segments (closed)")?;
    const DISPLACEMENT: &str = "wall node displacement from /wall/reference_nodes (y, z, 0)";
    const RADIAL: &str = "displacement along the outward radius of the reference node";
    const CURVATURE: &str = "signed Menger curvature of the outline at each node (positive convex)";
    put("displacement", &[m, n, 3], &disp, "m", DISPLACEMENT)?;
    put("radial_displacement", &[m, n], &radial, "m", RADIAL)?;
    put("curvature", &[m, n], &kappa, "1/m", CURVATURE)?;
    for (k, nodes) in wall.nodes.iter().enumerate() {
        let g = snapshot_group(k);
        let flat: Vec<f64> = nodes.iter().flatten().copied().collect();
        let what = "wall outline (y, z) at this snapshot";
        put(&format!("{g}/nodes"), &[n, 2], &flat, "m", what)?;
        let d = &disp[k * n * 3..(k + 1) * n * 3];
        put(&format!("{g}/displacement"), &[n, 3], d, "m", DISPLACEMENT)?;
        let r = &radial[k * n..(k + 1) * n];
        put(&format!("{g}/radial_displacement"), &[n], r, "m", RADIAL)?;
        let c = &kappa[k * n..(k + 1) * n];
        put(&format!("{g}/curvature"), &[n], c, "1/m", CURVATURE)?;
    }
    Ok(())
}

/// The group of snapshot `k` in `wall-fields.h5`.
pub fn snapshot_group(k: usize) -> String {
    format!("snapshots/{k:05}")
}

/// The XDMF text for `wall`, referencing the datasets of `fields_file` (see the module docs);
/// `result_file` is named in a comment, as the source of the geometry.
pub fn xdmf_text(wall: &WallSnapshots, result_file: &str, fields_file: &str) -> String {
    let n = wall.n_nodes();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    x.push_str("<Xdmf Version=\"3.0\">\n");
    x.push_str("  <Domain>\n");
    let _ = writeln!(
        x,
        "    <!-- wall snapshots of {result_file} (/wall/nodes), one grid per snapshot -->"
    );
    x.push_str("    <Grid Name=\"wall\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    let item = |dims: &str, number: &str, dataset: &str| -> String {
        format!(
            "          <DataItem Dimensions=\"{dims}\" NumberType=\"{number}\" Precision=\"8\" \
             Format=\"HDF\">{fields_file}:/{dataset}</DataItem>\n"
        )
    };
    for (k, t) in wall.times.iter().enumerate() {
        let g = snapshot_group(k);
        let _ = writeln!(x, "      <Grid Name=\"wall-{k}\" GridType=\"Uniform\">");
        let _ = writeln!(x, "        <Time Value=\"{t:.9}\"/>");
        let _ = writeln!(
            x,
            "        <Topology TopologyType=\"Polyline\" NodesPerElement=\"2\" NumberOfElements=\"{n}\">"
        );
        x.push_str(&item(&format!("{n} 2"), "Int", "connectivity"));
        x.push_str("        </Topology>\n");
        x.push_str("        <Geometry GeometryType=\"XY\">\n");
        x.push_str(&item(&format!("{n} 2"), "Float", &format!("{g}/nodes")));
        x.push_str("        </Geometry>\n");
        for (name, kind, dims) in [
            ("displacement", "Vector", format!("{n} 3")),
            ("radial_displacement", "Scalar", format!("{n}")),
            ("curvature", "Scalar", format!("{n}")),
        ] {
            let _ = writeln!(
                x,
                "        <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">"
            );
            x.push_str(&item(&dims, "Float", &format!("{g}/{name}")));
            x.push_str("        </Attribute>\n");
        }
        x.push_str("      </Grid>\n");
    }
    x.push_str("    </Grid>\n  </Domain>\n</Xdmf>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curvature_of_a_sampled_circle_is_one_over_r_and_positive_anticlockwise() {
        let r = 0.0375;
        let nodes: Vec<[f64; 2]> = (0..96)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 96.0;
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        for k in curvature(&nodes) {
            assert!((k - 1.0 / r).abs() < 1e-9 / r, "{k}");
        }
        let reversed: Vec<[f64; 2]> = nodes.iter().rev().copied().collect();
        assert!(curvature(&reversed).iter().all(|&k| k < 0.0));
    }
}
