//! A certificate that [`scan`](super::scan) finds nothing, and for how far the wall may move
//! before it has to look again.
//!
//! Most states of a swim are far from any contact (test 1 never touches), yet every step
//! attempt scanned the wall afresh (docs/performance.md, session 10: 8 % of test1-ring's run).
//! The scan's candidates are bounded: a surface pair needs the node's face point inside the
//! bounding box of the segment's face points widened by `reach = max(max_gap, h/2)` (the
//! sweep of `scan_face`), and a core pair needs `|p − c| − r < max_gap`. So a state `q0` at
//! which every face point lies more than `reach + margin` (in one coordinate at least) from
//! every box it could pair with, and more than `max_gap + margin` from the core, is *clear
//! by `margin`* ([`clear_of_contact`]). A face point `p = x + z n(ψ)` moves by at most
//! `|Δx| + |z| |Δψ|` (|n(a) − n(b)| ≤ |a − b|), and the box edges with their end points, so
//! at any state whose face points are within `margin/2` of `q0`'s ([`face_displacement_bound`])
//! the scan's candidate set is empty: it returns no pair, exactly as if it had run.

use super::{
    face_point_with, neighbour_skip, section_normal, ContactPair, ContactParams, Face, SegmentBoxes,
};
use crate::structure::ring::RingModel;

/// Whether `q` is clear of every pair a [`scan`](super::scan) at `max_gap` could return by
/// `margin` (m) more (module docs): then so is every state within
/// [`face_displacement_bound`] `< margin/2` of it, and the scan there finds nothing.
pub fn clear_of_contact(
    ring: &RingModel,
    params: &ContactParams,
    q: &[f64],
    max_gap: f64,
    margin: f64,
) -> bool {
    let n = ring.n_nodes();
    let normals: Vec<[f64; 2]> = (0..n).map(|i| section_normal(ring, q, i)).collect();
    if let Some(r) = params.core_radius {
        let c = params.core_centre;
        let near = normals.iter().enumerate().any(|(i, &normal)| {
            let (p, _) = face_point_with(ring, q, i, Face::Inner, normal);
            (p[0] - c[0]).hypot(p[1] - c[1]) - r <= max_gap + margin
        });
        if near {
            return false;
        }
    }
    if !params.self_contact {
        return true;
    }
    let reach = max_gap.max(0.5 * ring.section.thickness) + margin;
    let skip = neighbour_skip(ring);
    [Face::Inner, Face::Outer].into_iter().all(|face| {
        let points: Vec<[f64; 2]> = (0..n)
            .map(|i| face_point_with(ring, q, i, face, normals[i]).0)
            .collect();
        face_is_clear(&points, reach, skip)
    })
}

/// Whether no point of the closed polygon `points` lies within `reach` (in both coordinates)
/// of the bounding box of a segment that is not its own neighbourhood (`skip` segments
/// ahead, `skip + 1` behind, as in `scan_face`), by the binned boxes of the scan.
fn face_is_clear(points: &[[f64; 2]], reach: f64, skip: usize) -> bool {
    let n = points.len();
    let boxes = SegmentBoxes::new(n, |j| points[j], reach);
    let mut foreign = Vec::new();
    (points.iter().enumerate()).all(|(i, &p)| {
        boxes.foreign_containing(p, i, skip, &mut foreign);
        foreign.is_empty()
    })
}

/// [`scan`](super::scan) at one `max_gap`, skipped while the wall stays within half a margin
/// (h/2) of a state that was clear of contact by it (module docs): then the scan would find
/// nothing, and that is what it returns. The same pairs as the scan, always.
#[derive(Debug, Clone, Default)]
pub struct ClearScans {
    /// The state last found clear by the margin, and the `max_gap` it was found clear at.
    reference: Option<(Vec<f64>, f64)>,
}

impl ClearScans {
    /// The pairs of `scan(ring, params, q, max_gap)`.
    pub fn scan(
        &mut self,
        ring: &RingModel,
        params: &ContactParams,
        q: &[f64],
        max_gap: f64,
    ) -> Vec<ContactPair> {
        let margin = 0.5 * ring.section.thickness;
        if let Some((reference, gap)) = &self.reference {
            // 0.45, not 0.5: the bound's own rounding stays far inside the proof's slack.
            if *gap == max_gap && face_displacement_bound(ring, reference, q) < 0.45 * margin {
                return Vec::new();
            }
        }
        if clear_of_contact(ring, params, q, max_gap, margin) {
            // The last reference's storage, so that a certificate costs no allocation.
            let (mut state, _) = self.reference.take().unwrap_or_default();
            state.clear();
            state.extend_from_slice(q);
            self.reference = Some((state, max_gap));
            return Vec::new();
        }
        self.reference = None;
        super::scan(ring, params, q, max_gap)
    }
}

/// The largest distance any face point of the wall moves between the states `q0` and `q1`,
/// bounded by `|Δx| + (h/2) |Δψ|` per node (module docs); no trigonometry.
pub fn face_displacement_bound(ring: &RingModel, q0: &[f64], q1: &[f64]) -> f64 {
    let z = 0.5 * ring.section.thickness;
    q0.chunks_exact(3)
        .zip(q1.chunks_exact(3))
        .fold(0.0_f64, |d, (a, b)| {
            d.max((b[0] - a[0]).hypot(b[1] - a[1]) + z * (b[2] - a[2]).abs())
        })
}

#[cfg(test)]
mod tests {
    use super::super::tests::{ellipse, ring};
    use super::super::{scan, ContactParams};
    use super::*;

    /// The three ways a ring comes into contact, each as a family of states from far to
    /// touching: squashed into an ellipse (inner faces across the minor axis), shifted onto the
    /// core, and a notch pulled in at node 0 (outer faces of its flanks). Every state the
    /// certificate vouches for is moved towards the contact by 0.45 of the margin, node by
    /// node, and must still scan empty; and the flattest vouched state moved by 1.6 margins
    /// must not (so the family does reach the contact, and the certificate is sharp to
    /// within that). Dropping the margin from the box widening, the core or the outer face
    /// fails it.
    #[test]
    fn a_state_clear_by_a_margin_scans_empty_within_half_the_margin() {
        let ring = ring(64);
        let params = ContactParams::for_thickness(ring.section.thickness);
        let max_gap = params.detection_distance;
        let margin = 0.5 * ring.section.thickness;
        let n = ring.n_nodes();
        let angles = ring.mesh.node_angles_rad.clone();
        type Family<'a> = Box<dyn Fn(f64) -> Vec<f64> + 'a>;
        type Towards<'a> = &'a dyn Fn(&[f64], usize) -> [f64; 2];
        // Each family: the state at p ∈ [0, 1] and the unit direction of node i towards the
        // contact at that state.
        let squash: Family =
            Box::new(|p| ellipse(&ring, 0.0375, 0.0375 * (1.0 - 0.97 * p), |_| 0.0));
        let squash_towards = |q: &[f64], i: usize| [0.0, -q[3 * i + 1].signum()];
        let shift: Family = Box::new(|p| {
            let mut q = ellipse(&ring, 0.0375, 0.0375, |_| 0.0);
            q.chunks_exact_mut(3).for_each(|node| node[0] += 0.031 * p);
            q
        });
        let shift_towards = |_: &[f64], _: usize| [1.0, 0.0];
        let notch_angles = angles.clone();
        let notch: Family = Box::new(|p| {
            let mut q = ellipse(&ring, 0.0375, 0.0375, |_| 0.0);
            for (i, &a) in notch_angles.iter().enumerate() {
                let a = if a > std::f64::consts::PI {
                    a - 2.0 * std::f64::consts::PI
                } else {
                    a
                };
                let r = 0.0375 - p * 0.03 * (-(a / 0.4).powi(2)).exp();
                q[3 * i] = r * a.cos();
                q[3 * i + 1] = r * a.sin();
            }
            // Sections turned with the deformed tangent, so that the flanks' outer faces face
            // each other across the notch and their inner faces the chamber.
            for i in 0..n {
                let (a, b) = (3 * ((i + n - 1) % n), 3 * ((i + 1) % n));
                let tangent = (q[b + 1] - q[a + 1]).atan2(q[b] - q[a]);
                let turn = tangent - ring.node_tangent_angles[i];
                q[3 * i + 2] = (turn + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
            }
            q
        });
        let notch_towards = |q: &[f64], i: usize| {
            let near = q[3 * i] > 0.0 && q[3 * i + 1].abs() < 0.02;
            [0.0, if near { -q[3 * i + 1].signum() } else { 0.0 }]
        };
        let moved_by = |q0: &[f64], towards: Towards, d: f64| {
            let mut q1 = q0.to_vec();
            for i in 0..n {
                let u = towards(q0, i);
                q1[3 * i] += d * u[0];
                q1[3 * i + 1] += d * u[1];
            }
            q1
        };
        let families: [(&str, &Family, Towards); 3] = [
            ("squash", &squash, &squash_towards),
            ("core", &shift, &shift_towards),
            ("notch", &notch, &notch_towards),
        ];
        for (name, family, towards) in families {
            let mut flattest = None;
            for k in 0..=200 {
                let q0 = family(k as f64 / 200.0);
                if !clear_of_contact(&ring, &params, &q0, max_gap, margin) {
                    continue;
                }
                let q1 = moved_by(&q0, towards, 0.45 * margin);
                assert!(face_displacement_bound(&ring, &q0, &q1) < 0.5 * margin);
                assert!(
                    scan(&ring, &params, &q1, max_gap).is_empty(),
                    "{name}: p = {}",
                    k as f64 / 200.0
                );
                flattest = Some(q0);
            }
            let q0 = flattest.unwrap_or_else(|| panic!("{name}: no state vouched for"));
            let q1 = moved_by(&q0, towards, 1.6 * margin);
            assert!(
                !scan(&ring, &params, &q1, max_gap).is_empty(),
                "{name}: the family never reaches a contact the certificate refuses"
            );
        }
    }

    /// The bound is the face points' largest displacement or more, never less: measured
    /// against the face points themselves for both faces.
    #[test]
    fn the_displacement_bound_covers_every_face_point() {
        let ring = ring(32);
        let q0 = ellipse(&ring, 0.037, 0.03, |i| 0.1 * i as f64);
        let q1 = ellipse(&ring, 0.036, 0.031, |i| {
            0.1 * i as f64 - 0.3 * (i as f64).cos()
        });
        let bound = face_displacement_bound(&ring, &q0, &q1);
        let mut largest: f64 = 0.0;
        for face in [Face::Inner, Face::Outer] {
            for i in 0..ring.n_nodes() {
                let a = face_point_with(&ring, &q0, i, face, section_normal(&ring, &q0, i)).0;
                let b = face_point_with(&ring, &q1, i, face, section_normal(&ring, &q1, i)).0;
                largest = largest.max((b[0] - a[0]).hypot(b[1] - a[1]));
            }
        }
        assert!(
            largest <= bound && largest > 0.5 * bound,
            "{largest} against {bound}"
        );
    }
}
