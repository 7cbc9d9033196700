//! The attitude process-model trait the filter pipeline runs, and its TOML spec.

use std::fmt::Debug;

use magyq_ekf::{ProcessModel, StateLayout};
use magyq_geometry::Quat;
use magyq_sensors::{Epoch, Propagation, StaticWindow};
use magyq_spec::{KeyPath, SpecError};
use nalgebra::DMatrix;

/// Initial values chosen by the pipeline at the end of the static period.
#[derive(Debug, Clone, Copy)]
pub struct InitialConditions<'a> {
    /// Attitude from TRIAD (paper §4.2), q_nav_from_body.
    pub q_nav_from_body: &'a Quat,
    /// Means of the static window.
    pub window: &'a StaticWindow,
    /// Sample period at initialisation, s (the gyroscope quaternion depends on it, Eq 19).
    pub dt_s: f64,
}

/// A bound on the variance of a 3-dimensional block of δx after every propagation
/// ([`magyq_ekf::Ekf::cap_block_variance`]): directions past `max_variance` are shrunk to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VarianceCeiling {
    /// First component of the block in δx.
    pub dx_offset: usize,
    /// Largest variance kept, in the block's units squared.
    pub max_variance: f64,
}

/// A process model that owns an attitude: it declares the state blocks, initialises them, and
/// reads the attitude back. Object safe and `Send`.
pub trait AttitudeProcess: ProcessModel<Epoch> {
    /// The state blocks this model propagates; measurement models find their columns here.
    fn layout(&self) -> &StateLayout;
    /// Writes x₀ and P₀ (error-state order, dx × dx) from the initial conditions, and forgets
    /// any history.
    fn initialise(&mut self, init: &InitialConditions<'_>, x: &mut [f64], p0: &mut DMatrix<f64>);
    /// The attitude q_nav_from_body held in `x` (unit, scalar first).
    fn q_nav_from_body(&self, x: &[f64]) -> Quat;
    /// What the last `predict` (or `accumulate`) did: the increment q̂_ω and the bias terms
    /// it used (math §6), for the updates; None before the first step after `initialise`.
    fn propagation(&self) -> Option<Propagation>;
    /// A ceiling the pipeline applies to P after every propagation. None by default.
    fn variance_ceiling(&self) -> Option<VarianceCeiling> {
        None
    }
}

/// TOML form of a process model (`kind = "..."`).
#[typetag::serde(tag = "kind")]
pub trait ProcessModelSpec: Debug + Send + Sync {
    /// Validates the spec and builds the model; errors name the key under `path`.
    fn build(&self, path: &KeyPath) -> Result<Box<dyn AttitudeProcess>, SpecError>;
}
