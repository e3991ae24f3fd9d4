//! Validation of parameters against their declared ranges ([`super::table`]): a value outside
//! its range is clamped, a non-finite one replaced by a fallback, and each change is reported
//! as an [`Issue`] naming the parameter. The per-field code is generated from the table by the
//! build script, so a parameter cannot be declared without being validated.

use std::fmt;

use super::stability::viscosity_limit;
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
    /// In its range but past what the step is stable at: clamped to the limit.
    Unstable {
        /// The value used instead: the limit.
        limit: f64,
        /// What the limit is and what it depends on.
        reason: String,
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
            IssueKind::Unstable { limit, reason } => {
                write!(f, "{name} = {value} is above {reason}: clamped to {limit}")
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

/// A preset: its name and its parameters.
pub type Preset<P> = (&'static str, fn() -> P);

/// The named presets of a dimension, and the one each solver is tuned in: what a non-finite
/// parameter falls back to.
pub trait SolverPreset: Sized + 'static {
    /// Every preset by name, the default (`realtime`) first.
    fn presets() -> &'static [Preset<Self>];

    /// The preset called `name`, if there is one.
    fn named(name: &str) -> Option<Self> {
        Self::presets().iter().find(|(n, _)| *n == name).map(|(_, make)| make())
    }

    /// `water` for the force solver, `realtime` for the position-based one.
    fn solver_preset(solver: Solver) -> Self {
        let name = match solver {
            Solver::Forces => "water",
            Solver::PositionBased => "realtime",
        };
        Self::named(name).expect("both dimensions have water and realtime")
    }
}

impl SolverPreset for FluidParams<Space2> {
    fn presets() -> &'static [Preset<Self>] {
        &[
            ("realtime", Self::realtime),
            ("water", Self::water),
            ("accurate", Self::accurate),
            ("seed", Self::seed),
            ("viscous", Self::viscous),
        ]
    }
}

impl SolverPreset for FluidParams<Space3> {
    fn presets() -> &'static [Preset<Self>] {
        &[
            ("realtime", Self::realtime),
            ("water", Self::water),
            ("seed", Self::seed),
            ("viscous", Self::viscous),
        ]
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
        self.validated_from("")
    }

    /// As [`Self::validated`], but a non-finite value takes the value of the preset called
    /// `preset` (the one these parameters were made from), while its solver is this one's: a
    /// NaN in viscous water is viscous water's value, not water's. With no such preset, or one
    /// of the other solver, the solver's preset. Each issue names the preset used.
    pub fn validated_from(&self, preset: &str) -> (Self, Vec<Issue>) {
        let (name, fallback) = match Self::named(preset) {
            Some(p) if p.solver == self.solver => (preset, p),
            _ => {
                let name = match self.solver {
                    Solver::Forces => "water",
                    Solver::PositionBased => "realtime",
                };
                (name, Self::solver_preset(self.solver))
            }
        };
        let (mut v, mut issues) = self.validated_against(&fallback);
        for issue in &mut issues {
            if let IssueKind::NotFinite { replaced_by } = &mut issue.kind {
                *replaced_by = format!("the {name} preset's {replaced_by}");
            }
        }
        v.clamp_viscosity(&mut issues);
        (v, issues)
    }

    /// Clamps the viscosity to the explicit term's stability limit at this step, radius and
    /// spacing ([`viscosity_limit`]), with an issue naming it.
    fn clamp_viscosity(&mut self, issues: &mut Vec<Issue>) {
        let limit = viscosity_limit::<S>(self.smoothing_radius, self.particle_spacing, self.time_step);
        if self.viscosity_strength <= limit {
            return;
        }
        let unit = FLUID_PARAMETERS
            .iter()
            .find(|d| d.name == "viscosity_strength")
            .map_or("", |d| d.range(S::DIM).unit);
        issues.push(Issue {
            parameter: "viscosity_strength",
            value: self.viscosity_strength.to_string(),
            kind: IssueKind::Unstable {
                limit,
                reason: format!(
                    "the explicit viscosity's stability limit, {limit:.6} {unit} at time_step {} s, \
                     smoothing_radius {} and particle_spacing {} (2 / (time_step x the rest lattice's \
                     fastest viscous mode))",
                    self.time_step, self.smoothing_radius, self.particle_spacing
                ),
            },
        });
        self.viscosity_strength = limit;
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
            issues[3].to_string(),
            "time_step = NaN is not finite: using the realtime preset's 0.008333333333333333"
        );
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
    fn a_non_finite_value_takes_the_preset_it_was_made_from() {
        let mut viscous = FluidParams::<Space2>::viscous();
        viscous.viscosity_strength = f64::NAN;
        viscous.collision_damping = f64::INFINITY;
        let (v, issues) = viscous.validated_from("viscous");
        assert_eq!(v.viscosity_strength, 4000.0, "viscous water's, not water's 500");
        assert_eq!(v.collision_damping, 0.2);
        assert_eq!(
            issues[0].to_string(),
            "viscosity_strength = NaN is not finite: using the viscous preset's 4000"
        );
        // Made from viscous (position-based in 3D) and switched to the force solver: the time
        // step of the preset that solver is tuned in.
        let mut switched = FluidParams::<Space3>::viscous();
        switched.solver = Solver::Forces;
        switched.time_step = f64::NAN;
        let (v, issues) = switched.validated_from("viscous");
        assert_eq!(v.time_step, FluidParams::<Space3>::water().time_step);
        assert!(issues[0].to_string().contains("the water preset's"), "{}", issues[0]);
        // An unknown or empty name: the solver's preset.
        let mut unnamed = FluidParams::<Space2>::realtime();
        unnamed.time_step = f64::NAN;
        assert_eq!(unnamed.validated_from("").0.time_step, 1.0 / 120.0);
        assert_eq!(unnamed.validated_from("no such").0.time_step, 1.0 / 120.0);
    }

    #[test]
    fn every_preset_is_valid_in_its_dimension() {
        for (name, make) in FluidParams::<Space2>::presets() {
            assert_eq!(make().validated().1, [], "2D {name}");
        }
        for (name, make) in FluidParams::<Space3>::presets() {
            assert_eq!(make().validated().1, [], "3D {name}");
        }
    }

    #[test]
    fn a_viscosity_past_the_stability_limit_is_clamped_to_it() {
        let mut p = FluidParams::<Space2>::realtime();
        p.viscosity_strength = 1e5;
        let (v, issues) = p.validated();
        assert!((v.viscosity_strength - 9582.0).abs() < 5.0, "{}", v.viscosity_strength);
        assert_eq!(issues.len(), 1);
        let text = issues[0].to_string();
        assert!(text.starts_with("viscosity_strength = 100000 is above the explicit viscosity's stability limit"));
        assert!(text.contains("px²/s at time_step 0.008333333333333333 s"), "{text}");
        // Water's step is ten times shorter: 1e5 is above its limit too, 9000 is under both.
        p.viscosity_strength = 9000.0;
        assert_eq!(p.validated().1, []);
        let mut water = FluidParams::<Space2>::water();
        water.viscosity_strength = 9.0e4;
        assert_eq!(water.validated().1, []);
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
