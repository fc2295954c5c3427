//! A shell structure of MITC4 elements: nodal triads, constraints, global assembly over the
//! free unknowns, and the linear static solve `K u = f` by sparse Cholesky.
//!
//! Nodal triads: `V_n` is the given unit normal; `V_1 = a × V_n / |a × V_n|` with the
//! structure's reference axis `a` (the coordinate axis least aligned with `V_n` where `a` is
//! nearly parallel to it), `V_2 = V_n × V_1`. A constraint on the rotation about a global axis
//! `e`, `θ · e = α (V_1 · e) + β (V_2 · e) = 0`, fixes the one of `α`, `β` whose triad vector
//! has a component along `e`; the reference axis must be chosen so that at most one does
//! (e.g. the cylinder axis for a cylinder, whose symmetry planes then hold `V_1` or `V_2`), and
//! a rotation about `V_n` (the drilling rotation) is no unknown at all.

use super::law::ShellLaw;
use super::mitc4::{Mitc4Geometry, ShellMaterial, ELEMENT_DOFS, NODE_DOFS};
use crate::linalg::{LinearSolveError, SparseCholesky};
use faer::sparse::{SparseColMat, Triplet};
use nalgebra::Vector3;

/// Why a shell structure could not be built or solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShellError {
    #[error("shell thickness must be positive and finite, got {0} m")]
    BadThickness(f64),
    #[error("shell material: {0}")]
    BadMaterial(&'static str),
    #[error("node {node}: normal is not a unit vector (|n| = {length})")]
    BadNormal { node: usize, length: f64 },
    #[error("element {element} refers to node {node}, but there are {n_nodes} nodes")]
    BadConnectivity {
        element: usize,
        node: usize,
        n_nodes: usize,
    },
    #[error(
        "node {node}: the rotation about ({axis:?}) couples both rotation unknowns (V1·e = \
         {v1}, V2·e = {v2}); choose the reference axis in the constraint's plane"
    )]
    SkewRotationConstraint {
        node: usize,
        axis: [f64; 3],
        v1: f64,
        v2: f64,
    },
    #[error("element {element}: det J = {det} is not positive (element inverted or folded)")]
    InvertedElement { element: usize, det: f64 },
    #[error("stiffness is not positive definite (missing constraint?): {0}")]
    Solve(#[from] LinearSolveError),
}

/// A shell structure: geometry, triads, material, which unknowns are fixed.
#[derive(Debug, Clone)]
pub struct ShellStructure {
    nodes: Vec<Vector3<f64>>,
    v1: Vec<Vector3<f64>>,
    v2: Vec<Vector3<f64>>,
    vn: Vec<Vector3<f64>>,
    elements: Vec<[usize; 4]>,
    thickness: f64,
    material: ShellMaterial,
    law: ShellLaw,
    thickness_points: usize,
    fixed: Vec<bool>,
}

impl ShellStructure {
    /// A structure of quadrilaterals `elements` on `nodes` with unit `normals` (directors),
    /// thickness (m) and material; `reference_axis` orients the nodal triads (module docs).
    pub fn try_new(
        nodes: &[[f64; 3]],
        normals: &[[f64; 3]],
        elements: &[[usize; 4]],
        thickness: f64,
        material: ShellMaterial,
        reference_axis: [f64; 3],
    ) -> Result<Self, ShellError> {
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(ShellError::BadThickness(thickness));
        }
        if !(material.young_modulus.is_finite() && material.young_modulus > 0.0) {
            return Err(ShellError::BadMaterial("Young's modulus must be positive"));
        }
        // The plane-stress law (σ₃₃ = 0) stays finite at ν = 0.5: the incompressible rubber.
        if !(material.poisson_ratio > -1.0 && material.poisson_ratio <= 0.5) {
            return Err(ShellError::BadMaterial(
                "Poisson's ratio must lie in (−1, 0.5]",
            ));
        }
        if !(material.shear_correction > 0.0 && material.shear_correction <= 1.0) {
            return Err(ShellError::BadMaterial(
                "shear correction must lie in (0, 1]",
            ));
        }
        let n_nodes = nodes.len();
        for (element, q) in elements.iter().enumerate() {
            if let Some(&node) = q.iter().find(|&&n| n >= n_nodes) {
                return Err(ShellError::BadConnectivity {
                    element,
                    node,
                    n_nodes,
                });
            }
        }
        let axis = Vector3::from(reference_axis).normalize();
        let (mut v1, mut v2, mut vn) = (Vec::new(), Vec::new(), Vec::new());
        for (node, n) in normals.iter().enumerate() {
            let n = Vector3::from(*n);
            let length = n.norm();
            if (length - 1.0).abs() > 1e-10 {
                return Err(ShellError::BadNormal { node, length });
            }
            let mut a = axis;
            if a.cross(&n).norm() < 1e-3 {
                // The coordinate axis least aligned with the normal.
                let k = (0..3)
                    .min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
                    .expect("three axes");
                a = Vector3::zeros();
                a[k] = 1.0;
            }
            let t1 = a.cross(&n).normalize();
            v1.push(t1);
            v2.push(n.cross(&t1));
            vn.push(n);
        }
        let structure = Self {
            nodes: nodes.iter().map(|p| Vector3::from(*p)).collect(),
            v1,
            v2,
            vn,
            elements: elements.to_vec(),
            thickness,
            material,
            law: ShellLaw::SaintVenantKirchhoff,
            thickness_points: 2,
            fixed: vec![false; NODE_DOFS * n_nodes],
        };
        for element in 0..structure.elements.len() {
            let g = structure.geometry(element);
            for &(r, s) in &[(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let (_, det) = g.b_matrix(r, s, 0.0);
                if det.is_nan() || det <= 0.0 {
                    return Err(ShellError::InvertedElement { element, det });
                }
            }
        }
        Ok(structure)
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    /// Position of `node` (m).
    pub fn node(&self, node: usize) -> [f64; 3] {
        self.nodes[node].into()
    }

    /// The nodes of `element`.
    pub fn element_nodes(&self, element: usize) -> [usize; 4] {
        self.elements[element]
    }

    /// The wall thickness (m).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// The material.
    pub fn material(&self) -> &ShellMaterial {
        &self.material
    }

    /// Whether each nodal unknown (node-major, `NODE_DOFS` per node) is fixed.
    pub fn fixed(&self) -> &[bool] {
        &self.fixed
    }

    /// The nodal triad `(V_1, V_2, V_n)` of `node`.
    pub fn triad(&self, node: usize) -> [Vector3<f64>; 3] {
        [self.v1[node], self.v2[node], self.vn[node]]
    }

    /// The reference geometry of `element`.
    pub fn geometry(&self, element: usize) -> Mitc4Geometry {
        let q = self.elements[element];
        Mitc4Geometry {
            x: q.map(|n| self.nodes[n]),
            v1: q.map(|n| self.v1[n]),
            v2: q.map(|n| self.v2[n]),
            vn: q.map(|n| self.vn[n]),
            thickness: self.thickness,
        }
    }

    /// Fixes translation component `component` (0 x, 1 y, 2 z) of `node`.
    pub fn fix_translation(&mut self, node: usize, component: usize) {
        assert!(component < 3, "a translation component is 0, 1 or 2");
        self.fixed[NODE_DOFS * node + component] = true;
    }

    /// Gauss points through the thickness of the nonlinear element (2 unless set).
    pub fn thickness_points(&self) -> usize {
        self.thickness_points
    }

    /// Sets the nonlinear element's Gauss points through the thickness (1..=16): 2 integrate
    /// the energy at small strain; a wall bent at large strain needs more (the ring's section
    /// law takes 8).
    pub fn set_thickness_points(&mut self, points: usize) {
        assert!(
            (1..=16).contains(&points),
            "thickness points must lie in 1..=16, got {points}"
        );
        self.thickness_points = points;
    }

    /// The nonlinear element's material law (St. Venant-Kirchhoff unless set).
    pub fn law(&self) -> ShellLaw {
        self.law
    }

    /// The incompressible neo-Hookean law with shear modulus `shear_modulus` (Pa) for the
    /// nonlinear element, and the linear material its small-strain limit (`E = 3μ`, `ν = 0.5`,
    /// the shear correction kept).
    pub fn set_neo_hookean(&mut self, shear_modulus: f64) -> Result<(), ShellError> {
        if !(shear_modulus.is_finite() && shear_modulus > 0.0) {
            return Err(ShellError::BadMaterial("shear modulus must be positive"));
        }
        self.law = ShellLaw::NeoHookean { shear_modulus };
        self.material.young_modulus = 3.0 * shear_modulus;
        self.material.poisson_ratio = 0.5;
        Ok(())
    }

    /// Clamps `node`: its three translations and both rotation unknowns.
    pub fn clamp(&mut self, node: usize) {
        for d in 0..NODE_DOFS {
            self.fixed[NODE_DOFS * node + d] = true;
        }
    }

    /// Fixes the rotation of `node` about the global direction `axis` (module docs).
    pub fn fix_rotation_about(&mut self, node: usize, axis: [f64; 3]) -> Result<(), ShellError> {
        let e = Vector3::from(axis).normalize();
        let (c1, c2) = (self.v1[node].dot(&e), self.v2[node].dot(&e));
        let tol = 1e-9;
        match (c1.abs() > tol, c2.abs() > tol) {
            (true, true) => Err(ShellError::SkewRotationConstraint {
                node,
                axis,
                v1: c1,
                v2: c2,
            }),
            (true, false) => {
                self.fixed[NODE_DOFS * node + 3] = true;
                Ok(())
            }
            (false, true) => {
                self.fixed[NODE_DOFS * node + 4] = true;
                Ok(())
            }
            // Along the director: the drilling rotation, not an unknown.
            (false, false) => Ok(()),
        }
    }

    /// Mirror symmetry about the plane through `node` with unit normal `normal`: the
    /// displacement along the normal and the rotations about the two in-plane directions
    /// vanish (a rotation is a pseudovector: only its normal component survives the mirror).
    pub fn fix_symmetry(&mut self, node: usize, normal: [f64; 3]) -> Result<(), ShellError> {
        let n = Vector3::from(normal).normalize();
        let k = (0..3)
            .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
            .expect("three axes");
        assert!(
            (n[k].abs() - 1.0).abs() < 1e-12,
            "symmetry planes normal to a coordinate axis only"
        );
        self.fix_translation(node, k);
        for j in (0..3).filter(|&j| j != k) {
            let mut e = [0.0; 3];
            e[j] = 1.0;
            self.fix_rotation_about(node, e)?;
        }
        Ok(())
    }

    /// Global index of every unknown among the free ones (`None` if fixed), and their number.
    pub fn numbering(&self) -> (Vec<Option<usize>>, usize) {
        let mut count = 0;
        let map = self
            .fixed
            .iter()
            .map(|&f| {
                if f {
                    None
                } else {
                    count += 1;
                    Some(count - 1)
                }
            })
            .collect();
        (map, count)
    }

    /// The stiffness on the free unknowns (full symmetric pattern).
    pub fn stiffness(&self) -> SparseColMat<usize, f64> {
        let (map, n_free) = self.numbering();
        let mut triplets = Vec::with_capacity(self.elements.len() * ELEMENT_DOFS * ELEMENT_DOFS);
        for (element, q) in self.elements.iter().enumerate() {
            let k = self.geometry(element).stiffness(&self.material);
            let dofs: Vec<Option<usize>> = (0..ELEMENT_DOFS)
                .map(|l| map[NODE_DOFS * q[l / NODE_DOFS] + l % NODE_DOFS])
                .collect();
            for (a, da) in dofs.iter().enumerate() {
                let Some(i) = *da else { continue };
                for (b, db) in dofs.iter().enumerate() {
                    let Some(j) = *db else { continue };
                    triplets.push(Triplet::new(i, j, k[(a, b)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(n_free, n_free, &triplets)
            .expect("indices within the free unknowns")
    }

    /// Consistent nodal forces (per node, N) of a load `q` per unit area (N/m²) on every
    /// element.
    pub fn surface_load(&self, q: [f64; 3]) -> Vec<[f64; 3]> {
        let mut f = vec![[0.0; 3]; self.n_nodes()];
        for (element, quad) in self.elements.iter().enumerate() {
            let fe = self.geometry(element).surface_load(Vector3::from(q));
            for (a, &n) in quad.iter().enumerate() {
                for k in 0..3 {
                    f[n][k] += fe[a][k];
                }
            }
        }
        f
    }

    /// Solves `K u = f` for nodal forces `forces` (N, per node; moments none) with `solver`
    /// (its symbolic analysis is reused if it has one); the nodal unknowns
    /// `[u_x, u_y, u_z, α, β]`, fixed ones zero.
    pub fn solve_linear(
        &self,
        forces: &[[f64; 3]],
        solver: &mut SparseCholesky,
    ) -> Result<Vec<[f64; NODE_DOFS]>, ShellError> {
        assert_eq!(forces.len(), self.n_nodes(), "one force per node");
        let (map, n_free) = self.numbering();
        let mut rhs = vec![0.0; n_free];
        for (node, f) in forces.iter().enumerate() {
            for k in 0..3 {
                if let Some(i) = map[NODE_DOFS * node + k] {
                    rhs[i] += f[k];
                }
            }
        }
        let k = self.stiffness();
        solver.factorise(k.as_ref())?;
        solver.solve_in_place(&mut rhs)?;
        Ok((0..self.n_nodes())
            .map(|node| std::array::from_fn(|d| map[NODE_DOFS * node + d].map_or(0.0, |i| rhs[i])))
            .collect())
    }
}
