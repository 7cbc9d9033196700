//! Nelder–Mead (argmin) in the unit box of the searched parameters.
//!
//! The solver moves freely; every point is clamped to [0, 1]ⁿ before it is evaluated and the
//! cost is `f(clamped) + BOX_PENALTY · Σ (distance outside)²`, so the simplex is pushed back
//! inside while an evaluated point is always within the bounds. Distinct clamped points count
//! against `max_evaluations`; a point met again is not re-evaluated. The best point is the
//! evaluated (clamped) point with the lowest objective. No randomness: the same objective gives
//! the same sequence of points, which is what makes resuming by replay exact.

use std::cell::RefCell;
use std::collections::HashMap;

use argmin::core::{CostFunction, Executor, State, TerminationReason};
use argmin::solver::neldermead::NelderMead;
use argmin_math::{ArgminAdd, ArgminMul, ArgminSub};
use serde::{Deserialize, Serialize};

/// Cost added per unit² of distance outside the unit box (objective units, e.g. degrees).
pub const BOX_PENALTY: f64 = 100.0;

/// Optimiser settings (`[optimiser]` of the search spec).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Objective evaluations per tuning (distinct points), at least parameters + 2.
    pub max_evaluations: usize,
    /// Nelder–Mead iterations per tuning (each costs 1–2 evaluations, a shrink n).
    pub max_iterations: u64,
    /// Initial simplex edge in the unit box (0.1 = a tenth of the range, or of its decades).
    pub initial_step: f64,
    /// Stop when the standard deviation of the simplex's objective values falls below this.
    pub tolerance: f64,
}

impl Default for Settings {
    fn default() -> Self {
        Self { max_evaluations: 60, max_iterations: 200, initial_step: 0.1, tolerance: 1e-3 }
    }
}

/// Why a minimisation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// The simplex's objective spread fell below the tolerance.
    Converged,
    /// `max_iterations` reached.
    MaxIterations,
    /// `max_evaluations` reached.
    Budget,
}

impl Stop {
    /// Short text for tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Stop::Converged => "converged",
            Stop::MaxIterations => "max iterations",
            Stop::Budget => "evaluation budget",
        }
    }
}

/// The result of [`minimise`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The best evaluated point in the unit box.
    pub best_u: Vec<f64>,
    /// Its objective.
    pub best: f64,
    /// Distinct points evaluated.
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: Stop,
}

/// The optimiser failed: the objective's own error, or the solver's.
#[derive(Debug, thiserror::Error)]
pub enum OptimiseError<E: std::error::Error + 'static> {
    /// The objective returned an error (not a penalised failure: an I/O error, an interrupt).
    #[error(transparent)]
    Objective(E),
    /// Bad settings or a solver error.
    #[error("Nelder–Mead: {0}")]
    Solver(String),
}

/// A point of the solver (argmin's vector arithmetic on our own type).
#[derive(Debug, Clone, PartialEq)]
struct Point(Vec<f64>);

impl ArgminAdd<Point, Point> for Point {
    fn add(&self, other: &Point) -> Point {
        Point(self.0.iter().zip(&other.0).map(|(a, b)| a + b).collect())
    }
}

impl ArgminSub<Point, Point> for Point {
    fn sub(&self, other: &Point) -> Point {
        Point(self.0.iter().zip(&other.0).map(|(a, b)| a - b).collect())
    }
}

impl ArgminMul<f64, Point> for Point {
    fn mul(&self, other: &f64) -> Point {
        Point(self.0.iter().map(|a| a * other).collect())
    }
}

struct Inner<'f, E> {
    f: &'f mut dyn FnMut(&[f64]) -> Result<f64, E>,
    seen: HashMap<Vec<u64>, f64>,
    evaluations: usize,
    budget: usize,
    best: Option<(f64, Vec<f64>)>,
    error: Option<E>,
    exhausted: bool,
}

impl<E> Inner<'_, E> {
    /// The objective at the clamped `u` (cached), `None` when the budget or an error stops.
    fn eval(&mut self, u: &[f64]) -> Option<f64> {
        let (c, excess) = crate::space::clamp_unit(u);
        let key: Vec<u64> = c.iter().map(|x| x.to_bits()).collect();
        let value = match self.seen.get(&key) {
            Some(&v) => v,
            None => {
                if self.evaluations >= self.budget {
                    self.exhausted = true;
                    return None;
                }
                self.evaluations += 1;
                let v = match (self.f)(&c) {
                    Ok(v) => v,
                    Err(e) => {
                        self.error = Some(e);
                        return None;
                    }
                };
                // a non-finite objective is treated as worse than any finite one
                let v = if v.is_finite() { v } else { f64::MAX / 4.0 };
                self.seen.insert(key, v);
                if self.best.as_ref().is_none_or(|(b, _)| v < *b) {
                    self.best = Some((v, c));
                }
                v
            }
        };
        Some(value + BOX_PENALTY * excess)
    }
}

struct Problem<'a, 'f, E> {
    inner: &'a RefCell<Inner<'f, E>>,
}

#[derive(Debug, thiserror::Error)]
#[error("stopped")]
struct Stopped;

impl<E> CostFunction for Problem<'_, '_, E> {
    type Param = Point;
    type Output = f64;

    fn cost(&self, p: &Point) -> Result<f64, argmin::core::Error> {
        self.inner.borrow_mut().eval(&p.0).ok_or_else(|| Stopped.into())
    }
}

/// Minimises `f` over the unit box from `u0` (its coordinates in [0, 1]).
///
/// The initial simplex is `u0` and `u0 ± step·eᵢ` (minus where plus would leave the box).
pub fn minimise<E: std::error::Error + 'static>(
    u0: &[f64],
    settings: &Settings,
    f: &mut dyn FnMut(&[f64]) -> Result<f64, E>,
) -> Result<Outcome, OptimiseError<E>> {
    let n = u0.len();
    if n == 0 {
        return Err(OptimiseError::Solver("no parameters to search".into()));
    }
    if settings.max_evaluations < n + 2 {
        return Err(OptimiseError::Solver(format!(
            "max_evaluations = {} is too small for {n} parameters (at least {})",
            settings.max_evaluations,
            n + 2
        )));
    }
    let step = settings.initial_step;
    if !(step > 0.0 && step <= 0.5) {
        return Err(OptimiseError::Solver(format!("initial_step = {step}: must be in (0, 0.5]")));
    }
    let mut simplex = vec![Point(u0.to_vec())];
    for i in 0..n {
        let mut v = u0.to_vec();
        v[i] = if v[i] + step <= 1.0 { v[i] + step } else { v[i] - step };
        simplex.push(Point(v));
    }
    let inner = RefCell::new(Inner {
        f,
        seen: HashMap::new(),
        evaluations: 0,
        budget: settings.max_evaluations,
        best: None,
        error: None,
        exhausted: false,
    });
    // evaluate the simplex here: argmin's init does not pass an objective error on
    for v in &simplex {
        if inner.borrow_mut().eval(&v.0).is_none() {
            let error = inner.borrow_mut().error.take();
            return Err(error.map_or_else(
                || OptimiseError::Solver("budget too small for the initial simplex".into()),
                OptimiseError::Objective,
            ));
        }
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(settings.tolerance.max(0.0))
        .map_err(|e| OptimiseError::Solver(e.to_string()))?;
    let run = Executor::new(Problem { inner: &inner }, solver)
        .configure(|s| s.max_iters(settings.max_iterations))
        .run()
        .map(|result| match result.state().get_termination_reason() {
            Some(TerminationReason::SolverConverged) => Stop::Converged,
            _ => Stop::MaxIterations,
        })
        .map_err(|e| e.to_string());
    let Inner { best, error, exhausted, evaluations, .. } = inner.into_inner();
    if let Some(e) = error {
        return Err(OptimiseError::Objective(e));
    }
    let stop = match run {
        Ok(stop) => stop,
        Err(_) if exhausted => Stop::Budget,
        Err(e) => return Err(OptimiseError::Solver(e)),
    };
    let (best, best_u) = best.ok_or_else(|| OptimiseError::Solver("nothing evaluated".into()))?;
    Ok(Outcome { best_u, best, evaluations, stop })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("interrupted")]
    struct Interrupted;

    fn bowl(u: &[f64]) -> f64 {
        (u[0] - 0.3).powi(2) + 2.0 * (u[1] - 0.8).powi(2) + 0.5
    }

    #[test]
    fn finds_the_minimum_of_a_bowl_inside_the_box() {
        let s = Settings { max_evaluations: 200, tolerance: 1e-10, ..Default::default() };
        let mut f = |u: &[f64]| Ok::<_, Interrupted>(bowl(u));
        let o = minimise(&[0.5, 0.5], &s, &mut f).unwrap();
        assert!((o.best_u[0] - 0.3).abs() < 1e-3 && (o.best_u[1] - 0.8).abs() < 1e-3, "{o:?}");
        assert!((o.best - 0.5).abs() < 1e-6);
        assert!(o.evaluations <= 200);
    }

    #[test]
    fn an_optimum_beyond_the_box_ends_on_its_edge_and_budget_stops() {
        let s = Settings { max_evaluations: 80, tolerance: 0.0, ..Default::default() };
        let mut f = |u: &[f64]| Ok::<_, Interrupted>((u[0] - 1.5).powi(2));
        let o = minimise(&[0.5], &s, &mut f).unwrap();
        assert!((o.best_u[0] - 1.0).abs() < 1e-6, "{o:?}");
        let s = Settings { max_evaluations: 15, tolerance: 0.0, ..Default::default() };
        let mut f = |u: &[f64]| Ok::<_, Interrupted>(bowl(u));
        let o = minimise(&[0.5, 0.5], &s, &mut f).unwrap();
        assert_eq!((o.stop, o.evaluations), (Stop::Budget, 15));
        let s = Settings { max_evaluations: 500, max_iterations: 5, ..Default::default() };
        let o = minimise(&[0.5, 0.5], &s, &mut f).unwrap();
        assert_eq!(o.stop, Stop::MaxIterations);
    }

    #[test]
    fn objective_errors_and_tiny_budgets_are_errors_not_panics() {
        let mut calls = 0;
        let mut f = |u: &[f64]| {
            calls += 1;
            if calls > 5 { Err(Interrupted) } else { Ok(bowl(u)) }
        };
        let e = minimise(&[0.5, 0.5], &Settings::default(), &mut f).unwrap_err();
        assert!(matches!(e, OptimiseError::Objective(Interrupted)));
        let mut f = |u: &[f64]| if u[0] > 0.55 { Err(Interrupted) } else { Ok(bowl(u)) };
        let e = minimise(&[0.5, 0.5], &Settings::default(), &mut f).unwrap_err();
        assert!(matches!(e, OptimiseError::Objective(Interrupted)), "in the initial simplex");
        let s = Settings { max_evaluations: 3, ..Default::default() };
        let mut f = |u: &[f64]| Ok::<_, Interrupted>(bowl(u));
        assert!(minimise(&[0.5, 0.5], &s, &mut f).is_err());
    }
}
