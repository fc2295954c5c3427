//! Where each subsystem's unknowns sit in the global vector (STYLE §5).

use std::ops::Range;

/// Contiguous index ranges of the subsystems in the global unknown vector: the wall (structure
/// kernels expect it to start at 0), the cable tensions, the fluid and body unknowns, the
/// rod (empty unless the rod is an unknown) and the water's added-mass amplitudes (empty
/// without added mass). Coupling terms are kernels on the combined space;
/// the map only says where each block lives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DofMap {
    /// Wall unknowns (x, y, θ per node for the ring), starting at 0.
    pub wall: Range<usize>,
    /// Cable tensions, one per cable.
    pub cables: Range<usize>,
    /// Fluid and body unknowns, in the order of `crate::fluid::equations::index`.
    pub fluid: Range<usize>,
    /// Rod angle and speed with the gearmotor model; empty when the rod is prescribed.
    pub rod: Range<usize>,
    /// Fourier amplitudes of the wall's radial displacement that carry the water's added mass
    /// (`crate::structure::added_mass`); empty without added mass.
    pub added_mass: Range<usize>,
    /// Contact forces, one per tracked contact pair (last: their number changes as the wall
    /// moves, and resizing the tail leaves every other index in place).
    pub contacts: Range<usize>,
}

impl DofMap {
    /// Blocks of the given sizes, laid out in the order wall, cables, fluid, rod.
    pub fn from_sizes(wall: usize, cables: usize, fluid: usize, rod: usize) -> Self {
        let wall = 0..wall;
        let cables = wall.end..wall.end + cables;
        let fluid = cables.end..cables.end + fluid;
        let rod = fluid.end..fluid.end + rod;
        let added_mass = rod.end..rod.end;
        let contacts = rod.end..rod.end;
        Self {
            wall,
            cables,
            fluid,
            rod,
            added_mass,
            contacts,
        }
    }

    /// The same map with `contacts` contact forces at the end.
    pub fn with_contacts(&self, contacts: usize) -> Self {
        Self {
            contacts: self.added_mass.end..self.added_mass.end + contacts,
            ..self.clone()
        }
    }

    /// The same map with `n` added-mass amplitudes after the rod (and the contact forces after
    /// them).
    pub fn with_added_mass(mut self, n: usize) -> Self {
        self.added_mass = self.rod.end..self.rod.end + n;
        let k = self.contacts.len();
        self.contacts = self.added_mass.end..self.added_mass.end + k;
        self
    }

    /// Total number of unknowns.
    pub fn n_dofs(&self) -> usize {
        self.contacts.end
    }

    /// Global index of fluid unknown `local`.
    pub fn fluid_dof(&self, local: usize) -> usize {
        assert!(local < self.fluid.len(), "fluid index {local} out of range");
        self.fluid.start + local
    }

    /// Global index of rod unknown `local`.
    pub fn rod_dof(&self, local: usize) -> usize {
        assert!(local < self.rod.len(), "rod index {local} out of range");
        self.rod.start + local
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_are_contiguous_and_in_order() {
        let map = DofMap::from_sizes(9, 4, 11, 2);
        assert_eq!(map.wall, 0..9);
        assert_eq!(map.cables, 9..13);
        assert_eq!(map.fluid, 13..24);
        assert_eq!(map.rod, 24..26);
        assert_eq!(map.n_dofs(), 26);
        assert_eq!(map.fluid_dof(2), 15);
        assert_eq!(map.rod_dof(1), 25);
        assert!(map.added_mass.is_empty());
        let map = map.with_added_mass(6);
        assert_eq!(map.added_mass, 26..32);
        assert_eq!(map.n_dofs(), 32);
        let with = map.with_contacts(3);
        assert_eq!(with.contacts, 32..35);
        assert_eq!(with.n_dofs(), 35);
        assert_eq!(with.with_contacts(0), map);
    }
}
