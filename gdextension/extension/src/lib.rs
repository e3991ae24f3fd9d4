use godot::prelude::*;
struct SphFluid;
#[gdextension]
unsafe impl ExtensionLibrary for SphFluid {}
