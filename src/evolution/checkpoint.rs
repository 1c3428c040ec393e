//! The state of a batch of evolutionary runs after a generation, as one
//! file that is replaced whole (`files::write_atomic`).
//!
//! Layout: the magic `GPUALCKP`, the format version (u32 LE), a CRC-32 of
//! everything after it (u32 LE), the length of the JSON header (u64 LE),
//! the JSON header ([`Header`]), then every run's genes as f32 LE, run by
//! run, genotype by genotype. A truncated, corrupt or foreign file fails
//! its checks and is refused; nothing is resumed from it.

use std::path::Path;

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::ga::Population;
use crate::error::{Error, Result};
use crate::model::Genotype;
use crate::model::Shape;

const MAGIC: &[u8; 8] = b"GPUALCKP";
/// Bumped whenever the layout or the header's meaning changes.
pub const FORMAT_VERSION: u32 = 1;
const PREFIX: usize = 8 + 4 + 4 + 8;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The gpu-align version that wrote it, for messages.
    pub written_by: String,
    /// The resolved config as TOML; config.toml in the run directory must still say this.
    pub config: String,
    /// The backend kinds (`Evaluator::backend`: "cpu", "gpu", "gpu-fused")
    /// that evaluated the generations so far, as "cpu then gpu".
    pub backend: String,
    /// Generations done; the populations are those of this generation.
    pub next_generation: u32,
    pub population: u32,
    /// The network's shape, and so L, the genes of each genotype (SPEC
    /// §11; a checkpoint from before version 7 holds the paper's).
    #[serde(default = "paper_shape")]
    pub shape: Shape,
    pub runs: Vec<RunState>,
}

fn paper_shape() -> Shape {
    Shape::PAPER
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    pub seed: u32,
    pub rng: RngState,
    /// The best genotype of any generation so far (highest FF, earliest on ties).
    pub best: Option<Best>,
    /// Bytes of fitness.csv and best-per-generation.jsonl that count.
    pub fitness_csv_bytes: u64,
    pub bests_bytes: u64,
    /// Under a curriculum: the index of the run's group size, and the
    /// generations in a row its best FF has met the threshold there
    /// (absent in checkpoints from before curricula: 0).
    #[serde(default)]
    pub stage: u32,
    #[serde(default)]
    pub streak: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    pub generation: u32,
    pub fitness: f64,
    /// The genes' f32 bit patterns, so they come back exactly.
    pub gene_bits: Vec<u32>,
}

impl Best {
    pub fn new(generation: u32, fitness: f64, genotype: &Genotype) -> Best {
        Best {
            generation,
            fitness,
            gene_bits: genotype.genes().iter().map(|g| g.to_bits()).collect(),
        }
    }

    /// The genotype, of the run's network `shape`.
    pub fn genotype(&self, shape: Shape) -> Result<Genotype> {
        Genotype::shaped(
            shape,
            self.gene_bits.iter().map(|&b| f32::from_bits(b)).collect(),
        )
    }
}

/// ChaCha8's position: the seed, the stream and the word position in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    /// A u128, written as a decimal string.
    pub word_pos: String,
}

impl RngState {
    pub fn of(rng: &ChaCha8Rng) -> RngState {
        RngState {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    pub fn restore(&self) -> Option<ChaCha8Rng> {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos.parse().ok()?);
        Some(rng)
    }
}

pub fn encode(header: &Header, populations: &[Population]) -> Vec<u8> {
    let json = serde_json::to_vec(header).expect("a Header always serialises");
    let genes: usize = populations
        .iter()
        .map(|p| p.genotypes.len() * header.shape.genes())
        .sum();
    let mut body = Vec::with_capacity(8 + json.len() + 4 * genes);
    body.extend_from_slice(&(json.len() as u64).to_le_bytes());
    body.extend_from_slice(&json);
    for genotype in populations.iter().flat_map(|p| &p.genotypes) {
        body.extend_from_slice(bytemuck::cast_slice(genotype.genes()));
    }
    let mut out = Vec::with_capacity(16 + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&body).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// Reads a checkpoint back; every check that fails is an error naming `path`.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<(Header, Vec<Population>)> {
    let bad = |message: String| Error::Checkpoint {
        path: path.to_owned(),
        message,
    };
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(bad("is not a gpu-align checkpoint".into()));
    }
    if bytes.len() < PREFIX {
        return Err(bad(format!("is truncated ({} bytes)", bytes.len())));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(bad(format!(
            "has format version {version}; this gpu-align ({}) reads version {FORMAT_VERSION} only",
            env!("CARGO_PKG_VERSION")
        )));
    }
    let crc = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
    let body = &bytes[16..];
    if crc32fast::hash(body) != crc {
        return Err(bad(
            "is truncated or corrupt (its checksum does not match)".into()
        ));
    }
    let json_len = u64::from_le_bytes(body[..8].try_into().unwrap());
    let json = usize::try_from(json_len)
        .ok()
        .and_then(|n| body.get(8..8usize.checked_add(n)?))
        .ok_or_else(|| bad("has a header longer than the file".into()))?;
    let header: Header = serde_json::from_slice(json).map_err(|e| bad(format!("header: {e}")))?;
    let genes: &[u8] = &body[8 + json.len()..];
    let per_run = header.population as usize * header.shape.genes() * 4;
    if genes.len() != per_run * header.runs.len() {
        return Err(bad(format!(
            "holds {} bytes of genes, expected {} runs × {} genotypes",
            genes.len(),
            header.runs.len(),
            header.population
        )));
    }
    let populations = header
        .runs
        .iter()
        .zip(genes.chunks_exact(per_run.max(1)))
        .map(|(run, bytes)| {
            let rng = run
                .rng
                .restore()
                .ok_or_else(|| bad(format!("run of seed {}: bad RNG state", run.seed)))?;
            let genotypes = bytes
                .chunks_exact(header.shape.genes() * 4)
                .map(|g| {
                    let genes: Vec<f32> = g
                        .chunks_exact(4)
                        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
                        .collect();
                    Genotype::shaped(header.shape, genes).map_err(|e| bad(e.to_string()))
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(Population { genotypes, rng })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((header, populations))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn sample() -> (Header, Vec<Population>) {
        let mut populations = vec![
            Population::random(3, 6, Shape::PAPER),
            Population::random(4, 6, Shape::PAPER),
        ];
        // Move one stream along, so the word position is not 0.
        let _: u64 = populations[1].rng.random();
        let runs = populations
            .iter()
            .zip([3, 4])
            .map(|(p, seed)| RunState {
                seed,
                rng: RngState::of(&p.rng),
                best: Some(Best::new(2, 0.5, &p.genotypes[1])),
                fitness_csv_bytes: 10,
                bests_bytes: 20,
                stage: seed - 3,
                streak: 2,
            })
            .collect();
        let header = Header {
            written_by: "test".into(),
            config: "[ga]\n".into(),
            backend: "cpu".into(),
            next_generation: 3,
            population: 6,
            shape: Shape::PAPER,
            runs,
        };
        (header, populations)
    }

    #[test]
    fn round_trips_exactly() {
        let (header, mut populations) = sample();
        let bytes = encode(&header, &populations);
        let (back, mut restored) = decode(Path::new("c"), &bytes).unwrap();
        assert_eq!(back, header);
        for (a, b) in populations.iter_mut().zip(&mut restored) {
            assert_eq!(a.genotypes, b.genotypes);
            assert_eq!(a.rng.random::<u64>(), b.rng.random::<u64>());
        }
    }

    #[test]
    fn refuses_truncated_corrupt_and_foreign_files() {
        let (header, populations) = sample();
        let bytes = encode(&header, &populations);
        let says = |b: &[u8]| decode(Path::new("c"), b).unwrap_err().to_string();
        assert!(says(&bytes[..bytes.len() - 1]).contains("truncated or corrupt"));
        assert!(says(&bytes[..20]).contains("truncated"));
        let mut flipped = bytes.clone();
        flipped[100] ^= 1;
        assert!(says(&flipped).contains("corrupt"));
        let mut newer = bytes.clone();
        newer[8] = 2;
        assert!(says(&newer).contains("format version 2"));
        assert!(says(b"{\"genes\": []}").contains("not a gpu-align checkpoint"));
    }
}
