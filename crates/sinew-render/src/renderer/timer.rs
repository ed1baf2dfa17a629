//! GPU time of the 3D view's render pass, where the adapter has timestamp queries: two
//! timestamps around the pass, resolved and read back.

use crate::gpu::Gpu;

/// The queries and buffers of one pass's timing.
pub(crate) struct PassTimer {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    /// Nanoseconds per timestamp tick.
    period: f32,
}

impl PassTimer {
    /// A timer on `gpu`, or `None` where the device has no timestamp queries.
    pub fn new(gpu: &Gpu) -> Option<Self> {
        if !gpu
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return None;
        }
        let buffer = |usage| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass timestamps"),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(Self {
            queries: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: buffer(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            readback: buffer(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
            period: gpu.queue.get_timestamp_period(),
        })
    }

    /// The timestamp writes for the pass: at its start and its end.
    pub fn writes(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    /// Resolves the two timestamps into the read-back buffer (after the pass).
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.queries, 0..2, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, 16);
    }

    /// Milliseconds between the two timestamps of the last submitted pass (waits for it).
    pub fn read_ms(&self, gpu: &Gpu) -> Option<f32> {
        let bytes = gpu.read_buffer(&self.readback).ok()?;
        let t: [u64; 2] = bytemuck::pod_read_unaligned(bytes.get(..16)?);
        (t[1] >= t[0]).then(|| (t[1] - t[0]) as f32 * self.period / 1e6)
    }
}
