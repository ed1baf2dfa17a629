//! The wgpu device: a headless one for images and tests, from the environment's backend
//! choice (`WGPU_BACKEND`), software adapters (lavapipe, llvmpipe) included.

use thiserror::Error;

/// Why rendering could not start or finish.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No adapter: no GPU and no software driver (install mesa-vulkan-drivers).
    #[error(
        "no GPU adapter found ({0}); on a machine without a GPU install Mesa's software drivers: `apt-get install mesa-vulkan-drivers libvulkan1` (Vulkan) or `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (OpenGL, chosen with WGPU_BACKEND=gl)"
    )]
    NoAdapter(#[source] wgpu::RequestAdapterError),
    /// The device could not be created.
    #[error("cannot create the GPU device: {0}")]
    Device(#[source] wgpu::RequestDeviceError),
    /// The device refused a request (validation or out of memory).
    #[error("{what}: {source}")]
    Refused {
        /// What was asked for.
        what: String,
        /// The device's error.
        source: wgpu::Error,
    },
    /// Waiting for the GPU failed.
    #[error("waiting for the GPU failed: {0}")]
    Poll(#[source] wgpu::PollError),
    /// Mapping a buffer for read-back failed.
    #[error("GPU read-back failed: {0}")]
    Map(#[source] wgpu::BufferAsyncError),
    /// A mapped buffer's bytes could not be viewed.
    #[error("GPU read-back failed: {0}")]
    MapRange(#[source] wgpu::MapRangeError),
    /// Nothing was rendered yet to read back.
    #[error("GPU read-back failed: nothing rendered yet")]
    NothingRendered,
    /// The model does not fit the renderer (counts past its limits, missing vertices).
    #[error("{0}")]
    Model(String),
}

/// An adapter, its device and queue.
pub struct Gpu {
    /// The wgpu instance.
    pub instance: wgpu::Instance,
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device without a window: the backends `WGPU_BACKEND` names, or else Vulkan (Metal,
    /// DX12) first and OpenGL only where those find no adapter. GL is left alone when it is
    /// not needed: its EGL state is torn down badly when several threads used it (libglvnd;
    /// gfx-rs/wgpu#4285).
    pub fn headless() -> Result<Self, RenderError> {
        let request = |backends: Option<wgpu::Backends>| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            if let Some(b) = backends {
                desc.backends = b;
            }
            let instance = wgpu::Instance::new(desc);
            let adapter =
                pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::HighPerformance,
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    ..Default::default()
                }));
            adapter.map(|a| (instance, a))
        };
        let found = if wgpu::Backends::from_env().is_some() {
            request(None)
        } else {
            request(Some(wgpu::Backends::PRIMARY)).or_else(|_| request(None))
        };
        let (instance, adapter) = found.map_err(RenderError::NoAdapter)?;
        Self::with_adapter(instance, adapter)
    }

    /// A device on a chosen adapter.
    pub fn with_adapter(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
    ) -> Result<Self, RenderError> {
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sinew"),
            // Line polygon mode for the viewer's wireframe, BC texture sampling and timestamp
            // queries (the viewer's GPU time), where the adapter has them.
            required_features: adapter.features()
                & (wgpu::Features::POLYGON_MODE_LINE
                    | wgpu::Features::TEXTURE_COMPRESSION_BC
                    | wgpu::Features::TIMESTAMP_QUERY),
            // Exactly what the adapter has: GL adapters (llvmpipe through EGL) sit below
            // wgpu's downlevel defaults in places, and any request above them fails.
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(RenderError::Device)?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// "name (backend, type)" of the adapter.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }

    /// True when vertex shaders may read storage buffers (else palettes go in uniforms).
    pub fn vertex_storage(&self) -> bool {
        self.adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VERTEX_STORAGE)
            && self.device.limits().max_storage_buffers_per_shader_stage > 0
    }

    /// True when a texture may be viewed in a format other than its own (sRGB as UNORM);
    /// GL adapters lack it.
    pub fn view_formats(&self) -> bool {
        self.adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VIEW_FORMATS)
    }

    /// The largest MSAA sample count up to `want` that the adapter renders to in every format
    /// of `formats` (1 when none).
    pub fn sample_count(&self, want: u32, formats: &[wgpu::TextureFormat]) -> u32 {
        [16, 8, 4, 2]
            .into_iter()
            .filter(|n| *n <= want)
            .find(|n| {
                formats.iter().all(|f| {
                    self.adapter
                        .get_texture_format_features(*f)
                        .flags
                        .sample_count_supported(*n)
                })
            })
            .unwrap_or(1)
    }

    /// Runs `make` inside validation and out-of-memory error scopes: a request the device
    /// refuses comes back as an error instead of wgpu's panic.
    pub fn guarded<T>(&self, what: &str, make: impl FnOnce() -> T) -> Result<T, RenderError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let invalid = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = make();
        let e1 = pollster::block_on(invalid.pop());
        let e2 = pollster::block_on(oom.pop());
        match e1.or(e2) {
            None => Ok(value),
            Some(source) => Err(RenderError::Refused {
                what: what.to_string(),
                source,
            }),
        }
    }

    /// Waits for the queue's work to finish.
    pub fn wait(&self) -> Result<(), RenderError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(RenderError::Poll)
    }

    /// Copies a buffer's bytes back to the CPU (the buffer must have MAP_READ usage).
    pub fn read_buffer(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, RenderError> {
        let (tx, rx) = std::sync::mpsc::channel();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        // The callback has run once the wait is over; a dropped sender means it never will.
        rx.recv()
            .unwrap_or(Err(wgpu::BufferAsyncError))
            .map_err(RenderError::Map)?;
        let data = buffer
            .get_mapped_range(..)
            .map_err(RenderError::MapRange)?
            .to_vec();
        buffer.unmap();
        Ok(data)
    }
}
