//! The physical parameters as resources, one class per dimension (pixels in 2D, metres in 3D),
//! and their named presets. Their properties are generated from `sph_core`'s parameter table
//! ([`super::generated`]).

use godot::prelude::*;
use sph_core::params::stability::viscosity_limit;
use sph_core::params::SolverPreset;
use sph_core::{FluidParams, Space, Space2, Space3};

use super::generated::{FluidParameters2D, FluidParameters3D};

/// The preset called `name` of the dimension, or an error naming `class` and the known names.
fn preset<P: SolverPreset>(name: &GString, class: &str) -> Option<P> {
    let name = name.to_string();
    if let Some(p) = P::named(&name) {
        return Some(p);
    }
    let known: Vec<&str> = P::presets().iter().map(|(n, _)| *n).collect();
    godot_error!("{class}.preset: unknown preset '{name}' (known: {})", known.join(", "));
    None
}

/// The viscosity limit of `p` once validated as a node validates it (from `preset`).
fn stable_viscosity<S: Space>(p: FluidParams<S>, preset: &GString) -> f64
where
    FluidParams<S>: SolverPreset,
{
    let (v, _) = p.validated_from(&preset.to_string());
    viscosity_limit::<S>(v.smoothing_radius, v.particle_spacing, v.time_step)
}

#[godot_api(secondary)]
impl FluidParameters2D {
    /// A new resource holding a named preset: `"realtime"` (water with the position-based solver
    /// at two steps per frame, what a new resource holds), `"water"` (the force-based reference,
    /// 20 substeps per frame), `"accurate"` (the closest to the dam-break experiment: water with
    /// half its near pressure, at water's cost), `"seed"` (gravity and pressure scaled by
    /// 0.0005, slow motion) or `"viscous"`; null (with an error) for an unknown name. Its
    /// `preset_name` names it: a value set to NaN later takes this preset's.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        preset::<FluidParams<Space2>>(&name, "FluidParameters2D").map(|p| {
            let mut made = Self::from_params(&p);
            made.bind_mut().preset_name = name;
            made
        })
    }

    /// The largest viscosity_strength (px²/s) that the explicit viscosity damps at these
    /// parameters' time_step, smoothing_radius and particle_spacing: 2 / (time_step x the rest
    /// lattice's fastest viscous mode). A node clamps a larger value to it, with a warning.
    #[func]
    fn get_viscosity_limit(&self) -> f64 {
        stable_viscosity(self.to_core().0, &self.preset_name)
    }
}

#[godot_api(secondary)]
impl FluidParameters3D {
    /// A new resource holding a named preset: `"realtime"` (the position-based solver at two
    /// steps per frame, what a new resource holds), `"water"` (the force-based reference, 50
    /// substeps per frame), `"seed"` (slow motion) or `"viscous"`; null (with an error) for an
    /// unknown name. Its `preset` names it: a value set to NaN later takes this preset's.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        preset::<FluidParams<Space3>>(&name, "FluidParameters3D").map(|p| {
            let mut made = Self::from_params(&p);
            made.bind_mut().preset_name = name;
            made
        })
    }

    /// The largest viscosity_strength (m³/s) that the explicit viscosity damps at these
    /// parameters' time_step, smoothing_radius and particle_spacing: 2 / (time_step x the rest
    /// lattice's fastest viscous mode). A node clamps a larger value to it, with a warning.
    #[func]
    fn get_viscosity_limit(&self) -> f64 {
        stable_viscosity(self.to_core().0, &self.preset_name)
    }
}
