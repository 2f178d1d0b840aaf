//! Finite elements: nodes, 3-D beams, spring–dampers, point masses, assembly, linear solvers, Newmark/HHT-α stepping and modal analysis.

pub mod banded;
pub mod beam;
pub mod modal;
pub mod model;
pub mod newmark;
pub mod simplicial;
pub mod solver;
pub mod sparse;

/// Failures of the finite-element core, naming the equation involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FemError {
    /// A pivot of a Cholesky factorisation was not positive: the matrix is singular or indefinite at
    /// that equation (an unsupported mechanism, or a zero mass).
    #[error("matrix not positive definite at equation {equation} (pivot {pivot:e}): the structure is a mechanism or has a zero or negative stiffness or mass there")]
    NotPositiveDefinite {
        /// Index of the equation (free degree of freedom) where the factorisation broke down.
        equation: usize,
        /// The offending pivot value.
        pivot: f64,
    },
    /// The mass matrix could not be factorised for the eigenproblem.
    #[error("mass matrix not positive definite: every free degree of freedom needs mass or rotary inertia")]
    MassNotPositiveDefinite,
}
