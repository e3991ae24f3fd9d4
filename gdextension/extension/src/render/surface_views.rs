//! The 3D node's SURFACE in every viewport that shows its world: a [`ScreenSurface`] per
//! viewport with a camera (the node's own first, then the SubViewports that share its world, as
//! split screen has them), each computed for that viewport's camera and drawn only for it.

use godot::classes::{SubViewport, Texture2Drd, Viewport};
use godot::prelude::*;

use super::surface_3d::{ScreenSurface, SurfaceFrame};
use crate::scene_tree::Discovery;

/// Most viewports one node draws its surface in: each runs the surface's passes again.
pub const MAX_SURFACE_VIEWS: usize = 4;

/// The surfaces of one node, by viewport.
#[derive(Default)]
pub struct SurfaceViews {
    surfaces: Vec<(InstanceId, ScreenSurface)>,
    /// The node's own viewport, as of the last [`Self::viewports`].
    own: Option<InstanceId>,
    /// The tree's SubViewports.
    found: Option<Discovery<SubViewport>>,
}

impl SurfaceViews {
    /// The viewports that show `node`'s world through a camera, its own first, at most
    /// [`MAX_SURFACE_VIEWS`].
    pub fn viewports(&mut self, node: &Gd<Node3D>) -> Vec<Gd<Viewport>> {
        let Some(own) = node.get_viewport() else {
            self.own = None;
            return Vec::new();
        };
        self.own = Some(own.instance_id());
        let world = own.find_world_3d();
        let mut viewports = vec![own.clone()];
        if !node.is_inside_tree() {
            return viewports;
        }
        let tree = node.get_tree();
        if !self.found.as_ref().is_some_and(|d| d.follows(&tree)) {
            self.found = Some(Discovery::new(tree, |_| false));
        }
        let (found, _) = self.found.as_ref().expect("made above").found();
        for sub in found.into_iter().filter(|s| s.is_instance_valid()) {
            let sub = sub.upcast::<Viewport>();
            if sub != own && sub.find_world_3d() == world && sub.get_camera_3d().is_some() {
                viewports.push(sub);
            }
        }
        viewports.truncate(MAX_SURFACE_VIEWS);
        viewports
    }

    /// Draws each viewport's frame (`frames`: the viewport's id and its frame), making the
    /// surfaces of new viewports (internal children of `parent`) and freeing those of viewports
    /// that have none.
    pub fn draw(&mut self, parent: &mut Gd<Node3D>, frames: &[(InstanceId, SurfaceFrame)]) -> Result<(), String> {
        self.surfaces.retain(|(id, _)| frames.iter().any(|(f, _)| f == id));
        for (id, frame) in frames {
            let at = match self.surfaces.iter().position(|(s, _)| s == id) {
                Some(at) => at,
                None => {
                    self.surfaces.push((*id, ScreenSurface::new(parent)?));
                    self.surfaces.len() - 1
                }
            };
            self.surfaces[at].1.draw(frame)?;
        }
        Ok(())
    }

    /// Frees every surface.
    pub fn clear(&mut self) {
        self.surfaces.clear();
    }

    /// Whether no surface is drawn.
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// The surface in the node's own viewport, if it is drawn.
    fn own_surface(&self) -> Option<&ScreenSurface> {
        let own = self.own?;
        self.surfaces.iter().find(|(id, _)| *id == own).map(|(_, s)| s)
    }

    /// The GPU times of the passes of the surface in the node's own viewport (with
    /// `SurfaceFrame::profile`; empty without one).
    pub fn pass_times(&self) -> &[(String, f64)] {
        self.own_surface().map_or(&[], ScreenSurface::pass_times)
    }

    /// The texture of the surface in the node's own viewport, if it is drawn.
    pub fn texture(&self) -> Option<Gd<Texture2Drd>> {
        self.own_surface().map(ScreenSurface::texture)
    }
}
