//! RenderingDevice plumbing with ownership: every RID made here is freed by its owner's `Drop`,
//! in dependency order (uniform sets, then pipelines and shaders, then buffers).

use godot::classes::rendering_device::{ShaderStage, UniformType};
use godot::classes::{RdShaderSource, RdUniform, RenderingDevice, RenderingServer};
use godot::prelude::*;

use super::source::{ExpandedSource, ShaderError};

/// A device of one's own, for tests and offline work; freed when dropped, after whatever owns
/// resources on it (declare it last in a struct, so it drops last).
pub struct LocalDevice {
    rd: Gd<RenderingDevice>,
}

impl LocalDevice {
    /// Makes a local device, or says why none exists (`--headless`, Compatibility renderer).
    pub fn new() -> Result<Self, String> {
        RenderingServer::singleton()
            .create_local_rendering_device()
            .map(|rd| LocalDevice { rd })
            .ok_or_else(|| "no RenderingDevice: Godot runs headless or with the Compatibility renderer".into())
    }

    /// The device.
    pub fn rd(&self) -> Gd<RenderingDevice> {
        self.rd.clone()
    }
}

impl Drop for LocalDevice {
    fn drop(&mut self) {
        self.rd.clone().free();
    }
}

/// A storage buffer.
pub struct StorageBuffer {
    rd: Gd<RenderingDevice>,
    rid: Rid,
    size: u32,
}

impl StorageBuffer {
    /// A buffer holding `data` (at least 16 bytes are allocated: empty buffers are not allowed).
    pub fn with_data(rd: &Gd<RenderingDevice>, data: &[u8]) -> Result<Self, String> {
        let size = data.len().max(16);
        let size = u32::try_from(size).map_err(|_| format!("buffer of {size} bytes is too large"))?;
        let mut bytes = data.to_vec();
        bytes.resize(size as usize, 0);
        let rid = rd
            .clone()
            .storage_buffer_create_ex(size)
            .data(&PackedByteArray::from(bytes))
            .done();
        if !rid.is_valid() {
            return Err(format!(
                "the device could not allocate a storage buffer of {size} bytes"
            ));
        }
        Ok(StorageBuffer {
            rd: rd.clone(),
            rid,
            size,
        })
    }

    /// A zeroed buffer of `size` bytes.
    pub fn zeroed(rd: &Gd<RenderingDevice>, size: usize) -> Result<Self, String> {
        Self::with_data(rd, &vec![0u8; size])
    }

    /// The buffer's RID.
    pub fn rid(&self) -> Rid {
        self.rid
    }

    /// The buffer's size (bytes).
    pub fn size(&self) -> u32 {
        self.size
    }

    /// Overwrites the start of the buffer (a CPU to GPU copy).
    pub fn write(&self, data: &[u8]) {
        self.write_at(0, data);
    }

    /// Overwrites bytes from `offset` on (a CPU to GPU copy); what does not fit is dropped.
    pub fn write_at(&self, offset: u32, data: &[u8]) {
        let len = (data.len() as u32).min(self.size.saturating_sub(offset));
        self.rd
            .clone()
            .buffer_update(self.rid, offset, len, &PackedByteArray::from(&data[..len as usize]));
    }

    /// Reads the whole buffer back (stalls until the GPU is done: on request only).
    pub fn read(&self) -> PackedByteArray {
        self.rd.clone().buffer_get_data(self.rid)
    }
}

impl Drop for StorageBuffer {
    fn drop(&mut self) {
        self.rd.free_rid(self.rid);
    }
}

/// A compiled compute shader and its pipeline.
pub struct ComputePipeline {
    rd: Gd<RenderingDevice>,
    shader: Rid,
    pipeline: Rid,
    /// Name of the source, for messages.
    pub name: String,
}

impl ComputePipeline {
    /// Compiles `source` on `rd`; a compile error names the file and line of the shader source.
    pub fn new(rd: &Gd<RenderingDevice>, source: &ExpandedSource) -> Result<Self, ShaderError> {
        let mut rd = rd.clone();
        let mut src = RdShaderSource::new_gd();
        src.set_stage_source(ShaderStage::COMPUTE, &source.text);
        let spirv = rd.shader_compile_spirv_from_source(&src).ok_or_else(|| ShaderError {
            file: source.name.clone(),
            line: 0,
            message: "the device returned no SPIR-V".into(),
        })?;
        let error = spirv.get_stage_compile_error(ShaderStage::COMPUTE).to_string();
        if !error.trim().is_empty() {
            return Err(source.locate_error(&error));
        }
        let shader = rd.shader_create_from_spirv(&spirv);
        if !shader.is_valid() {
            return Err(ShaderError {
                file: source.name.clone(),
                line: 0,
                message: "the device rejected the compiled shader".into(),
            });
        }
        let pipeline = rd.compute_pipeline_create(shader);
        if !pipeline.is_valid() {
            rd.free_rid(shader);
            return Err(ShaderError {
                file: source.name.clone(),
                line: 0,
                message: "the device could not create a compute pipeline".into(),
            });
        }
        Ok(ComputePipeline {
            rd,
            shader,
            pipeline,
            name: source.name.clone(),
        })
    }

    /// Binds `buffers` (binding, buffer RID) as set 0 of this pipeline's shader.
    pub fn uniform_set(&self, buffers: &[(u32, Rid)]) -> Result<UniformSet, String> {
        let typed: Vec<_> = buffers
            .iter()
            .map(|&(binding, rid)| (binding, UniformType::STORAGE_BUFFER, rid))
            .collect();
        self.uniform_set_of(&typed)
    }

    /// Binds `uniforms` (binding, type, RID) as set 0 of this pipeline's shader.
    pub fn uniform_set_of(&self, uniforms: &[(u32, UniformType, Rid)]) -> Result<UniformSet, String> {
        let uniforms: Array<Gd<RdUniform>> = uniforms
            .iter()
            .map(|&(binding, kind, rid)| {
                let mut u = RdUniform::new_gd();
                u.set_uniform_type(kind);
                u.set_binding(binding as i32);
                u.add_id(rid);
                u
            })
            .collect();
        let rid = self.rd.clone().uniform_set_create(&uniforms, self.shader, 0);
        if !rid.is_valid() {
            return Err(format!("could not bind the buffers of shader {}", self.name));
        }
        Ok(UniformSet {
            rd: self.rd.clone(),
            rid,
        })
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // Freeing the shader also frees what depends on it; free the pipeline first, explicitly.
        if self.rd.compute_pipeline_is_valid(self.pipeline) {
            self.rd.free_rid(self.pipeline);
        }
        self.rd.free_rid(self.shader);
    }
}

/// A uniform set (the buffers one pass sees).
pub struct UniformSet {
    rd: Gd<RenderingDevice>,
    rid: Rid,
}

impl Drop for UniformSet {
    fn drop(&mut self) {
        // A set dies with any buffer or shader it used; only free one that is still alive.
        if self.rd.uniform_set_is_valid(self.rid) {
            self.rd.free_rid(self.rid);
        }
    }
}

/// Records dispatches, each in a compute list of its own, so Godot's render graph orders them by
/// the buffers they touch and every pass sees the previous pass's writes. (Godot 4.6's
/// `compute_list_add_barrier` restores the previous pass's push constants onto the next
/// pipeline, which fails for a pass without them.)
pub struct ComputeList {
    rd: Gd<RenderingDevice>,
    list: i64,
    dispatches: u32,
    /// While set, a GPU timestamp after each dispatch, named this prefix, the dispatch's
    /// number and its shader.
    profile: Option<String>,
}

impl ComputeList {
    /// Begins a compute list on `rd`.
    pub fn begin(rd: &Gd<RenderingDevice>) -> Self {
        let mut rd = rd.clone();
        let list = rd.compute_list_begin();
        ComputeList {
            rd,
            list,
            dispatches: 0,
            profile: None,
        }
    }

    /// Timestamps the dispatches from now on (`Some(prefix)`), or no longer (`None`).
    pub fn set_profile(&mut self, prefix: Option<String>) {
        self.profile = prefix;
    }

    /// Dispatches recorded so far.
    pub fn dispatches(&self) -> u32 {
        self.dispatches
    }

    /// Dispatches `pipeline` with `set` over `groups` workgroups, with optional push constants.
    pub fn dispatch(&mut self, pipeline: &ComputePipeline, set: &UniformSet, groups: u32, push: Option<&[u8]>) {
        if groups == 0 {
            return;
        }
        self.rd.compute_list_bind_compute_pipeline(self.list, pipeline.pipeline);
        self.rd.compute_list_bind_uniform_set(self.list, set.rid, 0);
        if let Some(bytes) = push {
            self.rd
                .compute_list_set_push_constant(self.list, &PackedByteArray::from(bytes), bytes.len() as u32);
        }
        self.rd.compute_list_dispatch(self.list, groups, 1, 1);
        self.dispatches += 1;
        self.rd.compute_list_end();
        if let Some(prefix) = &self.profile {
            let name = format!("{prefix}{:02} {}", self.dispatches, pipeline.name);
            self.rd.capture_timestamp(&name);
        }
        self.list = self.rd.compute_list_begin();
    }

    /// Ends the list.
    pub fn end(mut self) {
        self.rd.compute_list_end();
    }
}
