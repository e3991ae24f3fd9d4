//! The physical parameters as resources, one class per dimension (pixels in 2D, metres in 3D),
//! and their named presets. Their properties are generated from `sph_core`'s parameter table
//! ([`super::generated`]).

use godot::prelude::*;
use sph_core::{FluidParams, Space2, Space3};

use super::generated::{FluidParameters2D, FluidParameters3D};

/// A preset's name and its parameters.
type Preset<P> = (&'static str, fn() -> P);

/// The 2D presets by name.
const PRESETS_2D: &[Preset<FluidParams<Space2>>] = &[
    ("realtime", FluidParams::<Space2>::realtime),
    ("water", FluidParams::<Space2>::water),
    ("accurate", FluidParams::<Space2>::accurate),
    ("seed", FluidParams::<Space2>::seed),
    ("viscous", FluidParams::<Space2>::viscous),
];

/// The 3D presets by name.
const PRESETS_3D: &[Preset<FluidParams<Space3>>] = &[
    ("realtime", FluidParams::<Space3>::realtime),
    ("water", FluidParams::<Space3>::water),
    ("seed", FluidParams::<Space3>::seed),
    ("viscous", FluidParams::<Space3>::viscous),
];

/// The preset called `name` in `presets`, or an error naming `class` and the known names.
fn preset<P>(presets: &[Preset<P>], name: &GString, class: &str) -> Option<P> {
    let name = name.to_string();
    if let Some((_, make)) = presets.iter().find(|(n, _)| *n == name) {
        return Some(make());
    }
    let known: Vec<&str> = presets.iter().map(|(n, _)| *n).collect();
    godot_error!("{class}.preset: unknown preset '{name}' (known: {})", known.join(", "));
    None
}

#[godot_api(secondary)]
impl FluidParameters2D {
    /// A new resource holding a named preset: `"realtime"` (water with the position-based solver
    /// at two steps per frame, what a new resource holds), `"water"` (the force-based reference,
    /// 20 substeps per frame), `"accurate"` (the closest to the dam-break experiment: water with
    /// a tenth of its near pressure, at water's cost), `"seed"` (gravity and pressure scaled by
    /// 0.0005, slow motion) or `"viscous"`; null (with an error) for an unknown name.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        preset(PRESETS_2D, &name, "FluidParameters2D").map(|p| Self::from_params(&p))
    }
}

#[godot_api(secondary)]
impl FluidParameters3D {
    /// A new resource holding a named preset: `"realtime"` (the position-based solver at two
    /// steps per frame, what a new resource holds), `"water"` (the force-based reference, 50
    /// substeps per frame), `"seed"` (slow motion) or `"viscous"`; null (with an error) for an
    /// unknown name.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        preset(PRESETS_3D, &name, "FluidParameters3D").map(|p| Self::from_params(&p))
    }
}
