//! The finite-difference check of element kernels that every tangent test uses.
//!
//! A kernel's tangent is compared with central differences of its force, and (for potential
//! kernels) its force with central differences of its energy. The errors are measured block by
//! block: the unknowns fall into classes of one unit each (translations in m, rotations in
//! rad, each multiplier its own), and an entry's error is taken relative to the largest entry
//! of its (row class, column class) block. A relative error of the whole matrix would let the
//! stiff membrane entries (N/m) hide an error in the bending block (N m/rad): a 3 % error in the
//! bending stiffness passed such a test. Forces are measured relative to the largest force of
//! the row's class.

use super::{assemble_dense_tangent, assemble_residual_into, total_energy, ElementKernel};

/// Largest block-relative errors of one check, with where the tangent's worst entry is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TangentCheck {
    /// max over unknowns j of |∂E/∂x_j (FD) − f_j| / max |f| of j's class (0 if not checked).
    pub force_error: f64,
    /// max over (i, j) of |∂f_i/∂x_j (FD) − K_ij| / max |K| of the (class i, class j) block.
    pub tangent_error: f64,
    /// (row, column) of the worst tangent entry.
    pub worst_entry: (usize, usize),
}

/// Checks `kernels` at `state` with central-difference steps `steps` (one per unknown) and
/// unit classes `classes` (one per unknown); `potential` also checks force = ∇energy.
pub(crate) fn check_kernels(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
    steps: &[f64],
    classes: &[usize],
    potential: bool,
) -> TangentCheck {
    check_kernels_with_scaled_tangent(kernels, state, steps, classes, potential, |_, _| 1.0)
}

/// [`check_kernels`] with the assembled tangent's entry (i, j) multiplied by `factor(i, j)`
/// before the comparison: how a test shows that the check rejects a wrong tangent (a block
/// scaled by 1.001 must fail the tolerance the kernel's own test uses).
pub(crate) fn check_kernels_with_scaled_tangent(
    kernels: &[&dyn ElementKernel],
    state: &[f64],
    steps: &[f64],
    classes: &[usize],
    potential: bool,
    factor: impl Fn(usize, usize) -> f64,
) -> TangentCheck {
    let n = state.len();
    assert!(
        steps.len() == n && classes.len() == n,
        "one step and one class per unknown"
    );
    let n_classes = classes.iter().max().map_or(0, |m| m + 1);
    let mut force = vec![0.0; n];
    assemble_residual_into(kernels, state, &mut force).expect("kernels accept the state");
    let mut tangent = assemble_dense_tangent(kernels, state).expect("kernels accept the state");
    for i in 0..n {
        for j in 0..n {
            tangent[(i, j)] *= factor(i, j);
        }
    }
    let mut force_scale = vec![0.0_f64; n_classes];
    for (f, &c) in force.iter().zip(classes) {
        force_scale[c] = force_scale[c].max(f.abs());
    }
    let mut block_scale = vec![0.0_f64; n_classes * n_classes];
    for i in 0..n {
        for j in 0..n {
            let b = classes[i] * n_classes + classes[j];
            block_scale[b] = block_scale[b].max(tangent[(i, j)].abs());
        }
    }
    let mut check = TangentCheck {
        force_error: 0.0,
        tangent_error: 0.0,
        worst_entry: (0, 0),
    };
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let (mut plus, mut minus) = (state.to_vec(), state.to_vec());
        plus[j] += steps[j];
        minus[j] -= steps[j];
        if potential {
            let ep = total_energy(kernels, &plus).expect("kernels accept the state");
            let em = total_energy(kernels, &minus).expect("kernels accept the state");
            let fd = (ep - em) / (2.0 * steps[j]);
            let scale = force_scale[classes[j]];
            if scale > 0.0 {
                check.force_error = check.force_error.max((fd - force[j]).abs() / scale);
            }
        }
        assemble_residual_into(kernels, &plus, &mut fp).expect("kernels accept the state");
        assemble_residual_into(kernels, &minus, &mut fm).expect("kernels accept the state");
        for i in 0..n {
            let scale = block_scale[classes[i] * n_classes + classes[j]];
            let fd = (fp[i] - fm[i]) / (2.0 * steps[j]);
            let error = if scale > 0.0 {
                (fd - tangent[(i, j)]).abs() / scale
            } else {
                fd.abs()
            };
            if error > check.tangent_error {
                check.tangent_error = error;
                check.worst_entry = (i, j);
            }
        }
    }
    check
}
