pub fn write_glb(_: &sinew::Model) -> Result<Vec<u8>, super::GltfError> {
    todo!()
}
pub fn write_glb_file(_: &sinew::Model, _: &std::path::Path) -> Result<(), super::GltfError> {
    todo!()
}
