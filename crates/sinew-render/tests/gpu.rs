//! GPU tests on whatever adapter is there (Mesa's lavapipe/llvmpipe in CI): rendered
//! silhouettes against the CPU-skinned mesh projected with the same
//! camera, facing (culling and winding), animation, and mirroring.

use glam::Vec3;
use sinew::{Character, Model};
use sinew_offline::demo;
use sinew_render::compute::ComputeSkinner;
use sinew_render::{Camera, RenderOptions, Renderer, Textures, bounds_over_clip, facing};

use sinew_reference::harness;
#[path = "support/pictures.rs"]
mod pictures;

use pictures::{cpu_mask, shoot};

use harness::{Outcome, Skip};

fn main() {
    harness::run(&[
        (
            "silhouettes_match_the_cpu_projection_and_faces_point_at_the_eye",
            silhouettes_match_the_cpu_projection_and_faces_point_at_the_eye,
        ),
        (
            "walk_frames_differ_and_the_right_hand_waves_on_the_right",
            walk_frames_differ_and_the_right_hand_waves_on_the_right,
        ),
        (
            "uniform_palette_fallback_draws_the_same_picture",
            uniform_palette_fallback_draws_the_same_picture,
        ),
        (
            "bc_textures_upload_compressed_and_look_like_the_decoded_ones",
            bc_textures_upload_compressed_and_look_like_the_decoded_ones,
        ),
        (
            "mipmaps_keep_a_fine_texture_from_shimmering",
            mipmaps_keep_a_fine_texture_from_shimmering,
        ),
        (
            "empty_meshes_and_oversized_textures_are_warnings",
            empty_meshes_and_oversized_textures_are_warnings,
        ),
        (
            "the_pass_is_timed_where_timestamps_exist",
            the_pass_is_timed_where_timestamps_exist,
        ),
        (
            "vertex_colours_multiply_the_material",
            vertex_colours_multiply_the_material,
        ),
    ])
}

/// A renderer on the adapter `WGPU_BACKEND` picks, or a skip naming why there is none.
fn renderer() -> Result<Renderer, Skip> {
    Renderer::headless().map_err(|e| Skip(e.to_string()))
}

/// The demo, and the shared models that are present; the skip names those that are not.
fn models() -> (Vec<(String, Model)>, Option<Skip>) {
    let mut v = vec![("demo".to_string(), demo::build())];
    let mut missing = Vec::new();
    for rel in [
        "soldier/soldier.m3d",
        "gltf/CesiumMan/CesiumMan.glb",
        "gltf/RiggedFigure/RiggedFigure.glb",
    ] {
        match harness::shared_file(rel) {
            Ok(p) => v.push((
                rel.to_string(),
                if rel.ends_with(".m3d") {
                    sinew_formats::read_m3d_file(&p).unwrap()
                } else {
                    sinew_formats::read_gltf_file(&p).unwrap()
                },
            )),
            Err(Skip(why)) => missing.push(why),
        }
    }
    let skip = (!missing.is_empty())
        .then(|| Skip(format!("the demo was checked; {}", missing.join("; "))));
    (v, skip)
}

/// `Ok` when every model was there, else the skip that says which were not.
fn done(skip: Option<Skip>) -> Outcome {
    skip.map_or(Ok(()), Err)
}

fn silhouettes_match_the_cpu_projection_and_faces_point_at_the_eye() -> Outcome {
    let mut r = renderer()?;
    let (w, h) = (512u32, 512u32);
    let (models, skip) = models();
    for (name, m) in models {
        let clips: Vec<Option<usize>> = if m.clips.is_empty() {
            vec![None]
        } else {
            (0..m.clips.len().min(2)).map(Some).collect()
        };
        for clip in clips {
            let bounds = bounds_over_clip(&m, clip);
            let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
            let view_proj = camera.view_proj(1.0);
            let (t0, t1) = clip.map_or((0.0, 0.0), |c| m.clips[c].time_range());
            for k in [0.2f32, 0.6] {
                let t = t0 + (t1 - t0) * k;
                let frame_rig = sinew::Rig::build(&m).unwrap();
                let mut frame = Character::new(&frame_rig);
                frame.evaluate(&frame_rig, clip, t, false).unwrap();
                let shot = shoot(&mut r, &m, &frame, &camera, w, h, false);
                let cpu = cpu_mask(&m, &frame, view_proj, w, h);
                let inter = shot
                    .covered
                    .iter()
                    .zip(&cpu)
                    .filter(|(a, b)| **a && **b)
                    .count();
                let union = shot
                    .covered
                    .iter()
                    .zip(&cpu)
                    .filter(|(a, b)| **a || **b)
                    .count();
                let iou = inter as f64 / union.max(1) as f64;
                assert!(
                    union > 500,
                    "{name}: the character covers only {union} pixels"
                );
                assert!(iou >= 0.97, "{name} clip {clip:?} t={t}: IoU {iou:.4}");
                let facing_ok = shot.green as f64 / (shot.green + shot.red).max(1) as f64;
                assert!(
                    facing_ok > 0.9,
                    "{name} t={t}: only {:.1}% of the visible surface faces the eye",
                    100.0 * facing_ok
                );
            }
        }
        // The check would catch a wrong winding or culling: flipped, it fails.
        let bounds = bounds_over_clip(&m, None);
        let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
        let frame_rig = sinew::Rig::build(&m).unwrap();
        let mut frame = Character::new(&frame_rig);
        frame.evaluate(&frame_rig, None, 0.0, false).unwrap();
        let wrong = shoot(&mut r, &m, &frame, &camera, w, h, true);
        let ok = wrong.green as f64 / (wrong.green + wrong.red).max(1) as f64;
        assert!(
            ok < 0.5,
            "{name}: the facing check did not notice the wrong winding ({ok:.2})"
        );
    }
    done(skip)
}

fn walk_frames_differ_and_the_right_hand_waves_on_the_right() -> Outcome {
    let mut r = renderer()?;
    let m = demo::build();
    let (w, h) = (200u32, 200u32);
    let bounds = bounds_over_clip(&m, Some(0));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, Some(0), 0.1, false).unwrap();
    let a = shoot(&mut r, &m, &frame, &camera, w, h, false);
    frame.evaluate(&frame_rig, Some(0), 0.45, false).unwrap();
    let b = shoot(&mut r, &m, &frame, &camera, w, h, false);
    let differ = a
        .covered
        .iter()
        .zip(&b.covered)
        .filter(|(x, y)| x != y)
        .count();
    assert!(
        differ > (w * h) as usize / 100,
        "walk frames differ in only {differ} pixels"
    );

    // Waving, the character's right hand (bone hand_r) is raised. Seen from the front, a
    // character's right is on the viewer's left: the hand must be drawn there.
    let wave = m.find_clip("wave").unwrap();
    let bounds = bounds_over_clip(&m, Some(wave));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    frame.evaluate(&frame_rig, Some(wave), 0.9, false).unwrap();
    let shot = shoot(&mut r, &m, &frame, &camera, w, h, false);
    let hand = m.skeleton.find("hand_r").unwrap();
    let head = m.skeleton.find("head").unwrap();
    let vp = camera.view_proj(1.0);
    let project = |b: usize| {
        let c = vp * frame.to_root[b].w_axis;
        let n = c.truncate() / c.w;
        ((n.x * 0.5 + 0.5) * w as f32, (0.5 - n.y * 0.5) * h as f32)
    };
    let (hx, hy) = project(hand);
    let (headx, _) = project(head);
    assert!(
        hx < headx,
        "the right hand ({hx}) should be left of the head ({headx}) in the picture"
    );
    let near = (hy as i32 - 4..hy as i32 + 4)
        .flat_map(|y| (hx as i32 - 4..hx as i32 + 4).map(move |x| (x, y)))
        .filter(|(x, y)| *x >= 0 && *y >= 0 && (*x as u32) < w && (*y as u32) < h)
        .any(|(x, y)| shot.covered[(y as u32 * w + x as u32) as usize]);
    assert!(near, "nothing drawn at the raised right hand");
    Ok(())
}

fn uniform_palette_fallback_draws_the_same_picture() -> Outcome {
    let mut storage = renderer()?;
    // Compared with itself the test would prove nothing: it needs both paths.
    if !storage.uses_storage_palette() {
        return Err(Skip(format!(
            "{} has no storage buffers in vertex shaders: only the uniform palette path exists there",
            storage.gpu.describe()
        )));
    }
    let mut uniform =
        Renderer::with_uniform_palette(sinew_render::Gpu::headless().unwrap()).unwrap();
    assert!(!uniform.uses_storage_palette());
    let m = demo::build();
    let bounds = bounds_over_clip(&m, Some(1));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, Some(1), 0.8, false).unwrap();
    let opts = RenderOptions {
        width: 160,
        height: 160,
        ..Default::default()
    };
    let a = storage
        .render(
            &storage.upload(&m, &Textures::new()).unwrap(),
            &m,
            &frame,
            &camera,
            bounds,
            &opts,
        )
        .unwrap();
    let b = uniform
        .render(
            &uniform.upload(&m, &Textures::new()).unwrap(),
            &m,
            &frame,
            &camera,
            bounds,
            &opts,
        )
        .unwrap();
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(x, y)| x.0.iter().zip(y.0).any(|(p, q)| p.abs_diff(q) > 2))
        .count();
    assert!(
        differ < 20,
        "{differ} pixels differ between the storage and uniform palettes"
    );
    Ok(())
}

fn bc_textures_upload_compressed_and_look_like_the_decoded_ones() -> Outcome {
    let mut r = renderer()?;
    // An 8x8 BC1 texture: a checker of red and white 4x4 blocks (endpoint colours, index
    // 0), so that every mip level is exactly a BC1 block too.
    let (red, white) = (0xF800u16, 0xFFFFu16);
    let block = |c0: u16, c1: u16, indices: u32| {
        let mut b = c0.to_le_bytes().to_vec();
        b.extend_from_slice(&c1.to_le_bytes());
        b.extend_from_slice(&indices.to_le_bytes());
        b
    };
    let mut blocks = Vec::new();
    for c in [red, white, white, red] {
        blocks.extend(block(c, c, 0));
    }
    let mut rgba = vec![0u8; 8 * 8 * 4];
    for y in 0..8 {
        for x in 0..8 {
            let c = if (x / 4 + y / 4) % 2 == 0 {
                [255, 0, 0]
            } else {
                [255, 255, 255]
            };
            rgba[(y * 8 + x) * 4..][..4].copy_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    // Index bits (2 a texel, texel 0 lowest) picking c0 = red or c1 = white by quadrant.
    let pick = |side: u32| {
        let mut bits = 0u32;
        for y in 0..side.min(4) {
            for x in 0..side.min(4) {
                let q = side / 2;
                if (x / q.max(1) + y / q.max(1)) % 2 == 1 {
                    bits |= 1 << (2 * (y * 4 + x));
                }
            }
        }
        bits
    };
    // 1x1: red and white averaged in linear light (sRGB 255, 188, 188).
    let pink: u16 = (31 << 11) | (46 << 5) | 23;
    let bc_mips = vec![
        block(red, white, pick(4)),
        block(red, white, pick(2)),
        block(pink, pink, 0),
    ];
    let mut m = demo::build();
    m.materials[1].diffuse_map = Some("checker.dds".into());
    let bounds = bounds_over_clip(&m, None);
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    let frame_rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, None, 0.0, false).unwrap();
    let opts = RenderOptions {
        width: 128,
        height: 128,
        ..Default::default()
    };
    let decoded = sinew_render::Image {
        width: 8,
        height: 8,
        rgba: rgba.clone(),
        bc: None,
        bc_mips: Vec::new(),
    };
    // Its mips as a DDS file carries them: one block a level for 4x4, 2x2 and 1x1.
    let compressed = sinew_render::Image {
        width: 8,
        height: 8,
        rgba,
        bc: Some((1, blocks)),
        bc_mips,
    };
    // Without its mips a BC texture goes up decoded, with generated ones.
    let no_mips = sinew_render::Image {
        bc_mips: Vec::new(),
        ..compressed.clone()
    };
    assert_eq!(
        sinew_render::texture::upload_format(&r.gpu.device, &no_mips, true),
        "RGBA8 sRGB"
    );
    let tex = |img: sinew_render::Image| {
        Textures::from([("checker.dds".to_string(), std::sync::Arc::new(img))])
    };
    // Compared with itself the test would prove nothing: it needs the BC path.
    if sinew_render::texture::upload_format(&r.gpu.device, &compressed, true) != "BC1" {
        return Err(Skip(format!(
            "{} cannot sample BC textures: only the decoded upload exists there",
            r.gpu.describe()
        )));
    }
    assert_eq!(
        sinew_render::texture::upload_format(&r.gpu.device, &decoded, true),
        "RGBA8 sRGB"
    );
    let a = r.upload(&m, &tex(decoded)).unwrap();
    let a = r.render(&a, &m, &frame, &camera, bounds, &opts).unwrap();
    let b = r.upload(&m, &tex(compressed)).unwrap();
    let b = r.render(&b, &m, &frame, &camera, bounds, &opts).unwrap();
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(x, y)| x.0.iter().zip(y.0).any(|(p, q)| p.abs_diff(q) > 3))
        .count();
    assert!(
        differ < 20,
        "{differ} pixels differ between the compressed and decoded uploads"
    );
    // The texture is really used: the shirt is no longer its plain blue.
    let plain = r.upload(&m, &Textures::new()).unwrap();
    let c = r
        .render(&plain, &m, &frame, &camera, bounds, &opts)
        .unwrap();
    let changed = a.pixels().zip(c.pixels()).filter(|(x, y)| x != y).count();
    assert!(changed > 200, "the texture changed only {changed} pixels");
    Ok(())
}

/// A model whose only mesh has no vertices draws the ground alone with a warning; a texture
/// wider than the adapter's limit falls back to the material colour with a warning.
fn empty_meshes_and_oversized_textures_are_warnings() -> Outcome {
    let mut r = renderer()?;
    let mut empty = demo::build();
    for mesh in &mut empty.meshes {
        *mesh = sinew::Mesh {
            name: mesh.name.clone(),
            skin: mesh.skin,
            ..Default::default()
        };
    }
    let skinner = ComputeSkinner::new(&r.gpu);
    // No instances is an error; meshes without vertices have no output.
    assert!(skinner.prepare(&r.gpu, &empty, 0).is_err());
    let job = skinner.prepare(&r.gpu, &empty, 1).unwrap();
    assert!(job.output(0).is_none());
    assert!(skinner.read(&r.gpu, &job, 0).is_err());
    let g = r.upload(&empty, &Textures::new()).unwrap();
    assert!(
        g.warnings.iter().any(|w| w.contains("no triangles")),
        "{:?}",
        g.warnings
    );
    let frame_rig = sinew::Rig::build(&empty).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, None, 0.0, false).unwrap();
    let (lo, hi) = (Vec3::splat(-1.0), Vec3::splat(1.0));
    let camera = Camera::framing(lo, hi, 1.0, facing(&empty));
    let opts = RenderOptions {
        width: 64,
        height: 64,
        ..Default::default()
    };
    r.render(&g, &empty, &frame, &camera, (lo, hi), &opts)
        .unwrap();

    let m = demo::build();
    let max = r.gpu.device.limits().max_texture_dimension_2d;
    let wide = sinew_render::Image {
        width: max + 1,
        height: 4,
        rgba: vec![255; (max as usize + 1) * 16],
        bc: None,
        bc_mips: Vec::new(),
    };
    let mut m2 = m.clone();
    m2.materials[1].diffuse_map = Some("wide.png".into());
    let g = r
        .upload(
            &m2,
            &Textures::from([("wide.png".to_string(), std::sync::Arc::new(wide))]),
        )
        .unwrap();
    assert!(
        g.warnings
            .iter()
            .any(|w| w.contains("wide.png") && w.contains("material colour")),
        "{:?}",
        g.warnings
    );
    // Drawn, with the material colour: the same picture as without the texture.
    let frame_rig = sinew::Rig::build(&m2).unwrap();
    let mut frame = Character::new(&frame_rig);
    frame.evaluate(&frame_rig, None, 0.0, false).unwrap();
    let bounds = bounds_over_clip(&m2, None);
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m2));
    let a = r.render(&g, &m2, &frame, &camera, bounds, &opts).unwrap();
    let plain = r.upload(&m, &Textures::new()).unwrap();
    let b = r
        .render(&plain, &m, &frame, &camera, bounds, &opts)
        .unwrap();
    assert_eq!(a, b);
    Ok(())
}

/// A one-texel black-and-white checker on the shirt, drawn small: with generated mipmaps
/// the shirt's pixels are an even grey; with level 0 only they alias into noise.
fn mipmaps_keep_a_fine_texture_from_shimmering() -> Outcome {
    let mut r = renderer()?;
    let n = 256u32;
    let rgba: Vec<u8> = (0..n * n)
        .flat_map(|i| {
            let v = if (i % n + i / n).is_multiple_of(2) {
                0
            } else {
                255
            };
            [v, v, v, 255]
        })
        .collect();
    let image = sinew_render::Image {
        width: n,
        height: n,
        rgba,
        bc: None,
        bc_mips: Vec::new(),
    };
    let mut m = demo::build();
    m.materials[1].diffuse_map = Some("checker.png".into());
    let textures = Textures::from([("checker.png".to_string(), std::sync::Arc::new(image))]);
    let bounds = bounds_over_clip(&m, None);
    // From as far as the bounding sphere needs (farther than the framing's box fit): the
    // shirt's 256 texels across fall on a few dozen pixels.
    let radius = ((bounds.1 - bounds.0) * 0.5).length();
    let far = radius / (sinew_render::DEFAULT_FOV * 0.5).tan() * 0.92;
    let dir = sinew_render::view_direction(
        facing(&m),
        sinew_render::DEFAULT_YAW,
        sinew_render::DEFAULT_PITCH,
    );
    let camera = Camera::fit(
        bounds.0,
        bounds.1,
        1.0,
        dir,
        sinew_render::DEFAULT_FOV,
        Some(far),
    );
    let rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&rig);
    frame.evaluate(&rig, None, 0.0, false).unwrap();
    let opts = RenderOptions {
        width: 96,
        height: 96,
        ground: false,
        ..Default::default()
    };
    let plain = r.upload(&m, &Textures::new()).unwrap();
    let plain = r
        .render(&plain, &m, &frame, &camera, bounds, &opts)
        .unwrap();
    let mut shots = Vec::new();
    for on in [true, false] {
        r.set_mipmaps(on);
        let g = r.upload(&m, &textures).unwrap();
        shots.push(r.render(&g, &m, &frame, &camera, bounds, &opts).unwrap());
    }
    r.set_mipmaps(true);
    // The shirt: pixels the plain render draws in the shirt's blue.
    let shirt: Vec<(u32, u32)> = plain
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[2] as i32 > p.0[0] as i32 + 40 && p.0[2] > 90)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(shirt.len() > 150, "the shirt covers {} pixels", shirt.len());
    // Roughness: mean difference from the right-hand neighbour, over shirt pixels.
    let rough = |img: &image::RgbaImage| {
        let mut sum = 0.0;
        let mut k = 0;
        for &(x, y) in &shirt {
            if shirt.binary_search(&(x + 1, y)).is_ok() || shirt.contains(&(x + 1, y)) {
                let a = img.get_pixel(x, y).0[1] as f32;
                let b = img.get_pixel(x + 1, y).0[1] as f32;
                sum += (a - b).abs();
                k += 1;
            }
        }
        sum / k.max(1) as f32
    };
    let (with, without) = (rough(&shots[0]), rough(&shots[1]));
    assert!(
        with < 0.5 * without && with < 12.0,
        "neighbour differences {with:.1} with mipmaps, {without:.1} without"
    );
    Ok(())
}

/// With timestamp queries (lavapipe has them), the render pass's GPU time is read back as a
/// positive, finite number of milliseconds for every draw; without them, `None` (and the
/// viewer says it cannot measure it). A functional check, not a speed test.
fn the_pass_is_timed_where_timestamps_exist() -> Outcome {
    let mut r = renderer()?;
    let m = demo::build();
    let gpu = r.upload(&m, &Textures::new()).unwrap();
    let rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&rig);
    frame.evaluate(&rig, Some(0), 0.3, false).unwrap();
    let bounds = bounds_over_clip(&m, Some(0));
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    let has = r
        .gpu
        .device
        .features()
        .contains(sinew_render::wgpu::Features::TIMESTAMP_QUERY);
    let mut ms = Vec::new();
    for side in [64u32, 1024] {
        let opts = RenderOptions {
            width: side,
            height: side,
            ..Default::default()
        };
        for _ in 0..3 {
            r.render_offscreen(&gpu, &m, &frame, &camera, bounds, &opts);
            ms.push(r.last_draw_gpu_ms());
        }
    }
    println!("timestamp queries: {has}; passes at 64² and 1024²: {ms:?} ms");
    if has {
        for t in &ms {
            let t = t.expect("a time for every draw");
            assert!(t.is_finite() && t > 0.0 && t < 60_000.0, "{ms:?}");
        }
    } else {
        assert!(ms.iter().all(Option::is_none), "{ms:?}");
    }
    Ok(())
}

/// Vertex colours multiply the material's colour: white ones draw the very picture the mesh
/// draws without colours, black ones leave only the highlights (the figure much darker).
fn vertex_colours_multiply_the_material() -> Outcome {
    let mut r = renderer()?;
    let m = demo::build();
    let bounds = bounds_over_clip(&m, None);
    let camera = Camera::framing(bounds.0, bounds.1, 1.0, facing(&m));
    let rig = sinew::Rig::build(&m).unwrap();
    let mut frame = Character::new(&rig);
    frame.evaluate(&rig, None, 0.0, false).unwrap();
    let opts = RenderOptions {
        width: 128,
        height: 128,
        ..Default::default()
    };
    let tinted = |c: glam::Vec4| {
        let mut t = m.clone();
        for mesh in &mut t.meshes {
            mesh.colors = vec![c; mesh.vertex_count()].into();
        }
        t
    };
    let mut draw = |model: &Model| {
        let gpu = r.upload(model, &Textures::new()).unwrap();
        r.render(&gpu, model, &frame, &camera, bounds, &opts)
            .unwrap()
    };
    let plain = draw(&m);
    let white = draw(&tinted(glam::Vec4::ONE));
    let black = draw(&tinted(glam::Vec4::new(0.0, 0.0, 0.0, 1.0)));
    assert!(
        plain.pixels().eq(white.pixels()),
        "white vertex colours changed the picture"
    );
    let brightness = |p: &image::Rgba<u8>| p.0[..3].iter().map(|&c| c as f64).sum::<f64>();
    let figure: Vec<(f64, f64)> = (plain.pixels().zip(black.pixels()))
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (brightness(a), brightness(b)))
        .collect();
    assert!(figure.len() > 200, "only {} pixels changed", figure.len());
    let (lit, dark) = figure
        .iter()
        .fold((0.0, 0.0), |(s, t), (a, b)| (s + a, t + b));
    assert!(
        dark < 0.6 * lit,
        "black vertex colours left the figure at {:.0} % of its brightness",
        100.0 * dark / lit
    );
    Ok(())
}
