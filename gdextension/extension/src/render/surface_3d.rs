//! The 3D node's SURFACE drawing: screen-space fluid rendering for one viewport's camera, in
//! Godot's Forward+ frame. Each frame, compute passes on Godot's own RenderingDevice, reading the
//! MultiMesh buffer the simulation writes, ray-trace the particles as spheres into per-pixel
//! buffers (nearest front, thickness, speed colour, foam; `shaders/surface/10_splat.glsl`),
//! smooth the depth with a separable narrow-range filter that keeps silhouettes and planes
//! (`20_smooth.glsl`) and resolve it into a texture, with the normals at the same resolution
//! (`30_resolve.glsl`). A full-screen quad, first in the scene's transparent pass, shades it: the
//! textures interpolated over the fluid's texels, the scene behind (Godot's screen texture)
//! refracted and absorbed by the thickness (Beer-Lambert), and the front lit by Godot's lighting
//! (the scene's lights and shadows, the environment's reflections), whitened where fast particles
//! make foam; it writes the water's depth, so nearer scene geometry hides it and it hides the
//! transparent things behind it. No readback.

use godot::classes::geometry_instance_3d::ShadowCastingSetting;
use godot::classes::node::InternalMode;
use godot::classes::rendering_device::{DataFormat, TextureUsageBits, UniformType};
use godot::classes::{
    Material, MeshInstance3D, Node3D, QuadMesh, RdTextureFormat, RdTextureView, RenderingDevice, RenderingServer,
    ShaderMaterial, Texture2Drd,
};
use godot::prelude::*;

use crate::gpu::device::{ComputeList, ComputePipeline, StorageBuffer, UniformSet};
use crate::gpu::source::ExpandedSource;
use crate::gpu::timestamps;
use crate::sim::gpu::layout::{groups_for, SmoothRound, SurfaceBinding, SurfaceParams};

/// Numbers each surface's timestamp names apart.
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The per-pixel buffers and their bytes per pixel: depth bits, thickness, three colour sums and
/// the foam's, two (depth, thickness) pairs. The splat accumulates into the first three.
const PIXEL_BUFFERS: [(SurfaceBinding, u32); 5] = [
    (SurfaceBinding::DepthBits, 4),
    (SurfaceBinding::Thickness, 4),
    (SurfaceBinding::ColourSums, 16),
    (SurfaceBinding::DepthA, 8),
    (SurfaceBinding::DepthB, 8),
];

/// The smooth pass's rounds (`SmoothRound` in `shaders/surface/20_smooth.glsl`), as (source,
/// axis): the rows of the splat's depth, then the columns, twice; the last writes the second
/// depth buffer, which the resolve reads.
const SMOOTH_ROUNDS: [(u32, u32); 4] = [(0, 0), (1, 1), (2, 0), (1, 1)];

/// What one frame of the surface needs from the node and its camera.
pub struct SurfaceFrame {
    /// The camera's global transform and projection.
    pub camera: Transform3D,
    pub projection: Projection,
    /// The fluid's resolution (px).
    pub size: Vector2i,
    /// The particles' local space (the node's internal MultiMeshInstance3D) to the world.
    pub local_to_world: Transform3D,
    /// The MultiMesh's buffer on the RenderingDevice, its instance count and the particles'
    /// radius (local units).
    pub instances: Rid,
    pub count: u32,
    pub radius: f32,
    /// How the composite shades the water.
    pub look: SurfaceLook,
    /// The particle speed (local units/s) where foam starts; 0: none.
    pub foam_speed: f32,
    /// The density over the rest density under which a particle is spray; 0: none.
    pub spray_density: f32,
    /// Timestamps around each pass (the node's `profile_passes`).
    pub profile: bool,
}

/// The composite's shading, as the node's properties give it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceLook {
    /// Absorption per view unit of thickness, of the colours the speed colour lacks.
    pub absorption: f32,
    /// The screen's refraction offset (UV) per view unit of thickness.
    pub refraction: f32,
}

/// The per-pixel buffers and the texture, for one size.
struct Pixels {
    size: Vector2i,
    /// The smooth and resolve passes' bindings (the splat's follow the MultiMesh).
    smooth_set: UniformSet,
    resolve_set: UniformSet,
    /// The resolved textures (RGBA32F, and the normals' RGBA16F), freed by hand after the sets
    /// that use them.
    image: Rid,
    normals: Rid,
    buffers: Vec<StorageBuffer>,
    rd: Gd<RenderingDevice>,
}

impl Drop for Pixels {
    fn drop(&mut self) {
        // The sets go with the images they use; only free one while Godot still knows it.
        for image in [self.image, self.normals] {
            if self.rd.texture_is_valid(image) {
                self.rd.free_rid(image);
            }
        }
    }
}

/// The surface of one node: its passes, buffers, texture and the quad that shows it.
pub struct ScreenSurface {
    rd: Gd<RenderingDevice>,
    /// The splat's bindings and the MultiMesh buffer and pixels they were made for.
    splat_set: Option<(Rid, Vector2i, UniformSet)>,
    pixels: Option<Pixels>,
    params: StorageBuffer,
    splat: ComputePipeline,
    smooth: ComputePipeline,
    resolve: ComputePipeline,
    texture: Gd<Texture2Drd>,
    normals: Gd<Texture2Drd>,
    material: Gd<ShaderMaterial>,
    /// The shading the material's uniforms hold.
    look: Option<SurfaceLook>,
    quad: Gd<MeshInstance3D>,
    /// This surface's timestamps' names start with it (each node's surface has its own).
    timestamp_prefix: String,
    /// The GPU milliseconds of each pass of the last profiled frame that was read back.
    pass_times: Vec<(String, f64)>,
}

impl ScreenSurface {
    /// The passes on Godot's RenderingDevice and the quad, an internal child of `parent`; an
    /// error (no RenderingDevice, a shader that does not compile) says why there is none.
    pub fn new(parent: &mut Gd<Node3D>) -> Result<Self, String> {
        let rd = RenderingServer::singleton()
            .get_rendering_device()
            .ok_or("no RenderingDevice (the Compatibility renderer or --headless)")?;
        let pipeline = |name: &str| {
            ExpandedSource::embedded(name, &[])
                .and_then(|source| ComputePipeline::new(&rd, &source))
                .map_err(|e| e.to_string())
        };
        let splat = pipeline("surface/10_splat.glsl")?;
        let smooth = pipeline("surface/20_smooth.glsl")?;
        let resolve = pipeline("surface/30_resolve.glsl")?;
        let params = StorageBuffer::zeroed(&rd, std::mem::size_of::<SurfaceParams>())?;
        let texture = Texture2Drd::new_gd();
        let normals = Texture2Drd::new_gd();
        let mut material = super::shader_material(COMPOSITE_SHADER);
        // First of the transparent pass: what is drawn after it is hidden by the depth it writes.
        material.set_render_priority(Material::RENDER_PRIORITY_MIN);
        let mut mesh = QuadMesh::new_gd();
        mesh.set_size(Vector2::new(2.0, 2.0));
        let mut quad = MeshInstance3D::new_alloc();
        quad.set_mesh(&mesh);
        quad.set_material_override(&material);
        quad.set_cast_shadows_setting(ShadowCastingSetting::OFF);
        // The quad covers the screen wherever it is: never culled.
        quad.set_extra_cull_margin(16384.0);
        quad.set_visible(false);
        parent.add_child_ex(&quad).internal(InternalMode::FRONT).done();
        Ok(ScreenSurface {
            rd,
            splat_set: None,
            pixels: None,
            params,
            splat,
            smooth,
            resolve,
            texture,
            normals,
            material,
            look: None,
            quad,
            timestamp_prefix: format!(
                "sph_fluid_surface_{}_",
                NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            ),
            pass_times: Vec::new(),
        })
    }

    /// With `SurfaceFrame::profile`: each pass's GPU milliseconds, by dispatch and shader.
    pub fn pass_times(&self) -> &[(String, f64)] {
        &self.pass_times
    }

    /// Reads back the timestamps of a profiled frame a few frames ago (Godot keeps the captures of
    /// the frame it last finished): each pass's time since the timestamp before it.
    fn read_timestamps(&mut self) {
        let passes = timestamps::pass_times(&timestamps::captured(&self.rd, &self.timestamp_prefix));
        if !passes.is_empty() {
            self.pass_times = passes;
        }
    }

    /// The resolved texture: per pixel the smoothed view depth, the thickness (view units), the
    /// speed colour and the foam packed as RGBA8 in a float's bits (the foam in the alpha byte,
    /// 0x40 + 60 x foam), and 1; zero where there is no fluid.
    pub fn texture(&self) -> Gd<Texture2Drd> {
        self.texture.clone()
    }

    /// Records this frame's passes and shows the quad.
    pub fn draw(&mut self, frame: &SurfaceFrame) -> Result<(), String> {
        let size = Vector2i::new(frame.size.x.max(1), frame.size.y.max(1));
        if self.pixels.as_ref().is_none_or(|p| p.size != size) {
            // The textures stop pointing at the old images before they go.
            self.texture.set_texture_rd_rid(Rid::Invalid);
            self.normals.set_texture_rd_rid(Rid::Invalid);
            self.splat_set = None;
            self.pixels = None;
            let pixels = self.make_pixels(size)?;
            self.texture.set_texture_rd_rid(pixels.image);
            self.normals.set_texture_rd_rid(pixels.normals);
            self.pixels = Some(pixels);
            // The material holds the textures' RIDs as of when they were given: give them again.
            self.material.set_shader_parameter("fluid", &self.texture.to_variant());
            self.material
                .set_shader_parameter("normals", &self.normals.to_variant());
        }
        if self.look != Some(frame.look) {
            let look = frame.look;
            self.material
                .set_shader_parameter("absorption", &look.absorption.to_variant());
            self.material
                .set_shader_parameter("refraction", &look.refraction.to_variant());
            self.look = Some(look);
        }
        // The textures hold this camera's view: another viewport of the same world draws none.
        self.material
            .set_shader_parameter("camera_origin", &frame.camera.origin.to_variant());
        let forward = -frame.camera.basis.col_c();
        self.material
            .set_shader_parameter("camera_forward", &forward.to_variant());
        let pixels = self.pixels.as_ref().expect("made above");
        if self
            .splat_set
            .as_ref()
            .is_none_or(|(rid, at, _)| *rid != frame.instances || *at != size)
        {
            let mut uniforms = buffer_uniforms(self.params.rid(), &pixels.buffers);
            uniforms.push((
                SurfaceBinding::Instances as u32,
                UniformType::STORAGE_BUFFER,
                frame.instances,
            ));
            self.splat_set = Some((frame.instances, size, self.splat.uniform_set_of(&uniforms)?));
        }
        if frame.profile {
            self.read_timestamps();
            self.rd.capture_timestamp(&format!("{}begin", self.timestamp_prefix));
        } else {
            self.pass_times.clear();
        }
        let pixels = self.pixels.as_ref().expect("made above");
        let (_, _, splat_set) = self.splat_set.as_ref().expect("made above");

        self.params.write(bytemuck::bytes_of(&surface_params(frame, size)));
        for buffer in &pixels.buffers[..3] {
            self.rd.buffer_clear(buffer.rid(), 0, buffer.size());
        }
        let pixel_groups = groups_for((size.x * size.y) as u32);
        let mut list = ComputeList::begin(&self.rd);
        list.set_profile(frame.profile.then(|| format!("{}pass ", self.timestamp_prefix)));
        list.dispatch(&self.splat, splat_set, groups_for(frame.count), None);
        // Two rounds of the filter: one leaves the spheres' bumps visible.
        for (source, axis) in SMOOTH_ROUNDS {
            let round = SmoothRound {
                source,
                axis,
                ..SmoothRound::default()
            };
            list.dispatch(
                &self.smooth,
                &pixels.smooth_set,
                pixel_groups,
                Some(bytemuck::bytes_of(&round)),
            );
        }
        list.dispatch(&self.resolve, &pixels.resolve_set, pixel_groups, None);
        list.end();
        self.quad.set_visible(true);
        Ok(())
    }

    fn make_pixels(&self, size: Vector2i) -> Result<Pixels, String> {
        let count = (size.x * size.y) as usize;
        let buffers = PIXEL_BUFFERS
            .iter()
            .map(|&(_, bytes)| StorageBuffer::zeroed(&self.rd, count * bytes as usize))
            .collect::<Result<Vec<_>, _>>()?;
        let mut rd = self.rd.clone();
        let mut images = Vec::new();
        for data_format in [DataFormat::R32G32B32A32_SFLOAT, DataFormat::R16G16B16A16_SFLOAT] {
            let mut format = RdTextureFormat::new_gd();
            format.set_format(data_format);
            format.set_width(size.x as u32);
            format.set_height(size.y as u32);
            // Copied from too: `get_surface_texture().get_image()` reads it back.
            format.set_usage_bits(
                TextureUsageBits::STORAGE_BIT | TextureUsageBits::SAMPLING_BIT | TextureUsageBits::CAN_COPY_FROM_BIT,
            );
            let image = rd.texture_create(&format, &RdTextureView::new_gd());
            if !image.is_valid() {
                images.into_iter().for_each(|i| rd.free_rid(i));
                return Err(format!("could not make the surface's {}x{} textures", size.x, size.y));
            }
            images.push(image);
        }
        let (image, normals) = (images[0], images[1]);
        let uniforms = buffer_uniforms(self.params.rid(), &buffers);
        let smooth_set = self.smooth.uniform_set_of(&uniforms);
        let mut with_images = uniforms;
        with_images.push((SurfaceBinding::Image as u32, UniformType::IMAGE, image));
        with_images.push((SurfaceBinding::Normals as u32, UniformType::IMAGE, normals));
        let resolve_set = self.resolve.uniform_set_of(&with_images);
        let (smooth_set, resolve_set) = match (smooth_set, resolve_set) {
            (Ok(s), Ok(r)) => (s, r),
            (Err(e), _) | (_, Err(e)) => {
                rd.free_rid(image);
                rd.free_rid(normals);
                return Err(e);
            }
        };
        Ok(Pixels {
            size,
            smooth_set,
            resolve_set,
            image,
            normals,
            buffers,
            rd,
        })
    }
}

impl Drop for ScreenSurface {
    fn drop(&mut self) {
        self.material.set_shader_parameter("fluid", &Variant::nil());
        self.material.set_shader_parameter("normals", &Variant::nil());
        self.texture.set_texture_rd_rid(Rid::Invalid);
        self.normals.set_texture_rd_rid(Rid::Invalid);
        self.quad.queue_free();
    }
}

/// The bindings of the parameters and of the per-pixel `buffers` (made from `PIXEL_BUFFERS`).
fn buffer_uniforms(params: Rid, buffers: &[StorageBuffer]) -> Vec<(u32, UniformType, Rid)> {
    let pixels = PIXEL_BUFFERS
        .iter()
        .zip(buffers)
        .map(|(&(binding, _), buffer)| (binding, buffer.rid()));
    std::iter::once((SurfaceBinding::Params, params))
        .chain(pixels)
        .map(|(binding, rid)| (binding as u32, UniformType::STORAGE_BUFFER, rid))
        .collect()
}

/// The depth filter's Gaussian width, in particle radii: wide enough that a settled top, whose
/// spheres leave bumps a particle spacing apart, reads as one plane.
const FILTER_SIGMA_RADII: f32 = 2.0;
/// The filter's narrow range, in particle radii: past the bumps and the gaps between spheres
/// (up to a spacing deep), short of another body behind.
const FILTER_RANGE_RADII: f32 = 3.0;

/// The parameter block of a frame.
fn surface_params(frame: &SurfaceFrame, size: Vector2i) -> SurfaceParams {
    let local_to_view = frame.camera.affine_inverse() * frame.local_to_world;
    // Lengths in view units: the node's scale applies to the radius too.
    let radius = frame.radius * local_to_view.basis.col_a().length();
    let mat4 = |m: Projection| m.cols.map(|c| [c.x, c.y, c.z, c.w]);
    SurfaceParams {
        local_to_view: mat4(Projection::from(local_to_view)),
        projection: mat4(frame.projection),
        inverse_projection: mat4(frame.projection.inverse()),
        size: [size.x as f32, size.y as f32],
        radius,
        count: frame.count,
        filter_sigma: FILTER_SIGMA_RADII * radius,
        filter_range: FILTER_RANGE_RADII * radius,
        foam_speed: frame.foam_speed,
        spray_density: frame.spray_density,
    }
}

/// Shades the resolved fluid textures over the scene, in the transparent pass (it reads the
/// screen and depth textures). The textures are interpolated over the fluid's texels only (a
/// texel without fluid has weight 0, and the water covers a pixel where half the weights are
/// fluid), so a surface at a lower resolution than the screen is smooth, not blocky. Depth in
/// view space through Godot's inverse projection; the thickness absorbs the colours the speed
/// colour lacks, and foam whitens it (opaque and rough). Godot lights it at the water's front
/// (`LIGHT_VERTEX`): the scene's lights, shadows, reflections, ambient light and fog. It is drawn
/// first in that pass and writes the water's depth.
const COMPOSITE_SHADER: &str = "shader_type spatial;
render_mode cull_disabled, depth_draw_always;

uniform sampler2D fluid : filter_nearest;
uniform sampler2D normals : filter_nearest;
uniform sampler2D screen : hint_screen_texture, filter_linear;
// Absorption per view unit of thickness (the gradient's missing colours), refraction offset (of
// the screen) per view unit of thickness: the node's surface_absorption and surface_refraction.
uniform float absorption;
uniform float refraction;

// The camera the textures were made for (world space): another camera viewing the same world
// (a second viewport) would see this camera's water in the wrong place, so it sees none.
uniform vec3 camera_origin;
uniform vec3 camera_forward;

void vertex() {
    POSITION = vec4(VERTEX.xy, 1.0, 1.0);
}

void fragment() {
    // Within f32's rounding of the camera's place, far from the origin too.
    float tolerance = 1e-4 + 1e-5 * length(camera_origin);
    if (distance(INV_VIEW_MATRIX[3].xyz, camera_origin) > tolerance
            || dot(-INV_VIEW_MATRIX[2].xyz, camera_forward) < 0.99999) {
        discard;
    }
    // The four texels around this pixel, weighted bilinearly, those with fluid only.
    ivec2 size = textureSize(fluid, 0);
    vec2 f = SCREEN_UV * vec2(size) - 0.5;
    ivec2 base = ivec2(floor(f));
    vec2 t = f - floor(f);
    float cover = 0.0;
    float depth = 0.0;
    float thickness = 0.0;
    vec3 n = vec3(0.0);
    float packed = 0.0;
    float best = -1.0;
    for (int c = 0; c < 4; c++) {
        ivec2 o = ivec2(c & 1, c >> 1);
        ivec2 q = clamp(base + o, ivec2(0), size - 1);
        vec4 here = texelFetch(fluid, q, 0);
        if (here.x <= 0.0) {
            continue;
        }
        float w = (o.x == 1 ? t.x : 1.0 - t.x) * (o.y == 1 ? t.y : 1.0 - t.y);
        cover += w;
        depth += w * here.x;
        thickness += w * here.y;
        n += w * texelFetch(normals, q, 0).xyz;
        // The speed colour and the foam are packed: the nearest texel's.
        if (w > best) {
            best = w;
            packed = here.z;
        }
    }
    if (cover < 0.5) {
        discard;
    }
    depth /= cover;
    thickness /= cover;
    n = length(n) > 0.0 ? normalize(n) : VIEW;
    // The water's front as the fragment's depth: nearer scene geometry hides it, and it hides
    // the transparent things drawn after it.
    vec4 ray = INV_PROJECTION_MATRIX * vec4(SCREEN_UV * 2.0 - 1.0, 0.5, 1.0);
    ray.xyz /= ray.w;
    vec3 front = PROJECTION_MATRIX[3][3] == 0.0 ? ray.xyz * (depth / -ray.z) : vec3(ray.xy, -depth);
    vec4 clip = PROJECTION_MATRIX * vec4(front, 1.0);
    DEPTH = clip.z / clip.w;
    // Godot lights the water at its front (lights, shadows, the sky's reflection, ambient), not
    // at the quad.
    LIGHT_VERTEX = front;
    NORMAL = n;
    vec4 unpacked = unpackUnorm4x8(floatBitsToUint(packed));
    vec3 colour = unpacked.rgb;
    float foam = clamp((unpacked.a * 255.0 - 64.0) / 60.0, 0.0, 1.0);
    vec2 bent = SCREEN_UV + n.xy * vec2(1.0, -1.0) * refraction * thickness;
    vec3 behind = texture(screen, clamp(bent, vec2(0.0), vec2(1.0))).rgb;
    // What comes through the surface (Schlick's Fresnel, water's 2% at normal incidence) and
    // through the water: the scene behind, absorbed in the colours the speed colour lacks.
    float fresnel = 0.02 + 0.98 * pow(1.0 - clamp(dot(n, VIEW), 0.0, 1.0), 5.0);
    // Foam hides it.
    EMISSION = (1.0 - foam) * (1.0 - fresnel) * behind * exp(-(1.0 - colour) * absorption * thickness);
    // Light the water scatters back, in its own colour, more where it is thick: lit by the
    // scene's lights and ambient light. A smooth dielectric (specular 0.25: the same 2%) for
    // the reflections of the lights and the sky.
    // Foam scatters white, rough.
    ALBEDO = mix(colour * (1.0 - exp(-absorption * thickness)) * 0.35, vec3(0.85), foam);
    METALLIC = 0.0;
    ROUGHNESS = mix(0.04, 0.6, foam);
    SPECULAR = 0.25;
    ALPHA = 1.0;
}
";
