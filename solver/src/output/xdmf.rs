//! The XDMF sidecar of a result file with a surface wall (the shell): a light XML file next to
//! `result.h5` that tells ParaView (File > Open, "XDMF Reader") where the mesh and its fields
//! are, so that it shows the deformed wall over the run's samples (the load levels of a static
//! sweep, the pressures of a compliance path) without reading HDF5 itself.
//!
//! Layout (XDMF 3): one temporal collection, one uniform grid per sample `k`; every grid shares
//! the connectivity `/<group>/connectivity` `[E, 4]`, its time is the sample's value of the
//! label series (e.g. the contraction in m). Every data item is a whole dataset, no hyperslab
//! (meshio's reader takes none, as for the ring's `wall.xdmf` of `softjet post`): the run's end
//! copies sample `k` of each stacked `[n, count, components]` field into
//! `/<group>/levels/<k>/<name>` ([`level_path`]). The sidecar refers to the HDF5 file by its
//! name only, so that the two files can be moved together.

use super::recorder::SurfaceMesh;
use std::fmt::Write;

/// A per-sample field dataset the sidecar refers to: path (in the file, without a leading
/// `/`), count per sample and components.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldRef {
    pub path: String,
    pub count: usize,
    pub components: usize,
}

/// Where the writer copies sample `k` of a field (`leaf` its dataset name) so that every data
/// item of the sidecar is a whole dataset: `<group>/levels/<k, 5 digits>/<leaf>`.
pub fn level_path(group: &str, k: usize, leaf: &str) -> String {
    format!("{group}/levels/{k:05}/{leaf}")
}

/// The name of a field's dataset in its group (`shell/nodes` → `nodes`).
pub fn leaf(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The XDMF text for the samples of `mesh` in the HDF5 file named `h5_name`, one grid per
/// entry of `labels` (its time value); `fields` gives the shape of every per-sample dataset
/// named in `mesh`.
pub fn surface_xdmf(
    h5_name: &str,
    mesh: &SurfaceMesh,
    fields: &[FieldRef],
    labels: &[f64],
) -> String {
    let n_elements = mesh.quads.len();
    let shape = |path: &str| {
        fields
            .iter()
            .find(|f| f.path == path)
            .unwrap_or_else(|| panic!("the sidecar's field {path} is a channel of the run"))
    };
    let item = |out: &mut String, f: &FieldRef, k: usize| {
        let dims = if f.components == 1 {
            format!("{}", f.count)
        } else {
            format!("{} {}", f.count, f.components)
        };
        let _ = writeln!(
            out,
            "          <DataItem Dimensions=\"{dims}\" NumberType=\"Float\" Precision=\"8\" \
             Format=\"HDF\">{h5_name}:/{}</DataItem>",
            level_path(mesh.group, k, leaf(&f.path))
        );
    };
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n");
    out.push_str("<Xdmf Version=\"3.0\">\n  <Domain>\n");
    let _ = writeln!(
        out,
        "    <Grid Name=\"{}\" GridType=\"Collection\" CollectionType=\"Temporal\">",
        mesh.group
    );
    for (k, label) in labels.iter().enumerate() {
        let _ = writeln!(
            out,
            "      <Grid Name=\"{}-{k}\" GridType=\"Uniform\">",
            mesh.group
        );
        let _ = writeln!(out, "        <Time Value=\"{label:e}\"/>");
        let _ = writeln!(
            out,
            "        <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"{n_elements}\">"
        );
        let _ = writeln!(
            out,
            "          <DataItem Dimensions=\"{n_elements} 4\" NumberType=\"Int\" Precision=\"4\" \
             Format=\"HDF\">{h5_name}:/{}/connectivity</DataItem>",
            mesh.group
        );
        out.push_str("        </Topology>\n        <Geometry GeometryType=\"XYZ\">\n");
        let g = shape(mesh.geometry);
        assert_eq!(
            (g.count, g.components),
            (mesh.nodes.len(), 3),
            "the geometry is a position per node"
        );
        item(&mut out, g, k);
        out.push_str("        </Geometry>\n");
        for (paths, center) in [(&mesh.node_fields, "Node"), (&mesh.element_fields, "Cell")] {
            for path in paths {
                let f = shape(path);
                let kind = if f.components == 1 {
                    "Scalar"
                } else {
                    "Vector"
                };
                let _ = writeln!(
                    out,
                    "        <Attribute Name=\"{}\" AttributeType=\"{kind}\" Center=\"{center}\">",
                    leaf(path)
                );
                item(&mut out, f, k);
                out.push_str("        </Attribute>\n");
            }
        }
        out.push_str("      </Grid>\n");
    }
    out.push_str("    </Grid>\n  </Domain>\n</Xdmf>\n");
    out
}
