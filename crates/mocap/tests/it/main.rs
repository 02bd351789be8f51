mod curve;
mod gltf;
