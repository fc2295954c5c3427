//! The discretised ring: reference geometry, unknowns and geometric queries.
//!
//! Unknowns of node `i` are `q[3i..3i+3] = (x_i, y_i, θ_i)`: current position (m) and the
//! rotation of the section from its reference orientation (rad, counter-clockwise positive).
//! The section at node `i` has director angle `ψ_i = φ_i + θ_i`, `φ_i = a_i + π/2` the reference
//! tangent angle of the counter-clockwise circle at node angle `a_i`; tangent
//! `t = (cos ψ, sin ψ)`, inward normal `n = (−sin ψ, cos ψ)`. A surface of the wall at signed
//! offset `z` along `n` (inner surface `z = +h/2`, outer `z = −h/2`) passes through
//! `p_i = x_i + z n_i`; the surfaces are the polygons through these points.

use softjet_mesh::RingMesh;

use super::section::{SectionLaw, WallMaterial, WallSection};

/// Reference geometry of one 2-node element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementGeometry {
    /// Reference chord length L₀ (m).
    pub length: f64,
    /// Reference chord angle φ₀ (rad).
    pub chord_angle: f64,
}

/// A ring of beam elements with its material and section.
#[derive(Debug, Clone)]
pub struct RingModel {
    pub mesh: RingMesh,
    pub material: WallMaterial,
    pub section: WallSection,
    /// Reference tangent angle φ_i of every node (rad).
    pub node_tangent_angles: Vec<f64>,
    pub elements: Vec<ElementGeometry>,
    pub section_law: SectionLaw,
}

impl RingModel {
    /// Builds the model on `mesh` (reference curvature κ₀ = 1/R_m in the section law).
    pub fn new(mesh: RingMesh, material: WallMaterial, section: WallSection) -> Self {
        let node_tangent_angles = mesh
            .node_angles_rad
            .iter()
            .map(|a| a + std::f64::consts::FRAC_PI_2)
            .collect();
        let elements = mesh
            .elements
            .iter()
            .map(|&[i, j]| {
                let (a, b) = (mesh.nodes[i], mesh.nodes[j]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                // For the inscribed polygon the chord direction is exactly the mean of the two
                // node tangent angles; taking it so keeps ψ continuous (no 2π jumps).
                let gap = (mesh.node_angles_rad[j] - mesh.node_angles_rad[i])
                    .rem_euclid(std::f64::consts::TAU);
                let chord_angle = mesh.node_angles_rad[i] + 0.5 * gap + std::f64::consts::FRAC_PI_2;
                ElementGeometry {
                    length: dx.hypot(dy),
                    chord_angle,
                }
            })
            .collect();
        let section_law = SectionLaw::new(material, section, 1.0 / mesh.mid_radius);
        Self {
            mesh,
            material,
            section,
            node_tangent_angles,
            elements,
            section_law,
        }
    }

    pub fn n_nodes(&self) -> usize {
        self.mesh.n_nodes()
    }

    pub fn n_elements(&self) -> usize {
        self.mesh.n_elements()
    }

    /// Number of ring unknowns (3 per node).
    pub fn n_dofs(&self) -> usize {
        3 * self.n_nodes()
    }

    /// Reference state: nodes on the circle, zero rotations.
    pub fn reference_state(&self) -> Vec<f64> {
        let mut q = Vec::with_capacity(self.n_dofs());
        for p in &self.mesh.nodes {
            q.extend_from_slice(&[p[0], p[1], 0.0]);
        }
        q
    }

    /// Position of node `i` in state `q`.
    pub fn node_position(&self, q: &[f64], i: usize) -> [f64; 2] {
        [q[3 * i], q[3 * i + 1]]
    }

    /// Points of the wall surface at signed offset `z` (m) along the inward section normal.
    pub fn surface_points(&self, q: &[f64], z: f64) -> Vec<[f64; 2]> {
        (0..self.n_nodes())
            .map(|i| {
                let psi = self.node_tangent_angles[i] + q[3 * i + 2];
                [q[3 * i] - z * psi.sin(), q[3 * i + 1] + z * psi.cos()]
            })
            .collect()
    }

    /// [`Self::surface_points`] at the two offsets `z` (bitwise the same points), from one
    /// sine and cosine per node.
    pub fn surface_point_pair(&self, q: &[f64], z: [f64; 2]) -> [Vec<[f64; 2]>; 2] {
        let n = self.n_nodes();
        let mut points = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for i in 0..n {
            let psi = self.node_tangent_angles[i] + q[3 * i + 2];
            let (s, c) = psi.sin_cos();
            for (points, z) in points.iter_mut().zip(z) {
                points.push([q[3 * i] - z * s, q[3 * i + 1] + z * c]);
            }
        }
        points
    }

    /// Lumped mass per node (kg) and rotary inertia per node (kg m²): half of each adjacent
    /// element, `ρ h w L₀/2` and `ρ h³/12 w L₀/2`.
    pub fn lumped_masses(&self) -> Vec<[f64; 2]> {
        let rho = self.material.density;
        let (h, w) = (self.section.thickness, self.section.width);
        let mut masses = vec![[0.0; 2]; self.n_nodes()];
        for (e, &[i, j]) in self.mesh.elements.iter().enumerate() {
            let half = 0.5 * self.elements[e].length;
            for node in [i, j] {
                masses[node][0] += rho * h * w * half;
                masses[node][1] += rho * h.powi(3) / 12.0 * w * half;
            }
        }
        masses
    }

    /// Nodes midway (in reference angle) between neighbouring attachments, one per gap in
    /// counter-clockwise order from each attachment (order of the attachment list). Falls back
    /// to the nearest node when the midpoint is not a node.
    pub fn midway_nodes(&self) -> Vec<usize> {
        let n = self.n_nodes();
        let attachments = &self.mesh.attachment_nodes;
        let mut sorted: Vec<usize> = attachments.clone();
        sorted.sort_unstable();
        attachments
            .iter()
            .map(|&a| {
                let k = sorted.iter().position(|&s| s == a).expect("in list");
                let next = sorted[(k + 1) % sorted.len()];
                let gap = if next > a { next - a } else { next + n - a };
                (a + gap / 2) % n
            })
            .collect()
    }
}

/// Signed area of a closed polygon (shoelace), positive for counter-clockwise order.
pub fn polygon_area(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
}

/// First pair of non-adjacent polygon edges `(i, j)`, i < j (edge `i` from point `i` to
/// `i + 1`), that intersect, if any; "first" in the order of (i, j).
///
/// Sort and sweep: edges sorted by the left end of their bounding box, each compared only with
/// the edges whose x-range overlaps its own (and then only when the y-ranges overlap too). For
/// a wall outline that is O(N log N) instead of the O(N²) of all pairs; the coupled model runs
/// it after every step.
pub fn first_self_intersection(points: &[[f64; 2]]) -> Option<(usize, usize)> {
    first_self_intersection_reusing(points, &mut Vec::new())
}

/// [`first_self_intersection`] with the sweep's order kept in `order` between calls: a wall
/// that moved a little since the last call is nearly in order already, and an insertion sort
/// puts it back in O(N) where a fresh sort costs O(N log N) (on test1-ring the two crossing
/// checks of every accepted step spent 2 % of the run sorting). The order is unique (left box
/// edge, ties by index), so the answer is the same whatever `order` holds on entry; one whose
/// length is not `points.len()` is started afresh, and an insertion sort that has shifted more
/// than 8 N entries gives way to a full sort.
pub fn first_self_intersection_reusing(
    points: &[[f64; 2]],
    order: &mut Vec<usize>,
) -> Option<(usize, usize)> {
    let n = points.len();
    let edge = |i: usize| (points[i], points[(i + 1) % n]);
    let boxes: Vec<[f64; 4]> = (0..n)
        .map(|i| {
            let (a, b) = edge(i);
            [
                a[0].min(b[0]),
                a[0].max(b[0]),
                a[1].min(b[1]),
                a[1].max(b[1]),
            ]
        })
        .collect();
    // Ties by index: the order of the stable sort.
    let before = |i: usize, j: usize| boxes[i][0].total_cmp(&boxes[j][0]).then(i.cmp(&j));
    let fresh = order.len() != n || order.iter().any(|&i| i >= n);
    if fresh || !insertion_sort_within(order, 8 * n, |&i, &j| before(i, j).is_lt()) {
        order.clear();
        order.extend(0..n);
        order.sort_unstable_by(|&i, &j| before(i, j));
    }
    let order = &order[..];
    let mut first: Option<(usize, usize)> = None;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if boxes[j][0] > boxes[i][1] {
                break;
            }
            if boxes[j][2] > boxes[i][3] || boxes[i][2] > boxes[j][3] {
                continue;
            }
            let (lo, hi) = (i.min(j), i.max(j));
            let adjacent = hi == lo + 1 || (lo == 0 && hi == n - 1);
            if adjacent {
                continue;
            }
            let ((a, b), (c, d)) = (edge(lo), edge(hi));
            if segments_intersect(a, b, c, d) && first.is_none_or(|f| (lo, hi) < f) {
                first = Some((lo, hi));
            }
        }
    }
    first
}

/// Sorts `v` by `less` with an insertion sort, giving up (`false`, `v` a permutation of what
/// it was) once more than `max_shifts` entries have been moved.
fn insertion_sort_within<T: Copy>(
    v: &mut [T],
    max_shifts: usize,
    less: impl Fn(&T, &T) -> bool,
) -> bool {
    let mut shifts = 0;
    for k in 1..v.len() {
        let x = v[k];
        let mut m = k;
        while m > 0 && less(&x, &v[m - 1]) {
            v[m] = v[m - 1];
            m -= 1;
        }
        v[m] = x;
        shifts += k - m;
        if shifts > max_shifts {
            return false;
        }
    }
    true
}

/// All pairs, O(N²): the reference for [`first_self_intersection`] in tests.
#[cfg(test)]
pub(crate) fn first_self_intersection_all_pairs(points: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = points.len();
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (c, d) = (points[j], points[(j + 1) % n]);
            if segments_intersect(a, b, c, d) {
                return Some((i, j));
            }
        }
    }
    None
}

fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}
