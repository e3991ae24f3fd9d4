//! `FluidSimulation3D`: what the 3D node does beyond the shared core ([`super::core`]) and its
//! generated properties: its particles, outline and screen-space surface, and its scene
//! colliders.

use godot::classes::node::InternalMode;
use godot::classes::{Engine, INode3D, MultiMesh, RenderingServer, Texture2Drd, Viewport};
use godot::prelude::*;
use sph_core::Space3;

use super::core::{self, fluid_node_api, FluidNode, NodeCore, NodeSettings};
use super::drain::{drains_3d, Drain};
use super::emitter::{emitters_3d, Emitter};
use super::generated::{FluidParameters3D, FluidSimulation3D, ParticleSpawner3D};
use super::scene_colliders::SceneColliders3D;
use super::state::{state_api, FluidState3D};
use crate::render::outline_3d::{Outline3D, OutlineSpec};
use crate::render::particles_3d::Particles3D;
use crate::render::surface_3d::{SurfaceFrame, SurfaceLook};
use crate::render::surface_views::SurfaceViews;
use crate::render::{default_gradient, RenderMode};
use crate::sim::driver::{Canvas, Warning};

/// The surface's spheres are at least this many particle spacings in radius, so that a settled
/// fluid leaves no holes between them (holes are depth steps, whose normals sparkle).
const SURFACE_SPHERE_SPACINGS: f64 = 0.75;

/// What the 3D node keeps besides its properties and the core: its drawing and colliders.
#[derive(Default)]
pub struct View3D {
    particles: Particles3D,
    outline: Outline3D,
    surfaces: SurfaceViews,
    /// Connected to RenderingServer's `frame_pre_draw` while in the tree (not in the editor).
    pre_draw: Option<Callable>,
    pub(crate) colliders: SceneColliders3D,
}

impl View3D {
    /// The MultiMesh being drawn, if any.
    pub fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.particles.multimesh()
    }
}

#[godot_api]
impl INode3D for FluidSimulation3D {
    fn process(&mut self, _delta: f64) {
        let s = core::settings(self);
        let spec = OutlineSpec {
            bounds: self.bounds.abs(),
            spawn: s.sim.spawn.clone(),
            shown: s.scalars.show_bounds,
            editor: Engine::singleton().is_editor_hint(),
        };
        self.ensure_children();
        self.view.outline.update(spec);
        self.restyle_particles();
    }

    fn physics_process(&mut self, delta: f64) {
        if !Engine::singleton().is_editor_hint() {
            core::physics_tick(self, delta);
        }
    }

    fn enter_tree(&mut self) {
        self.parameters.get_or_insert_with(FluidParameters3D::new_gd);
        self.spawner.get_or_insert_with(ParticleSpawner3D::new_gd);
        self.gradient.get_or_insert_with(default_gradient);
        self.ensure_children();
        if !Engine::singleton().is_editor_hint() {
            // SURFACE follows the camera where it is drawn: after every _process of the frame.
            let id = self.base().instance_id();
            let pre_draw = Callable::from_fn("sph_fluid_surface_pre_draw", move |_: &[&Variant]| {
                if let Ok(mut node) = Gd::<FluidSimulation3D>::try_from_instance_id(id) {
                    node.bind_mut().update_surface();
                }
            });
            RenderingServer::singleton().connect("frame_pre_draw", &pre_draw);
            self.view.pre_draw = Some(pre_draw);
        }
    }

    fn exit_tree(&mut self) {
        if let Some(pre_draw) = self.view.pre_draw.take() {
            RenderingServer::singleton().disconnect("frame_pre_draw", &pre_draw);
        }
        self.view.surfaces.clear();
        core::stop(self);
    }
}

fluid_node_api!(FluidSimulation3D);
state_api!(FluidSimulation3D, FluidState3D);

#[godot_api(secondary)]
impl FluidSimulation3D {
    /// SURFACE's texture for the node's own viewport's camera, or null in PARTICLES mode: per pixel (rows
    /// from the top) the smoothed view depth (m; 0 where there is no fluid), the thickness (m),
    /// the speed colour and the foam as RGBA8 bits in a float (the foam in the alpha byte, 0x40 +
    /// 60 x foam, 0 to 1), and 1. For your own compositing; its image
    /// reads the GPU back.
    #[func]
    fn get_surface_texture(&self) -> Option<Gd<Texture2Drd>> {
        self.view.surfaces.texture()
    }

    /// With `profile_passes` on, in SURFACE mode: the GPU milliseconds of each pass of the
    /// surface in the node's own viewport, of a recent frame (timestamps, a few frames late),
    /// keyed as get_pass_times() keys the fluid's, `"01 surface/10_splat.glsl"` (with the
    /// clearing of its buffers) to `"06 surface/30_resolve.glsl"`, in the order they ran. Empty
    /// otherwise.
    #[func]
    fn get_surface_pass_times(&self) -> VarDictionary {
        let mut times = VarDictionary::new();
        for (name, ms) in self.view.surfaces.pass_times() {
            times.set(name.as_str(), *ms);
        }
        times
    }
}

impl FluidNode for FluidSimulation3D {
    fn emitters(&self) -> Vec<Box<dyn Emitter<Space3>>> {
        emitters_3d(&self.to_gd().upcast())
    }

    fn drains(&self) -> Vec<Box<dyn Drain<Space3>>> {
        drains_3d(&self.to_gd().upcast())
    }

    fn with_canvas(&mut self, _: &NodeSettings<Space3>, f: impl FnOnce(&mut NodeCore<Space3>, &mut dyn Canvas)) {
        self.ensure_children();
        let mut canvas = self.view.particles.canvas(self.mesh.clone(), self.bounds.abs());
        f(&mut self.core, &mut canvas);
    }
}

impl FluidSimulation3D {
    /// Adds the internal children that draw the particles and the outline, once (a node out of
    /// the tree may have them too).
    fn ensure_children(&mut self) {
        for child in [self.view.particles.new_child(), self.view.outline.new_child()]
            .into_iter()
            .flatten()
        {
            self.base_mut()
                .add_child_ex(&child)
                .internal(InternalMode::FRONT)
                .done();
        }
    }

    /// Draws this frame's SURFACE (just before Godot draws the frame), or frees it and shows the
    /// particles in PARTICLES mode, while stopped, without a camera, or where it cannot run
    /// (said once). Hidden, it keeps its buffers and records nothing.
    fn update_surface(&mut self) {
        let s = core::settings(self);
        let frames = match s.scalars.render_mode {
            RenderMode::Surface => self.surface_frames(&s),
            RenderMode::Particles => Vec::new(),
        };
        let drawn = if frames.is_empty() {
            Ok(false)
        } else if !self.base().is_visible_in_tree() {
            Ok(!self.view.surfaces.is_empty())
        } else {
            let mut parent = self.to_gd().upcast::<Node3D>();
            self.view.surfaces.draw(&mut parent, &frames).map(|()| true)
        };
        match drawn {
            Ok(true) => {}
            Ok(false) => self.view.surfaces.clear(),
            Err(e) => {
                let message = format!("FluidSimulation3D.render_mode = SURFACE cannot run ({e}): drawing particles");
                self.core.driver.warn_once(Warning::Drawing, message);
                self.view.surfaces.clear();
            }
        }
        self.restyle_particles();
    }

    /// The particles in the node's material and shadow setting, shown unless the surface draws
    /// them.
    fn restyle_particles(&mut self) {
        let shown = self.view.surfaces.is_empty();
        let material = self.material_override.clone();
        self.view.particles.restyle(material, self.cast_shadows, shown);
    }

    /// The SURFACE frame for each viewport that shows the node's world through a camera (its
    /// id and the frame), while the simulation runs.
    fn surface_frames(&mut self, s: &NodeSettings<Space3>) -> Vec<(InstanceId, SurfaceFrame)> {
        if self.core.driver.backend().is_none() {
            return Vec::new();
        }
        self.ensure_children();
        let node = self.to_gd().upcast::<Node3D>();
        let viewports = self.view.surfaces.viewports(&node);
        viewports
            .iter()
            .filter_map(|viewport| Some((viewport.instance_id(), self.surface_frame(s, viewport)?)))
            .collect()
    }

    /// The SURFACE frame for `viewport`'s camera.
    fn surface_frame(&self, s: &NodeSettings<Space3>, viewport: &Gd<Viewport>) -> Option<SurfaceFrame> {
        let instance = self.view.particles.instance();
        let multimesh = instance.get_multimesh()?;
        let camera = viewport.get_camera_3d()?;
        let size = viewport.get_visible_rect().size * s.scalars.surface_resolution_scale as f32;
        let radius = s
            .scalars
            .particle_size
            .max(SURFACE_SPHERE_SPACINGS * s.sim.params.particle_spacing);
        Some(SurfaceFrame {
            camera: camera.get_camera_transform(),
            projection: camera.get_camera_projection(),
            size: Vector2i::new(size.x.ceil() as i32, size.y.ceil() as i32),
            local_to_world: instance.get_global_transform(),
            instances: RenderingServer::singleton().multimesh_get_buffer_rd_rid(multimesh.get_rid()),
            count: multimesh.get_instance_count().max(0) as u32,
            radius: radius as f32,
            look: SurfaceLook {
                absorption: s.scalars.surface_absorption as f32,
                refraction: s.scalars.surface_refraction as f32,
            },
            foam_speed: s.scalars.surface_foam_threshold as f32,
            spray_density: s.scalars.surface_spray_density as f32,
            profile: s.scalars.profile_passes,
        })
    }
}
