//! The capsule mid-surface of the whole thruster wall, meshed with 4-node quadrilaterals for the
//! finite-element shell (DESIGN §4.2b, issue 13).
//!
//! Geometry (Table I of Serchi et al. 2013): a cylinder of mid-surface radius `R` (outer radius
//! minus half the wall) and length `L_c` between two hemispherical caps of the same radius, the
//! axis along x, the nose cap (closed) at `x > L_c/2`, the rear cap at `x < −L_c/2` with the
//! nozzle opening about the rear pole. The opening is the circle of radius `r_n` about the axis
//! on the mid-surface, i.e. the polar angle `θ_h = asin(r_n/R)` from the rear pole. A point at
//! azimuth `φ` (from +y towards +z) has `(y, z) = ρ (cos φ, sin φ)`; cable `c` of `n_c`
//! equispaced cables sits at `φ_c = 2π c / n_c` on the cross-section `x = x_c`.
//!
//! Construction. One eighth `φ ∈ [0, π/4]` is meshed and copied into the other eighths by
//! reflections `φ → 2kπ/4 − φ` and rotations (every copy shares its boundary nodes, which are
//! merged), so the full capsule, the quarter and the eighth are the same mesh restricted.
//! Every patch is meshed uniformly in a *conformal* coordinate, so that square parameter cells
//! map to nearly square elements:
//! - cylinder: `(x, R φ)`, with `Δx ≈ R Δφ`, split at the cable section so that the section is
//!   a node line;
//! - rear cap: Mercator `(u, φ)` with `u = ln tan(θ/2)` from the opening `θ_h` to the equator
//!   `θ = π/2`, since `ds² = R² sin²θ (du² + dφ²)`;
//! - nose cap: the stereographic plane `w = 2 tan(θ/2) (cos φ, sin φ)` (pole at 0, equator on
//!   the circle |w| = 2). The eighth of it is the triangle (0, P1, P2) with the arc P1P2 on
//!   the equator, split into three quadrilaterals at its centroid and edge midpoints (no
//!   degenerate element at the pole), each meshed by transfinite (Coons) interpolation with
//!   the arc edges exact.
//!
//! Refinement `n` gives `2n` elements per eighth around (`16 n` around the full circle),
//! `Δφ = π/(8n)`. Elements are numbered patch by patch, nodes in order of creation; the quad
//! nodes run counter-clockwise seen from outside (outward normal `(x₂ − x₀) × (x₃ − x₁)`).

use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// Which part of the capsule is meshed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sector {
    /// The whole capsule.
    Full,
    /// `φ ∈ [0, π/2]`: symmetry planes at `φ = 0` and `φ = π/2`.
    Quarter,
    /// `φ ∈ [0, π/4]`: symmetry planes at `φ = 0` and `φ = π/4`.
    Eighth,
}

impl Sector {
    /// Azimuthal extent of the sector (rad).
    pub fn angle(self) -> f64 {
        match self {
            Sector::Full => TAU,
            Sector::Quarter => FRAC_PI_2,
            Sector::Eighth => FRAC_PI_4,
        }
    }

    fn n_eighths(self) -> usize {
        match self {
            Sector::Full => 8,
            Sector::Quarter => 2,
            Sector::Eighth => 1,
        }
    }
}

/// Parameters of a capsule mesh (lengths in m).
#[derive(Debug, Clone, PartialEq)]
pub struct CapsuleParams {
    /// Mid-surface radius `R` of cylinder and caps, > 0 (Table I: 40 mm − 5 mm / 2 = 37.5 mm).
    pub mid_radius: f64,
    /// Length `L_c` of the cylindrical part, ≥ 0 (Table I: 210 mm − 2 × 40 mm = 130 mm; 0 gives
    /// a sphere).
    pub cylinder_length: f64,
    /// Radius `r_n` of the nozzle opening about the rear pole, on the mid-surface, in
    /// `[0, R)`; 0 closes the rear cap.
    pub nozzle_radius: f64,
    /// Axial position `x_c` of the cable cross-section, from the middle of the cylinder, in
    /// `[−L_c/2, L_c/2]` (default 0: the actuator plane).
    pub cable_section_x: f64,
    /// Number of equispaced cables, the first at `φ = 0`.
    pub n_cables: usize,
    /// Refinement `n ≥ 1`: `16 n` elements around the circumference.
    pub refinement: usize,
    /// The part meshed.
    pub sector: Sector,
}

impl CapsuleParams {
    /// The capsule of an outer length, outer radius and wall thickness (Table I: 0.210 m,
    /// 0.040 m, 0.005 m), with a nozzle of diameter `nozzle_diameter`, 4 cables at the middle
    /// of the cylinder.
    pub fn from_outer(
        outer_length: f64,
        outer_radius: f64,
        wall_thickness: f64,
        nozzle_diameter: f64,
        refinement: usize,
        sector: Sector,
    ) -> Self {
        Self {
            mid_radius: outer_radius - 0.5 * wall_thickness,
            cylinder_length: outer_length - 2.0 * outer_radius,
            nozzle_radius: 0.5 * nozzle_diameter,
            cable_section_x: 0.0,
            n_cables: 4,
            refinement,
            sector,
        }
    }
}

/// Which patch an element belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    NoseCap,
    Cylinder,
    RearCap,
}

/// A symmetry plane of a sector: the plane through the axis at azimuth `angle`, its nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct SymmetryPlane {
    /// Azimuth of the plane (rad); its unit normal is `(0, −sin φ, cos φ)`.
    pub angle_rad: f64,
    /// Nodes on the plane (the nose pole included), increasing.
    pub nodes: Vec<usize>,
}

impl SymmetryPlane {
    /// Unit normal of the plane.
    pub fn normal(&self) -> [f64; 3] {
        [0.0, -self.angle_rad.sin(), self.angle_rad.cos()]
    }
}

/// A quadrilateral mesh of the capsule mid-surface (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CapsuleMesh {
    /// The parameters it was built from.
    pub params: CapsuleParams,
    /// Node coordinates (m).
    pub nodes: Vec<[f64; 3]>,
    /// Exact outward unit normal of the mid-surface at every node (the shell directors).
    pub normals: Vec<[f64; 3]>,
    /// Quadrilaterals, counter-clockwise seen from outside.
    pub quads: Vec<[usize; 4]>,
    /// Patch of every quadrilateral.
    pub regions: Vec<Region>,
    /// Nodes of the cable cross-section `x = x_c`, by increasing azimuth.
    pub section_nodes: Vec<usize>,
    /// `(cable index, node)` of every cable attachment inside the sector (boundary included).
    pub cable_nodes: Vec<(usize, usize)>,
    /// Nodes on the edge of the nozzle opening, by increasing azimuth (empty if closed).
    pub nozzle_nodes: Vec<usize>,
    /// The symmetry planes bounding the sector (none for the full capsule).
    pub symmetry_planes: Vec<SymmetryPlane>,
}

/// Why a capsule mesh could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CapsuleError {
    #[error("capsule: mid-surface radius must be positive and finite, got {0} m")]
    BadRadius(f64),
    #[error("capsule: cylinder length must be non-negative and finite, got {0} m")]
    BadCylinderLength(f64),
    #[error("capsule: nozzle radius {nozzle_radius} m must lie in [0, {mid_radius}) m")]
    BadNozzle { nozzle_radius: f64, mid_radius: f64 },
    #[error("capsule: cable section at x = {x} m lies off the cylinder (|x| ≤ {half_length} m)")]
    SectionOffCylinder { x: f64, half_length: f64 },
    #[error("capsule: refinement must be at least 1")]
    NoRefinement,
    #[error(
        "capsule: cable {cable} at {angle_deg}° is not a node of the section ({n_around} nodes \
         around): use a cable count that divides {n_around}"
    )]
    CableOffMesh {
        cable: usize,
        angle_deg: f64,
        n_around: usize,
    },
    #[error(
        "capsule: a {sector:?} sector needs cables symmetric about its planes (a multiple of 4), \
         got {n_cables}"
    )]
    AsymmetricCables { sector: Sector, n_cables: usize },
}

/// A surface that does not close ([`CapsuleMesh::check_closed`]); `at` is the edge's
/// midpoint (m).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosureError {
    #[error(
        "mesh does not close: edge {edge:?} at ({:.4}, {:.4}, {:.4}) m belongs to one element \
         and lies neither on the nozzle opening nor on a symmetry plane",
        at[0], at[1], at[2]
    )]
    OpenEdge { edge: [usize; 2], at: [f64; 3] },
    #[error(
        "mesh is not consistently oriented: the two elements at edge {edge:?} at ({:.4}, \
         {:.4}, {:.4}) m run it in the same direction",
        at[0], at[1], at[2]
    )]
    Inconsistent { edge: [usize; 2], at: [f64; 3] },
    #[error(
        "mesh is not a surface: edge {edge:?} at ({:.4}, {:.4}, {:.4}) m belongs to {uses} \
         elements",
        at[0], at[1], at[2]
    )]
    NonManifold {
        edge: [usize; 2],
        at: [f64; 3],
        uses: usize,
    },
}

/// Quality figures of a quadrilateral mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quality {
    /// Smallest and largest corner angle (degrees).
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    /// Largest ratio of longest to shortest edge of one element.
    pub max_aspect: f64,
    /// Largest warp: distance of the nodes from their mean plane over the mean diagonal.
    pub max_warp: f64,
    /// Smallest corner Jacobian `(x₁ − x₀) × (x₃ − x₀) · n` over the element's mean, i.e.
    /// positive for every element oriented with the outward normal.
    pub min_jacobian_ratio: f64,
}

/// Bounds an acceptable mesh satisfies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityBounds {
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    pub max_aspect: f64,
    pub max_warp: f64,
    pub min_jacobian_ratio: f64,
}

impl Default for QualityBounds {
    /// Bounds for MITC4 shells (angles 30°-150°, aspect ≤ 4, warp ≤ 5 %, positive Jacobian).
    fn default() -> Self {
        Self {
            min_angle_deg: 30.0,
            max_angle_deg: 150.0,
            max_aspect: 4.0,
            max_warp: 0.05,
            min_jacobian_ratio: 0.2,
        }
    }
}

/// A mesh that violates a quality bound.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("mesh quality: element {element}: {what} = {value} outside the bound {bound}")]
pub struct QualityError {
    pub element: usize,
    pub what: &'static str,
    pub value: f64,
    pub bound: f64,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Area of a bilinear quadrilateral, `∫|x_r × x_s| dr ds` by 3 × 3 Gauss.
pub fn bilinear_quad_area(x: [[f64; 3]; 4]) -> f64 {
    let g = (0.6_f64).sqrt();
    let points = [(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)];
    let mut area = 0.0;
    for &(r, wr) in &points {
        for &(s, ws) in &points {
            let dr = [-(1.0 - s), 1.0 - s, 1.0 + s, -(1.0 + s)];
            let ds = [-(1.0 - r), -(1.0 + r), 1.0 + r, 1.0 - r];
            let mut xr = [0.0; 3];
            let mut xs = [0.0; 3];
            for a in 0..4 {
                for k in 0..3 {
                    xr[k] += 0.25 * dr[a] * x[a][k];
                    xs[k] += 0.25 * ds[a] * x[a][k];
                }
            }
            area += wr * ws * norm(cross(xr, xs));
        }
    }
    area
}

/// Quality figures of the quadrilaterals `quads` on `nodes` with reference normals `normals`.
pub fn quad_quality(
    nodes: &[[f64; 3]],
    normals: &[[f64; 3]],
    quads: &[[usize; 4]],
) -> Vec<Quality> {
    quads
        .iter()
        .map(|q| {
            let x = q.map(|n| nodes[n]);
            let mut nref = [0.0; 3];
            for &n in q {
                for k in 0..3 {
                    nref[k] += 0.25 * normals[n][k];
                }
            }
            let (mut amin, mut amax) = (f64::INFINITY, 0.0_f64);
            let (mut lmin, mut lmax) = (f64::INFINITY, 0.0_f64);
            let mut jac = [0.0; 4];
            for a in 0..4 {
                let e1 = sub(x[(a + 1) % 4], x[a]);
                let e0 = sub(x[(a + 3) % 4], x[a]);
                let cos = dot(e0, e1) / (norm(e0) * norm(e1));
                let angle = cos.clamp(-1.0, 1.0).acos().to_degrees();
                amin = amin.min(angle);
                amax = amax.max(angle);
                lmin = lmin.min(norm(e1));
                lmax = lmax.max(norm(e1));
                jac[a] = dot(cross(e1, e0), nref);
            }
            let mean_jac = jac.iter().sum::<f64>() / 4.0;
            let centre = [0, 1, 2].map(|k| x.iter().map(|p| p[k]).sum::<f64>() / 4.0);
            let plane_normal = cross(sub(x[2], x[0]), sub(x[3], x[1]));
            let unit = plane_normal.map(|c| c / norm(plane_normal));
            let warp = x
                .iter()
                .map(|p| dot(sub(*p, centre), unit).abs())
                .fold(0.0, f64::max);
            let diagonal = 0.5 * (norm(sub(x[2], x[0])) + norm(sub(x[3], x[1])));
            Quality {
                min_angle_deg: amin,
                max_angle_deg: amax,
                max_aspect: lmax / lmin,
                max_warp: warp / diagonal,
                min_jacobian_ratio: jac.iter().cloned().fold(f64::INFINITY, f64::min) / mean_jac,
            }
        })
        .collect()
}

impl CapsuleMesh {
    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of quadrilaterals.
    pub fn n_elements(&self) -> usize {
        self.quads.len()
    }

    /// Area of the discrete mid-surface (bilinear elements), m².
    pub fn area(&self) -> f64 {
        self.quads
            .iter()
            .map(|q| bilinear_quad_area(q.map(|n| self.nodes[n])))
            .sum()
    }

    /// Area of the exact mid-surface of the sector, m².
    pub fn exact_area(&self) -> f64 {
        let p = &self.params;
        let r = p.mid_radius;
        let cos_hole = (1.0 - (p.nozzle_radius / r).powi(2)).sqrt();
        let full = 2.0 * PI * r * r * (1.0 + cos_hole) + TAU * r * p.cylinder_length;
        full * p.sector.angle() / TAU
    }

    /// Quality of every element.
    pub fn quality(&self) -> Vec<Quality> {
        quad_quality(&self.nodes, &self.normals, &self.quads)
    }

    /// The worst figures over the mesh.
    pub fn worst_quality(&self) -> Quality {
        self.quality().into_iter().fold(
            Quality {
                min_angle_deg: 180.0,
                max_angle_deg: 0.0,
                max_aspect: 1.0,
                max_warp: 0.0,
                min_jacobian_ratio: f64::INFINITY,
            },
            |w, q| Quality {
                min_angle_deg: w.min_angle_deg.min(q.min_angle_deg),
                max_angle_deg: w.max_angle_deg.max(q.max_angle_deg),
                max_aspect: w.max_aspect.max(q.max_aspect),
                max_warp: w.max_warp.max(q.max_warp),
                min_jacobian_ratio: w.min_jacobian_ratio.min(q.min_jacobian_ratio),
            },
        )
    }

    /// Checks every element against `bounds`; the first violation found.
    pub fn check_quality(&self, bounds: &QualityBounds) -> Result<(), QualityError> {
        for (element, q) in self.quality().into_iter().enumerate() {
            let checks = [
                (
                    "smallest angle (°)",
                    q.min_angle_deg,
                    bounds.min_angle_deg,
                    q.min_angle_deg < bounds.min_angle_deg,
                ),
                (
                    "largest angle (°)",
                    q.max_angle_deg,
                    bounds.max_angle_deg,
                    q.max_angle_deg > bounds.max_angle_deg,
                ),
                (
                    "aspect ratio",
                    q.max_aspect,
                    bounds.max_aspect,
                    q.max_aspect > bounds.max_aspect,
                ),
                (
                    "warp",
                    q.max_warp,
                    bounds.max_warp,
                    q.max_warp > bounds.max_warp,
                ),
                (
                    "Jacobian ratio",
                    q.min_jacobian_ratio,
                    bounds.min_jacobian_ratio,
                    q.min_jacobian_ratio.is_nan()
                        || q.min_jacobian_ratio < bounds.min_jacobian_ratio,
                ),
            ];
            if let Some(&(what, value, bound, _)) = checks.iter().find(|c| c.3) {
                return Err(QualityError {
                    element,
                    what,
                    value,
                    bound,
                });
            }
        }
        Ok(())
    }

    /// Checks that the surface closes: every edge is shared by exactly two elements that run
    /// it in opposite directions (a consistently oriented two-sided surface), except the open
    /// edges allowed by construction, which lie on the nozzle opening or on one of the sector's
    /// symmetry planes. The first violation found.
    pub fn check_closed(&self) -> Result<(), ClosureError> {
        let on_plane = |e: [usize; 2]| {
            self.symmetry_planes.iter().any(|p| {
                p.nodes.binary_search(&e[0]).is_ok() && p.nodes.binary_search(&e[1]).is_ok()
            })
        };
        let on_opening =
            |e: [usize; 2]| self.nozzle_nodes.contains(&e[0]) && self.nozzle_nodes.contains(&e[1]);
        for (edge, uses) in edge_uses(&self.quads) {
            let at = [0, 1, 2].map(|k| 0.5 * (self.nodes[edge[0]][k] + self.nodes[edge[1]][k]));
            match uses.len() {
                1 if on_plane(edge) || on_opening(edge) => {}
                1 => return Err(ClosureError::OpenEdge { edge, at }),
                2 if uses[0] == [uses[1][1], uses[1][0]] => {}
                2 => return Err(ClosureError::Inconsistent { edge, at }),
                n => return Err(ClosureError::NonManifold { edge, at, uses: n }),
            }
        }
        Ok(())
    }

    /// Boundary edges (used by one element), each as it runs in its element, sorted.
    pub fn boundary_edges(&self) -> Vec<[usize; 2]> {
        edge_uses(&self.quads)
            .into_iter()
            .filter(|(_, uses)| uses.len() == 1)
            .map(|(_, uses)| uses[0])
            .collect()
    }
}

/// For every undirected edge `[min, max]`, the directed edges of the elements using it.
pub fn edge_uses(quads: &[[usize; 4]]) -> BTreeMap<[usize; 2], Vec<[usize; 2]>> {
    let mut uses: BTreeMap<[usize; 2], Vec<[usize; 2]>> = BTreeMap::new();
    for q in quads {
        for a in 0..4 {
            let (i, j) = (q[a], q[(a + 1) % 4]);
            uses.entry([i.min(j), i.max(j)]).or_default().push([i, j]);
        }
    }
    uses
}

/// Nodes merged by position: a grid of cells of size `tol`, looking into the neighbouring
/// cells so that two copies of a point straddling a cell face are still found.
struct NodeSet {
    tol: f64,
    cells: BTreeMap<[i64; 3], Vec<usize>>,
    nodes: Vec<[f64; 3]>,
    normals: Vec<[f64; 3]>,
}

impl NodeSet {
    fn key(&self, p: [f64; 3]) -> [i64; 3] {
        p.map(|c| (c / self.tol).floor() as i64)
    }

    fn find(&self, p: [f64; 3]) -> Option<usize> {
        let k = self.key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &n in list {
                            if norm(sub(self.nodes[n], p)) < self.tol {
                                return Some(n);
                            }
                        }
                    }
                }
            }
        }
        None
    }

    fn insert(&mut self, p: [f64; 3], normal: [f64; 3]) -> usize {
        if let Some(n) = self.find(p) {
            return n;
        }
        let n = self.nodes.len();
        self.nodes.push(p);
        self.normals.push(normal);
        let k = self.key(p);
        self.cells.entry(k).or_default().push(n);
        n
    }
}

/// A point of the surface given by its patch coordinates and the exact normal.
fn sphere_point(centre_x: f64, sign: f64, r: f64, theta: f64, phi: f64) -> ([f64; 3], [f64; 3]) {
    // sign +1: nose cap (pole at +x), −1: rear cap.
    let n = [
        sign * theta.cos(),
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
    ];
    ([centre_x + r * n[0], r * n[1], r * n[2]], n)
}

/// Builds the capsule mesh (see the module docs).
pub fn capsule_mesh(params: &CapsuleParams) -> Result<CapsuleMesh, CapsuleError> {
    let r = params.mid_radius;
    let lc = params.cylinder_length;
    if !(r.is_finite() && r > 0.0) {
        return Err(CapsuleError::BadRadius(r));
    }
    if !(lc.is_finite() && lc >= 0.0) {
        return Err(CapsuleError::BadCylinderLength(lc));
    }
    if !(params.nozzle_radius >= 0.0 && params.nozzle_radius < r) {
        return Err(CapsuleError::BadNozzle {
            nozzle_radius: params.nozzle_radius,
            mid_radius: r,
        });
    }
    let xc = params.cable_section_x;
    if !(xc.is_finite() && xc.abs() <= 0.5 * lc) {
        return Err(CapsuleError::SectionOffCylinder {
            x: xc,
            half_length: 0.5 * lc,
        });
    }
    let n = params.refinement;
    if n == 0 {
        return Err(CapsuleError::NoRefinement);
    }
    let n_around = 16 * n;
    if params.sector != Sector::Full && params.n_cables % 4 != 0 {
        return Err(CapsuleError::AsymmetricCables {
            sector: params.sector,
            n_cables: params.n_cables,
        });
    }
    for c in 0..params.n_cables {
        // Cable c is at node index n_around c / n_cables of the section.
        if (n_around * c) % params.n_cables != 0 {
            return Err(CapsuleError::CableOffMesh {
                cable: c,
                angle_deg: 360.0 * c as f64 / params.n_cables as f64,
                n_around,
            });
        }
    }

    let dphi = FRAC_PI_4 / (2 * n) as f64;
    let h = r * dphi;
    let mut set = NodeSet {
        tol: 1e-9 * r,
        cells: BTreeMap::new(),
        nodes: Vec::new(),
        normals: Vec::new(),
    };
    let mut quads: Vec<[usize; 4]> = Vec::new();
    let mut regions: Vec<Region> = Vec::new();

    // Axial node lines of the cylinder, the section among them.
    let (a, b) = (xc + 0.5 * lc, 0.5 * lc - xc);
    let na = if a > 0.0 {
        ((a / h).round() as usize).max(1)
    } else {
        0
    };
    let nb = if b > 0.0 {
        ((b / h).round() as usize).max(1)
    } else {
        0
    };
    let mut xs: Vec<f64> = (0..na)
        .map(|i| -0.5 * lc + a * i as f64 / na as f64)
        .collect();
    xs.push(xc);
    xs.extend((1..=nb).map(|i| xc + b * i as f64 / nb as f64));

    // Rear cap: Mercator coordinate from the opening (or near the pole) to the equator.
    let theta_hole = (params.nozzle_radius / r).asin();
    let rear_closed = params.nozzle_radius == 0.0;

    for k in 0..params.sector.n_eighths() {
        // Azimuth map of eighth k: rotations for even k, reflections for odd k.
        let map_phi = |phi: f64| -> f64 {
            if k % 2 == 0 {
                k as f64 * FRAC_PI_4 + phi
            } else {
                (k + 1) as f64 * FRAC_PI_4 - phi
            }
        };
        let add_grid =
            |set: &mut NodeSet,
             quads: &mut Vec<[usize; 4]>,
             regions: &mut Vec<Region>,
             region: Region,
             ni: usize,
             nj: usize,
             point: &dyn Fn(usize, usize) -> ([f64; 3], [f64; 3])| {
                let mut ids = vec![0usize; (ni + 1) * (nj + 1)];
                for i in 0..=ni {
                    for j in 0..=nj {
                        let (p, nrm) = point(i, j);
                        ids[i * (nj + 1) + j] = set.insert(p, nrm);
                    }
                }
                for i in 0..ni {
                    for j in 0..nj {
                        let q = [
                            ids[i * (nj + 1) + j],
                            ids[(i + 1) * (nj + 1) + j],
                            ids[(i + 1) * (nj + 1) + j + 1],
                            ids[i * (nj + 1) + j + 1],
                        ];
                        quads.push(q);
                        regions.push(region);
                    }
                }
            };

        // Cylinder: i along φ, j along x.
        let cyl = |i: usize, j: usize| {
            let phi = map_phi(i as f64 * dphi);
            let nrm = [0.0, phi.cos(), phi.sin()];
            ([xs[j], r * nrm[1], r * nrm[2]], nrm)
        };
        add_grid(
            &mut set,
            &mut quads,
            &mut regions,
            Region::Cylinder,
            2 * n,
            xs.len() - 1,
            &cyl,
        );

        // Rear cap: i along φ, j along u (Mercator) from the hole to the equator.
        if !rear_closed {
            let u_hole = (0.5 * theta_hole).tan().ln();
            let nu = ((-u_hole / dphi).round() as usize).max(1);
            let rear = |i: usize, j: usize| {
                let u = u_hole * (1.0 - j as f64 / nu as f64);
                let theta = 2.0 * u.exp().atan();
                sphere_point(-0.5 * lc, -1.0, r, theta, map_phi(i as f64 * dphi))
            };
            add_grid(
                &mut set,
                &mut quads,
                &mut regions,
                Region::RearCap,
                2 * n,
                nu,
                &rear,
            );
        }

        // Caps on the stereographic triangle: three Coons patches.
        for (sign, centre, region) in [
            (1.0, 0.5 * lc, Region::NoseCap),
            (-1.0, -0.5 * lc, Region::RearCap),
        ] {
            if sign < 0.0 && !rear_closed {
                continue;
            }
            let arc = |phi: f64| [2.0 * phi.cos(), 2.0 * phi.sin()];
            let p0 = [0.0, 0.0];
            let p1 = arc(0.0);
            let p2 = arc(FRAC_PI_4);
            let m01 = [1.0, 0.0];
            let m20 = [FRAC_PI_4.cos(), FRAC_PI_4.sin()];
            let m12 = arc(0.5 * FRAC_PI_4);
            let c = [(p1[0] + p2[0]) / 3.0, (p1[1] + p2[1]) / 3.0];
            type Edge<'a> = Box<dyn Fn(f64) -> [f64; 2] + 'a>;
            let line = |a: [f64; 2], b: [f64; 2]| -> Edge {
                Box::new(move |t| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            };
            let arc_edge = |a: f64, b: f64| -> Edge { Box::new(move |t| arc(a + t * (b - a))) };
            // Each patch: corners c00, c10, c11, c01 and edges bottom (c00→c10), right
            // (c10→c11), top (c01→c11), left (c00→c01).
            let patches: [([[f64; 2]; 4], [Edge; 4]); 3] = [
                (
                    [p0, m01, c, m20],
                    [line(p0, m01), line(m01, c), line(m20, c), line(p0, m20)],
                ),
                (
                    [m01, p1, m12, c],
                    [
                        line(m01, p1),
                        arc_edge(0.0, 0.5 * FRAC_PI_4),
                        line(c, m12),
                        line(m01, c),
                    ],
                ),
                (
                    [c, m12, p2, m20],
                    [
                        line(c, m12),
                        arc_edge(0.5 * FRAC_PI_4, FRAC_PI_4),
                        line(m20, p2),
                        line(c, m20),
                    ],
                ),
            ];
            for (corners, edges) in &patches {
                let point = |i: usize, j: usize| {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let (bot, rig, top, lef) = (edges[0](u), edges[1](v), edges[2](u), edges[3](v));
                    let mut w = [0.0; 2];
                    for d in 0..2 {
                        w[d] = (1.0 - v) * bot[d] + v * top[d] + (1.0 - u) * lef[d] + u * rig[d]
                            - ((1.0 - u) * (1.0 - v) * corners[0][d]
                                + u * (1.0 - v) * corners[1][d]
                                + u * v * corners[2][d]
                                + (1.0 - u) * v * corners[3][d]);
                    }
                    let rho = (w[0] * w[0] + w[1] * w[1]).sqrt();
                    let theta = 2.0 * (0.5 * rho).atan();
                    let phi = if rho > 0.0 { w[1].atan2(w[0]) } else { 0.0 };
                    sphere_point(centre, sign, r, theta, map_phi(phi))
                };
                add_grid(&mut set, &mut quads, &mut regions, region, n, n, &point);
            }
        }
    }

    // Orient every element with the outward normal.
    for q in quads.iter_mut() {
        let x = q.map(|i| set.nodes[i]);
        let nq = cross(sub(x[2], x[0]), sub(x[3], x[1]));
        let nref: [f64; 3] = [0, 1, 2].map(|d| q.iter().map(|&i| set.normals[i][d]).sum::<f64>());
        if dot(nq, nref) < 0.0 {
            q.swap(1, 3);
        }
    }

    let tol = 1e-9 * r;
    let nodes = set.nodes;
    let normals = set.normals;
    let azimuth = |p: [f64; 3]| p[2].atan2(p[1]).rem_euclid(TAU);
    let by_azimuth = |mut list: Vec<usize>| {
        list.sort_by(|&a, &b| azimuth(nodes[a]).total_cmp(&azimuth(nodes[b])));
        list
    };
    let on_cylinder = |p: [f64; 3]| ((p[1] * p[1] + p[2] * p[2]).sqrt() - r).abs() < tol;
    let section_nodes = by_azimuth(
        (0..nodes.len())
            .filter(|&i| (nodes[i][0] - xc).abs() < tol && on_cylinder(nodes[i]))
            .collect(),
    );
    let nozzle_nodes = if rear_closed {
        Vec::new()
    } else {
        let x_hole = -0.5 * lc - r * theta_hole.cos();
        by_azimuth(
            (0..nodes.len())
                .filter(|&i| (nodes[i][0] - x_hole).abs() < tol)
                .collect(),
        )
    };
    let sector_angle = params.sector.angle();
    let mut cable_nodes = Vec::new();
    for c in 0..params.n_cables {
        let phi = TAU * c as f64 / params.n_cables as f64;
        if params.sector != Sector::Full && phi > sector_angle + 1e-12 {
            continue;
        }
        let target = [xc, r * phi.cos(), r * phi.sin()];
        let node = section_nodes
            .iter()
            .copied()
            .find(|&i| norm(sub(nodes[i], target)) < tol)
            .expect("cable angles were checked to be section node angles");
        cable_nodes.push((c, node));
    }
    let symmetry_planes = if params.sector == Sector::Full {
        Vec::new()
    } else {
        [0.0, sector_angle]
            .iter()
            .map(|&angle| {
                let plane = SymmetryPlane {
                    angle_rad: angle,
                    nodes: Vec::new(),
                };
                let nrm = plane.normal();
                let inside = [0.0, angle.cos(), angle.sin()];
                let nodes_on: Vec<usize> = (0..nodes.len())
                    .filter(|&i| dot(nodes[i], nrm).abs() < tol && dot(nodes[i], inside) > -tol)
                    .collect();
                SymmetryPlane {
                    nodes: nodes_on,
                    ..plane
                }
            })
            .collect()
    };

    Ok(CapsuleMesh {
        params: params.clone(),
        nodes,
        normals,
        quads,
        regions,
        section_nodes,
        cable_nodes,
        nozzle_nodes,
        symmetry_planes,
    })
}

#[cfg(test)]
mod tests;
