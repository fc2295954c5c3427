//! softjet-mesh: geometry and discretisation of the thruster wall.
//!
//! A [`RingMesh`] is the closed mid-surface line of the wall cross-section at the cable plane:
//! nodes on the circle of radius `R_m = R_o − h/2` about the origin, numbered counter-clockwise,
//! element `e` joining node `e` to node `e + 1` (the last element closes the ring back to node 0).
//! Angles are in radians, measured counter-clockwise from +x; lengths in metres.
//!
//! Cable attachments must be nodes, so the mesher places one node exactly at every attachment
//! angle and splits each gap between neighbouring attachments (going counter-clockwise) into
//! elements of equal arc length. The total element count `n` is distributed over the gaps in
//! proportion to their arc length by the largest-remainder rule, each gap getting at least one
//! element: gap `k` of angular size `Δ_k` gets `floor(n Δ_k / 2π)` elements plus one of the
//! leftover elements in order of decreasing remainder (ties broken by gap order, so the result is
//! deterministic). Node 0 sits at the smallest attachment angle (or at angle 0 without
//! attachments), so rotating all attachments rotates the mesh and keeps the numbering.
//!
//! [`capsule`]: the quadrilateral mesh of the whole capsule mid-surface for the shell model.

pub mod capsule;

pub use capsule::{capsule_mesh, CapsuleError, CapsuleMesh, CapsuleParams, ClosureError, Sector};

use std::f64::consts::TAU;

/// Parameters of a ring mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct RingMeshParams {
    /// Mid-surface radius `R_m` (m), > 0.
    pub mid_radius: f64,
    /// Angles of the cable attachments (rad, any real value, taken modulo 2π), in cable order.
    /// May be empty; must be pairwise distinct modulo 2π.
    pub attachment_angles_rad: Vec<f64>,
    /// Total number of elements, ≥ 3 and ≥ the number of attachments.
    pub n_elements: usize,
}

/// A closed ring of 2-node elements on a circle.
#[derive(Debug, Clone, PartialEq)]
pub struct RingMesh {
    /// Mid-surface radius (m).
    pub mid_radius: f64,
    /// Angle of every node on the circle (rad, in `[a_0, a_0 + 2π)`, increasing).
    pub node_angles_rad: Vec<f64>,
    /// Node coordinates `(R cos a, R sin a)` (m).
    pub nodes: Vec<[f64; 2]>,
    /// Element connectivity `[e, (e + 1) mod n]`.
    pub elements: Vec<[usize; 2]>,
    /// Node index of each attachment, in the order the attachment angles were given.
    pub attachment_nodes: Vec<usize>,
}

impl RingMesh {
    /// Number of nodes (equal to the number of elements for a closed ring).
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }
}

/// Why a ring mesh could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RingMeshError {
    #[error("mid-surface radius must be positive and finite, got {mid_radius} m")]
    BadRadius { mid_radius: f64 },
    #[error("attachment angle {index} is not finite ({angle})")]
    BadAngle { index: usize, angle: f64 },
    #[error(
        "attachments {first} and {second} coincide (angles {first_angle} and {second_angle} rad modulo 2π)"
    )]
    CoincidentAttachments {
        first: usize,
        second: usize,
        first_angle: f64,
        second_angle: f64,
    },
    #[error("{n_elements} elements are too few: need at least 3 and at least one per gap ({n_gaps} gaps)")]
    TooFewElements { n_elements: usize, n_gaps: usize },
}

/// Builds a ring mesh with nodes exactly at the attachment angles (see the module docs).
pub fn ring_mesh(params: &RingMeshParams) -> Result<RingMesh, RingMeshError> {
    let radius = params.mid_radius;
    if !(radius.is_finite() && radius > 0.0) {
        return Err(RingMeshError::BadRadius { mid_radius: radius });
    }
    let mut reduced: Vec<(f64, usize)> = Vec::with_capacity(params.attachment_angles_rad.len());
    for (index, &angle) in params.attachment_angles_rad.iter().enumerate() {
        if !angle.is_finite() {
            return Err(RingMeshError::BadAngle { index, angle });
        }
        reduced.push((angle.rem_euclid(TAU), index));
    }
    reduced.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // Two attachments closer than this (relative to a full turn) are one point.
    let coincidence_tolerance = 1e-12 * TAU;
    for k in 0..reduced.len() {
        let (a, ia) = reduced[k];
        let (b, ib) = reduced[(k + 1) % reduced.len()];
        let gap = if k + 1 == reduced.len() {
            b + TAU - a
        } else {
            b - a
        };
        if reduced.len() > 1 && gap < coincidence_tolerance {
            return Err(RingMeshError::CoincidentAttachments {
                first: ia.min(ib),
                second: ia.max(ib),
                first_angle: a,
                second_angle: b,
            });
        }
    }
    let n_gaps = reduced.len().max(1);
    let n = params.n_elements;
    if n < 3 || n < n_gaps {
        return Err(RingMeshError::TooFewElements {
            n_elements: n,
            n_gaps,
        });
    }

    // Gap k runs from attachment k counter-clockwise to attachment k + 1.
    let (start_angles, gap_sizes): (Vec<f64>, Vec<f64>) = if reduced.is_empty() {
        (vec![0.0], vec![TAU])
    } else {
        let m = reduced.len();
        (0..m)
            .map(|k| {
                let a = reduced[k].0;
                let b = if k + 1 == m {
                    reduced[0].0 + TAU
                } else {
                    reduced[k + 1].0
                };
                (a, b - a)
            })
            .unzip()
    };
    let counts = distribute_elements(&gap_sizes, n);

    let mut node_angles_rad = Vec::with_capacity(n);
    let mut gap_first_node = Vec::with_capacity(counts.len());
    for (k, &count) in counts.iter().enumerate() {
        gap_first_node.push(node_angles_rad.len());
        for j in 0..count {
            node_angles_rad.push(start_angles[k] + gap_sizes[k] * j as f64 / count as f64);
        }
    }
    let nodes = node_angles_rad
        .iter()
        .map(|&a| [radius * a.cos(), radius * a.sin()])
        .collect();
    let elements = (0..n).map(|e| [e, (e + 1) % n]).collect();
    let mut attachment_nodes = vec![0; reduced.len()];
    for (k, &(_, original_index)) in reduced.iter().enumerate() {
        attachment_nodes[original_index] = gap_first_node[k];
    }
    Ok(RingMesh {
        mid_radius: radius,
        node_angles_rad,
        nodes,
        elements,
        attachment_nodes,
    })
}

/// Largest-remainder split of `n` elements over gaps proportional to `sizes`, at least one each.
fn distribute_elements(sizes: &[f64], n: usize) -> Vec<usize> {
    let total: f64 = sizes.iter().sum();
    let quotas: Vec<f64> = sizes.iter().map(|s| n as f64 * s / total).collect();
    let mut counts: Vec<usize> = quotas.iter().map(|q| (q.floor() as usize).max(1)).collect();
    let mut assigned: usize = counts.iter().sum();
    // Hand out what is left by decreasing remainder; take back (from the largest gaps that can
    // spare one) if the at-least-one rule overshot.
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by(|&a, &b| {
        let ra = quotas[a] - counts[a] as f64;
        let rb = quotas[b] - counts[b] as f64;
        rb.total_cmp(&ra).then(a.cmp(&b))
    });
    let mut k = 0;
    while assigned < n {
        counts[order[k % order.len()]] += 1;
        assigned += 1;
        k += 1;
    }
    while assigned > n {
        let donor = (0..sizes.len())
            .filter(|&g| counts[g] > 1)
            .max_by(|&a, &b| {
                let ra = counts[a] as f64 - quotas[a];
                let rb = counts[b] as f64 - quotas[b];
                ra.total_cmp(&rb).then(b.cmp(&a))
            })
            .expect("n >= number of gaps, so some gap has more than one element");
        counts[donor] -= 1;
        assigned -= 1;
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn mesh(angles: &[f64], n: usize) -> RingMesh {
        ring_mesh(&RingMeshParams {
            mid_radius: 0.0375,
            attachment_angles_rad: angles.to_vec(),
            n_elements: n,
        })
        .unwrap()
    }

    #[test]
    fn nodes_sit_exactly_at_attachment_angles() {
        let angles = [0.3, 2.0, -1.0, 4.4];
        let m = mesh(&angles, 37);
        assert_eq!(m.attachment_nodes.len(), 4);
        for (i, &a) in angles.iter().enumerate() {
            let node = m.attachment_nodes[i];
            let expected = [0.0375 * a.cos(), 0.0375 * a.sin()];
            let p = m.nodes[node];
            assert!((p[0] - expected[0]).abs() < 1e-16 && (p[1] - expected[1]).abs() < 1e-16);
        }
    }

    #[test]
    fn counts_closed_ring_and_proportional_split() {
        let m = mesh(
            &[PI / 4.0, 3.0 * PI / 4.0, 5.0 * PI / 4.0, 7.0 * PI / 4.0],
            64,
        );
        assert_eq!(m.n_nodes(), 64);
        assert_eq!(m.n_elements(), 64);
        assert_eq!(m.elements[63], [63, 0]);
        for (e, el) in m.elements.iter().enumerate() {
            assert_eq!(*el, [e, (e + 1) % 64]);
        }
        assert_eq!(m.attachment_nodes, vec![0, 16, 32, 48]);
        // Unequal gaps: 90° and 270° with 8 elements -> 2 and 6.
        let m = mesh(&[0.0, PI / 2.0], 8);
        assert_eq!(m.attachment_nodes, vec![0, 2]);
        // A tiny gap still gets one element.
        let m = mesh(&[0.0, 1e-3], 5);
        assert_eq!(m.attachment_nodes, vec![0, 1]);
        assert_eq!(m.n_nodes(), 5);
        // Angles increase strictly around the ring.
        for w in m.node_angles_rad.windows(2) {
            assert!(w[1] > w[0]);
        }
        assert!(m.node_angles_rad[4] < m.node_angles_rad[0] + TAU);
    }

    #[test]
    fn no_attachments_gives_uniform_ring_and_errors_are_typed() {
        let m = mesh(&[], 12);
        assert_eq!(m.n_nodes(), 12);
        assert!((m.node_angles_rad[3] - PI / 2.0).abs() < 1e-15);
        let err = ring_mesh(&RingMeshParams {
            mid_radius: 1.0,
            attachment_angles_rad: vec![0.5, 0.5 + TAU],
            n_elements: 8,
        })
        .unwrap_err();
        assert!(matches!(
            err,
            RingMeshError::CoincidentAttachments {
                first: 0,
                second: 1,
                ..
            }
        ));
        let err = ring_mesh(&RingMeshParams {
            mid_radius: 1.0,
            attachment_angles_rad: vec![0.0, 1.0, 2.0, 3.0],
            n_elements: 3,
        })
        .unwrap_err();
        assert!(matches!(err, RingMeshError::TooFewElements { .. }));
    }

    #[test]
    fn renumbering_attachments_permutes_only_the_attachment_list() {
        let a = mesh(&[0.1, 1.7, 3.9], 30);
        let b = mesh(&[3.9, 0.1, 1.7], 30);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(
            b.attachment_nodes,
            vec![
                a.attachment_nodes[2],
                a.attachment_nodes[0],
                a.attachment_nodes[1]
            ]
        );
    }
}
