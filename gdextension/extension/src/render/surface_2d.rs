//! The 2D node's SURFACE drawing. The particles' MultiMesh is drawn a second way: as soft blobs
//! added into a float field that covers the tank (an offscreen viewport of the RenderingServer,
//! in the node's local coordinates), and one rectangle on the node's canvas item thresholds that
//! field into a body of water with a lighter rim, inside the tank. Both halves are Godot drawing over the buffer
//! the simulation already writes: no compute pass of its own and no readback, on either
//! backend. The field lives in local coordinates, so the rectangle follows the node's transform,
//! the camera, z-index, visibility and modulate as any canvas item does, and its resolution
//! (texels per local px) is fixed by the node, not by the zoom.

use godot::classes::rendering_server::{CanvasItemTextureFilter, ViewportUpdateMode};
use godot::classes::{MultiMesh, RenderingServer, ShaderMaterial};
use godot::prelude::*;

use super::shader_material;

/// A blob reaches this many particle spacings: at 2, a point inside the water lies under about
/// a dozen blobs, enough for a field without the bumps of single particles.
const BLOB_RADIUS_SPACINGS: f32 = 2.0;

/// The field texture's largest side (texels): Godot's viewports go further, but a tank that
/// large at full resolution costs more memory (8 bytes a texel) than it shows.
pub const MAX_FIELD_TEXELS: i32 = 4096;

/// Where the field lies and how fine it is; a change rebuilds the viewport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldLayout {
    /// The tank (local px): the water is drawn inside it only, as it lies against the walls.
    pub bounds: Rect2,
    /// The area the field covers (local px): the tank grown by a blob's reach, so that blobs at
    /// the walls are whole.
    pub rect: Rect2,
    /// Its size in texels.
    pub texels: Vector2i,
    /// The blob's reach (local px).
    pub blob_radius: f32,
}

impl FieldLayout {
    /// The field over `bounds` for particles `spacing` apart at `scale` texels per px, its sides
    /// capped at [`MAX_FIELD_TEXELS`] (the second value says whether the cap applied).
    pub fn new(bounds: Rect2, spacing: f32, scale: f32) -> (Self, bool) {
        let blob_radius = BLOB_RADIUS_SPACINGS * spacing;
        let rect = bounds.grow(blob_radius);
        let wanted = rect.size * scale;
        let side = |v: f32| (v.ceil() as i32).clamp(1, MAX_FIELD_TEXELS);
        let texels = Vector2i::new(side(wanted.x), side(wanted.y));
        let capped = wanted.x > MAX_FIELD_TEXELS as f32 || wanted.y > MAX_FIELD_TEXELS as f32;
        (
            FieldLayout {
                bounds,
                rect,
                texels,
                blob_radius,
            },
            capped,
        )
    }

    /// Texels per local px, on each axis.
    fn scale(self) -> Vector2 {
        Vector2::new(
            self.texels.x as f32 / self.rect.size.x,
            self.texels.y as f32 / self.rect.size.y,
        )
    }

    /// Local px to texels.
    fn to_texels(self) -> Transform2D {
        let scale = self.scale();
        Transform2D::from_cols(
            Vector2::new(scale.x, 0.0),
            Vector2::new(0.0, scale.y),
            -self.rect.position * scale,
        )
    }

    /// The tank's part of the texture (texels).
    fn tank_texels(self) -> Rect2 {
        let scale = self.scale();
        Rect2::new(
            (self.bounds.position - self.rect.position) * scale,
            self.bounds.size * scale,
        )
    }
}

/// The two materials, made once per node and shared by the layers it builds.
#[derive(Clone)]
pub struct SurfaceMaterials {
    splat: Gd<ShaderMaterial>,
    threshold: Gd<ShaderMaterial>,
}

impl Default for SurfaceMaterials {
    fn default() -> Self {
        let mut splat = shader_material(SPLAT_SHADER);
        // The integral of the blob's weight (1 - r^2)^2 over its disc is pi R^2 / 3, and the
        // interior holds one particle per spacing^2: dividing by their product makes the field
        // about 1 inside the water whatever the spacing.
        let interior = std::f32::consts::PI * BLOB_RADIUS_SPACINGS * BLOB_RADIUS_SPACINGS / 3.0;
        splat.set_shader_parameter("weight_scale", &(1.0 / interior).to_variant());
        SurfaceMaterials {
            splat,
            threshold: shader_material(THRESHOLD_SHADER),
        }
    }
}

/// The SURFACE drawing of a running simulation: the field's viewport with the blobs in it, and
/// the thresholding rectangle on the node's canvas item. Every RID here is freed on drop.
pub struct SurfaceLayer {
    viewport: Rid,
    canvas: Rid,
    splat: Rid,
    item: Rid,
    pub layout: FieldLayout,
    /// Whether the field's viewport renders (not while the node is hidden).
    active: bool,
}

impl SurfaceLayer {
    /// Draws `multimesh` as a surface on a new child of `parent`; `parent_viewport` (the node's
    /// viewport) is told it depends on the field, so Godot renders the field first each frame.
    pub fn new(
        parent: Rid,
        parent_viewport: Rid,
        multimesh: &Gd<MultiMesh>,
        materials: &SurfaceMaterials,
        layout: FieldLayout,
    ) -> Self {
        let mut rs = RenderingServer::singleton();
        let viewport = rs.viewport_create();
        rs.viewport_set_size(viewport, layout.texels.x, layout.texels.y);
        // Float texels: the sums go past 1 and their fractions need more than 8 bits.
        rs.viewport_set_use_hdr_2d(viewport, true);
        rs.viewport_set_transparent_background(viewport, true);
        rs.viewport_set_disable_3d(viewport, true);
        rs.viewport_set_parent_viewport(viewport, parent_viewport);
        rs.viewport_set_update_mode(viewport, ViewportUpdateMode::ALWAYS);
        rs.viewport_set_active(viewport, true);
        let canvas = rs.canvas_create();
        rs.viewport_attach_canvas(viewport, canvas);
        rs.viewport_set_canvas_transform(viewport, canvas, layout.to_texels());

        let splat = rs.canvas_item_create();
        rs.canvas_item_set_parent(splat, canvas);
        let mut splat_material = materials.splat.clone();
        splat_material.set_shader_parameter("radius", &layout.blob_radius.to_variant());
        rs.canvas_item_set_material(splat, splat_material.get_rid());
        rs.canvas_item_add_multimesh(splat, multimesh.get_rid());

        let item = rs.canvas_item_create();
        rs.canvas_item_set_parent(item, parent);
        rs.canvas_item_set_material(item, materials.threshold.get_rid());
        // Bilinear whatever the project's default filter: the threshold of an interpolated
        // field is a smooth curve, of a nearest-sampled one a staircase.
        rs.canvas_item_set_default_texture_filter(item, CanvasItemTextureFilter::LINEAR);
        let texture = rs.viewport_get_texture(viewport);
        rs.canvas_item_add_texture_rect_region(item, layout.bounds, texture, layout.tank_texels());
        SurfaceLayer {
            viewport,
            canvas,
            splat,
            item,
            layout,
            active: true,
        }
    }

    /// Renders the field each frame, or not (a hidden node's blobs cost nothing).
    pub fn set_active(&mut self, active: bool) {
        if active != self.active {
            RenderingServer::singleton().viewport_set_active(self.viewport, active);
            self.active = active;
        }
    }
}

impl Drop for SurfaceLayer {
    fn drop(&mut self) {
        let mut rs = RenderingServer::singleton();
        for rid in [self.item, self.splat, self.canvas, self.viewport] {
            rs.free_rid(rid);
        }
    }
}

/// One blob per particle, added into the field. The quad's corners are at +-1 around the
/// instance's origin; the drawn particle size (the instance's scale) plays no part beyond 0
/// (a free slot), so the surface depends only on where the particles are.
const SPLAT_SHADER: &str = "shader_type canvas_item;
render_mode blend_add, skip_vertex_transform;

// The blob's reach (local px) and 1 / the field deep inside the water.
uniform float radius = 12.0;
uniform float weight_scale = 0.24;

void vertex() {
    // A free slot of the fluid's budget is an instance of scale 0: no blob.
    float reach = MODEL_MATRIX[0][0] == 0.0 ? 0.0 : radius;
    VERTEX = (MODEL_MATRIX * vec4(0.0, 0.0, 0.0, 1.0)).xy + VERTEX * reach;
}

void fragment() {
    vec2 d = UV * 2.0 - 1.0;
    float r2 = dot(d, d);
    if (r2 >= 1.0) {
        discard;
    }
    float w = (1.0 - r2) * (1.0 - r2) * weight_scale;
    // Additive blending adds rgb * a to the colour and a * a to the alpha: with a = sqrt(w)
    // a texel sums w in alpha and the speed colours weighted by w in rgb.
    float a = sqrt(w);
    COLOR = vec4(COLOR.rgb * a, a);
}
";

/// The field into water: inside where it passes `threshold`, with an edge a screen pixel wide
/// (anti-aliased at any zoom) and a lighter rim where the field is still rising. The colour is
/// the blobs' weighted mean speed colour, times the node's modulate.
const THRESHOLD_SHADER: &str = "shader_type canvas_item;

// The field at the water's edge (1 is deep inside), and the rise above it that the rim spans.
const float threshold = 0.3;
const float rim_width = 0.3;
const float rim_lightness = 0.45;

varying vec4 modulate;

void vertex() {
    modulate = COLOR;
}

void fragment() {
    vec4 field = texture(TEXTURE, UV);
    float edge = max(fwidth(field.a), 1e-4);
    float coverage = clamp((field.a - threshold) / edge + 0.5, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    vec3 colour = field.rgb / max(field.a, 1e-4);
    float rim = 1.0 - smoothstep(threshold, threshold + rim_width, field.a);
    colour = mix(colour, vec3(1.0), rim_lightness * rim);
    COLOR = vec4(colour, coverage) * modulate;
}
";
