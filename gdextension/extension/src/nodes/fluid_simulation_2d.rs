//! `FluidSimulation2D`: what the 2D node does beyond the shared core ([`super::core`]) and its
//! generated properties: its canvas, its scene colliders and its editor preview.

use godot::classes::{Engine, INode2D, MultiMesh};
use godot::prelude::*;
use sph_core::Space2;

use super::convert::GodotVector;
use super::core::{self, fluid_node_api, FluidNode, NodeCore, NodeSettings};
use super::drain::{drains_2d, Drain};
use super::emitter::{emitters_2d, Emitter};
use super::generated::{FluidParameters2D, FluidSimulation2D, ParticleSpawner2D};
use super::scene_colliders::SceneColliders2D;
use super::state::{state_api, FluidState2D};
use crate::render::canvas_2d::{Canvas2D, Style2D};
use crate::render::surface_2d::MAX_FIELD_TEXELS;
use crate::render::{default_gradient, RenderMode};
use crate::sim::driver::{Canvas, Warning};

/// The editor previews the spawned particles only up to this many (past it, only the regions).
const PREVIEW_MAX_PARTICLES: u64 = 20_000;

/// What the 2D node keeps besides its properties and the core: its drawing and colliders.
#[derive(Default)]
pub struct View2D {
    canvas: Canvas2D,
    pub(crate) colliders: SceneColliders2D,
}

impl View2D {
    /// The MultiMesh being drawn, if any.
    pub fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.canvas.multimesh()
    }
}

#[godot_api]
impl INode2D for FluidSimulation2D {
    fn process(&mut self, _delta: f64) {
        if Engine::singleton().is_editor_hint() {
            // The editor preview follows every inspector edit.
            self.base_mut().queue_redraw();
            return;
        }
        // Here, not in the physics tick: a paused node switches mode too.
        let s = core::settings(self);
        let style = self.style(&s);
        let visible = self.base().is_visible_in_tree();
        let capped = self.view.canvas.restyle(&style, visible);
        self.warn_capped(&style, capped);
    }

    fn physics_process(&mut self, delta: f64) {
        if !Engine::singleton().is_editor_hint() {
            core::physics_tick(self, delta);
        }
    }

    fn enter_tree(&mut self) {
        // A node added without resources gets the realtime preset and a default spawner, in the
        // editor too, so its inspector shows what it will simulate.
        self.parameters.get_or_insert_with(FluidParameters2D::new_gd);
        self.spawner.get_or_insert_with(ParticleSpawner2D::new_gd);
        self.gradient.get_or_insert_with(default_gradient);
    }

    fn exit_tree(&mut self) {
        core::stop(self);
    }

    fn draw(&mut self) {
        if !self.show_bounds {
            return;
        }
        let bounds = self.bounds.abs();
        self.base_mut()
            .draw_rect_ex(bounds, Color::from_rgba(0.8, 0.85, 0.9, 0.9))
            .filled(false)
            .width(2.0)
            .done();
        if Engine::singleton().is_editor_hint() {
            self.draw_spawn_preview();
        }
    }
}

fluid_node_api!(FluidSimulation2D);
state_api!(FluidSimulation2D, FluidState2D);

impl FluidNode for FluidSimulation2D {
    fn emitters(&self) -> Vec<Box<dyn Emitter<Space2>>> {
        emitters_2d(&self.to_gd().upcast())
    }

    fn drains(&self) -> Vec<Box<dyn Drain<Space2>>> {
        drains_2d(&self.to_gd().upcast())
    }

    fn with_canvas(&mut self, s: &NodeSettings<Space2>, f: impl FnOnce(&mut NodeCore<Space2>, &mut dyn Canvas)) {
        let style = self.style(s);
        let (mut canvas, capped) = self.view.canvas.styled(&style);
        f(&mut self.core, &mut canvas);
        self.warn_capped(&style, capped);
    }
}

impl FluidSimulation2D {
    /// How the particles are drawn in `s`.
    fn style(&self, s: &NodeSettings<Space2>) -> Style2D {
        let p = &s.sim.params;
        let bounds = Rect2::new(
            Vector2::from_core(p.bounds_min),
            Vector2::from_core(p.bounds_max - p.bounds_min),
        );
        Style2D {
            parent: self.base().get_canvas_item(),
            viewport: self
                .base()
                .get_viewport()
                .map_or(Rid::Invalid, |v| v.get_viewport_rid()),
            bounds,
            surface_scale: (s.scalars.render_mode == RenderMode::Surface)
                .then_some(s.scalars.surface_resolution_scale as f32),
            spacing: p.particle_spacing as f32,
            mesh: self.mesh.clone(),
            node_material: self.base().get_material().is_some(),
        }
    }

    /// Says once that SURFACE's field was capped at `capped` texels.
    fn warn_capped(&mut self, style: &Style2D, capped: Option<Vector2i>) {
        let (Some(texels), Some(scale)) = (capped, style.surface_scale) else {
            return;
        };
        let message = format!(
            "FluidSimulation2D.surface_resolution_scale = {scale} over bounds {} asks for more than \
             {MAX_FIELD_TEXELS} texels a side: the field is capped at {texels}",
            style.bounds
        );
        self.core.driver.warn_once(Warning::Drawing, message);
    }

    fn draw_spawn_preview(&mut self) {
        let spec = core::settings(self).sim.spawn.clone();
        for region in &spec.regions {
            let min = Vector2::from_core(region.min);
            let rect = Rect2::new(min, Vector2::from_core(region.max) - min);
            self.base_mut().draw_rect(rect, Color::from_rgba(0.2, 0.5, 1.0, 0.15));
        }
        // A preview of where the particles start, while it stays cheap to draw: the count is
        // known before anything is spawned (a tiny spacing over a big region asks for billions).
        if spec.count() > PREVIEW_MAX_PARTICLES {
            return;
        }
        let radius = (self.particle_size as f32).max(0.5);
        let colour = Color::from_rgba(0.3, 0.6, 1.0, 0.8);
        for p in spec.spawn().positions {
            self.base_mut().draw_circle(Vector2::from_core(p), radius, colour);
        }
    }
}
