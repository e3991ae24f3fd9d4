//! Godot's values to the core's: f32 vectors to f64 ones and back, and signed counts to
//! unsigned ones.

use glam::{DVec2, DVec3};
use godot::prelude::*;
use sph_core::params::table::Declaration;
use sph_core::params::validate::check_number;
use sph_core::Issue;

/// Godot's `int` count `value` of parameter `d` as the core's `u32`, clamped into its range in
/// `dim` dimensions (a negative count has no `u32`), with an issue naming the value given.
pub fn count_to_core(value: i32, d: &Declaration, dim: usize, issues: &mut Vec<Issue>) -> u32 {
    let mut v = value as f64;
    check_number(&mut v, d.range(dim).min, d, dim, issues);
    v as u32
}

/// A Godot vector with its `sph_core` counterpart.
pub trait GodotVector: Copy {
    /// The core's vector of the same dimension.
    type Core;
    /// This vector in f64.
    fn to_core(self) -> Self::Core;
    /// `v` in f32.
    fn from_core(v: Self::Core) -> Self;
}

impl GodotVector for Vector2 {
    type Core = DVec2;

    fn to_core(self) -> DVec2 {
        DVec2::new(self.x as f64, self.y as f64)
    }

    fn from_core(v: DVec2) -> Self {
        Vector2::new(v.x as f32, v.y as f32)
    }
}

impl GodotVector for Vector3 {
    type Core = DVec3;

    fn to_core(self) -> DVec3 {
        DVec3::new(self.x as f64, self.y as f64, self.z as f64)
    }

    fn from_core(v: DVec3) -> Self {
        Vector3::new(v.x as f32, v.y as f32, v.z as f32)
    }
}
