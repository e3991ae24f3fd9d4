//! What the 2D and the 3D node share besides the driver: the neighbour-search choice, the speed
//! colours and the frame budget's validation.

use godot::classes::Gradient;
use godot::prelude::*;
use sph_core::NeighbourSearch;

use super::validate::Validator;
use crate::gpu::layout::GRADIENT_SAMPLES;

/// How the simulation finds each particle's neighbours.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum NeighbourSearchMode {
    /// Spatial hash on the GPU: O(N) per step. The normal choice.
    Hash = 0,
    /// Every pair, O(N^2): the report's method, kept as the benchmark baseline and test oracle.
    BruteForce = 1,
}

impl From<NeighbourSearchMode> for NeighbourSearch {
    fn from(m: NeighbourSearchMode) -> Self {
        match m {
            NeighbourSearchMode::Hash => NeighbourSearch::Hash,
            NeighbourSearchMode::BruteForce => NeighbourSearch::BruteForce,
        }
    }
}

/// The default speed colours: blue when still, through cyan and yellow, to red.
pub fn default_gradient() -> Gd<Gradient> {
    let mut g = Gradient::new_gd();
    g.set_offsets(&PackedFloat32Array::from(&[0.0, 0.35, 0.7, 1.0][..]));
    g.set_colors(&PackedColorArray::from(
        &[
            Color::from_rgb(0.08, 0.25, 0.85),
            Color::from_rgb(0.2, 0.75, 1.0),
            Color::from_rgb(1.0, 0.9, 0.3),
            Color::from_rgb(1.0, 0.25, 0.1),
        ][..],
    ));
    g
}

/// `gradient` (or the default) sampled into the instance pass's colour table.
pub fn gradient_table(gradient: Option<&Gd<Gradient>>) -> Vec<[f32; 4]> {
    let mut gradient = gradient.cloned().unwrap_or_else(default_gradient);
    (0..GRADIENT_SAMPLES)
        .map(|i| {
            let c = gradient.sample(i as f32 / (GRADIENT_SAMPLES - 1) as f32);
            [c.r, c.g, c.b, c.a]
        })
        .collect()
}

/// The frame budget's two properties, validated: (ticks, milliseconds).
pub fn frame_budget(v: &mut Validator, max_ticks_per_frame: i32, frame_budget_ms: f64) -> (u32, f64) {
    let ticks = v.check("max_ticks_per_frame", max_ticks_per_frame as f64, 4.0) as u32;
    (ticks, v.check("frame_budget_ms", frame_budget_ms, 25.0))
}
