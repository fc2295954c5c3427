//! The shell's `static` analysis (issue 13, stage 4): the capsule of Table I contracted by its
//! tension-only cables, chamber vented (pressure zero), the inner surface kept off the rigid
//! core, and the expelled volume `V(0) − V(c)` against the contraction `c`, with no effective
//! width.
//!
//! Unknowns: the shell's nodal unknowns, then one tension per cable
//! ([`crate::cables::SpatialCableKernel`]: the ring's cable terms in 3D, fairlead `O` on the
//! axis at the cable section, `L = L₀ − c`, just taut at `c = 0`, tied over a patch of nodes
//! about the attachment node: [`ShellStaticParams::attachment_radius`]), then one force per core
//! contact candidate ([`crate::shell::core_contact::CoreContactKernel`], every node that is not
//! clamped). Each contraction level is a [`ShellNewton::solve_constrained`] with a fixed set of
//! taut cables and active contacts, then the set is updated by the cables' rule
//! ([`ActiveSetRule`]: release a taut cable at `T < 0` or a contact at `λ < 0`, engage a slack
//! cable or an inactive contact at `g < 0`) and solved again until it settles. Levels step from
//! the previous equilibrium towards the next requested contraction, the step halved when Newton
//! fails.
//!
//! Symmetry sectors (`mesh::capsule::Sector`; the full capsule or a quarter, whose mirror planes
//! are coordinate planes; the eighth's π/4 plane is not supported by the structure's symmetry
//! conditions yet): a node on a mirror plane carries half of its
//! cable's or contact's force (share ½, so the multipliers stay the physical forces), one on
//! both planes (the nose pole) `1/m` of it for `m` images; volumes are multiplied by `m`.
//! Supports: the edge of the nozzle opening clamped (the rigid nozzle), the mirror planes'
//! symmetry conditions; these remove the rigid motions.

use crate::assembly::ElementKernel;
use crate::cables::{ActiveSetRule, CableMode, SpatialCable, SpatialCableKernel};
use crate::case::Case;
use crate::common::robot;
use crate::shell::compliance::chamber_volume;
use crate::shell::core_contact::{core_gap, CoreContactKernel, RigidCore};
use crate::shell::{
    NodalTriads, OpeningCap, ShellConstraints, ShellMaterial, ShellNewton, ShellNewtonError,
    ShellStructure, NODE_DOFS,
};
use crate::structure::contact::ContactParams;
use softjet_mesh::capsule::{
    bilinear_quad_area, capsule_mesh, CapsuleError, CapsuleMesh, CapsuleParams, Sector,
};

/// Why a shell static analysis failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShellStaticError {
    #[error("mesh: {0}")]
    Mesh(#[from] CapsuleError),
    #[error("{0}")]
    Shell(String),
    #[error(
        "no equilibrium at contraction {contraction} m (last converged {converged} m, step \
         {step} m below the minimum): {reason}"
    )]
    NoConvergence {
        contraction: f64,
        converged: f64,
        step: f64,
        reason: ShellNewtonError,
    },
    #[error(
        "the active set did not settle after {changes} changes at contraction {contraction} m"
    )]
    ActiveSetCycling { changes: usize, contraction: f64 },
}

/// The capsule, its supports, cables and core: what a sweep runs on.
pub struct ShellCableModel {
    pub mesh: CapsuleMesh,
    pub structure: ShellStructure,
    pub cap: OpeningCap,
    pub cables: Vec<SpatialCable>,
    /// The core and the candidate nodes with their shares (`None`: no core).
    pub core: Option<(RigidCore, Vec<usize>, Vec<f64>)>,
    /// Number of images of the sector in the whole capsule (1, 4 or 8).
    pub copies: f64,
}

/// Share of a node's force on the meshed sector (module docs).
fn share(mesh: &CapsuleMesh, node: usize, copies: f64) -> f64 {
    let planes = mesh
        .symmetry_planes
        .iter()
        .filter(|p| p.nodes.binary_search(&node).is_ok())
        .count();
    match planes {
        0 => 1.0,
        1 => 0.5,
        _ => 1.0 / copies,
    }
}

/// Parameters of the shell's static model.
#[derive(Debug, Clone, PartialEq)]
pub struct ShellStaticParams {
    /// The capsule mesh (Table I by [`ShellStaticParams::table_one`]).
    pub capsule: CapsuleParams,
    /// Wall thickness (m).
    pub thickness: f64,
    /// Neo-Hookean shear modulus (Pa).
    pub shear_modulus: f64,
    /// Core radius (m), `None` for no core. Default the ring's ([`ContactParams::CORE_RADIUS`],
    /// 6 mm).
    pub core_radius: Option<f64>,
    /// Axial extent of the core's cylinder (m), hemispherical ends beyond it. Default the
    /// cylinder part of the capsule, `[−L_c/2, L_c/2]` [E]: the mould runs from the nozzle
    /// mount to the nose; the paper gives no dimension.
    pub core_extent: [f64; 2],
    /// Gauss points through the thickness of the nonlinear element. Default 8, the ring's:
    /// with 2 the lobes' bending at large strain is under-integrated (docs/validation.md §7.8).
    pub thickness_points: usize,
    /// Radius `a` of the patch each cable is tied over (m; nodes within it of the attachment
    /// node, weighted by their tributary area times `1 − (d/a)²`: a paraboloid traction over
    /// the patch). 0 ties it to the one node, a point load (docs/physics.md §7.8). Default 5 mm [E]: a knot or
    /// washer about the wall's thickness; the paper gives none.
    pub attachment_radius: f64,
    /// Shear correction factor of the section's transverse shear. Default 5/6 (rectangle,
    /// [`robot::SHEAR_CORRECTION`]).
    pub shear_correction: f64,
}

impl ShellStaticParams {
    /// The default refinement `n` (16 n elements around, [`robot::SHELL_REFINEMENT`]).
    pub const REFINEMENT: usize = robot::SHELL_REFINEMENT;
    /// The default attachment patch radius (m) [E] ([`robot::SHELL_ATTACHMENT_RADIUS`]).
    pub const ATTACHMENT_RADIUS: f64 = robot::SHELL_ATTACHMENT_RADIUS;
    /// The default number of Gauss points through the thickness.
    pub const THICKNESS_POINTS: usize = robot::SHELL_THICKNESS_POINTS;

    /// The shell's parameters of a resolved case (model = "shell"): the capsule of
    /// [`Case::shell_capsule_params`], the wall's thickness, neo-Hookean `wall.shear_modulus`
    /// and `wall.shear_correction`, the `[shell]` keys, and the core of `[contact]` (none when
    /// contact is off or `core_radius = 0`).
    pub fn from_case(case: &Case) -> Self {
        let sh = &case.shell;
        let k = &case.contact;
        let core_radius = k
            .core_radius
            .filter(|&r| r > 0.0 && k.enabled == Some(true));
        Self {
            capsule: case.shell_capsule_params(),
            thickness: case.wall.thickness,
            shear_modulus: case.wall.shear_modulus,
            core_radius,
            core_extent: sh.core_extent.expect("a resolved case"),
            thickness_points: sh.thickness_points.expect("a resolved case"),
            attachment_radius: sh.attachment_radius.expect("a resolved case"),
            shear_correction: case.wall.shear_correction,
        }
    }

    /// Table I: 210 mm × 80 mm capsule, 5 mm wall, Nozzle-1's 30 mm opening, 4 cables at the
    /// middle of the cylinder, EcoFlex 00-30 (μ = 16 kPa), the ring's 6 mm core along the
    /// cylinder.
    pub fn table_one(refinement: usize, sector: Sector) -> Self {
        let capsule = CapsuleParams::from_outer(0.210, 0.040, 0.005, 0.030, refinement, sector);
        let half = 0.5 * capsule.cylinder_length;
        Self {
            capsule,
            thickness: robot::WALL_THICKNESS,
            shear_modulus: robot::ECOFLEX_SHEAR_MODULUS,
            core_radius: Some(ContactParams::CORE_RADIUS),
            core_extent: [-half, half],
            thickness_points: Self::THICKNESS_POINTS,
            attachment_radius: Self::ATTACHMENT_RADIUS,
            shear_correction: robot::SHEAR_CORRECTION,
        }
    }
}

impl ShellCableModel {
    /// Builds mesh, structure (neo-Hookean, nozzle edge clamped, mirror planes), the four
    /// cables just taut at rest and the core's candidates.
    pub fn try_new(params: &ShellStaticParams) -> Result<Self, ShellStaticError> {
        if params.capsule.sector == Sector::Eighth {
            // Its φ = π/4 mirror plane is no coordinate plane, which the structure's symmetry
            // condition (`ShellStructure::fix_symmetry`) does not take yet.
            return Err(ShellStaticError::Shell(
                "the eighth sector's π/4 mirror plane is not supported: use a quarter".into(),
            ));
        }
        let mesh = capsule_mesh(&params.capsule)?;
        let shell_error = |e: &dyn std::fmt::Display| ShellStaticError::Shell(e.to_string());
        let mu = params.shear_modulus;
        let material = ShellMaterial {
            young_modulus: 3.0 * mu,
            poisson_ratio: 0.5,
            shear_correction: params.shear_correction,
        };
        let mut structure = ShellStructure::try_new(
            &mesh.nodes,
            &mesh.normals,
            &mesh.quads,
            params.thickness,
            material,
            [1.0, 0.0, 0.0],
        )
        .map_err(|e| shell_error(&e))?;
        structure.set_neo_hookean(mu).map_err(|e| shell_error(&e))?;
        structure.set_thickness_points(params.thickness_points);
        for &node in &mesh.nozzle_nodes {
            structure.clamp(node);
        }
        for plane in &mesh.symmetry_planes {
            for &node in &plane.nodes {
                if !mesh.nozzle_nodes.contains(&node) {
                    structure
                        .fix_symmetry(node, plane.normal())
                        .map_err(|e| shell_error(&e))?;
                }
            }
        }
        let closed = mesh.params.sector == Sector::Full;
        let cap = OpeningCap::try_new(&mesh.nozzle_nodes, closed, &mesh.quads)
            .map_err(|e| shell_error(&e))?;
        let copies = std::f64::consts::TAU / mesh.params.sector.angle();
        let fairlead = [mesh.params.cable_section_x, 0.0, 0.0];
        // Tributary area of every node (a quarter of each element's), for the patch weights.
        let mut tributary = vec![0.0; mesh.n_nodes()];
        for q in &mesh.quads {
            let area = bilinear_quad_area(q.map(|n| mesh.nodes[n]));
            for &n in q {
                tributary[n] += 0.25 * area;
            }
        }
        let cables = mesh
            .cable_nodes
            .iter()
            .map(|&(_, node)| {
                let centre = mesh.nodes[node];
                let mut patch: Vec<usize> = (0..mesh.n_nodes())
                    .filter(|&n| {
                        n != node
                            && (0..3)
                                .map(|k| (mesh.nodes[n][k] - centre[k]).powi(2))
                                .sum::<f64>()
                                .sqrt()
                                < params.attachment_radius
                    })
                    .collect();
                patch.insert(0, node);
                // A patch cut by a mirror plane: the whole patch's mean is the projection of
                // the sector's half on the plane.
                let mut projector = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                if patch.len() > 1 {
                    if let Some(plane) = mesh
                        .symmetry_planes
                        .iter()
                        .find(|p| p.nodes.binary_search(&node).is_ok())
                    {
                        let nrm = plane.normal();
                        for i in 0..3 {
                            for j in 0..3 {
                                projector[i][j] -= nrm[i] * nrm[j];
                            }
                        }
                    }
                }
                // Weights: tributary area times the paraboloid 1 − (d/a)², a traction falling
                // smoothly to zero at the patch's edge, so that a node entering the patch under
                // refinement enters with a small weight (no jump in the patch's extent).
                let weight = |n: usize| {
                    let d2: f64 = (0..3).map(|k| (mesh.nodes[n][k] - centre[k]).powi(2)).sum();
                    let a = params.attachment_radius;
                    if a > 0.0 {
                        tributary[n] * (1.0 - d2 / (a * a)).max(0.0)
                    } else {
                        1.0
                    }
                };
                SpatialCable::over_patch(
                    patch.iter().map(|&n| (n, weight(n))).collect(),
                    patch.iter().map(|&n| mesh.nodes[n]).collect(),
                    projector,
                    fairlead,
                    share(&mesh, node, copies),
                )
            })
            .collect();
        let core = params.core_radius.map(|radius| {
            let core = RigidCore {
                radius,
                x_start: params.core_extent[0],
                x_end: params.core_extent[1],
            };
            let nodes: Vec<usize> = (0..mesh.n_nodes())
                .filter(|n| !mesh.nozzle_nodes.contains(n))
                .collect();
            let shares = nodes.iter().map(|&n| share(&mesh, n, copies)).collect();
            (core, nodes, shares)
        });
        Ok(Self {
            mesh,
            structure,
            cap,
            cables,
            core,
            copies,
        })
    }

    /// Number of unknowns: nodal, tensions, contact forces.
    pub fn n_unknowns(&self) -> usize {
        NODE_DOFS * self.structure.n_nodes() + self.n_extra()
    }

    fn n_extra(&self) -> usize {
        self.cables.len() + self.core.as_ref().map_or(0, |(_, n, _)| n.len())
    }

    /// The whole chamber's volume at `state` (m³).
    pub fn volume(&self, triads: &NodalTriads, state: &[f64]) -> f64 {
        let n = NODE_DOFS * self.structure.n_nodes();
        self.copies
            * chamber_volume(&self.structure, triads, Some(&self.cap), &state[..n])
                .expect("a volume of an accepted state")
    }
}

/// The cable and contact kernels of one level (the [`ShellConstraints`] of the Newton solve).
struct Level<'m> {
    cables: &'m [SpatialCable],
    core: Option<&'m (RigidCore, Vec<usize>, Vec<f64>)>,
    contraction: f64,
    taut: Vec<bool>,
    active: Vec<bool>,
}

impl ShellConstraints for Level<'_> {
    fn n_unknowns(&self) -> usize {
        self.cables.len() + self.core.map_or(0, |(_, n, _)| n.len())
    }

    fn kernels<'a>(
        &'a self,
        structure: &'a ShellStructure,
        triads: &'a NodalTriads,
    ) -> Vec<Box<dyn ElementKernel + 'a>> {
        let n = NODE_DOFS * structure.n_nodes();
        let mut kernels: Vec<Box<dyn ElementKernel + 'a>> = vec![Box::new(SpatialCableKernel {
            cables: self.cables,
            contraction: self.contraction,
            modes: self
                .taut
                .iter()
                .map(|&t| if t { CableMode::Taut } else { CableMode::Slack })
                .collect(),
            node_stride: NODE_DOFS,
            tension_offset: n,
        })];
        if let Some((core, nodes, shares)) = self.core {
            kernels.push(Box::new(CoreContactKernel {
                structure,
                triads,
                core: *core,
                nodes,
                shares,
                active: &self.active,
                multiplier_offset: n + self.cables.len(),
            }));
        }
        kernels
    }
}

/// One point of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct ShellStaticPoint {
    /// Cable contraction c (m).
    pub contraction: f64,
    /// Chamber volume, whole capsule (m³).
    pub volume: f64,
    /// `V(0) − V(c)` (m³).
    pub expelled_volume: f64,
    /// Tension of every cable of the sector (N, the whole cable's).
    pub tensions: Vec<f64>,
    /// Whether each cable is taut.
    pub taut: Vec<bool>,
    /// `|x − O| − (L₀ − c)` of every cable (m; `x` its attachment point): zero when taut,
    /// negative when slack.
    pub cable_excess: Vec<f64>,
    /// Radial inward displacement of every cable's attachment node (the patch's centre, m).
    pub attachment_inward_displacement: Vec<f64>,
    /// Radial outward displacement of the section node midway between the first two cables
    /// (m).
    pub midway_outward_displacement: f64,
    /// Smallest gap of the inner surface to the core over every node (m; `None`: no core).
    pub smallest_core_gap: Option<f64>,
    /// Closest approach of the inner surface to itself (m): the smallest distance between the
    /// inner-surface points of two nodes (the sector's and its mirror images') that were more
    /// than three wall thicknesses apart at rest. Self-contact is not modelled; this says how
    /// far the wall is from it.
    pub closest_self_approach: f64,
    /// Active core contacts and their total force (N, on the sector).
    pub core_contacts: usize,
    pub core_force: f64,
    /// Newton iterations spent reaching this point (all levels and active-set passes).
    pub newton_iterations: usize,
}

/// A contraction sweep on one model (module docs).
pub struct ShellCableSweep<'m> {
    pub model: &'m ShellCableModel,
    pub newton: ShellNewton,
    pub rule: ActiveSetRule,
    /// Smallest contraction step before giving up (m).
    pub min_step: f64,
    /// Largest contraction step (m).
    pub max_step: f64,
    pub max_active_set_changes: usize,
    state: Vec<f64>,
    triads: NodalTriads,
    contraction: f64,
    taut: Vec<bool>,
    active: Vec<bool>,
    reference_volume: f64,
}

impl<'m> ShellCableSweep<'m> {
    /// A sweep at rest (all cables taut with zero tension, no contact).
    pub fn new(model: &'m ShellCableModel) -> Self {
        let triads = NodalTriads::reference(&model.structure);
        let state = vec![0.0; model.n_unknowns()];
        let reference_volume = model.volume(&triads, &state);
        let n_core = model.core.as_ref().map_or(0, |(_, n, _)| n.len());
        Self {
            model,
            newton: ShellNewton::default(),
            rule: ActiveSetRule {
                tension_tolerance: 1e-12,
                gap_tolerance: 1e-12,
            },
            min_step: 1e-5,
            max_step: 2e-3,
            max_active_set_changes: 20,
            state,
            triads,
            contraction: 0.0,
            taut: vec![true; model.cables.len()],
            active: vec![false; n_core],
            reference_volume,
        }
    }

    /// The chamber volume at rest (m³).
    pub fn reference_volume(&self) -> f64 {
        self.reference_volume
    }

    /// The current state (nodal unknowns, tensions, contact forces) and triads.
    pub fn state(&self) -> (&[f64], &NodalTriads) {
        (&self.state, &self.triads)
    }

    /// Continues from the current equilibrium to contraction `target` (m, ≥ the current).
    pub fn advance_to(&mut self, target: f64) -> Result<ShellStaticPoint, ShellStaticError> {
        let mut iterations = 0;
        let mut step = (target - self.contraction).min(self.max_step);
        while self.contraction < target {
            step = step.min(target - self.contraction);
            let trial = if target - (self.contraction + step) < 1e-12 {
                target
            } else {
                self.contraction + step
            };
            match self.solve_level(trial) {
                Ok(n) => {
                    iterations += n;
                    self.contraction = trial;
                    step = (1.5 * step).min(self.max_step);
                }
                Err(reason) => {
                    step *= 0.5;
                    if step < self.min_step {
                        return Err(match reason {
                            LevelFailure::Newton(reason) => ShellStaticError::NoConvergence {
                                contraction: trial,
                                converged: self.contraction,
                                step,
                                reason,
                            },
                            LevelFailure::Cycling(changes) => ShellStaticError::ActiveSetCycling {
                                changes,
                                contraction: trial,
                            },
                        });
                    }
                }
            }
        }
        Ok(self.point(iterations))
    }

    /// Solves at contraction `c` from the current state, iterating the active set; on success
    /// the state moves there.
    fn solve_level(&mut self, c: f64) -> Result<usize, LevelFailure> {
        let model = self.model;
        let n = NODE_DOFS * model.structure.n_nodes();
        let n_cables = model.cables.len();
        let mut state = self.state.clone();
        let mut triads = self.triads.clone();
        let mut taut = self.taut.clone();
        let mut active = self.active.clone();
        let load = vec![0.0; n];
        let mut iterations = 0;
        for changes in 0..=self.max_active_set_changes {
            let level = Level {
                cables: &model.cables,
                core: model.core.as_ref(),
                contraction: c,
                taut: taut.clone(),
                active: active.clone(),
            };
            let report = self
                .newton
                .solve_constrained(
                    &model.structure,
                    &mut triads,
                    &load,
                    None,
                    &level,
                    &mut state,
                )
                .map_err(LevelFailure::Newton)?;
            iterations += report.iterations;
            let kernel = SpatialCableKernel {
                cables: &model.cables,
                contraction: c,
                modes: Vec::new(),
                node_stride: NODE_DOFS,
                tension_offset: n,
            };
            let cable_gaps: Vec<f64> = (0..n_cables).map(|i| kernel.gap(i, &state)).collect();
            let mut changed =
                self.rule
                    .update(&mut taut, |i| state[n + i], |i| cable_gaps[i], |_| {});
            if let Some((core, nodes, _)) = &model.core {
                let gaps: Vec<f64> = nodes
                    .iter()
                    .map(|&node| {
                        core_gap(
                            &model.structure,
                            &triads,
                            core,
                            node,
                            &state[NODE_DOFS * node..NODE_DOFS * (node + 1)],
                        )
                        .unwrap_or(f64::NEG_INFINITY)
                    })
                    .collect();
                let offset = n + n_cables;
                changed |=
                    self.rule
                        .update(&mut active, |k| state[offset + k], |k| gaps[k], |_| {});
            }
            // A released cable or contact starts the next pass with no force.
            for i in 0..n_cables {
                if !taut[i] {
                    state[n + i] = 0.0;
                }
            }
            for (k, a) in active.iter().enumerate() {
                if !a {
                    state[n + n_cables + k] = 0.0;
                }
            }
            if !changed {
                self.state = state;
                self.triads = triads;
                self.taut = taut;
                self.active = active;
                return Ok(iterations);
            }
            if changes == self.max_active_set_changes {
                return Err(LevelFailure::Cycling(changes));
            }
        }
        unreachable!("the loop returns")
    }

    fn point(&self, newton_iterations: usize) -> ShellStaticPoint {
        let model = self.model;
        let mesh = &model.mesh;
        let n = NODE_DOFS * model.structure.n_nodes();
        let n_cables = model.cables.len();
        let c = self.contraction;
        let state = &self.state;
        let volume = model.volume(&self.triads, state);
        let radial = |node: usize| {
            let x = mesh.nodes[node];
            let rho0 = x[1].hypot(x[2]);
            let y = x[1] + state[NODE_DOFS * node + 1];
            let z = x[2] + state[NODE_DOFS * node + 2];
            y.hypot(z) - rho0
        };
        let kernel = SpatialCableKernel {
            cables: &model.cables,
            contraction: c,
            modes: Vec::new(),
            node_stride: NODE_DOFS,
            tension_offset: n,
        };
        let cable_excess = (0..n_cables).map(|i| -kernel.gap(i, state)).collect();
        // The section node midway between the first two cables (azimuth π/n_cables): on the
        // section, sorted by azimuth.
        let midway_angle = std::f64::consts::PI / mesh.params.n_cables as f64;
        let midway = mesh
            .section_nodes
            .iter()
            .copied()
            .min_by(|&a, &b| {
                let angle = |i: usize| mesh.nodes[i][2].atan2(mesh.nodes[i][1]);
                (angle(a) - midway_angle)
                    .abs()
                    .total_cmp(&(angle(b) - midway_angle).abs())
            })
            .expect("a section");
        let (smallest_core_gap, core_contacts, core_force) = match &model.core {
            None => (None, 0, 0.0),
            Some((core, nodes, _)) => {
                let smallest = nodes
                    .iter()
                    .filter_map(|&node| {
                        core_gap(
                            &model.structure,
                            &self.triads,
                            core,
                            node,
                            &state[NODE_DOFS * node..NODE_DOFS * (node + 1)],
                        )
                    })
                    .fold(f64::INFINITY, f64::min);
                let offset = n + n_cables;
                let force = (0..nodes.len())
                    .filter(|&k| self.active[k])
                    .map(|k| state[offset + k])
                    .sum();
                (
                    Some(smallest),
                    self.active.iter().filter(|&&a| a).count(),
                    force,
                )
            }
        };
        let closest_self_approach = self.closest_self_approach();
        ShellStaticPoint {
            contraction: c,
            closest_self_approach,
            volume,
            expelled_volume: self.reference_volume - volume,
            tensions: state[n..n + n_cables].to_vec(),
            taut: self.taut.clone(),
            cable_excess,
            attachment_inward_displacement: model
                .cables
                .iter()
                .map(|cable| -radial(cable.attachment[0].0))
                .collect(),
            midway_outward_displacement: radial(midway),
            smallest_core_gap,
            core_contacts,
            core_force,
            newton_iterations,
        }
    }
}

impl ShellCableSweep<'_> {
    /// [`ShellStaticPoint::closest_self_approach`] at the current state.
    fn closest_self_approach(&self) -> f64 {
        let model = self.model;
        let structure = &model.structure;
        let half = 0.5 * structure.thickness();
        let n_nodes = structure.n_nodes();
        let inner: Vec<[f64; 3]> = (0..n_nodes)
            .map(|a| {
                let d = self.triads.director(a, &self.state);
                let x = structure.node(a);
                std::array::from_fn(|k| x[k] + self.state[NODE_DOFS * a + k] - half * d[k])
            })
            .collect();
        // The mirror images of a quarter: y → ±y, z → ±z (the full capsule: itself only).
        let signs: &[[f64; 2]] = if model.mesh.params.sector == Sector::Full {
            &[[1.0, 1.0]]
        } else {
            &[[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]]
        };
        let far = (3.0 * structure.thickness()).powi(2);
        let distance2 = |p: [f64; 3], q: [f64; 3], s: [f64; 2]| {
            (p[0] - q[0]).powi(2) + (p[1] - s[0] * q[1]).powi(2) + (p[2] - s[1] * q[2]).powi(2)
        };
        let mut closest = f64::INFINITY;
        for a in 0..n_nodes {
            let xa = structure.node(a);
            for b in 0..n_nodes {
                let xb = structure.node(b);
                for &s in signs {
                    if distance2(xa, xb, s) > far {
                        closest = closest.min(distance2(inner[a], inner[b], s));
                    }
                }
            }
        }
        closest.sqrt()
    }
}

enum LevelFailure {
    Newton(ShellNewtonError),
    Cycling(usize),
}

#[cfg(test)]
mod tests;
