//! Embeds the renderer in your own wgpu program: you make the instance, adapter, device and
//! queue (and own the frame's command encoder and target textures); sinew records its draw
//! into your encoder, and you submit and read back as your program does.
//!
//! Run: `cargo run -p sinew-render --example embed_wgpu`

use sinew::{Character, Rig};
use sinew_render::renderer::{COLOR, DEPTH};
use sinew_render::{
    Camera, Gpu, RenderOptions, Renderer, Textures, bounds_over_clip, facing, wgpu,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Your program's wgpu set-up.
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))?;
    let gpu = Gpu::with_adapter(instance, adapter)?;
    let mut renderer = Renderer::new(gpu)?;

    let model = sinew_offline::demo::build();
    let rig = Rig::build(&model).unwrap();
    let wave = model.find_clip("wave").ok_or("the demo waves")?;
    let uploaded = renderer.upload(&model, &Textures::default())?;
    let bounds = bounds_over_clip(&model, Some(wave));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&model));
    let (w, h) = (256u32, 256u32);
    let options = RenderOptions {
        width: w,
        height: h,
        ground: false,
        ..Default::default()
    };

    // Your own targets, in the renderer's formats and sample count.
    let device = &renderer.gpu.device;
    let samples = renderer.sample_count();
    let size = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 1,
    };
    let texture = |format, samples, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("my target"),
            size,
            mip_level_count: 1,
            sample_count: samples,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let resolved = texture(
        COLOR,
        1,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let resolved_view = resolved.create_view(&Default::default());
    let msaa = (samples > 1).then(|| {
        texture(COLOR, samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
            .create_view(&Default::default())
    });
    let depth = texture(DEPTH, samples, wgpu::TextureUsages::RENDER_ATTACHMENT)
        .create_view(&Default::default());

    // Per frame: pose on the CPU, hand sinew the palettes and the scene, record its pass.
    let mut frame = Character::new(&rig);
    frame.evaluate(&rig, Some(wave), 0.9, false)?;
    renderer.update(&uploaded, &model, &frame);
    renderer.set_scene(&camera, (w, h), bounds.0, bounds.1, false);
    let mut encoder = renderer
        .gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("my frame"),
        });
    let (view, resolve) = match &msaa {
        Some(m) => (m, Some(&resolved_view)),
        None => (&resolved_view, None),
    };
    renderer.encode(&mut encoder, view, resolve, &depth, &uploaded, &options, 0);

    // Your own read-back of the picture: count the pixels the character covers.
    let row = (w * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = renderer.gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("my read-back"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        resolved.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        size,
    );
    renderer.gpu.queue.submit([encoder.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.expect("mapped"));
    renderer
        .gpu
        .device
        .poll(wgpu::PollType::wait_indefinitely())?;
    let bytes = buffer.slice(..).get_mapped_range()?;
    let background = options.background.map(|c| (c * 255.0).round() as i32);
    let mut figure = 0;
    for y in 0..h {
        for x in 0..w {
            let p = &bytes[(y * row + x * 4) as usize..][..3];
            let off = (0..3)
                .map(|c| (i32::from(p[c]) - background[c]).abs())
                .max();
            if off.unwrap_or(0) > 40 {
                figure += 1;
            }
        }
    }
    println!("drew into my own {w}x{h} target: {figure} pixels differ from the background");
    Ok(())
}
