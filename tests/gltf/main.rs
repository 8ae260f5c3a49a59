//! glTF 2.0 import: hand-built files, each checked against the TOML scene that says the same
//! thing, rendered by traco: the same image.

#[path = "../common/mod.rs"]
mod common;

mod builder;
mod faults;
mod geometry;
mod materials;
mod mutations;
mod nodes;
mod standalone;
mod textures;
