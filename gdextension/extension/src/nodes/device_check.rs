use godot::prelude::*;

use crate::gpu::device::{ComputeList, ComputePipeline, LocalDevice, StorageBuffer};
use crate::gpu::source::{ExpandedSource, ShaderError, SHADER_FILES};
use crate::sim::gpu::layout::groups_for;

/// Checks that this machine can run the plugin's compute shaders, and reports shader compile
/// errors with their file and line. Works on a local RenderingDevice of its own, so it can be
/// used anywhere (a settings screen, a test) without touching the game's rendering.
#[derive(GodotClass)]
#[class(init, base = RefCounted)]
pub struct FluidDeviceCheck {
    last_error: VarDictionary,
    base: Base<RefCounted>,
}

#[godot_api]
impl FluidDeviceCheck {
    /// Runs `shaders/smoke_test.glsl` over `values` on a local device and returns what the GPU
    /// computed (each value times 2 plus its index), or an empty array on failure (see
    /// `get_last_error()`).
    #[func]
    fn run_smoke_test(&mut self, values: PackedFloat32Array) -> PackedFloat32Array {
        let result = ExpandedSource::embedded("smoke_test.glsl", &[])
            .map_err(|e| self.fail_shader(e))
            .and_then(|src| smoke_test(&src, values.as_slice()).map_err(|e| self.fail(e)));
        match result {
            Ok(out) => {
                self.last_error = VarDictionary::new();
                PackedFloat32Array::from(out.as_slice())
            }
            Err(()) => PackedFloat32Array::new(),
        }
    }

    /// Compiles a GLSL compute source given as text (its `#include`s resolve against the
    /// plugin's shaders). Returns true on success; on failure, reports the error once with
    /// `push_error` and keeps it for `get_last_error()`.
    #[func]
    fn compile_source(&mut self, file_name: GString, source: GString) -> bool {
        let file_name = file_name.to_string();
        ExpandedSource::from_text(&file_name, &source.to_string(), &[])
            .and_then(|src| compile_on_local_device(&src))
            .map(|()| self.last_error = VarDictionary::new())
            .map_err(|e| self.fail_shader(e))
            .is_ok()
    }

    /// Compiles one of the plugin's embedded shaders (a path relative to `shaders/`), with the
    /// given `#define`s (name -> value).
    #[func]
    fn compile_embedded(&mut self, file_name: GString, defines: VarDictionary) -> bool {
        let defines: Vec<(String, String)> = defines
            .iter_shared()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let defines: Vec<(&str, String)> = defines.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        ExpandedSource::embedded(&file_name.to_string(), &defines)
            .and_then(|src| compile_on_local_device(&src))
            .map(|()| self.last_error = VarDictionary::new())
            .map_err(|e| self.fail_shader(e))
            .is_ok()
    }

    /// The last failure: `{file, line, message}` for shader errors, `{message}` otherwise;
    /// empty after a success.
    #[func]
    fn get_last_error(&self) -> VarDictionary {
        self.last_error.clone()
    }

    /// The plugin's version (for example `"0.1.0"`): the `version` of
    /// `gdextension/extension/Cargo.toml`, the one place it is set, built into the library. The
    /// release package `sph_fluid-<version>.zip` and `CHANGELOG.md` use the same number.
    #[func]
    fn get_version() -> GString {
        GString::from(env!("CARGO_PKG_VERSION"))
    }

    /// Every shader file embedded in the library, relative to `shaders/`.
    #[func]
    fn embedded_shaders() -> PackedStringArray {
        SHADER_FILES.iter().map(|(name, _)| GString::from(*name)).collect()
    }

    fn fail_shader(&mut self, e: ShaderError) {
        godot_error!("shader error: {e}");
        self.last_error = vdict! { "file" => e.file.clone(), "line" => e.line, "message" => e.message.clone() };
    }

    fn fail(&mut self, message: String) {
        godot_error!("{message}");
        self.last_error = vdict! { "message" => message };
    }
}

fn compile_on_local_device(src: &ExpandedSource) -> Result<(), ShaderError> {
    let device = LocalDevice::new().map_err(|message| ShaderError {
        file: src.name.clone(),
        line: 0,
        message,
    })?;
    ComputePipeline::new(&device.rd(), src).map(drop)
}

fn smoke_test(src: &ExpandedSource, values: &[f32]) -> Result<Vec<f32>, String> {
    let device = LocalDevice::new()?;
    let mut rd = device.rd();
    let pipeline = ComputePipeline::new(&rd, src).map_err(|e| e.to_string())?;
    let buffer = StorageBuffer::with_data(&rd, bytemuck::cast_slice(values))?;
    let set = pipeline.uniform_set(&[(0, buffer.rid())])?;
    let count = values.len() as u32;
    let mut list = ComputeList::begin(&rd);
    list.dispatch(
        &pipeline,
        &set,
        groups_for(count),
        Some(bytemuck::cast_slice(&[count, 0, 0, 0])),
    );
    list.end();
    rd.submit();
    rd.sync();
    let bytes = buffer.read();
    // A copy: the readback's bytes need not be aligned for f32.
    Ok(bytemuck::pod_collect_to_vec(&bytes.as_slice()[..values.len() * 4]))
}
