//! Arc-of-circle lobes of the squeezed cross-section (Serchi et al. 2013, eqs. 9-12).
//!
//! N cable attachments A_i sit on the circle of radius R at angles θ_i (sorted anticlockwise).
//! A cable contraction moves each point a distance d straight towards the fairlead O, to A'_i.
//! Each lobe between neighbours keeps the original arc length a_i = R Δθ_i (the wall is taken as
//! inextensible) and is approximated by an arc of circle through A'_i and A'_{i+1}, of chord
//! m_i = |A'_{i+1} − A'_i|. Its subtended angle β_i solves (eq. 10)
//!
//! ```text
//! f(β) = m_i β / (2 a_i) − sin(β/2) = 0,   0 < β < 2π,
//! ```
//!
//! equivalently sinc(β/2) = m_i / a_i, which has exactly one root in (0, 2π) while 0 < m_i < a_i
//! (sinc decreases monotonically from 1 to 0 on (0, π)); β = 0 is the trivial root that the
//! bracketed Newton iteration below never approaches. Then r_i = a_i/β_i and the segment between
//! chord and arc has area ½ r_i² (β_i − sin β_i) (eq. 11, a major segment when β_i > π). The
//! cross-section is the polygon A'_1..A'_N (Gauss's shoelace formula) plus the segments (eq. 12).
//! At d = 0, β_i = Δθ_i and the sum is exactly π R².
//!
//! Coordinates are the cross-section's (y, z), metres; angles radians from +y towards +z.

use std::f64::consts::{PI, TAU};

/// A lobe could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LobeError {
    /// The chord reached the arc length: the points moved apart, no arc of that length fits.
    #[error("lobe {lobe}: chord {chord:.6e} m is not shorter than its arc {arc:.6e} m")]
    Stretched {
        /// Index of the lobe (from attachment `lobe` to the next).
        lobe: usize,
        /// Chord length, m.
        chord: f64,
        /// Arc length, m.
        arc: f64,
    },
    /// Two moved points coincide: the lobe would be a full circle through one point.
    #[error("lobe {lobe}: its end points coincide (chord {chord:.3e} m)")]
    Collapsed {
        /// Index of the lobe.
        lobe: usize,
        /// Chord length, m.
        chord: f64,
    },
    /// Newton-Raphson did not converge (never expected: the iteration is bracketed).
    #[error("lobe {lobe}: Newton on eq. 10 did not converge in {iterations} iterations")]
    NoConvergence {
        /// Index of the lobe.
        lobe: usize,
        /// Iterations made.
        iterations: usize,
    },
}

/// The attachment geometry of the lumped model's cross-section.
#[derive(Debug, Clone, PartialEq)]
pub struct LobeGeometry {
    radius: f64,
    /// Attachment angles, sorted anticlockwise in [0, 2π).
    angles: Vec<f64>,
    /// Per attachment, fixed for the geometry: its rest point (y, z), the vector (dy, dz) to
    /// the fairlead and that vector's length, so that a shape costs no trigonometry for its
    /// points (the same floating-point operations as computing them each time).
    rays: Vec<[f64; 5]>,
    /// Arc length a_i of each lobe (m).
    arcs: Vec<f64>,
    /// Equal arcs pulled towards the centre: every lobe has the same chord at every
    /// displacement, so one lobe's angle serves all (the robot's four cables).
    symmetric: bool,
}

/// The shape of the cross-section at one attachment displacement.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LobeShape {
    /// Moved attachment points A'_i, m (sorted anticlockwise).
    pub points: Vec<[f64; 2]>,
    /// Subtended angle β_i of each lobe, rad.
    pub angles: Vec<f64>,
    /// Radius r_i of each lobe's arc, m.
    pub radii: Vec<f64>,
    /// Enclosed cross-section area A_s, m².
    pub area: f64,
    /// Newton iterations, summed over the lobes.
    pub iterations: usize,
}

impl LobeGeometry {
    /// Attachments at `angles` (any order, radians) on a circle of `radius` around the body
    /// axis, pulled towards `fairlead`. The caller has validated distinct angles and a fairlead
    /// inside the circle.
    pub fn new(radius: f64, angles: &[f64], fairlead: [f64; 2]) -> Self {
        assert!(
            angles.len() >= 2,
            "the lobe model needs at least two cables"
        );
        let mut angles: Vec<f64> = angles.iter().map(|a| a.rem_euclid(TAU)).collect();
        angles.sort_by(f64::total_cmp);
        let [oy, oz] = fairlead;
        let rays = angles
            .iter()
            .map(|t| {
                let (y, z) = (radius * t.cos(), radius * t.sin());
                let (dy, dz) = (oy - y, oz - z);
                [y, z, dy, dz, dy.hypot(dz)]
            })
            .collect();
        let n = angles.len();
        let arcs: Vec<f64> = (0..n)
            .map(|i| {
                let next = if i + 1 == n {
                    angles[0] + TAU
                } else {
                    angles[i + 1]
                };
                radius * (next - angles[i])
            })
            .collect();
        let centred = oy.hypot(oz) <= 1e-12 * radius;
        let equal_arcs = arcs
            .iter()
            .all(|a: &f64| (a - arcs[0]).abs() <= 1e-12 * arcs[0]);
        LobeGeometry {
            radius,
            angles,
            rays,
            symmetric: centred && equal_arcs,
            arcs,
        }
    }

    /// Number of cables (and lobes).
    pub fn n_cables(&self) -> usize {
        self.angles.len()
    }

    /// Undeformed cross-section area π R², m².
    pub fn reference_area(&self) -> f64 {
        PI * self.radius * self.radius
    }

    /// Attachment points after each moves `displacement` towards the fairlead, m.
    pub fn moved_points(&self, displacement: f64) -> Vec<[f64; 2]> {
        let mut points = Vec::with_capacity(self.rays.len());
        self.moved_points_into(displacement, &mut points);
        points
    }

    fn moved_points_into(&self, displacement: f64, points: &mut Vec<[f64; 2]>) {
        points.clear();
        points.extend(self.rays.iter().map(|&[y, z, dy, dz, dist]| {
            [y + displacement * dy / dist, z + displacement * dz / dist]
        }));
    }

    /// The lobed cross-section when every attachment has moved `displacement` (m).
    pub fn shape(&self, displacement: f64) -> Result<LobeShape, LobeError> {
        let mut shape = LobeShape::default();
        self.shape_into(displacement, &mut shape)?;
        Ok(shape)
    }

    /// [`Self::shape`] into `shape`'s storage (no allocation once it has held a shape of this
    /// geometry); on an error `shape` holds a partial result.
    pub fn shape_into(&self, displacement: f64, shape: &mut LobeShape) -> Result<(), LobeError> {
        self.moved_points_into(displacement, &mut shape.points);
        let points = &shape.points;
        let n = points.len();
        shape.angles.resize(n, 0.0);
        shape.radii.resize(n, 0.0);
        let mut iterations = 0;
        // Gauss's formula for the polygon, then one circular segment per lobe.
        let mut area = 0.0;
        for i in 0..n {
            let (p, q) = (points[i], points[(i + 1) % n]);
            area += 0.5 * (p[0] * q[1] - q[0] * p[1]);
            let arc = self.arcs[i];
            let (beta, its) = if self.symmetric && i > 0 {
                (shape.angles[0], 0)
            } else {
                let chord = (q[0] - p[0]).hypot(q[1] - p[1]);
                solve_lobe_angle(chord, arc, i)?
            };
            let r = arc / beta;
            area += 0.5 * r * r * (beta - beta.sin());
            shape.angles[i] = beta;
            shape.radii[i] = r;
            iterations += its;
        }
        shape.area = area;
        shape.iterations = iterations;
        Ok(())
    }

    /// Appends the outline of `shape` to `out`: `points_per_lobe` points per lobe, starting at
    /// each moved attachment and going anticlockwise along its arc.
    pub fn outline_into(&self, shape: &LobeShape, points_per_lobe: usize, out: &mut Vec<[f64; 2]>) {
        let n = shape.points.len();
        for i in 0..n {
            let (p, q) = (shape.points[i], shape.points[(i + 1) % n]);
            let (beta, r) = (shape.angles[i], shape.radii[i]);
            let (dy, dz) = (q[0] - p[0], q[1] - p[1]);
            let m = dy.hypot(dz);
            // Outward normal of an anticlockwise edge; the centre lies r cos(β/2) behind the
            // chord's midpoint (in front of it for a major arc, where cos(β/2) < 0).
            let normal = [dz / m, -dy / m];
            let h = r * (0.5 * beta).cos();
            let centre = [
                0.5 * (p[0] + q[0]) - h * normal[0],
                0.5 * (p[1] + q[1]) - h * normal[1],
            ];
            let start = (p[1] - centre[1]).atan2(p[0] - centre[0]);
            for j in 0..points_per_lobe {
                let phi = start + beta * j as f64 / points_per_lobe as f64;
                out.push([centre[0] + r * phi.cos(), centre[1] + r * phi.sin()]);
            }
        }
    }
}

/// Solves eq. 10 for the subtended angle β of a lobe of chord `chord` and arc `arc`.
///
/// Works on x = β/2 with g(x) = sin x / x − m/a, which decreases monotonically on (0, π); Newton
/// steps that leave the bracket [lo, hi] are replaced by bisection, so the iteration converges
/// for every 0 < m < a. Returns β and the iteration count.
pub fn solve_lobe_angle(chord: f64, arc: f64, lobe: usize) -> Result<(f64, usize), LobeError> {
    let k = chord / arc;
    if k >= 1.0 {
        return Err(LobeError::Stretched { lobe, chord, arc });
    }
    if k <= 1e-12 {
        return Err(LobeError::Collapsed { lobe, chord });
    }
    let g = |x: f64| x.sin() / x - k;
    let dg = |x: f64| (x * x.cos() - x.sin()) / (x * x);
    let (mut lo, mut hi) = (0.0_f64, PI);
    // Initial guess from the series sinc x ≈ 1 − x²/6 near k = 1, or x ≈ π (1 − k) near k = 0.
    let mut x = if k > 0.5 {
        (6.0 * (1.0 - k)).sqrt().min(PI * 0.999)
    } else {
        PI * (1.0 - k)
    };
    const MAX_ITERATIONS: usize = 100;
    for it in 1..=MAX_ITERATIONS {
        let gx = g(x);
        // sin x / x − k is computed with an absolute error of about one ulp of 1 (sinc x and k
        // are O(1)), so once |g| is at that level x is as accurate as the data allow; further
        // steps only follow rounding noise (they cost 15-25 iterations per lobe before this test).
        if gx.abs() <= 2.0 * f64::EPSILON {
            return Ok((2.0 * x, it));
        }
        if gx > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let step = gx / dg(x);
        let mut next = x - step;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-15 * x.max(1.0) || hi - lo <= 4.0 * f64::EPSILON * hi {
            return Ok((2.0 * next, it));
        }
        x = next;
    }
    Err(LobeError::NoConvergence {
        lobe,
        iterations: MAX_ITERATIONS,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> LobeGeometry {
        let angles: Vec<f64> = (0..4).map(|i| i as f64 * PI / 2.0).collect();
        LobeGeometry::new(0.040, &angles, [0.0, 0.0])
    }

    /// The symmetric robot solves one lobe for all four; each lobe's own solve (its own chord,
    /// which differs from lobe 0's by rounding) gives the same angle and area to 1e-14. An
    /// off-centre fairlead or unequal arcs are not taken for symmetric.
    #[test]
    fn one_lobe_serves_the_symmetric_robot() {
        let g = robot();
        assert!(g.symmetric);
        for d in [0.0005, 0.004, 0.012, 0.02, 0.0279] {
            let shape = g.shape(d).unwrap();
            let points = g.moved_points(d);
            let mut area = 0.0;
            for i in 0..4 {
                let (p, q) = (points[i], points[(i + 1) % 4]);
                area += 0.5 * (p[0] * q[1] - q[0] * p[1]);
                let chord = (q[0] - p[0]).hypot(q[1] - p[1]);
                let (beta, _) = solve_lobe_angle(chord, g.arcs[i], i).unwrap();
                let r = g.arcs[i] / beta;
                area += 0.5 * r * r * (beta - beta.sin());
                assert!(
                    (shape.angles[i] - beta).abs() <= 1e-14 * beta,
                    "d {d}, lobe {i}"
                );
            }
            assert!((shape.area - area).abs() <= 1e-14 * area, "d {d}");
        }
        assert!(!LobeGeometry::new(0.04, &[0.0, PI / 2.0, PI, 1.5 * PI], [0.002, 0.0]).symmetric);
        assert!(!LobeGeometry::new(0.04, &[0.0, PI / 2.0, PI, 1.4 * PI], [0.0, 0.0]).symmetric);
    }

    #[test]
    fn zero_contraction_gives_the_circle_exactly() {
        for angles in [
            vec![0.0, PI / 2.0, PI, 1.5 * PI],
            vec![0.3, 1.0, 2.9, 4.0, 5.5],
            vec![0.0, 2.0],
            vec![0.1, 0.5, 1.0],
        ] {
            let g = LobeGeometry::new(0.04, &angles, [0.0, 0.0]);
            let s = g.shape(0.0).unwrap();
            let rel = (s.area - g.reference_area()).abs() / g.reference_area();
            assert!(
                rel < 1e-14,
                "angles {angles:?}: relative area error {rel:e}"
            );
        }
    }

    #[test]
    fn a_shape_into_a_used_buffer_is_the_fresh_shape_to_the_bit() {
        // The rays fixed at construction give the points of the trigonometric formula exactly,
        // and a buffer that held another shape leaves nothing behind.
        let g = LobeGeometry::new(0.04, &[0.3, 1.0, 2.9, 4.0, 5.5], [0.003, -0.002]);
        let mut reused = g.shape(0.02).unwrap();
        for &d in &[0.0, 0.005, 0.014, 0.025] {
            g.shape_into(d, &mut reused).unwrap();
            assert_eq!(reused, g.shape(d).unwrap());
            for (p, t) in reused.points.iter().zip(&g.angles) {
                let (y, z) = (0.04 * t.cos(), 0.04 * t.sin());
                let (dy, dz) = (0.003 - y, -0.002 - z);
                let dist = dy.hypot(dz);
                assert_eq!(*p, [y + d * dy / dist, z + d * dz / dist]);
            }
        }
    }

    #[test]
    fn area_decreases_monotonically_with_contraction() {
        let g = robot();
        let mut last = f64::INFINITY;
        for k in 0..=390 {
            let d = 1e-4 * k as f64; // up to 39 mm of a 40 mm radius
            let a = g.shape(d).unwrap().area;
            assert!(a < last, "area not decreasing at d = {d}: {a} >= {last}");
            last = a;
        }
    }

    #[test]
    fn paper_volumes_of_both_travel_readings() {
        // V = Cs c (A0 − A_s): 233 ml when the points move c = 28 mm, 99 ml when they move c/2.
        let g = robot();
        let c = 0.028;
        let v_full = 3.0 * c * (g.reference_area() - g.shape(c).unwrap().area);
        let v_half = 3.0 * c * (g.reference_area() - g.shape(0.5 * c).unwrap().area);
        assert!(
            (v_full * 1e6 - 233.4).abs() < 0.5,
            "full travel: {} ml",
            v_full * 1e6
        );
        assert!(
            (v_half * 1e6 - 98.9).abs() < 0.5,
            "half travel: {} ml",
            v_half * 1e6
        );
    }

    #[test]
    fn newton_converges_for_every_admitted_chord_ratio() {
        for i in 1..2000 {
            let k = i as f64 / 2000.0;
            let (beta, its) = solve_lobe_angle(k, 1.0, 0).unwrap();
            let f = k * beta / 2.0 - (beta / 2.0).sin();
            assert!(f.abs() < 1e-14, "k = {k}: residual {f:e}");
            assert!(beta > 0.0 && beta < TAU);
            assert!(its < 60, "k = {k}: {its} iterations");
        }
    }

    #[test]
    fn newton_converges_up_to_the_validation_limit() {
        // Validation admits travel up to 98 % of the distance to the fairlead.
        let g = robot();
        for k in 0..=98 {
            let d = 0.04 * k as f64 / 100.0;
            assert!(g.shape(d).is_ok(), "d = {d}");
        }
    }

    #[test]
    fn independent_of_cable_numbering_and_rigid_rotation() {
        let base = [0.2, 1.4, 2.2, 3.9, 5.0];
        let g = LobeGeometry::new(0.04, &base, [0.003, -0.002]);
        let reordered = [3.9, 0.2, 5.0, 2.2, 1.4];
        let g2 = LobeGeometry::new(0.04, &reordered, [0.003, -0.002]);
        let rot = 0.77_f64;
        let rotated: Vec<f64> = base.iter().map(|a| a + rot).collect();
        let f = [
            0.003 * rot.cos() + 0.002 * rot.sin(),
            0.003 * rot.sin() - 0.002 * rot.cos(),
        ];
        let g3 = LobeGeometry::new(0.04, &rotated, f);
        for &d in &[0.0, 0.005, 0.014, 0.025] {
            let a = g.shape(d).unwrap().area;
            assert_eq!(a, g2.shape(d).unwrap().area);
            let a3 = g3.shape(d).unwrap().area;
            assert!(
                (a - a3).abs() < 1e-13 * a,
                "rotation changes the area: {a} vs {a3}"
            );
        }
    }

    #[test]
    fn outline_passes_through_the_points_and_stays_on_the_circle_at_rest() {
        let g = robot();
        let s = g.shape(0.0).unwrap();
        let mut out = Vec::new();
        g.outline_into(&s, 8, &mut out);
        assert_eq!(out.len(), 32);
        for p in &out {
            assert!((p[0].hypot(p[1]) - 0.04).abs() < 1e-15);
        }
        let s = g.shape(0.014).unwrap();
        out.clear();
        g.outline_into(&s, 200, &mut out);
        for (i, p) in s.points.iter().enumerate() {
            let o = out[i * 200];
            assert!((o[0] - p[0]).abs() < 1e-14 && (o[1] - p[1]).abs() < 1e-14);
        }
        // The polygon of a finely sampled outline encloses the lobe area.
        let n = out.len();
        let poly: f64 = (0..n)
            .map(|i| {
                let (p, q) = (out[i], out[(i + 1) % n]);
                0.5 * (p[0] * q[1] - q[0] * p[1])
            })
            .sum();
        assert!(
            (poly - s.area).abs() / s.area < 1e-4,
            "{poly} vs {}",
            s.area
        );
    }
}
