//! Godot's f32 vectors to and from the core's f64 vectors.

use glam::{DVec2, DVec3};
use godot::prelude::*;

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
