//! The editor's handles and previews for the fluid nodes: the plugin ([`plugin`]), the 3D
//! gizmos ([`gizmo_3d`]), the 2D canvas overlay ([`canvas_2d`]), over the handle maths both
//! share ([`handles`]) and the boxes they drag with undo ([`boxes`]). Above `nodes`: it reads the
//! nodes through their properties, as the inspector does.

mod boxes;
mod canvas_2d;
mod gizmo_3d;
pub mod handles;
mod plugin;
