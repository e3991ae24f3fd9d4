//! Validation of parameters against their declared ranges ([`super::table`]): a value outside
//! its range is clamped, a non-finite one replaced by a fallback, and each change is reported
//! as an [`Issue`] naming the parameter. The per-field code is generated from the table by the
//! build script, so a parameter cannot be declared without being validated.

use std::fmt;

use super::table::{Declaration, FLUID_PARAMETERS, SPAWNER_PARAMETERS};
use super::{FluidParams, Solver};
use crate::space::{Space, Space2, Space3};
use crate::spawn::SpawnerParams;

/// What was wrong with a parameter, and what is used instead.
#[derive(Clone, Debug, PartialEq)]
pub struct Issue {
    /// The parameter's name (as declared, the same in Godot).
    pub parameter: &'static str,
    /// The value given, as text.
    pub value: String,
    /// What was done about it.
    pub kind: IssueKind,
}

/// How a bad value was replaced.
#[derive(Clone, Debug, PartialEq)]
pub enum IssueKind {
    /// NaN or infinite: the fallback (as text) is used.
    NotFinite {
        /// The value used instead.
        replaced_by: String,
    },
    /// Outside `[min, max]`: clamped to the nearer bound.
    OutOfRange {
        /// The range's lower end.
        min: f64,
        /// The range's upper end.
        max: f64,
        /// The value used instead.
        clamped: f64,
    },
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (name, value) = (self.parameter, &self.value);
        match &self.kind {
            IssueKind::NotFinite { replaced_by } => {
                write!(f, "{name} = {value} is not finite: using {replaced_by}")
            }
            IssueKind::OutOfRange { min, max, clamped } => {
                write!(
                    f,
                    "{name} = {value} is outside its range [{min}, {max}]: clamped to {clamped}"
                )
            }
        }
    }
}

/// `value` clamped into the declared range of `d` in `dim` dimensions, or `fallback` when it is
/// not finite; an issue for each change.
pub fn check_number(value: &mut f64, fallback: f64, d: &Declaration, dim: usize, issues: &mut Vec<Issue>) {
    if !value.is_finite() {
        issues.push(Issue {
            parameter: d.name,
            value: value.to_string(),
            kind: IssueKind::NotFinite {
                replaced_by: fallback.to_string(),
            },
        });
        *value = fallback;
        return;
    }
    let r = d.range(dim);
    let clamped = value.clamp(r.min, r.max);
    if clamped != *value {
        issues.push(Issue {
            parameter: d.name,
            value: value.to_string(),
            kind: IssueKind::OutOfRange {
                min: r.min,
                max: r.max,
                clamped,
            },
        });
        *value = clamped;
    }
}

/// As [`check_number`] for a count.
pub fn check_count(value: &mut u32, d: &Declaration, dim: usize, issues: &mut Vec<Issue>) {
    let mut v = *value as f64;
    check_number(&mut v, 0.0, d, dim, issues);
    *value = v as u32;
}

/// `value`, or `fallback` when a component is not finite (with an issue).
pub fn check_vector<S: Space>(value: &mut S::Vector, fallback: S::Vector, d: &Declaration, issues: &mut Vec<Issue>) {
    if (0..S::DIM).all(|axis| value[axis].is_finite()) {
        return;
    }
    issues.push(Issue {
        parameter: d.name,
        value: format!("{value:?}"),
        kind: IssueKind::NotFinite {
            replaced_by: format!("{fallback:?}"),
        },
    });
    *value = fallback;
}

include!(concat!(env!("OUT_DIR"), "/validation.rs"));

/// The preset each solver is tuned in: what a non-finite parameter falls back to.
pub trait SolverPreset: Sized {
    /// `water` for the force solver, `realtime` for the position-based one.
    fn solver_preset(solver: Solver) -> Self;
}

impl SolverPreset for FluidParams<Space2> {
    fn solver_preset(solver: Solver) -> Self {
        match solver {
            Solver::Forces => Self::water(),
            Solver::PositionBased => Self::realtime(),
        }
    }
}

impl SolverPreset for FluidParams<Space3> {
    fn solver_preset(solver: Solver) -> Self {
        match solver {
            Solver::Forces => Self::water(),
            Solver::PositionBased => Self::realtime(),
        }
    }
}

impl<S: Space> FluidParams<S>
where
    Self: SolverPreset,
{
    /// These parameters with every declared one in its range, and what was changed. A
    /// non-finite value takes the value of the preset its solver is tuned in (`water` for
    /// `Forces`, `realtime` for `PositionBased`), so that a NaN time step stays one the solver
    /// is stable at. The tank and the pointer are not checked here.
    pub fn validated(&self) -> (Self, Vec<Issue>) {
        self.validated_against(&Self::solver_preset(self.solver))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_range_and_non_finite_values_are_replaced_and_named() {
        let mut p = FluidParams::<Space2>::realtime();
        p.smoothing_radius = 500.0;
        p.time_step = f64::NAN;
        p.iterations = 0;
        p.gravity.x = f64::INFINITY;
        let (v, issues) = p.validated();
        assert_eq!(v.smoothing_radius, 200.0);
        assert_eq!(v.time_step, FluidParams::<Space2>::realtime().time_step);
        assert_eq!(v.iterations, 1);
        assert_eq!(v.gravity, FluidParams::<Space2>::realtime().gravity);
        let names: Vec<_> = issues.iter().map(|i| i.parameter).collect();
        assert_eq!(names, ["iterations", "smoothing_radius", "gravity", "time_step"]);
        assert_eq!(
            issues[1].to_string(),
            "smoothing_radius = 500 is outside its range [1, 200]: clamped to 200"
        );
    }

    #[test]
    fn a_non_finite_value_takes_its_solvers_preset() {
        let mut water = FluidParams::<Space2>::water();
        water.time_step = f64::NAN;
        assert_eq!(water.validated().0.time_step, FluidParams::<Space2>::water().time_step);
        let mut realtime = FluidParams::<Space3>::realtime();
        realtime.time_step = f64::INFINITY;
        assert_eq!(
            realtime.validated().0.time_step,
            FluidParams::<Space3>::realtime().time_step
        );
    }

    #[test]
    fn every_preset_is_valid_in_its_dimension() {
        for p in [
            FluidParams::<Space2>::water(),
            FluidParams::<Space2>::realtime(),
            FluidParams::<Space2>::accurate(),
            FluidParams::<Space2>::seed(),
            FluidParams::<Space2>::viscous(),
        ] {
            assert_eq!(p.validated().1, []);
        }
        for p in [
            FluidParams::<Space3>::water(),
            FluidParams::<Space3>::realtime(),
            FluidParams::<Space3>::seed(),
            FluidParams::<Space3>::viscous(),
        ] {
            assert_eq!(p.validated().1, []);
        }
    }

    #[test]
    fn ranges_are_per_dimension() {
        let mut p = FluidParams::<Space3>::realtime();
        p.smoothing_radius = 50.0;
        let (v, issues) = p.validated();
        assert_eq!(v.smoothing_radius, 10.0);
        assert_eq!(issues.len(), 1);
    }

    #[test]
    fn every_number_has_a_range_and_a_doc() {
        for d in FLUID_PARAMETERS.iter().chain(SPAWNER_PARAMETERS) {
            assert!(d.doc.ends_with('.'), "{}: the doc is a sentence", d.name);
            for dim in [2, 3] {
                let r = d.range(dim);
                assert!(r.min <= r.max, "{} in {dim}D: min above max", d.name);
            }
        }
    }
}
