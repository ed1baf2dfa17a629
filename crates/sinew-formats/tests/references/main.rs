//! sinew-formats against references it shares no code with: the book's soldier and its
//! numbers, the Khronos glTF samples, three.js, real BVH motion capture (from `../shared/data`,
//! skipped with a note where it is missing, a failure under `CI=true`). One binary.

use sinew_reference::harness;

#[cfg(all(feature = "gltf", feature = "bvh"))]
mod bvh;
#[cfg(all(feature = "gltf", feature = "fbx"))]
mod fbx;
#[cfg(feature = "gltf")]
mod gltf_assets;
#[cfg(feature = "gltf")]
mod gltf_roundtrip;
#[cfg(feature = "gltf")]
mod interpolation;
#[cfg(all(feature = "gltf", feature = "snw"))]
mod morph;
mod soldier;

fn main() {
    let mut tests: Vec<harness::Test> = Vec::new();
    tests.extend_from_slice(soldier::TESTS);
    #[cfg(all(feature = "gltf", feature = "bvh"))]
    tests.extend_from_slice(bvh::TESTS);
    #[cfg(feature = "gltf")]
    tests.extend_from_slice(gltf_assets::TESTS);
    #[cfg(feature = "gltf")]
    tests.extend_from_slice(gltf_roundtrip::TESTS);
    #[cfg(feature = "gltf")]
    tests.extend_from_slice(interpolation::TESTS);
    #[cfg(all(feature = "gltf", feature = "snw"))]
    tests.extend_from_slice(morph::TESTS);
    #[cfg(all(feature = "gltf", feature = "fbx"))]
    tests.extend_from_slice(fbx::TESTS);
    harness::run(&tests)
}
