//! The readers and writers against malformed corpora, round trips and closed forms, one
//! binary. Every module's file is refused with a located error, never a panic, and no
//! malformed file makes a reader allocate much more than its size (`largest_alloc`).

#[path = "../support/largest_alloc.rs"]
mod largest_alloc;

#[path = "../support/corpus.rs"]
mod corpus;

#[global_allocator]
static GLOBAL: largest_alloc::Largest = largest_alloc::Largest;

#[cfg(feature = "gltf")]
mod eight_influences;
#[cfg(all(feature = "fbx", feature = "gltf", feature = "snw"))]
mod fbx_shapes;
mod graph_file;

#[cfg(feature = "gltf")]
mod error_kinds;
mod malformed;
#[cfg(feature = "bvh")]
mod malformed_bvh;
#[cfg(feature = "fbx")]
mod malformed_fbx;
#[cfg(feature = "gltf")]
mod malformed_gltf;
#[cfg(feature = "snw")]
mod malformed_snw;
mod roundtrip;
#[cfg(feature = "gltf")]
mod shared_meshes;
#[cfg(feature = "textures")]
mod texture;
