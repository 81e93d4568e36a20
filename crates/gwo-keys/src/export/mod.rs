//! What an extraction is turned into beside its report: glTF animations
//! (feature `gltf`), SVG plots (feature `svg`) and the offline viewer page
//! (feature `pages`).

#[cfg(feature = "gltf")]
pub mod gltf;
#[cfg(feature = "svg")]
pub mod plot;
#[cfg(feature = "pages")]
pub mod view;
