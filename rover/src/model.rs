//! A trained visual brain on disk: the wavelet config and the FSOFM.
//!
//! File layout (little-endian), version 1:
//! `b"BSOM"`, version u16, vector length u32, width u16, height u16,
//! finest level u8, levels u8, node count u16, fuzzifier f32; then per node
//! its action index u8, its scale f32 and `vector length` u8 weights
//! (weight = q · scale). Weights are clamped to ≥ 0 after training (the
//! vector holds |detail|), so unsigned bytes with a per-node scale keep them
//! to within 0.2 % of the node's largest weight: 40,960 values a node, about
//! 40 KB, a quarter of f32 weights; the map keeps them as they are.

use std::path::Path;

use crate::fsofm::{Action, Fsofm};
use crate::vision::VisionConfig;

const MAGIC: &[u8; 4] = b"BSOM";
pub const VERSION: u16 = 1;
const HEADER_BYTES: usize = 4 + 2 + 4 + 2 + 2 + 1 + 1 + 2 + 4;

/// The model shipped with the rover (`rover/models/default.bsom`).
static DEFAULT_MODEL: &[u8] = include_bytes!("../models/default.bsom");

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{file}: cannot read the model: {source}")]
    Io { file: String, source: std::io::Error },
    #[error("{file}: not a bismarc model (no BSOM header)")]
    Magic { file: String },
    #[error("{file}: model format version {found}, this build reads version {VERSION}")]
    Version { file: String, found: u16 },
    #[error("{file}: the model is truncated ({found} bytes, {expected} expected)")]
    Truncated { file: String, found: usize, expected: usize },
    #[error(
        "{file}: the model's vector length {found} does not match its wavelet levels ({expected} values for \
         {width} × {height}, levels {finest}..)"
    )]
    Length { file: String, found: usize, expected: usize, width: usize, height: usize, finest: usize },
    #[error("{file}: bad model field `{field}`")]
    Field { file: String, field: &'static str },
}

/// The wavelet config and the map it was trained with.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub vision: VisionConfig,
    pub map: Fsofm,
}

impl Model {
    /// Reads a model file; every error names the file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ModelError::Io { file: file.clone(), source })?;
        Self::parse(&bytes, &file)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Model, ModelError> {
        Self::parse(bytes, "(model bytes)")
    }

    /// The model built into the binary.
    pub fn embedded_default() -> Model {
        Self::parse(DEFAULT_MODEL, "rover/models/default.bsom").expect("the embedded model parses (tested)")
    }

    /// The file's bytes: the weights quantised to u8 with a per-node scale.
    pub fn to_bytes(&self) -> Vec<u8> {
        let dim = self.map.dim();
        let mut out = Vec::with_capacity(HEADER_BYTES + self.map.node_count() * (5 + dim));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(dim as u32).to_le_bytes());
        out.extend_from_slice(&(self.vision.width as u16).to_le_bytes());
        out.extend_from_slice(&(self.vision.height as u16).to_le_bytes());
        out.push(self.vision.finest_level as u8);
        out.push(self.vision.levels as u8);
        out.extend_from_slice(&(self.map.node_count() as u16).to_le_bytes());
        out.extend_from_slice(&self.map.fuzzifier().to_le_bytes());
        for j in 0..self.map.node_count() {
            let (class, scale, codes) = self.map.node(j);
            out.push(class.index() as u8);
            out.extend_from_slice(&scale.to_le_bytes());
            out.extend_from_slice(codes);
        }
        out
    }

    fn parse(bytes: &[u8], file: &str) -> Result<Model, ModelError> {
        let file = || file.to_owned();
        if bytes.len() < 6 || &bytes[..4] != MAGIC {
            return Err(ModelError::Magic { file: file() });
        }
        let u16_at = |i: usize| u16::from_le_bytes([bytes[i], bytes[i + 1]]);
        let version = u16_at(4);
        if version != VERSION {
            return Err(ModelError::Version { file: file(), found: version });
        }
        if bytes.len() < HEADER_BYTES {
            return Err(ModelError::Truncated { file: file(), found: bytes.len(), expected: HEADER_BYTES });
        }
        let dim = u32::from_le_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]) as usize;
        let vision = VisionConfig {
            width: usize::from(u16_at(10)),
            height: usize::from(u16_at(12)),
            finest_level: usize::from(bytes[14]),
            levels: usize::from(bytes[15]),
        };
        let nodes = usize::from(u16_at(16));
        let fuzzifier = f32::from_le_bytes([bytes[18], bytes[19], bytes[20], bytes[21]]);
        if !vision.is_valid() {
            return Err(ModelError::Field { file: file(), field: "wavelet levels" });
        }
        if dim != vision.vector_len() {
            return Err(ModelError::Length {
                file: file(),
                found: dim,
                expected: vision.vector_len(),
                width: vision.width,
                height: vision.height,
                finest: vision.finest_level,
            });
        }
        let expected = HEADER_BYTES + nodes * (5 + dim);
        if bytes.len() != expected {
            return Err(ModelError::Truncated { file: file(), found: bytes.len(), expected });
        }
        let mut classes = Vec::with_capacity(nodes);
        let mut scales = Vec::with_capacity(nodes);
        let mut codes = Vec::with_capacity(nodes * dim);
        for node in bytes[HEADER_BYTES..].chunks_exact(5 + dim) {
            classes.push(
                Action::from_index(usize::from(node[0]))
                    .ok_or(ModelError::Field { file: file(), field: "node class" })?,
            );
            let scale = f32::from_le_bytes([node[1], node[2], node[3], node[4]]);
            if !(scale.is_finite() && scale > 0.0) {
                return Err(ModelError::Field { file: file(), field: "node scale" });
            }
            scales.push(scale);
            codes.extend_from_slice(&node[5..]);
        }
        let map = Fsofm::from_codes(dim, classes, scales, codes, fuzzifier)
            .ok_or(ModelError::Field { file: file(), field: "nodes or fuzzifier" })?;
        Ok(Model { vision, map })
    }
}

#[cfg(test)]
mod tests;
