//! Frictionless contact of the wall's inner surface with a rigid core and with itself
//! (DESIGN §4.2c, docs/physics.md §4.10).
//!
//! The contacting points are the inner-surface points of the nodes,
//! `p_i = x_i + z n(ψ_i)`, `z = h/2`, `n = (−sin ψ, cos ψ)` the inward section normal
//! (`crate::structure::ring`). Two kinds of contact pair:
//!
//! - **Core**: node `i` against the rigid core, a circle of radius `r_c` about `c` (the
//!   central mould at the cable plane): gap `g = |p_i − c| − r_c`.
//! - **Surface**: node `i` against the nearest inner-surface segment from `p_j` to `p_{j+1}`,
//!   touched from the chamber side: `g = w · (p_i − (1 − s) p_j − s p_{j+1})`, the signed
//!   distance to the segment's chord: `s ∈ [0, 1]` the orthogonal projection of `p_i` and `w`
//!   the chord's unit normal on the chamber side. In a convex corner's dead zone (the node
//!   projects onto neither segment) `s` is clamped, the node meets the corner node, and `w` is
//!   the bisector of the two chord normals. Where a face chord runs against its mid-surface
//!   chord (the offset polyline folded over itself) `w` is the normalised interpolation `ν`
//!   of the two nodal section normals, `s` where `ν` through the node meets the segment
//!   (`segment_geometry`). `s` and `w`
//!   are evaluated at the start of each step (or load level) and held fixed during it: the gap
//!   is then a sum of functions of one node each, so its Hessian has no entry between the
//!   contacting nodes and the wall block stays banded; the tangent of the gap actually enforced
//!   is exact. Between steps the pair is projected afresh (a sliding node moves on to the next
//!   segment). Both surfaces' nodes are tested against the other's segments (two passes):
//!   with one pass the master side's nodes poked through the slave segments at the attachment
//!   tips by up to 0.5 mm. Where nodes face nodes, or along a flat contact, the two passes give
//!   redundant pairs; a small compliance `ε` (`g + ε λ ≥ 0`, ε = 1e-3 of the wall's
//!   through-thickness compliance, about 1e-6 m/N) keeps their multipliers solvable and
//!   shares the force between them. It is a spring: its work is `−Δ(½ ε λ²)`. On the step's
//!   force increment instead (`g + ε (λ − λ_n) ≥ 0`, λ_n the force at the step's start) each
//!   step ended at `g = −ε Δλ`, and the contact force's work summed to `≈ ε Σ Δλ² > 0`, an
//!   energy source wherever the force jumps (docs/physics.md §4.10). Segments within
//!   `neighbour_skip` of the node are skipped (the surface's own continuation).
//! - **Outer face**: the same on the outer surface, `p_i = x_i − (h/2) n(ψ_i)`, touched from
//!   the outer water with the normal `−ν`: the two flanks of a notch at a pulled attachment
//!   meet there. Without it the flanks passed through each other from outside (test 4 at 2π f
//!   with the water's added mass, t = 6.21 s: mid-surfaces crossed by 2.8 mm), until the
//!   inner-face scan read the crossed flank as a node 2.4-2.5 mm behind the other's inner
//!   face, a penetration no step cut could undo (docs/physics.md §4.10).
//!
//! Each pair is a unilateral constraint like a cable: `g ≥ 0`, contact force `λ ≥ 0` (N, on the
//! slice), `λ g = 0`, `λ` the Lagrange multiplier of `ℒ = Π − λ g`. An active pair contributes
//! `−λ ∇g` to the wall rows and `−g` to its own row (the force on the wall, `+λ ∇g`, pushes the
//! surfaces apart); an inactive pair only `−s λ` (s = 1 m/N), which pins `λ = 0`, as a slack
//! cable does. The pairs change as the wall moves: [`scan`] finds every pair closer than a
//! detection distance, the solvers hold the set fixed over a step, update active/inactive by the
//! cables' active-set rule (`crate::cables::ActiveSetRule`) and end steps on the switches.
//!
//! [`ContactKernel`] splits each pair into one element per node it involves ("pieces":
//! `g = Σ_a g_a(q_a)`), acting on `(x_a, y_a, θ_a, λ)`, so that the assembler's pattern couples
//! each node only with the pair's multiplier.

use super::ring::RingModel;
use crate::assembly::{ElementKernel, KernelError};
use crate::common::robot;

mod clearance;
pub use clearance::{clear_of_contact, face_displacement_bound, ClearScans};

/// The rigid core and which contacts are on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Radius of the rigid core (m), `None` for none. Default 0.006 [E]: the central mould at
    /// the cable plane holds the fixed pulley beside the GM12A gearmotor (12 mm housing); the
    /// paper gives no dimension (docs/physics.md §4.10). Valid: > 0 and below the inner radius.
    pub core_radius: Option<f64>,
    /// Centre of the core (m). Default the ring centre.
    pub core_centre: [f64; 2],
    /// Inner surface against itself. Default true.
    pub self_contact: bool,
    /// Pairs closer than this are tracked (m). Default 0.5 h at construction by
    /// [`ContactParams::for_thickness`]. Valid: > 0.
    pub detection_distance: f64,
    /// Largest penetration an accepted state may keep (m), measured from both sides: the
    /// geometry held over a step and the regularising compliance leave small residues.
    /// Default 0.02 h. Valid: > 0.
    pub penetration_tolerance: f64,
    /// Largest fresh penetration an error-controlled step may add to the one its start state
    /// has (m): a step that adds more is retaken shorter, as the error control retakes a
    /// step (at the shortest step it is kept, within `penetration_tolerance`). The geometry
    /// held over a step lets a pair that is not yet active end a step "touching" on its held
    /// line while its fresh gap is tens of µm negative; the next steps push that out, and the
    /// contact force works on it (docs/physics.md §4.10). Default 2e-4 h (1 µm for the robot).
    /// Valid: > 0.
    pub penetration_growth: f64,
    /// Compliance of a wall-on-wall pair as a fraction of the wall's through-thickness
    /// compliance h/(E L w) over one element (−): `g + ε λ ≥ 0`, a spring. It keeps the
    /// redundant pairs of a two-sided contact (each surface's nodes against the other's
    /// segments) solvable. Default 1e-3 (ε ≈ 1e-6 m/N for the robot: 1 µm per N). Valid: > 0.
    pub compliance_fraction: f64,
}

impl ContactParams {
    /// Default core radius (m), see [`ContactParams::core_radius`].
    pub const CORE_RADIUS: f64 = 0.006;

    /// The defaults for a wall of thickness `h` (m): core of [`Self::CORE_RADIUS`] at the
    /// centre, self-contact on, detection at h/2, tolerance 0.02 h, compliance fraction 1e-3.
    pub fn for_thickness(h: f64) -> Self {
        Self {
            core_radius: Some(Self::CORE_RADIUS),
            core_centre: [0.0, 0.0],
            self_contact: true,
            detection_distance: 0.5 * h,
            penetration_tolerance: 0.02 * h,
            penetration_growth: 2e-4 * h,
            compliance_fraction: 1e-3,
        }
    }

    /// No contact at all (what the model did before contact existed).
    pub fn off(h: f64) -> Self {
        Self {
            core_radius: None,
            self_contact: false,
            ..Self::for_thickness(h)
        }
    }

    /// Whether any contact is modelled.
    pub fn enabled(&self) -> bool {
        self.core_radius.is_some() || self.self_contact
    }
}

impl Default for ContactParams {
    /// [`ContactParams::for_thickness`] of the robot's 5 mm wall.
    fn default() -> Self {
        Self::for_thickness(robot::WALL_THICKNESS)
    }
}

/// Which face of the wall a surface pair's node and segment lie on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Face {
    /// The chamber side, `p = x + (h/2) n`, touched from the chamber.
    Inner,
    /// The outer water's side, `p = x − (h/2) n`, touched from outside: the two flanks of a
    /// notch at a pulled attachment meet there.
    Outer,
}

impl Face {
    /// Offset `z` of the face's points along the section normal `n` (m), for thickness `h`.
    pub fn offset(self, h: f64) -> f64 {
        match self {
            Face::Inner => 0.5 * h,
            Face::Outer => -0.5 * h,
        }
    }
}

/// What a node touches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// The rigid core (with the node's inner-surface point).
    Core,
    /// The segment of face `face` from node `start` to the next, at parameter `s` with the
    /// unit normal `normal` (the gap's weight `w`) on the side it is touched from (the chamber
    /// side for the inner face, the water side for the outer; both held fixed over a step);
    /// the node's point is on the same face.
    Surface {
        start: usize,
        s: f64,
        normal: [f64; 2],
        face: Face,
    },
}

/// One contact pair: a node's inner-surface point and what it may touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPair {
    pub node: usize,
    pub target: Target,
}

impl ContactPair {
    /// Identity across re-projections: the node and the kind of target (a node sliding onto
    /// the next segment stays the same pair, keeping its force and active flag).
    pub fn key(&self) -> (usize, Option<Face>) {
        match self.target {
            Target::Core => (self.node, None),
            Target::Surface { face, .. } => (self.node, Some(face)),
        }
    }

    /// The face the pair's node point lies on (the inner one for the core).
    pub fn face(&self) -> Face {
        match self.target {
            Target::Core => Face::Inner,
            Target::Surface { face, .. } => face,
        }
    }
}

/// Point of node `i` on face `face` and the face's normal there, pointing away from the wall
/// (into the chamber for the inner face, into the outer water for the outer).
fn face_point(ring: &RingModel, q: &[f64], i: usize, face: Face) -> ([f64; 2], [f64; 2]) {
    face_point_with(ring, q, i, face, section_normal(ring, q, i))
}

/// The section normal `n(ψ_i)` of node `i` at `q`.
fn section_normal(ring: &RingModel, q: &[f64], i: usize) -> [f64; 2] {
    let psi = ring.node_tangent_angles[i] + q[3 * i + 2];
    [-psi.sin(), psi.cos()]
}

/// [`face_point`] with the node's section normal `n` already evaluated (a scan evaluates it
/// once per node for the core and both faces).
fn face_point_with(
    ring: &RingModel,
    q: &[f64],
    i: usize,
    face: Face,
    n: [f64; 2],
) -> ([f64; 2], [f64; 2]) {
    let z = face.offset(ring.section.thickness);
    let sign = z.signum();
    (
        [q[3 * i] + z * n[0], q[3 * i + 1] + z * n[1]],
        [sign * n[0], sign * n[1]],
    )
}

/// Inner-surface point of node `i` and the section normal there.
#[cfg(test)]
fn surface_point(ring: &RingModel, q: &[f64], i: usize) -> ([f64; 2], [f64; 2]) {
    face_point(ring, q, i, Face::Inner)
}

/// Gap of `pair` at state `q` with its held geometry (m).
pub fn gap(ring: &RingModel, params: &ContactParams, q: &[f64], pair: &ContactPair) -> f64 {
    let (p, _) = face_point(ring, q, pair.node, pair.face());
    match pair.target {
        Target::Core => {
            let c = params.core_centre;
            (p[0] - c[0]).hypot(p[1] - c[1]) - params.core_radius.unwrap_or(0.0)
        }
        Target::Surface {
            start,
            s,
            normal,
            face,
        } => {
            let n = ring.n_nodes();
            let (a, _) = face_point(ring, q, start, face);
            let (b, _) = face_point(ring, q, (start + 1) % n, face);
            let m = [(1.0 - s) * a[0] + s * b[0], (1.0 - s) * a[1] + s * b[1]];
            normal[0] * (p[0] - m[0]) + normal[1] * (p[1] - m[1])
        }
    }
}

/// Nodes skipped on either side of a segment when looking for surface contact: the surface's
/// own continuation within about one wall thickness (at least two elements).
pub fn neighbour_skip(ring: &RingModel) -> usize {
    let element = ring.elements.first().map_or(1.0, |e| e.length);
    ((ring.section.thickness / element).ceil() as usize).max(2)
}

/// Every pair at state `q` whose gap is below `max_gap` (m), freshly projected: for each node
/// its core pair, and its nearest admissible surface segment (gap above −h/2; a clamped
/// projection only in a corner's dead zone) when that segment's gap is below `max_gap`; in
/// node order, core first; surface pairs from both sides (module docs).
pub fn scan(ring: &RingModel, params: &ContactParams, q: &[f64], max_gap: f64) -> Vec<ContactPair> {
    let mut pairs = Vec::new();
    let normals: Vec<[f64; 2]> = (0..ring.n_nodes())
        .map(|i| section_normal(ring, q, i))
        .collect();
    if let Some(r) = params.core_radius {
        let c = params.core_centre;
        for (i, &normal) in normals.iter().enumerate() {
            let (p, _) = face_point_with(ring, q, i, Face::Inner, normal);
            if (p[0] - c[0]).hypot(p[1] - c[1]) - r < max_gap {
                pairs.push(ContactPair {
                    node: i,
                    target: Target::Core,
                });
            }
        }
    }
    if params.self_contact {
        for face in [Face::Inner, Face::Outer] {
            scan_face(ring, q, &normals, max_gap, face, &mut pairs);
        }
    }
    pairs.sort_by_key(ContactPair::key);
    pairs
}

/// The surface pairs of face `face` at `q` closer than `max_gap` into `pairs` ([`scan`]).
fn scan_face(
    ring: &RingModel,
    q: &[f64],
    normals: &[[f64; 2]],
    max_gap: f64,
    face: Face,
    pairs: &mut Vec<ContactPair>,
) {
    let n = ring.n_nodes();
    let points: Vec<([f64; 2], [f64; 2])> = (0..n)
        .map(|i| face_point_with(ring, q, i, face, normals[i]))
        .collect();
    let h = ring.section.thickness;
    let skip = neighbour_skip(ring);
    let boxes = SegmentBoxes::new(n, |j| points[j].0, max_gap.max(0.5 * h));
    let mut candidates = Vec::new();
    for (i, &(p, _)) in points.iter().enumerate() {
        let mut best: Option<(f64, f64, ContactPair)> = None;
        boxes.foreign_containing(p, i, skip, &mut candidates);
        for &j in &candidates {
            debug_assert!(!own_neighbourhood(i, j, n, skip));
            let k = (j + 1) % n;
            let ((a, na), (b, nb)) = (points[j], points[k]);
            let t = [b[0] - a[0], b[1] - a[1]];
            let length2 = t[0] * t[0] + t[1] * t[1];
            if length2 == 0.0 {
                continue;
            }
            // Clamped to the segment: a node facing a convex corner of the other surface (in
            // the dead zone between its two segments' normals) meets the corner node itself.
            // Only there: a node beyond the segment's end that projects onto the adjacent
            // segment faces that one (or, when it is the node's own neighbourhood, nothing),
            // and the clamped `g` would measure it against the extension of this segment
            // behind a fold, a penetration that is not there.
            let raw = ((p[0] - a[0]) * t[0] + (p[1] - a[1]) * t[1]) / length2;
            let beyond = |from: usize| {
                let (c, d) = (points[from % n].0, points[(from + 1) % n].0);
                let u = [d[0] - c[0], d[1] - c[1]];
                ((p[0] - c[0]) * u[0] + (p[1] - c[1]) * u[1]) / (u[0] * u[0] + u[1] * u[1])
            };
            if (raw > 1.0 && beyond(j + 1) > 0.0) || (raw < 0.0 && beyond(j + n - 1) < 1.0) {
                continue;
            }
            let held = if (0.0..=1.0).contains(&raw) {
                let mid = [q[3 * k] - q[3 * j], q[3 * k + 1] - q[3 * j + 1]];
                segment_geometry(face, p, (a, na), (b, nb), mid, raw)
            } else {
                // The corner node at the clamped end and the chords on either side of it.
                let chord = |from: usize| {
                    let (c, d) = (points[from % n].0, points[(from + 1) % n].0);
                    [d[0] - c[0], d[1] - c[1]]
                };
                let (s, before, after) = if raw > 1.0 {
                    (1.0, t, chord(j + 1))
                } else {
                    (0.0, chord(j + n - 1), t)
                };
                let c = if raw > 1.0 { b } else { a };
                corner_normal(face, before, after)
                    .or_else(|| interpolated_normal(na, nb, s))
                    .map(|bisector| (s, towards_corner(p, c, bisector)))
            };
            let Some((s, normal)) = held else {
                continue;
            };
            let m = [a[0] + s * t[0], a[1] + s * t[1]];
            let g = normal[0] * (p[0] - m[0]) + normal[1] * (p[1] - m[1]);
            // The nearest segment (Euclidean) is the one the node faces. Its gap decides
            // whether the pair is tracked, not the other way round: a segment whose end the
            // node lies beyond (clamped projection) can give a negative `g` while the adjacent
            // segment, which the node does face and which is nearer, gives a positive one.
            let distance = (p[0] - m[0]).hypot(p[1] - m[1]);
            if g > -0.5 * h && best.is_none_or(|(bd, _, _)| distance < bd) {
                best = Some((
                    distance,
                    g,
                    ContactPair {
                        node: i,
                        target: Target::Surface {
                            start: j,
                            s,
                            normal,
                            face,
                        },
                    },
                ));
            }
        }
        if let Some((_, g, pair)) = best {
            if g < max_gap {
                pairs.push(pair);
            }
        }
    }
}

/// The unit normal of a face chord `t` on the side the face is touched from: left of the
/// ring's anticlockwise order on the inner face (the chamber), right on the outer.
fn chord_normal(face: Face, t: [f64; 2]) -> [f64; 2] {
    let length = t[0].hypot(t[1]);
    let left = [-t[1] / length, t[0] / length];
    match face {
        Face::Inner => left,
        Face::Outer => [-left[0], -left[1]],
    }
}

/// The normalised interpolation `(1 − s) na + s nb` of two nodal normals; `None` when it
/// (nearly) vanishes.
fn interpolated_normal(na: [f64; 2], nb: [f64; 2], s: f64) -> Option<[f64; 2]> {
    let nu = [(1.0 - s) * na[0] + s * nb[0], (1.0 - s) * na[1] + s * nb[1]];
    let norm = nu[0].hypot(nu[1]);
    (norm >= 1e-6).then(|| [nu[0] / norm, nu[1] / norm])
}

/// The normal of a convex corner between the face chords `before` and `after` (a node in the
/// corner's dead zone meets the corner node): the bisector of the two chord normals, so that
/// the dead zone's gap meets each segment's at its edge to first order at contact. It was the
/// corner node's section normal, which a sheared section tilts towards the surface (test5-ring
/// with the water's added mass, 8.73-8.78 s: within 11° of the chord, 2.8e-3 J of contact work
/// in 50 ms as the node went on and off the corner). `None` for a hairpin.
fn corner_normal(face: Face, before: [f64; 2], after: [f64; 2]) -> Option<[f64; 2]> {
    let (u, v) = (chord_normal(face, before), chord_normal(face, after));
    let sum = [u[0] + v[0], u[1] + v[1]];
    let norm = sum[0].hypot(sum[1]);
    (norm >= 1e-3).then(|| [sum[0] / norm, sum[1] / norm])
}

/// The weight of a node at `p` in the dead zone of the corner `c` (`bisector`: the corner's
/// normal, [`corner_normal`]): the unit vector from the corner to the node, signed by the side
/// of the bisector, so that the gap is the signed distance to the corner point. That is the
/// distance to the polyline, and at the dead zone's edges it meets each segment's distance to
/// its chord in value and gradient. Measured along the bisector instead, the gap fell short of
/// a segment's by `1 − cos(α/2)` at the edge (α the angle between the chords): a node held
/// onto a sharp corner went between the dead zone and a segment at nearly every step, and
/// each change of measure was a jump that the next step pushed out (test6-ring with the
/// water's added mass at 9.55-9.58 s, chords 80° apart: 4.4e-3 J in 30 ms; docs/physics.md
/// §4.10). At the corner itself, the bisector.
fn towards_corner(p: [f64; 2], c: [f64; 2], bisector: [f64; 2]) -> [f64; 2] {
    let r = [p[0] - c[0], p[1] - c[1]];
    let distance = r[0].hypot(r[1]);
    if distance <= 1e-12 {
        return bisector;
    }
    let sign = if r[0] * bisector[0] + r[1] * bisector[1] < 0.0 {
        -1.0
    } else {
        1.0
    };
    [sign * r[0] / distance, sign * r[1] / distance]
}

/// Where a node at `p` facing the segment of face `face` from `a` to `b` (nodal normals
/// `na`, `nb` on the touched side; `mid` the mid-surface chord of the same element; `raw ∈
/// [0, 1]` the chord's orthogonal foot) meets it, and the held gap's weight `w`, so that the
/// gap is `w · (p − (1 − s) a − s b)`; `None` for a degenerate normal.
///
/// - The signed distance to the chord: `s` the orthogonal foot and `w` the chord's unit normal
///   on the touched side ([`chord_normal`]). Held over a step its zero set is the chord's line
///   itself, so a node that slides along the segment keeps its gap to second order, and the
///   fresh projection at the step's end agrees with the held one. Before, the gap was measured
///   along the interpolated nodal normal `ν` (`w = ν`, `s` where `ν` through the node meets the
///   segment). Held, that zero set is the line through the contact point perpendicular to `ν`,
///   which leaves the chord by `sin β` per unit of slide where `ν` leans against the chord's
///   normal by `β`. A sliding node then ended every step freshly projected `L Δs sin β` behind
///   the chord, and the next step pushed that out under the contact force: work fed into the
///   wall at every step, however short. In test4-ring with the water's added mass it was
///   84-93 % of the contact work that stopped the run (5.39-5.46 s: β ≈ 30-55° on the outer
///   face of a fold, 16-35 µm behind at 20-60 N, up to 1.5e-3 J per step), and next to a
///   pulled attachment sheared sections tilted `ν` to within 12° of the chord (docs/physics.md
///   §4.10).
/// - A face chord that runs against its mid-surface chord (the concave face of a fold tighter
///   than the face's offset, where the offset polyline folds over itself) has no touched side
///   of its own: there the gap is measured along `ν` as before.
fn segment_geometry(
    face: Face,
    p: [f64; 2],
    (a, na): ([f64; 2], [f64; 2]),
    (b, nb): ([f64; 2], [f64; 2]),
    mid: [f64; 2],
    raw: f64,
) -> Option<(f64, [f64; 2])> {
    let t = [b[0] - a[0], b[1] - a[1]];
    if t[0] * mid[0] + t[1] * mid[1] <= 0.0 {
        let s = normal_projection(p, a, t, na, nb).unwrap_or(raw);
        return interpolated_normal(na, nb, s).map(|nu| (s, nu));
    }
    Some((raw, chord_normal(face, t)))
}

/// The segment boxes of a closed polygon of `n` points (segment `j` from point `j` to `j + 1`),
/// widened by `reach`, binned on a uniform grid whose cells are at least as large as every box.
///
/// A query visits only the boxes that overlap the query point's cell. The sorted sweep this
/// replaces visited every box whose left edge lay within two box widths of the point: a
/// vertical strip across the whole ring, which at the left and right of the ring runs along
/// the wall for several centimetres, so that a scan cost O(N²) once the widening (half the
/// wall's thickness) spanned many elements (1024 elements: 29 % of a step, the top-end slope
/// of docs/performance.md). A cell now holds the segments of a few millimetres of wall. The
/// boxes that contain a point are the same and come in the same order.
struct SegmentBoxes {
    /// `(x0, x1, y0, y1)` of every segment `j`, at index `j`.
    boxes: Vec<(f64, f64, f64, f64)>,
    /// Lower-left corner of the grid.
    origin: [f64; 2],
    /// Side of a cell (at least the largest box extent).
    cell: f64,
    /// Cells along x and y.
    shape: [usize; 2],
    /// Start of each cell's list in `binned` (row-major cells, one more entry at the end).
    cell_start: Vec<usize>,
    /// The segments `j` whose boxes overlap each cell, increasing within a cell (so that a
    /// node's own neighbourhood, a range of `j`, is skipped by two binary searches).
    binned: Vec<usize>,
}

impl SegmentBoxes {
    fn new(n: usize, point: impl Fn(usize) -> [f64; 2], reach: f64) -> Self {
        let boxes: Vec<(f64, f64, f64, f64)> = (0..n)
            .map(|j| {
                let (a, b) = (point(j), point((j + 1) % n));
                (
                    a[0].min(b[0]) - reach,
                    a[0].max(b[0]) + reach,
                    a[1].min(b[1]) - reach,
                    a[1].max(b[1]) + reach,
                )
            })
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut extent = 0.0_f64;
        for b in &boxes {
            lo = [lo[0].min(b.0), lo[1].min(b.2)];
            hi = [hi[0].max(b.1), hi[1].max(b.3)];
            extent = extent.max(b.1 - b.0).max(b.3 - b.2);
        }
        let finite = boxes
            .iter()
            .all(|b| [b.0, b.1, b.2, b.3].iter().all(|v| v.is_finite()));
        if boxes.is_empty() || !finite {
            // No grid: one cell holding every box (a state with non-finite points is refused
            // elsewhere; here it only must not loop or allocate without bound).
            return Self {
                binned: (0..boxes.len()).collect(),
                cell_start: vec![0, boxes.len()],
                boxes,
                origin: [0.0; 2],
                cell: f64::INFINITY,
                shape: [1, 1],
            };
        }
        // Cells at least as large as every box (so a box overlaps at most 2 × 2 of them), and
        // at most about 4 n of them.
        let size = [hi[0] - lo[0], hi[1] - lo[1]];
        let max_cells = (4 * n).max(16) as f64;
        let cell = extent
            .max((size[0] * size[1] / max_cells).sqrt())
            .max(f64::MIN_POSITIVE);
        let cells_along = |length: f64| (length / cell).floor() as usize + 1;
        let shape = [cells_along(size[0]), cells_along(size[1])];
        let index = |v: f64, axis: usize| {
            (((v - lo[axis]) / cell).floor().max(0.0) as usize).min(shape[axis] - 1)
        };
        let cells_of = |b: &(f64, f64, f64, f64)| {
            let (x0, x1) = (index(b.0, 0), index(b.1, 0));
            let (y0, y1) = (index(b.2, 1), index(b.3, 1));
            (y0..=y1).flat_map(move |y| (x0..=x1).map(move |x| y * shape[0] + x))
        };
        let mut cell_start = vec![0usize; shape[0] * shape[1] + 1];
        for b in &boxes {
            for c in cells_of(b) {
                cell_start[c + 1] += 1;
            }
        }
        for c in 0..shape[0] * shape[1] {
            cell_start[c + 1] += cell_start[c];
        }
        let mut fill = cell_start.clone();
        // Filled in segment order, so that each cell's list comes out sorted by `j`.
        let mut binned = vec![0; cell_start[shape[0] * shape[1]]];
        for (j, b) in boxes.iter().enumerate() {
            for c in cells_of(b) {
                binned[fill[c]] = j;
                fill[c] += 1;
            }
        }
        Self {
            boxes,
            origin: lo,
            cell,
            shape,
            cell_start,
            binned,
        }
    }

    /// The segments whose (closed) box contains `p` and that are not node `i`'s own
    /// neighbourhood ([`own_neighbourhood`] with `skip`), in the order of their left edges
    /// (ties by index), into `out` (cleared first).
    ///
    /// A box that contains `p` overlaps `p`'s cell (the cell index is monotone in the
    /// coordinate, rounding included), so only that cell's list is read, and in it only the
    /// segments outside the own neighbourhood: the boxes widened by half the wall's thickness
    /// overlap every segment within about a thickness of the node along its own surface
    /// (2 skip of them, a number that grows with the mesh), and those are never partners.
    fn foreign_containing(&self, p: [f64; 2], i: usize, skip: usize, out: &mut Vec<usize>) {
        out.clear();
        let n = self.boxes.len();
        if 2 * skip + 2 >= n {
            return;
        }
        let cell = |v: f64, axis: usize| {
            let u = ((v - self.origin[axis]) / self.cell).floor();
            (u >= 0.0 && u < self.shape[axis] as f64).then_some(u as usize)
        };
        let list = match (cell(p[0], 0), cell(p[1], 1)) {
            _ if !self.cell.is_finite() => &self.binned[..],
            (Some(x), Some(y)) => {
                let c = y * self.shape[0] + x;
                &self.binned[self.cell_start[c]..self.cell_start[c + 1]]
            }
            _ => return,
        };
        // Own neighbourhood: j from i − skip − 1 to i + skip, modulo n.
        let (lo, hi) = (i as isize - skip as isize - 1, i + skip);
        let start = |j: usize| list.partition_point(|&e| e < j);
        let end = |j: usize| list.partition_point(|&e| e <= j);
        let ranges = if lo < 0 {
            // Own: [0, hi] and [lo + n, n).
            [end(hi)..start((lo + n as isize) as usize), 0..0]
        } else if hi >= n {
            // Own: [lo, n) and [0, hi − n].
            [end(hi - n)..start(lo as usize), 0..0]
        } else {
            [0..start(lo as usize), end(hi)..list.len()]
        };
        for range in ranges {
            for &j in &list[range] {
                let (x0, x1, y0, y1) = self.boxes[j];
                if p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1 {
                    out.push(j);
                }
            }
        }
        // The left-edge order, ties by index (the sweep's, which came from a sort of all
        // the boxes; only the few found are sorted now).
        out.sort_unstable_by(|&a, &b| self.boxes[a].0.total_cmp(&self.boxes[b].0).then(a.cmp(&b)));
    }
}

/// Whether segment `j` is node `i`'s own neighbourhood on a surface of `n` nodes: within
/// `skip` segments ahead or `skip + 1` behind ([`neighbour_skip`]), never a contact partner.
fn own_neighbourhood(i: usize, j: usize, n: usize, skip: usize) -> bool {
    let ahead = (j + n - i) % n;
    ahead <= skip || n - ahead <= skip + 1
}

/// The parameter `s ∈ [0, 1]` at which the point `p` lies on the line through the segment
/// point `a + s t` along the interpolated normal `(1 − s) na + s nb`, the root of
/// `(p − a − s t) × ((1 − s) na + s nb) = 0` nearest the chord's foot; `None` when no root
/// lies on the segment.
///
/// Used where the gap is measured along the interpolated normal (a face chord reversed
/// against its mid-surface chord, `segment_geometry`); there this, not the chord's orthogonal
/// foot, is the `s` at which a point's gap does not depend on the projection to first
/// order: where the nodal normals lean against the chord (the outer face at a tight fold, the
/// section rotated against the chord by shear), the orthogonal foot moved the measured gap by
/// `L Δs sin β` as a node slid (test4-ring with added mass at 8.79 s: a node on the core,
/// its outer face sliding by Δs = 0.07 along a segment whose normals lean by β ≈ 25°, held
/// gap 6e-11 m, freshly projected −1.2e-4 m, a penetration no step cut could undo).
fn normal_projection(
    p: [f64; 2],
    a: [f64; 2],
    t: [f64; 2],
    na: [f64; 2],
    nb: [f64; 2],
) -> Option<f64> {
    let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
    let d = [p[0] - a[0], p[1] - a[1]];
    let dn = [nb[0] - na[0], nb[1] - na[1]];
    // c0 + c1 s + c2 s² = 0.
    let (c0, c1, c2) = (cross(d, na), cross(d, dn) - cross(t, na), -cross(t, dn));
    let scale = c0.abs().max(c1.abs()).max(c2.abs());
    if scale == 0.0 {
        return None;
    }
    let roots: Vec<f64> = if c2.abs() <= 1e-12 * scale {
        if c1 == 0.0 {
            return None;
        }
        vec![-c0 / c1]
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return None;
        }
        // The root without cancellation, and the other from the product c0/c2.
        let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
        if q == 0.0 {
            vec![0.0]
        } else {
            vec![q / c2, c0 / q]
        }
    };
    let foot = (d[0] * t[0] + d[1] * t[1]) / (t[0] * t[0] + t[1] * t[1]);
    roots
        .into_iter()
        .filter(|s| (0.0..=1.0).contains(s))
        .min_by(|x, y| (x - foot).abs().total_cmp(&(y - foot).abs()))
}

/// The tracked pairs and their active flags.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactSet {
    pub pairs: Vec<ContactPair>,
    /// Whether each pair is active (`g = 0` enforced) or inactive (`λ = 0`).
    pub active: Vec<bool>,
}

impl ContactSet {
    /// Re-projects the set at state `q`: the pairs closer than the detection distance, plus
    /// every active pair (whatever its gap), flags carried over by [`ContactPair::key`].
    /// Returns the new set and, for each new pair, its index in the old set (to carry its
    /// multiplier).
    pub fn rescan(
        &self,
        ring: &RingModel,
        params: &ContactParams,
        q: &[f64],
    ) -> (ContactSet, Vec<Option<usize>>) {
        self.rescan_with(
            ring,
            params,
            q,
            scan(ring, params, q, params.detection_distance),
        )
    }

    /// [`Self::rescan`] with the scan at the detection distance already done: `scanned` must
    /// be `scan(ring, params, q, params.detection_distance)`.
    pub fn rescan_with(
        &self,
        ring: &RingModel,
        params: &ContactParams,
        q: &[f64],
        scanned: Vec<ContactPair>,
    ) -> (ContactSet, Vec<Option<usize>>) {
        let mut pairs = scanned;
        let keys: Vec<_> = pairs.iter().map(|p| p.key()).collect();
        // An active pair stays tracked even when the scan (gap window, projection range)
        // would drop it: its release is the active-set rule's to decide.
        for (pair, &active) in self.pairs.iter().zip(&self.active) {
            if active && !keys.contains(&pair.key()) {
                let fresh = scan(ring, params, q, f64::INFINITY)
                    .into_iter()
                    .find(|p| p.key() == pair.key());
                pairs.push(fresh.unwrap_or(*pair));
            }
        }
        pairs.sort_by_key(ContactPair::key);
        let old: Vec<Option<usize>> = pairs
            .iter()
            .map(|p| self.pairs.iter().position(|o| o.key() == p.key()))
            .collect();
        let active = old
            .iter()
            .map(|k| k.is_some_and(|k| self.active[k]))
            .collect();
        (ContactSet { pairs, active }, old)
    }

    /// The nodes each pair's gap involves (the node, and the segment's two ends or the node
    /// again for the core): what the assembler's pattern depends on.
    pub fn pattern(&self, n_nodes: usize) -> Vec<[usize; 3]> {
        self.pairs
            .iter()
            .map(|p| match p.target {
                Target::Core => [p.node; 3],
                Target::Surface { start, .. } => [p.node, start, (start + 1) % n_nodes],
            })
            .collect()
    }

    /// The forces of a rescanned set (`old` from [`Self::rescan`]) from the previous set's
    /// `forces`: carried over by pair, zero for a new pair.
    pub fn carried_forces(old: &[Option<usize>], forces: &[f64]) -> Vec<f64> {
        old.iter().map(|k| k.map_or(0.0, |k| forces[k])).collect()
    }

    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// How one piece of a pair's gap depends on its node's surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PieceLaw {
    /// `g_a = |p_a − c| − r`.
    Core { centre: [f64; 2], radius: f64 },
    /// `g_a = w · p_a`.
    Linear { weight: [f64; 2] },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    pair: usize,
    node: usize,
    law: PieceLaw,
    /// Offset of the node's point along its section normal (m): +h/2 on the inner face,
    /// −h/2 on the outer.
    offset: f64,
    /// The first piece of its pair carries the pinning row of an inactive pair and the
    /// compliance of an active one.
    first: bool,
    active: bool,
    /// Compliance ε of the pair (m/N; 0 for the core).
    compliance: f64,
}

/// Compliance pinning the force of an inactive pair to zero (m/N), as for a slack cable.
const INACTIVE_COMPLIANCE: f64 = 1.0;

/// The contact pairs as an [`ElementKernel`] (module docs): one element per (pair, node),
/// acting on `(x_a, y_a, θ_a, λ_k)`, `λ_k` the unknown at `multiplier_offset + k`.
pub struct ContactKernel<'a> {
    ring: &'a RingModel,
    pieces: Vec<Piece>,
    multiplier_offset: usize,
}

impl<'a> ContactKernel<'a> {
    pub fn new(
        ring: &'a RingModel,
        params: &ContactParams,
        set: &ContactSet,
        multiplier_offset: usize,
    ) -> Self {
        let n = ring.n_nodes();
        let compliance = wall_compliance(ring, params);
        let mut pieces = Vec::new();
        for (k, (pair, &active)) in set.pairs.iter().zip(&set.active).enumerate() {
            match pair.target {
                Target::Core => pieces.push(Piece {
                    pair: k,
                    node: pair.node,
                    law: PieceLaw::Core {
                        centre: params.core_centre,
                        radius: params.core_radius.unwrap_or(0.0),
                    },
                    offset: Face::Inner.offset(ring.section.thickness),
                    first: true,
                    active,
                    compliance: 0.0,
                }),
                Target::Surface {
                    start,
                    s,
                    normal,
                    face,
                } => {
                    let weighted = |c: f64| PieceLaw::Linear {
                        weight: [c * normal[0], c * normal[1]],
                    };
                    for (node, c, first) in [
                        (pair.node, 1.0, true),
                        (start, -(1.0 - s), false),
                        ((start + 1) % n, -s, false),
                    ] {
                        pieces.push(Piece {
                            pair: k,
                            node,
                            law: weighted(c),
                            offset: face.offset(ring.section.thickness),
                            first,
                            active,
                            compliance,
                        });
                    }
                }
            }
        }
        Self {
            ring,
            pieces,
            multiplier_offset,
        }
    }

    /// g_a, ∇g_a (3) and ∇²g_a (3×3 row-major) of piece `e` at its node's `(x, y, θ)`.
    fn piece_gap(&self, e: usize, local: &[f64]) -> Result<(f64, [f64; 3], [f64; 9]), KernelError> {
        let piece = &self.pieces[e];
        let z = piece.offset;
        let psi = self.ring.node_tangent_angles[piece.node] + local[2];
        let (sin, cos) = psi.sin_cos();
        let p = [local[0] - z * sin, local[1] + z * cos];
        // ∂p/∂θ and ∂²p/∂θ².
        let dp = [-z * cos, -z * sin];
        let ddp = [z * sin, -z * cos];
        let mut hessian = [0.0; 9];
        match piece.law {
            PieceLaw::Core { centre, radius } => {
                let d = [p[0] - centre[0], p[1] - centre[1]];
                let rho = d[0].hypot(d[1]);
                if rho.is_nan() || rho <= 1e-12 {
                    return Err(KernelError::NonFinite { element: e });
                }
                let u = [d[0] / rho, d[1] / rho];
                // ∂g/∂p = u, ∂²g/∂p² = (I − u uᵀ)/ρ; chain through J = [I | dp].
                let j = [[1.0, 0.0, dp[0]], [0.0, 1.0, dp[1]]];
                let hp = [
                    [(1.0 - u[0] * u[0]) / rho, -u[0] * u[1] / rho],
                    [-u[0] * u[1] / rho, (1.0 - u[1] * u[1]) / rho],
                ];
                let grad = [u[0], u[1], u[0] * dp[0] + u[1] * dp[1]];
                for a in 0..3 {
                    for b in 0..3 {
                        let mut v = 0.0;
                        for k in 0..2 {
                            for l in 0..2 {
                                v += j[k][a] * hp[k][l] * j[l][b];
                            }
                        }
                        hessian[3 * a + b] = v;
                    }
                }
                hessian[8] += u[0] * ddp[0] + u[1] * ddp[1];
                Ok((rho - radius, grad, hessian))
            }
            PieceLaw::Linear { weight: w } => {
                let grad = [w[0], w[1], w[0] * dp[0] + w[1] * dp[1]];
                hessian[8] = w[0] * ddp[0] + w[1] * ddp[1];
                Ok((w[0] * p[0] + w[1] * p[1], grad, hessian))
            }
        }
    }
}

impl ElementKernel for ContactKernel<'_> {
    fn n_elements(&self) -> usize {
        self.pieces.len()
    }

    fn n_local_dofs(&self) -> usize {
        4
    }

    fn local_dofs_into(&self, element: usize, dofs: &mut [usize]) {
        let piece = &self.pieces[element];
        let i = 3 * piece.node;
        dofs.copy_from_slice(&[i, i + 1, i + 2, self.multiplier_offset + piece.pair]);
    }

    fn energy(&self, element: usize, local: &[f64]) -> Result<f64, KernelError> {
        let piece = &self.pieces[element];
        let lambda = local[3];
        Ok(if piece.active {
            let own = if piece.first { piece.compliance } else { 0.0 };
            -lambda * self.piece_gap(element, local)?.0 - 0.5 * own * lambda * lambda
        } else if piece.first {
            -0.5 * INACTIVE_COMPLIANCE * lambda * lambda
        } else {
            0.0
        })
    }

    fn internal_force_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut stiffness = [0.0; 16];
        self.force_and_stiffness_into(element, local, force, &mut stiffness)
    }

    fn stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let mut force = [0.0; 4];
        self.force_and_stiffness_into(element, local, &mut force, stiffness)
    }

    fn force_and_stiffness_into(
        &self,
        element: usize,
        local: &[f64],
        force: &mut [f64],
        stiffness: &mut [f64],
    ) -> Result<(), KernelError> {
        let piece = &self.pieces[element];
        let lambda = local[3];
        force.iter_mut().for_each(|f| *f = 0.0);
        stiffness.iter_mut().for_each(|k| *k = 0.0);
        if piece.active {
            let (g, grad, hessian) = self.piece_gap(element, local)?;
            for a in 0..3 {
                force[a] = -lambda * grad[a];
                for b in 0..3 {
                    stiffness[4 * a + b] = -lambda * hessian[3 * a + b];
                }
                stiffness[4 * a + 3] = -grad[a];
                stiffness[12 + a] = -grad[a];
            }
            force[3] = -g;
            if piece.first {
                force[3] -= piece.compliance * lambda;
                stiffness[15] = -piece.compliance;
            }
        } else if piece.first {
            force[3] = -INACTIVE_COMPLIANCE * lambda;
            stiffness[15] = -INACTIVE_COMPLIANCE;
        }
        if force.iter().chain(stiffness.iter()).any(|v| !v.is_finite()) {
            return Err(KernelError::NonFinite { element });
        }
        Ok(())
    }
}

/// Compliance ε of a wall-on-wall pair (m/N): `compliance_fraction · h / (E L w)`, the wall's
/// through-thickness compliance over one element of length L and the slice width w.
pub fn wall_compliance(ring: &RingModel, params: &ContactParams) -> f64 {
    let length = ring.elements.first().map_or(1.0, |e| e.length);
    let (h, w) = (ring.section.thickness, ring.section.width);
    params.compliance_fraction * h / (ring.material.small_strain_youngs_modulus() * length * w)
}

/// ∇g of `pair` at `q` with its held geometry: one `(node, [∂g/∂x, ∂g/∂y, ∂g/∂θ])` per node
/// the gap involves (for the impact loss of a closing contact).
pub fn gap_gradient(
    ring: &RingModel,
    params: &ContactParams,
    q: &[f64],
    pair: &ContactPair,
) -> Vec<(usize, [f64; 3])> {
    let set = ContactSet {
        pairs: vec![*pair],
        active: vec![true],
    };
    let kernel = ContactKernel::new(ring, params, &set, 0);
    (0..kernel.pieces.len())
        .filter_map(|e| {
            let node = kernel.pieces[e].node;
            let local = [q[3 * node], q[3 * node + 1], q[3 * node + 2], 0.0];
            kernel.piece_gap(e, &local).ok().map(|(_, g, _)| (node, g))
        })
        .collect()
}

/// Smallest gap over every pair the scan finds at `q` (freshly projected, from both sides),
/// with its pair; `None` when no pair is within `max_gap`. What "the wall penetrates" is
/// measured by.
pub fn smallest_gap(
    ring: &RingModel,
    params: &ContactParams,
    q: &[f64],
    max_gap: f64,
) -> Option<(f64, ContactPair)> {
    smallest_gap_of(ring, params, q, &scan(ring, params, q, max_gap))
}

/// Smallest gap at `q` over `pairs` (freshly projected by a scan at `q`), with its pair; the
/// first of equal ones.
pub fn smallest_gap_of(
    ring: &RingModel,
    params: &ContactParams,
    q: &[f64],
    pairs: &[ContactPair],
) -> Option<(f64, ContactPair)> {
    pairs
        .iter()
        .map(|p| (gap(ring, params, q, p), *p))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Whether [`scan`] at `max_gap` selects, node by node, the same segments as at 0, so that the
/// pairs of the scan at 0 are exactly those of the scan at `max_gap` with a negative gap:
/// both sweep the segment boxes widened by `max(max_gap, h/2)` (`scan_face`).
pub fn scan_contains_the_penetrating_pairs(ring: &RingModel, max_gap: f64) -> bool {
    max_gap <= 0.5 * ring.section.thickness
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::testing::check_kernels;
    use crate::structure::{WallMaterial, WallSection};
    use softjet_mesh::{ring_mesh, RingMeshParams};

    /// Where the interpolated normal meets the point twice on the segment, the projection is
    /// the root nearest the chord's orthogonal foot (a state no swim test builds: mutation
    /// testing found the foot's formula unchecked). Segment from (0, 0) along (2, 0), nodal
    /// normals (−1, 1) and (2, −0.5), the point (0.6, −0.45): roots near s = 0.129 and 0.388,
    /// foot 0.3.
    #[test]
    fn the_normal_projection_takes_the_root_nearest_the_foot() {
        let (p, a, t, na, nb) = (
            [0.6, -0.45],
            [0.0, 0.0],
            [2.0, 0.0],
            [-1.0, 1.0],
            [2.0, -0.5],
        );
        let residual = |s: f64| {
            let n = [(1.0 - s) * na[0] + s * nb[0], (1.0 - s) * na[1] + s * nb[1]];
            (p[0] - a[0] - s * t[0]) * n[1] - (p[1] - a[1] - s * t[1]) * n[0]
        };
        // Both roots on the segment, bracketed independently of the function under test.
        let bisect = |mut lo: f64, mut hi: f64| {
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if residual(lo) * residual(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let (first, second) = (bisect(0.0, 0.25), bisect(0.25, 1.0));
        assert!(residual(0.0) * residual(0.25) < 0.0 && residual(0.25) * residual(1.0) < 0.0);
        assert!(
            (first - 0.129).abs() < 1e-3 && (second - 0.388).abs() < 1e-3,
            "{first} {second}"
        );
        let s = normal_projection(p, a, t, na, nb).expect("two roots on the segment");
        // The foot is 0.3: the second root is nearer.
        assert!(
            (s - second).abs() < 1e-12,
            "{s} against {second} (the other root {first})"
        );
    }

    /// The grid query against the brute force over every segment (its box contains the point,
    /// not the node's own neighbourhood, in the order of the left edges with ties by index),
    /// on folded, self-crossing and tiny polygons, for every node, with the own neighbourhood
    /// wrapping round either end of the numbering, and for points off the polygon.
    #[test]
    fn the_binned_boxes_find_what_a_brute_force_finds_in_its_order() {
        let mut rng = crate::common::Lcg::new(21);
        for (n, skip, reach, wobble) in [
            (64, 2, 2.5e-3, 0.3),
            (1024, 22, 2.5e-3, 0.05),
            (200, 6, 0.0, 0.8),
            (7, 2, 1e-3, 0.5),
            (6, 2, 1e-3, 0.5),
            (5, 1, 1e-2, 0.0),
        ] {
            // A ring with a random radial wobble, squashed into a figure of eight (folds that
            // bring far segments close and make boxes share left edges).
            let points: Vec<[f64; 2]> = (0..n)
                .map(|j| {
                    let a = std::f64::consts::TAU * j as f64 / n as f64;
                    let r = 0.0375 * (1.0 + wobble * 0.1 * rng.next());
                    [r * a.cos(), 0.6 * r * (2.0 * a).sin()]
                })
                .collect();
            let boxes = SegmentBoxes::new(n, |j| points[j], reach);
            let mut queries: Vec<(usize, [f64; 2])> = points.iter().copied().enumerate().collect();
            queries.extend((0..n).map(|i| (i, [0.05 * rng.next(), 0.05 * rng.next()])));
            queries.push((0, [1.0, 1.0]));
            let mut found = Vec::new();
            for (i, p) in queries {
                let mut expected: Vec<(f64, usize)> = (0..n)
                    .filter(|&j| !own_neighbourhood(i, j, n, skip))
                    .filter_map(|j| {
                        let (a, b) = (points[j], points[(j + 1) % n]);
                        let x0 = a[0].min(b[0]) - reach;
                        let inside = p[0] >= x0
                            && p[0] <= a[0].max(b[0]) + reach
                            && p[1] >= a[1].min(b[1]) - reach
                            && p[1] <= a[1].max(b[1]) + reach;
                        inside.then_some((x0, j))
                    })
                    .collect();
                expected.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
                let expected: Vec<usize> = expected.into_iter().map(|e| e.1).collect();
                boxes.foreign_containing(p, i, skip, &mut found);
                assert_eq!(found, expected, "n = {n}, node {i}, point {p:?}");
            }
        }
    }

    /// The robot's ring: R_m = 37.5 mm, h = 5 mm, w = 32 mm, attachments at 0°, 90°, ...
    pub(super) fn ring(n_elements: usize) -> RingModel {
        let mesh = ring_mesh(&RingMeshParams {
            mid_radius: 0.0375,
            attachment_angles_rad: (0..4)
                .map(|k| k as f64 * std::f64::consts::FRAC_PI_2)
                .collect(),
            n_elements,
        })
        .expect("mesh");
        RingModel::new(
            mesh,
            WallMaterial::ecoflex_00_30(),
            WallSection::new(0.005, 0.032),
        )
    }

    /// A state with the ring squashed into an ellipse of semi-axes (a, b) and rotations
    /// `theta(i)`: two flanks facing each other across the minor axis.
    pub(super) fn ellipse(
        ring: &RingModel,
        a: f64,
        b: f64,
        theta: impl Fn(usize) -> f64,
    ) -> Vec<f64> {
        let mut q = ring.reference_state();
        for (i, angle) in ring.mesh.node_angles_rad.iter().enumerate() {
            q[3 * i] = a * angle.cos();
            q[3 * i + 1] = b * angle.sin();
            q[3 * i + 2] = theta(i);
        }
        q
    }

    /// FD check of the kernel with every branch: core pairs and surface pairs, active and
    /// inactive, at a deformed state with non-zero multipliers. Per-block scaling: a 0.1 %
    /// error in any block (the geometric λ ∇²g block included) fails the 1e-6 tolerance.
    #[test]
    fn tangent_and_force_match_finite_differences_on_every_branch() {
        let ring = ring(32);
        let n = ring.n_nodes();
        let h = ring.section.thickness;
        let q = ellipse(&ring, 0.036, 0.0045, |i| 0.05 * (i as f64).sin());
        let params = ContactParams {
            core_radius: Some(0.001),
            detection_distance: 0.01,
            ..ContactParams::for_thickness(h)
        };
        let mut pairs = scan(&ring, &params, &q, 0.02);
        let surface = pairs
            .iter()
            .filter(|p| {
                matches!(
                    p.target,
                    Target::Surface {
                        face: Face::Inner,
                        ..
                    }
                )
            })
            .count();
        let core = pairs
            .iter()
            .filter(|p| matches!(p.target, Target::Core))
            .count();
        assert!(
            surface >= 4 && core >= 4,
            "{surface} surface and {core} core pairs"
        );
        // Outer-face pairs (the branch with the point at −h/2 along the normal): the kernel
        // does not care whether the geometry is one the scan would find.
        for i in [3, 11, 20] {
            pairs.push(ContactPair {
                node: i,
                target: Target::Surface {
                    start: (i + n / 2) % n,
                    s: 0.3,
                    normal: face_point(&ring, &q, (i + n / 2) % n, Face::Outer).1,
                    face: Face::Outer,
                },
            });
        }
        let set = ContactSet {
            active: (0..pairs.len()).map(|k| k % 3 != 2).collect(),
            pairs,
        };
        let offset = 3 * n;
        let kernel = ContactKernel::new(&ring, &params, &set, offset);
        let mut state = q.clone();
        state.extend((0..set.len()).map(|k| 0.3 + 0.1 * k as f64));
        let steps: Vec<f64> = (0..state.len())
            .map(|i| if i < offset && i % 3 != 2 { 1e-7 } else { 1e-6 })
            .collect();
        let classes: Vec<usize> = (0..state.len())
            .map(|i| {
                if i >= offset {
                    2
                } else {
                    usize::from(i % 3 == 2)
                }
            })
            .collect();
        let check = check_kernels(&[&kernel], &state, &steps, &classes, true);
        // force = ∇energy to the round-off of differencing an energy of ~0.6 J·m/m against the
        // 1e-3 N m rotation forces (1e-6); the tangent to 1e-9.
        assert!(check.force_error < 1e-5, "{check:?}");
        assert!(check.tangent_error < 1e-6, "{check:?}");
    }

    #[test]
    fn the_surface_gap_is_the_distance_across_a_squashed_ring_from_both_sides() {
        let ring = ring(64);
        let h = ring.section.thickness;
        let params = ContactParams {
            core_radius: None,
            ..ContactParams::for_thickness(h)
        };
        // Semi-minor axis b: the inner surfaces at the top and bottom are 2 (b − h/2) apart.
        let b = 0.004;
        let q = ellipse(&ring, 0.04, b, |_| 0.0);
        let pairs = scan(&ring, &params, &q, 2.0 * h);
        let top = 16; // node at 90°
        let pair = pairs
            .iter()
            .find(|p| {
                p.node == top
                    && matches!(
                        p.target,
                        Target::Surface {
                            face: Face::Inner,
                            ..
                        }
                    )
            })
            .expect("the top node sees the bottom surface");
        let g = gap(&ring, &params, &q, pair);
        // Along the interpolated nodal normal the gap is the distance across to second order
        // in the tilt between the segment and the normals (here 3.6e-6 relative).
        assert!((g / (2.0 * (b - 0.5 * h)) - 1.0).abs() < 1e-5, "gap {g}");
        // Both sides: the bottom node sees the top surface across the same gap (the pairs are
        // redundant where nodes face nodes; the compliance keeps them solvable).
        let bottom = pairs
            .iter()
            .find(|p| {
                p.node == 48
                    && matches!(
                        p.target,
                        Target::Surface {
                            face: Face::Inner,
                            ..
                        }
                    )
            })
            .expect("the bottom node sees the top surface");
        assert!((gap(&ring, &params, &q, bottom) - g).abs() < 1e-9);
        let (smallest, _) = smallest_gap(&ring, &params, &q, 2.0 * h).expect("pairs");
        assert!(smallest <= g, "{smallest} vs {g}");
    }

    /// A slot at the bottom of the ring (nodes 44-52: an attachment pulled up into the
    /// chamber), its flanks the mid-surfaces x = ∓d: the outer faces, x = ∓(d − h/2), face
    /// each other across the slot's water, the inner faces look away. With `d` below h/2 the
    /// outer faces overlap (the flanks pass through each other from outside, as measured in
    /// test 4 at 2π f with the water's added mass, docs/physics.md §4.10).
    fn slot(ring: &RingModel, d: f64) -> Vec<f64> {
        let mut q = ring.reference_state();
        let top = 48;
        for k in 0..=4_usize {
            let y = -0.012 - 0.004 * k as f64;
            for (node, x, direction) in [
                (top - k, -d, std::f64::consts::FRAC_PI_2),
                (top + k, d, -std::f64::consts::FRAC_PI_2),
            ] {
                q[3 * node] = x;
                q[3 * node + 1] = y;
                q[3 * node + 2] = direction - ring.node_tangent_angles[node];
            }
        }
        q
    }

    #[test]
    fn the_outer_faces_of_a_slot_meet_and_their_overlap_is_a_penetration() {
        let ring = ring(64);
        let h = ring.section.thickness;
        let params = ContactParams {
            core_radius: None,
            ..ContactParams::for_thickness(h)
        };
        let outer_pair = |q: &[f64], node: usize| {
            scan(&ring, &params, q, params.detection_distance)
                .into_iter()
                .find(|p| p.node == node && p.face() == Face::Outer)
        };
        // Outer faces 1 mm apart across the slot, from both sides.
        let d = 0.5 * h + 0.0005;
        let q = slot(&ring, d);
        for (node, other) in [(46, 50), (50, 46)] {
            let pair = outer_pair(&q, node).expect("the flank sees the other flank's outer face");
            let Target::Surface { start, .. } = pair.target else {
                panic!("a surface pair");
            };
            assert!(start.abs_diff(other) <= 1, "{pair:?}");
            let g = gap(&ring, &params, &q, &pair);
            assert!((g - (2.0 * d - h)).abs() < 1e-9, "gap {g}");
        }
        // The flanks crossed by 1 mm from outside: the inner faces are 2d + h apart and see
        // nothing; the outer ones report the overlap.
        let d = 0.5 * h - 0.0005;
        let q = slot(&ring, d);
        let (g, pair) = smallest_gap(&ring, &params, &q, 0.0).expect("a penetration");
        assert_eq!(pair.face(), Face::Outer, "{pair:?}");
        assert!((g - (2.0 * d - h)).abs() < 1e-9, "gap {g}");
        let inner_only = scan(&ring, &params, &q, 0.0)
            .into_iter()
            .filter(|p| p.face() == Face::Inner)
            .count();
        assert_eq!(inner_only, 0);
    }

    /// Moves node `i` so that its inner-surface point lands on `target`.
    fn place(ring: &RingModel, q: &mut [f64], i: usize, target: [f64; 2]) {
        let (p, _) = surface_point(ring, q, i);
        q[3 * i] += target[0] - p[0];
        q[3 * i + 1] += target[1] - p[1];
    }

    /// A node sliding along a segment whose nodal normals lean against the chord (sections
    /// rotated by 0.4 rad, as at a tight fold or next to a pulled attachment): the gap held from
    /// the start of the slide is the freshly projected one after it. Measured along the
    /// interpolated normal `ν`, the held line left the chord by `sin β` per unit of slide, and
    /// the two differed by `L Δs sin β` (1.4e-4 m here for Δs = 0.1), which the next step
    /// pushed out under the contact force: the contact work that stopped test4-ring with the
    /// water's added mass (docs/physics.md §4.10).
    #[test]
    fn a_node_sliding_along_a_leaning_segment_keeps_its_held_gap() {
        let ring = ring(64);
        let h = ring.section.thickness;
        let params = ContactParams {
            core_radius: None,
            ..ContactParams::for_thickness(h)
        };
        let (top, start) = (16, 47);
        let mut q = ellipse(&ring, 0.04, 0.006, |i| {
            if (44..=52).contains(&i) {
                0.4
            } else {
                0.0
            }
        });
        let (a, na) = surface_point(&ring, &q, start);
        let (b, _) = surface_point(&ring, &q, start + 1);
        let t = [b[0] - a[0], b[1] - a[1]];
        let length = t[0].hypot(t[1]);
        // The chamber side of the bottom segment (anticlockwise order: left of the chord).
        let nc = [-t[1] / length, t[0] / length];
        assert!(nc[0] * na[0] + nc[1] * na[1] < 0.95, "the sections lean");
        let d = 2e-4;
        let on = |s: f64| [a[0] + s * t[0] + d * nc[0], a[1] + s * t[1] + d * nc[1]];
        place(&ring, &mut q, top, on(0.3));
        let find = |q: &[f64]| {
            scan(&ring, &params, q, params.detection_distance)
                .into_iter()
                .find(|p| p.node == top && p.face() == Face::Inner)
                .expect("the top node sees the bottom surface")
        };
        let held = find(&q);
        let Target::Surface { start: j, s, .. } = held.target else {
            panic!("a surface pair");
        };
        assert_eq!(j, start);
        assert!((s - 0.3).abs() < 1e-9, "s = {s}");
        assert!((gap(&ring, &params, &q, &held) - d).abs() < 1e-12);
        place(&ring, &mut q, top, on(0.4));
        let fresh = find(&q);
        let (g_held, g_fresh) = (
            gap(&ring, &params, &q, &held),
            gap(&ring, &params, &q, &fresh),
        );
        assert!((g_fresh - d).abs() < 1e-12, "fresh gap {g_fresh}");
        assert!(
            (g_held - g_fresh).abs() < 1e-12,
            "held {g_held}, fresh {g_fresh}"
        );
    }

    /// A node in the dead zone of a convex corner (beyond the end of both segments) whose
    /// corner node's section is rotated by 1.2 rad (a sheared section beside a pulled
    /// attachment): its gap is its distance from the corner point, the distance to the
    /// surface, which meets each segment's gap at the dead zone's edges. Neither the corner's
    /// section normal (which leant towards the surface) nor the bisector of the chord normals
    /// (short of a segment's gap by `1 − cos(α/2)` at the edge) is used away from the corner
    /// itself: as a node held onto a sharp corner went between the dead zone and a segment,
    /// each change of measure was a jump that the next step pushed out under the contact
    /// force (docs/physics.md §4.10).
    #[test]
    fn a_node_beyond_a_convex_corner_is_at_its_distance_from_the_corner() {
        let ring = ring(64);
        let h = ring.section.thickness;
        let params = ContactParams {
            core_radius: None,
            ..ContactParams::for_thickness(h)
        };
        let (top, corner) = (16, 48);
        // A convex corner at the bottom node: the bottom pushed up by 2 mm (a notch seen from
        // inside is a convex corner of the inner surface).
        let mut q = ellipse(&ring, 0.04, 0.006, |i| if i == corner { 1.2 } else { 0.0 });
        q[3 * corner + 1] += 0.002;
        let (c, _) = surface_point(&ring, &q, corner);
        let chord = |from: usize| {
            let (u, _) = surface_point(&ring, &q, from);
            let (v, _) = surface_point(&ring, &q, from + 1);
            let t = [v[0] - u[0], v[1] - u[1]];
            let l = t[0].hypot(t[1]);
            [-t[1] / l, t[0] / l]
        };
        let (n0, n1) = (chord(corner - 1), chord(corner));
        let unit = |m: [f64; 2]| {
            let l = m[0].hypot(m[1]);
            [m[0] / l, m[1] / l]
        };
        let bisector = unit([n0[0] + n1[0], n0[1] + n1[1]]);
        // Inside the dead zone, near its edge on the second segment's side.
        let towards = unit([n0[0] + 4.0 * n1[0], n0[1] + 4.0 * n1[1]]);
        assert!(1.0 - (towards[0] * bisector[0] + towards[1] * bisector[1]) > 1e-3);
        let d = 3e-4;
        place(
            &ring,
            &mut q,
            top,
            [c[0] + d * towards[0], c[1] + d * towards[1]],
        );
        let pair = scan(&ring, &params, &q, params.detection_distance)
            .into_iter()
            .find(|p| p.node == top && p.face() == Face::Inner)
            .expect("the top node sees the corner");
        let Target::Surface { s, start, .. } = pair.target else {
            panic!("a surface pair");
        };
        assert!(
            (start == corner - 1 && s == 1.0) || (start == corner && s == 0.0),
            "{pair:?}"
        );
        let g = gap(&ring, &params, &q, &pair);
        assert!((g - d).abs() < 1e-12, "gap {g}");
    }

    /// Whether segments (a, b) and (c, d) cross (proper intersection).
    fn crosses(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
        let side = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        };
        side(a, b, c) * side(a, b, d) < 0.0 && side(c, d, a) * side(c, d, b) < 0.0
    }

    /// A notch (the bottom surface pushed up into the chamber at one node, as a cable pulls an
    /// attachment in) with a node of the top surface hovering over the notch's flank: the node
    /// lies beyond the end of the flank's neighbour, whose clamped projection gives a negative
    /// `g`, but it faces the flank at a positive gap. The inner surface is a simple polygon
    /// (checked independently), so nothing penetrates and nothing may be reported.
    #[test]
    fn a_node_over_the_flank_of_a_notch_is_not_taken_for_a_penetration() {
        let ring = ring(64);
        let h = ring.section.thickness;
        let params = ContactParams {
            core_radius: None,
            ..ContactParams::for_thickness(h)
        };
        let mut q = ellipse(&ring, 0.04, 0.004, |_| 0.0);
        let (top, notch) = (16, 48);
        q[3 * notch + 1] += 0.0015;
        let inner = |q: &[f64], i: usize| surface_point(&ring, q, i).0;
        // The flank from the notch to the next node, and its chamber-side normal.
        let (a, b) = (inner(&q, notch), inner(&q, notch + 1));
        let t = [b[0] - a[0], b[1] - a[1]];
        let l = t[0].hypot(t[1]);
        let normal = [-t[1] / l, t[0] / l];
        assert!(normal[1] > 0.0, "the flank's chamber side is up");
        let d = 0.0008;
        let target = [
            0.5 * (a[0] + b[0]) + d * normal[0],
            0.5 * (a[1] + b[1]) + d * normal[1],
        ];
        // Move the top node so that its inner point (h/2 below it: θ = 0 there) is the target.
        let (p, n) = surface_point(&ring, &q, top);
        q[3 * top] += target[0] - p[0];
        q[3 * top + 1] += target[1] - p[1];
        assert!((surface_point(&ring, &q, top).1[1] + 1.0).abs() < 1e-12 && n[1] < 0.0);
        let points: Vec<[f64; 2]> = (0..ring.n_nodes()).map(|i| inner(&q, i)).collect();
        let m = points.len();
        for i in 0..m {
            for j in i + 2..m {
                if (j + 1) % m == i {
                    continue;
                }
                let (p0, p1, p2, p3) = (
                    points[i],
                    points[(i + 1) % m],
                    points[j],
                    points[(j + 1) % m],
                );
                assert!(!crosses(p0, p1, p2, p3), "segments {i} and {j} cross");
            }
        }
        // The trap: the notch's other flank, clamped at the notch, sees the node behind it.
        let behind = ContactPair {
            node: top,
            target: Target::Surface {
                start: notch - 1,
                s: 1.0,
                normal: surface_point(&ring, &q, notch).1,
                face: Face::Inner,
            },
        };
        let g_behind = gap(&ring, &params, &q, &behind);
        assert!(g_behind < 0.0 && g_behind > -0.5 * h, "{g_behind}");
        // What the scan finds: the flank it faces, at the constructed gap; and no penetration.
        let pairs = scan(&ring, &params, &q, params.detection_distance);
        let facing = pairs
            .iter()
            .find(|p| {
                p.node == top
                    && matches!(
                        p.target,
                        Target::Surface {
                            face: Face::Inner,
                            ..
                        }
                    )
            })
            .expect("the top node sees the flank");
        assert!(
            matches!(facing.target, Target::Surface { start, .. } if start == notch),
            "{facing:?}"
        );
        // The distance to the flank's chord: p − m(s) along its chamber-side normal.
        let Target::Surface { s: sf, .. } = facing.target else {
            panic!("a surface pair");
        };
        let m = [(1.0 - sf) * a[0] + sf * b[0], (1.0 - sf) * a[1] + sf * b[1]];
        let (p, _) = surface_point(&ring, &q, top);
        let r = [p[0] - m[0], p[1] - m[1]];
        let t = [b[0] - a[0], b[1] - a[1]];
        assert!(
            (r[0] * t[0] + r[1] * t[1]).abs() < 1e-12 * t[0].hypot(t[1]),
            "{r:?} not across {t:?}"
        );
        let expected = (r[1] * t[0] - r[0] * t[1]) / t[0].hypot(t[1]);
        let g = gap(&ring, &params, &q, facing);
        assert!(
            (g - expected).abs() < 1e-9 * d && g > 0.9 * d,
            "{g} vs {expected}"
        );
        assert_eq!(smallest_gap(&ring, &params, &q, 0.0), None);
    }

    #[test]
    fn the_core_gap_and_a_rest_state_with_nothing_near() {
        let ring = ring(32);
        let h = ring.section.thickness;
        let params = ContactParams::for_thickness(h);
        let q = ring.reference_state();
        assert!(scan(&ring, &params, &q, params.detection_distance).is_empty());
        let pair = ContactPair {
            node: 3,
            target: Target::Core,
        };
        let inner = 0.040 - h;
        let g = gap(&ring, &params, &q, &pair);
        assert!(
            (g - (inner - ContactParams::CORE_RADIUS)).abs() < 1e-12,
            "{g}"
        );
    }
}
