//! The 3D node's SURFACE drawing: screen-space fluid rendering for the viewport's camera, in
//! Godot's Forward+ frame. Each frame, compute passes on Godot's own RenderingDevice, reading the
//! MultiMesh buffer the simulation writes, ray-trace the particles as spheres into per-pixel
//! buffers (nearest front, thickness, speed colour; `shaders/surface/10_splat.glsl`), smooth the
//! depth with a bilateral filter (twice) that keeps silhouettes (`20_smooth.glsl`) and resolve
//! it into a texture (`30_resolve.glsl`). A full-screen quad in the scene's transparent pass
//! shades that texture: normals from the smoothed depth, the scene behind (Godot's screen
//! texture) refracted and absorbed by the thickness (Beer-Lambert), a Fresnel sky reflection and
//! a highlight, hidden behind nearer scene geometry (Godot's depth texture). No readback.

use godot::classes::geometry_instance_3d::ShadowCastingSetting;
use godot::classes::node::InternalMode;
use godot::classes::rendering_device::{DataFormat, TextureUsageBits, UniformType};
use godot::classes::{
    MeshInstance3D, Node3D, QuadMesh, RdTextureFormat, RdTextureView, RenderingDevice, RenderingServer, ShaderMaterial,
    Texture2Drd,
};
use godot::prelude::*;

use crate::gpu::device::{ComputeList, ComputePipeline, StorageBuffer, UniformSet};
use crate::gpu::source::ExpandedSource;
use crate::sim::gpu::layout::{groups_for, SmoothRound, SurfaceBinding, SurfaceParams};

/// The per-pixel buffers and their bytes per pixel: depth bits, thickness, three colour sums,
/// two depths. The splat accumulates into the first three.
const PIXEL_BUFFERS: [(SurfaceBinding, u32); 5] = [
    (SurfaceBinding::DepthBits, 4),
    (SurfaceBinding::Thickness, 4),
    (SurfaceBinding::ColourSums, 12),
    (SurfaceBinding::DepthA, 4),
    (SurfaceBinding::DepthB, 4),
];

/// The smooth pass's rounds (`Pass.mode` in `shaders/surface/20_smooth.glsl`): from the splat,
/// then from the first round.
const SMOOTH_ROUNDS: [u32; 2] = [0, 1];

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
    /// A point of the fluid (local), where the filter's reach in pixels is measured.
    pub centre: Vector3,
}

/// The per-pixel buffers and the texture, for one size.
struct Pixels {
    size: Vector2i,
    /// The smooth and resolve passes' bindings (the splat's follow the MultiMesh).
    smooth_set: UniformSet,
    resolve_set: UniformSet,
    /// The resolved texture (RGBA32F), freed by hand after the sets that use it.
    image: Rid,
    buffers: Vec<StorageBuffer>,
    rd: Gd<RenderingDevice>,
}

impl Drop for Pixels {
    fn drop(&mut self) {
        // The sets go with the image they use; only free it while Godot still knows it.
        if self.rd.texture_is_valid(self.image) {
            self.rd.free_rid(self.image);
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
    material: Gd<ShaderMaterial>,
    quad: Gd<MeshInstance3D>,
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
        let material = super::shader_material(COMPOSITE_SHADER);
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
            material,
            quad,
        })
    }

    /// The resolved texture: per pixel the smoothed view depth, the thickness (view units), the
    /// speed colour packed as RGBA8 in a float's bits, and 1; zero where there is no fluid.
    pub fn texture(&self) -> Gd<Texture2Drd> {
        self.texture.clone()
    }

    /// Records this frame's passes and shows the quad.
    pub fn draw(&mut self, frame: &SurfaceFrame) -> Result<(), String> {
        let size = Vector2i::new(frame.size.x.max(1), frame.size.y.max(1));
        if self.pixels.as_ref().is_none_or(|p| p.size != size) {
            // The texture stops pointing at the old image before it goes.
            self.texture.set_texture_rd_rid(Rid::Invalid);
            self.splat_set = None;
            self.pixels = None;
            self.pixels = Some(self.make_pixels(size)?);
            let image = self.pixels.as_ref().map_or(Rid::Invalid, |p| p.image);
            self.texture.set_texture_rd_rid(image);
            // The material holds the texture's RID as of when it was given: give it again.
            self.material.set_shader_parameter("fluid", &self.texture.to_variant());
        }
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
        let (_, _, splat_set) = self.splat_set.as_ref().expect("made above");

        self.params.write(bytemuck::bytes_of(&surface_params(frame, size)));
        for buffer in &pixels.buffers[..3] {
            self.rd.buffer_clear(buffer.rid(), 0, buffer.size());
        }
        let pixel_groups = groups_for((size.x * size.y) as u32);
        let mut list = ComputeList::begin(&self.rd);
        list.dispatch(&self.splat, splat_set, groups_for(frame.count), None);
        // Two rounds of the filter: one leaves the spheres' bumps visible.
        for pass in SMOOTH_ROUNDS {
            let round = SmoothRound {
                mode: pass,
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
        let mut format = RdTextureFormat::new_gd();
        format.set_format(DataFormat::R32G32B32A32_SFLOAT);
        format.set_width(size.x as u32);
        format.set_height(size.y as u32);
        // Copied from too: `get_surface_texture().get_image()` reads it back.
        format.set_usage_bits(
            TextureUsageBits::STORAGE_BIT | TextureUsageBits::SAMPLING_BIT | TextureUsageBits::CAN_COPY_FROM_BIT,
        );
        let mut rd = self.rd.clone();
        let image = rd.texture_create(&format, &RdTextureView::new_gd());
        if !image.is_valid() {
            return Err(format!("could not make the surface's {}x{} texture", size.x, size.y));
        }
        let uniforms = buffer_uniforms(self.params.rid(), &buffers);
        let smooth_set = self.smooth.uniform_set_of(&uniforms);
        let mut with_image = uniforms;
        with_image.push((SurfaceBinding::Image as u32, UniformType::IMAGE, image));
        let resolve_set = self.resolve.uniform_set_of(&with_image);
        let (smooth_set, resolve_set) = match (smooth_set, resolve_set) {
            (Ok(s), Ok(r)) => (s, r),
            (Err(e), _) | (_, Err(e)) => {
                rd.free_rid(image);
                return Err(e);
            }
        };
        Ok(Pixels {
            size,
            smooth_set,
            resolve_set,
            image,
            buffers,
            rd,
        })
    }
}

impl Drop for ScreenSurface {
    fn drop(&mut self) {
        self.material.set_shader_parameter("fluid", &Variant::nil());
        self.texture.set_texture_rd_rid(Rid::Invalid);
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

/// The parameter block of a frame.
fn surface_params(frame: &SurfaceFrame, size: Vector2i) -> SurfaceParams {
    let local_to_view = frame.camera.affine_inverse() * frame.local_to_world;
    // Lengths in view units: the node's scale applies to the radius too.
    let radius = frame.radius * local_to_view.basis.col_a().length();
    let centre = local_to_view * frame.centre;
    // The filter reaches about four particle radii on screen at the fluid's distance, and
    // neighbours a few radii nearer or further count less: the spheres' bumps even out, edges
    // between bodies at different depths stay.
    let scale = frame.projection.cols[1].y * 0.5 * size.y as f32;
    let distance = if frame.projection.cols[3].w == 0.0 {
        (-centre.z).max(radius)
    } else {
        1.0
    };
    let mat4 = |m: Projection| m.cols.map(|c| [c.x, c.y, c.z, c.w]);
    SurfaceParams {
        local_to_view: mat4(Projection::from(local_to_view)),
        projection: mat4(frame.projection),
        inverse_projection: mat4(frame.projection.inverse()),
        size: [size.x as f32, size.y as f32],
        radius,
        count: frame.count,
        filter_pixels: (4.0 * radius * scale / distance).clamp(1.0, 16.0),
        filter_depth: 4.0 * radius,
        ..SurfaceParams::default()
    }
}

/// Shades the resolved fluid texture over the scene, in the transparent pass (it reads the
/// screen and depth textures). Depth and normals in view space through Godot's inverse
/// projection; the thickness absorbs the colours the speed colour lacks.
const COMPOSITE_SHADER: &str = "shader_type spatial;
render_mode unshaded, cull_disabled, depth_draw_never, depth_test_disabled, shadows_disabled, fog_disabled;

uniform sampler2D fluid : filter_nearest;
uniform sampler2D screen : hint_screen_texture, filter_linear;
uniform sampler2D scene_depth : hint_depth_texture, filter_nearest;
// Absorption per view unit of thickness (the gradient's missing colours), refraction offset (of
// the screen) per view unit of thickness.
const float absorption = 18.0;
const float refraction = 0.6;

void vertex() {
    POSITION = vec4(VERTEX.xy, 1.0, 1.0);
}

vec3 view_point(vec2 uv, float depth, mat4 inv_projection, bool perspective) {
    vec4 p = inv_projection * vec4(uv * 2.0 - 1.0, 0.5, 1.0);
    p.xyz /= p.w;
    return perspective ? p.xyz * (depth / -p.z) : vec3(p.xy, -depth);
}

void fragment() {
    ivec2 size = textureSize(fluid, 0);
    ivec2 q = clamp(ivec2(SCREEN_UV * vec2(size)), ivec2(0), size - 1);
    vec4 here = texelFetch(fluid, q, 0);
    if (here.x <= 0.0) {
        discard;
    }
    bool perspective = PROJECTION_MATRIX[3][3] == 0.0;
    vec4 scene = INV_PROJECTION_MATRIX * vec4(SCREEN_UV * 2.0 - 1.0, texture(scene_depth, SCREEN_UV).r, 1.0);
    if (-scene.z / scene.w < here.x) {
        discard;
    }
    vec2 texel = 1.0 / vec2(size);
    vec2 uv = (vec2(q) + 0.5) * texel;
    vec3 centre = view_point(uv, here.x, INV_PROJECTION_MATRIX, perspective);
    // Each axis's step to the neighbour whose depth is nearer (the other may be across an edge).
    vec3 axes[2];
    for (int a = 0; a < 2; a++) {
        ivec2 step = a == 0 ? ivec2(1, 0) : ivec2(0, 1);
        float after = texelFetch(fluid, clamp(q + step, ivec2(0), size - 1), 0).x;
        float before = texelFetch(fluid, clamp(q - step, ivec2(0), size - 1), 0).x;
        bool use_after = after > 0.0 && (before <= 0.0 || abs(after - here.x) <= abs(before - here.x));
        vec2 offset = vec2(step) * texel;
        if (use_after) {
            axes[a] = view_point(uv + offset, after, INV_PROJECTION_MATRIX, perspective) - centre;
        } else if (before > 0.0) {
            axes[a] = centre - view_point(uv - offset, before, INV_PROJECTION_MATRIX, perspective);
        } else {
            axes[a] = vec3(0.0);
        }
    }
    vec3 n = cross(axes[0], axes[1]);
    n = length(n) > 0.0 ? normalize(n) : VIEW;
    if (dot(n, VIEW) < 0.0) {
        n = -n;
    }
    vec3 colour = unpackUnorm4x8(floatBitsToUint(here.z)).rgb;
    float thickness = here.y;
    vec2 bent = SCREEN_UV + n.xy * vec2(1.0, -1.0) * refraction * thickness;
    vec3 behind = texture(screen, clamp(bent, vec2(0.0), vec2(1.0))).rgb;
    vec3 transmitted = behind * exp(-(1.0 - colour) * absorption * thickness);
    // Light the water scatters back: its own colour, more where it is thick.
    vec3 body = colour * (1.0 - exp(-absorption * thickness)) * 0.35;
    float fresnel = 0.02 + 0.98 * pow(1.0 - max(dot(n, VIEW), 0.0), 5.0);
    vec3 mirrored = reflect(-VIEW, n);
    vec3 sky = mix(vec3(0.35, 0.42, 0.5), vec3(0.85, 0.92, 1.0), clamp(mirrored.y * 0.5 + 0.5, 0.0, 1.0));
    vec3 light = normalize(vec3(0.3, 0.8, 0.5));
    float highlight = pow(max(dot(n, normalize(light + VIEW)), 0.0), 80.0);
    ALBEDO = mix(transmitted + body, sky, fresnel) + vec3(highlight) * 0.8;
    ALPHA = 1.0;
}
";
