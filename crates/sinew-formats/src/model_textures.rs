//! A model's textures, loaded: each map a material names, from the model's embedded images
//! or from files inside the model's folder (or one more folder), found by the containment
//! rules of [`crate::texture::find`], each distinct image decoded once, all of them within a
//! decoded-memory budget. Problems are notes; the material colour is drawn instead.
//!
//! ```
//! let model = sinew_offline::demo::build();
//! let mut notes = Vec::new();
//! let textures = sinew_formats::load_textures(&model, None, None, &mut notes);
//! assert!(textures.is_empty() && notes.is_empty()); // the demo has colours, no maps
//! ```

use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::path::Path;
use std::sync::Arc;

use sinew::{DecodedImage, Model, Textures};

/// Decoded texture memory one model may use, in bytes (RGBA8 plus BC blocks); images past
/// it are drawn with their material colour, with a warning.
pub const MAX_TEXTURE_BYTES: u64 = 1 << 30;

/// Decoded textures for every map a material names, looked for among the model's images,
/// then beside `model_path` and in `extra`; each problem is one note (once per distinct
/// cause: materials often share a missing file), and that material keeps its colour.
pub fn load_textures(
    model: &Model,
    model_path: Option<&Path>,
    extra: Option<&Path>,
    notes: &mut crate::Notes,
) -> Textures {
    let mut warn = |w: String| {
        if !notes.contains(&w) {
            notes.push(w);
        }
    };
    load_textures_within(model, model_path, extra, MAX_TEXTURE_BYTES, &mut warn)
}

/// [`load_textures`] with a chosen budget and warning sink.
pub fn load_textures_within(
    model: &Model,
    model_path: Option<&Path>,
    extra: Option<&Path>,
    budget: u64,
    warn: &mut dyn FnMut(String),
) -> Textures {
    let mut dirs: Vec<&Path> = Vec::new();
    if let Some(d) = model_path.and_then(Path::parent) {
        dirs.push(if d.as_os_str().is_empty() {
            Path::new(".")
        } else {
            d
        });
    }
    if let Some(d) = extra {
        dirs.push(d);
    }
    let mut out = Textures::new();
    // Decoded images by content: names that reach the same bytes share one decode.
    let mut by_content: HashMap<(u64, usize), Option<Arc<DecodedImage>>> = HashMap::new();
    let mut used = 0u64;
    let names = model
        .materials
        .iter()
        .flat_map(|m| [&m.diffuse_map, &m.normal_map])
        .flatten();
    for name in names {
        if out.contains_key(name) {
            continue;
        }
        let bytes: Option<std::borrow::Cow<[u8]>> =
            match model.images.iter().find(|i| &i.name == name) {
                Some(img) => Some((&img.bytes[..]).into()),
                None => match crate::texture::find(name, &dirs) {
                    Err(e) => {
                        warn(format!("texture {e}; using the material colour"));
                        continue;
                    }
                    Ok(None) => None,
                    Ok(Some(p)) => {
                        match crate::file::read_regular(&p, crate::file::MAX_IMAGE_FILE_BYTES) {
                            Ok(b) => Some(b.into()),
                            Err(e) => {
                                warn(format!(
                                    "texture '{name}' ({}): {e}; using the material colour",
                                    p.display()
                                ));
                                continue;
                            }
                        }
                    }
                },
            };
        let Some(bytes) = bytes else {
            warn(format!(
                "texture '{name}' not found (looked in {}); using the material colour",
                dirs.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            continue;
        };
        let mut h = std::collections::hash_map::DefaultHasher::new();
        bytes.hash(&mut h);
        let key = (h.finish(), bytes.len());
        let image = match by_content.get(&key) {
            Some(done) => done.clone(),
            None => {
                let img = decode_within(name, &bytes, budget, &mut used, warn);
                by_content.insert(key, img.clone());
                img
            }
        };
        if let Some(img) = image {
            out.insert(name.clone(), img);
        }
    }
    out
}

/// Decodes one image if it fits what is left of the budget (checked from its header).
fn decode_within(
    name: &str,
    bytes: &[u8],
    budget: u64,
    used: &mut u64,
    warn: &mut dyn FnMut(String),
) -> Option<Arc<DecodedImage>> {
    let (w, h) = match crate::texture::dimensions(name, bytes) {
        Ok(d) => d,
        Err(e) => {
            warn(format!("texture {e}; using the material colour"));
            return None;
        }
    };
    // RGBA8, plus at most as much again for BC blocks kept beside it.
    let cost = 4 * w as u64 * h as u64 * if bytes.starts_with(b"DDS ") { 2 } else { 1 };
    if *used + cost > budget {
        warn(format!(
            "texture '{name}' ({w}x{h}) would take decoded texture memory past {budget} bytes ({} used); using the material colour",
            *used
        ));
        return None;
    }
    match crate::texture::decode(name, bytes) {
        Ok(t) => {
            *used += cost;
            // BC1/BC3/BC5 DDS blocks go to the GPU as they are where it samples them.
            let (bc, bc_mips) = match crate::texture::dds_blocks(bytes) {
                Some(x) => (Some((x.bc, x.blocks)), x.mips),
                None => (None, Vec::new()),
            };
            Some(Arc::new(DecodedImage {
                width: t.width,
                height: t.height,
                rgba: t.pixels,
                bc,
                bc_mips,
            }))
        }
        Err(e) => {
            warn(format!("texture {e}; using the material colour"));
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(w: u32, h: u32, shade: u8) -> Vec<u8> {
        let mut out = Vec::new();
        image::RgbaImage::from_pixel(w, h, image::Rgba([shade, 0, 0, 255]))
            .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
            .unwrap();
        out
    }

    /// The demo with `names` as its materials' diffuse maps, each an embedded image.
    fn model_with(images: &[(&str, Vec<u8>)]) -> Model {
        let mut m = sinew_offline::demo::build();
        let template = m.materials[0].clone();
        m.materials = images
            .iter()
            .map(|(n, _)| sinew::Material {
                diffuse_map: Some(n.to_string()),
                ..template.clone()
            })
            .collect();
        m.images = images
            .iter()
            .map(|(n, b)| sinew::Image {
                name: n.to_string(),
                mime: "image/png".into(),
                bytes: b.clone(),
            })
            .collect();
        m
    }

    #[test]
    fn one_image_under_many_names_is_decoded_once() {
        let big = png(64, 64, 9);
        let names: Vec<String> = (0..20).map(|i| format!("copy{i}.png")).collect();
        let imgs: Vec<(&str, Vec<u8>)> = names.iter().map(|n| (n.as_str(), big.clone())).collect();
        let m = model_with(&imgs);
        let mut warnings = Vec::new();
        // A budget that holds the image once but not twice.
        let t = load_textures_within(&m, None, None, 4 * 64 * 64 + 100, &mut |w| warnings.push(w));
        assert_eq!(t.len(), 20, "{warnings:?}");
        assert!(warnings.is_empty(), "{warnings:?}");
        let first = &t["copy0.png"];
        assert!(t.values().all(|i| Arc::ptr_eq(i, first)));
    }

    #[test]
    fn files_under_other_spellings_of_one_path_are_decoded_once() {
        let dir = std::env::temp_dir().join(format!("sinew-tex-once-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("x.png"), png(32, 32, 1)).unwrap();
        let mut m = sinew_offline::demo::build();
        let template = m.materials[0].clone();
        m.materials = ["x.png", "./x.png", "././x.png"]
            .iter()
            .map(|n| sinew::Material {
                diffuse_map: Some(n.to_string()),
                ..template.clone()
            })
            .collect();
        let mut warnings = Vec::new();
        let t = load_textures_within(
            &m,
            Some(&dir.join("model.m3d")),
            None,
            4 * 32 * 32,
            &mut |w| warnings.push(w),
        );
        assert_eq!(t.len(), 3, "{warnings:?}");
        assert!(Arc::ptr_eq(&t["x.png"], &t["././x.png"]));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn past_the_budget_images_fall_back_with_a_warning() {
        let m = model_with(&[("a.png", png(64, 64, 1)), ("b.png", png(64, 64, 2))]);
        let mut warnings = Vec::new();
        let t = load_textures_within(&m, None, None, 4 * 64 * 64, &mut |w| warnings.push(w));
        assert_eq!(t.len(), 1);
        assert!(
            warnings
                .iter()
                .any(|w| w.contains("b.png") && w.contains("material colour")),
            "{warnings:?}"
        );
    }
}
