//! XDMF sidecar for ParaView: the wall snapshots as a temporal collection of closed polylines.
//!
//! Geometry is read straight from the result file by an HDF5 hyperslab of `/wall/nodes`
//! (`[m x n_nodes x 2]`, one slab per snapshot); the nodal fields that the result file does not
//! store (displacement from `/wall/reference_nodes`, its radial part, the polyline's curvature)
//! go into `wall-fields.h5` beside it and are referenced the same way. The plane (y, z) of the
//! cross-section appears as ParaView's (X, Y).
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
    let Some(wall) = &r.wall else {
        return Ok(None);
    };
    let dir = &r.run_dir;
    let fields = dir.join(FIELDS_FILE);
    write_fields(wall, &fields).map_err(|e| XdmfError {
        path: fields.clone(),
        message: e.to_string(),
    })?;
    let result_name = r
        .path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let xml = xdmf_text(wall, &result_name, FIELDS_FILE);
    let path = dir.join(XDMF_FILE);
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
    let put = |name: &str, shape: &[usize], data: &[f64], units: &str, what: &str| {
        let ds = file
            .new_dataset::<f64>()
            .shape(shape.to_vec())
            .create(name)?;
        ds.write_raw(data)?;
        for (k, v) in [("units", units), ("description", what)] {
            let v: hdf5::types::VarLenUnicode = v.parse().expect("plain text");
            ds.new_attr::<hdf5::types::VarLenUnicode>()
                .shape(())
                .create(k)?
                .write_scalar(&v)?;
        }
        Ok::<_, hdf5::Error>(())
    };
    put(
        "displacement",
        &[m, n, 3],
        &disp,
        "m",
        "wall node displacement from /wall/reference_nodes (y, z, 0)",
    )?;
    put(
        "radial_displacement",
        &[m, n],
        &radial,
        "m",
        "displacement along the outward radius of the reference node",
    )?;
    put(
        "curvature",
        &[m, n],
        &kappa,
        "1/m",
        "signed Menger curvature of the outline at each node (positive convex)",
    )?;
    Ok(())
}

/// The XDMF text for `wall`, referencing `result_file:/wall/nodes` and `fields_file`.
pub fn xdmf_text(wall: &WallSnapshots, result_file: &str, fields_file: &str) -> String {
    let (m, n) = (wall.times.len(), wall.n_nodes());
    let mut connectivity = String::new();
    for i in 0..n {
        let _ = write!(connectivity, "{i} ");
    }
    connectivity.push('0');
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    x.push_str("<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n");
    x.push_str("  <Domain>\n");
    x.push_str("    <Grid Name=\"wall\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    let slab = |i: usize, file: &str, dataset: &str, dims: &[usize], per: &str| -> String {
        let full: Vec<String> = dims.iter().map(usize::to_string).collect();
        let zeros = vec!["0"; dims.len() - 1].join(" ");
        let ones = vec!["1"; dims.len()].join(" ");
        let rest: Vec<String> = dims[1..].iter().map(usize::to_string).collect();
        format!(
            "          <DataItem ItemType=\"HyperSlab\" Dimensions=\"{per}\" Type=\"HyperSlab\">\n\
             \x20           <DataItem Dimensions=\"3 {rank}\" Format=\"XML\">{i} {zeros} {ones} 1 {rest}</DataItem>\n\
             \x20           <DataItem Dimensions=\"{full}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{file}:{dataset}</DataItem>\n\
             \x20         </DataItem>\n",
            rank = dims.len(),
            rest = rest.join(" "),
            full = full.join(" "),
        )
    };
    for (i, t) in wall.times.iter().enumerate() {
        let _ = writeln!(x, "      <Grid Name=\"wall-{i}\" GridType=\"Uniform\">");
        let _ = writeln!(x, "        <Time Value=\"{t:.9}\"/>");
        let _ = writeln!(
            x,
            "        <Topology TopologyType=\"Polyline\" NodesPerElement=\"{}\" NumberOfElements=\"1\">",
            n + 1
        );
        let _ = writeln!(
            x,
            "          <DataItem Dimensions=\"1 {}\" NumberType=\"Int\" Format=\"XML\">{connectivity}</DataItem>",
            n + 1
        );
        x.push_str("        </Topology>\n");
        x.push_str("        <Geometry GeometryType=\"XY\">\n");
        x.push_str(&slab(
            i,
            result_file,
            "/wall/nodes",
            &[m, n, 2],
            &format!("1 {n} 2"),
        ));
        x.push_str("        </Geometry>\n");
        for (name, kind, dataset, dims, per) in [
            (
                "displacement",
                "Vector",
                "/displacement",
                vec![m, n, 3],
                format!("1 {n} 3"),
            ),
            (
                "radial_displacement",
                "Scalar",
                "/radial_displacement",
                vec![m, n],
                format!("1 {n}"),
            ),
            (
                "curvature",
                "Scalar",
                "/curvature",
                vec![m, n],
                format!("1 {n}"),
            ),
        ] {
            let _ = writeln!(
                x,
                "        <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">"
            );
            x.push_str(&slab(i, fields_file, dataset, &dims, &per));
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
