//! SPEC §4 "Genotype": 182 genes in [0, 1] and their decoding into a network.

use std::path::Path;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

use crate::config::Controller;
use crate::error::{Error, Result};
use crate::model::sigmoid::sigmoid;

pub const SENSOR_NEURONS: usize = 8;
pub const MESSAGE_NEURONS: usize = 3;
pub const INPUT_NEURONS: usize = SENSOR_NEURONS + MESSAGE_NEURONS;
pub const INTER_NEURONS: usize = 7;
pub const OUTPUT_NEURONS: usize = 5;
pub const GENES: usize = 182;

const INPUT_WEIGHTS: usize = INPUT_NEURONS * INTER_NEURONS; // 77
const INTER_WEIGHTS: usize = INTER_NEURONS * INTER_NEURONS; // 49
const OUTPUT_WEIGHTS: usize = INTER_NEURONS * OUTPUT_NEURONS; // 35
const TAU_GENES: usize = INTER_WEIGHTS + INPUT_WEIGHTS + OUTPUT_WEIGHTS; // 161
const BIAS_GENES: usize = TAU_GENES + INTER_NEURONS + OUTPUT_NEURONS; // 173
const OUTPUT_BIAS_GENE: usize = BIAS_GENES + INTER_NEURONS; // 180
const GAIN_GENE: usize = OUTPUT_BIAS_GENE + 1; // 181

/// 182 genes, each a finite f32 in [0, 1].
///
/// File format: `{"genes": [182 numbers]}`. Numbers are parsed to the nearest
/// f32 (not through f64) and written in the shortest form that parses back
/// to the same f32.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Genotype {
    genes: Vec<f32>,
}

impl Genotype {
    pub fn new(genes: Vec<f32>) -> Result<Genotype> {
        if genes.len() != GENES {
            return Err(Error::Genotype(format!(
                "has {} genes, expected {GENES}",
                genes.len()
            )));
        }
        if let Some((i, g)) = genes
            .iter()
            .enumerate()
            .find(|(_, g)| !(0.0..=1.0).contains(*g))
        {
            return Err(Error::Genotype(format!("gene {i} is {g}, outside [0, 1]")));
        }
        Ok(Genotype { genes })
    }

    pub fn genes(&self) -> &[f32] {
        &self.genes
    }

    /// Reads a file holding one genotype object or a JSON list of them.
    pub fn load_all(path: &Path) -> Result<Vec<Genotype>> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        let bad = |message: String| Error::GenotypeFile {
            path: path.to_owned(),
            message,
        };
        let parsed: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let list = match parsed {
            serde_json::Value::Array(_) => serde_json::from_str::<Vec<Genotype>>(&text),
            _ => serde_json::from_str::<Genotype>(&text).map(|g| vec![g]),
        }
        .map_err(|e| bad(e.to_string()))?;
        if list.is_empty() {
            return Err(bad("holds an empty list".into()));
        }
        Ok(list)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a Genotype always serialises")
    }
}

impl<'de> Deserialize<'de> for Genotype {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Other keys (`fitness`, `generation`, `seed` in the files `evolve`
        // writes) are allowed and ignored.
        #[derive(Deserialize)]
        struct Raw {
            genes: Vec<Box<serde_json::value::RawValue>>,
        }
        let raw = Raw::deserialize(d)?;
        let genes = raw
            .genes
            .iter()
            .enumerate()
            .map(|(i, g)| {
                g.get()
                    .parse::<f32>()
                    .map_err(|_| D::Error::custom(format!("gene {i} is not a number: {}", g.get())))
            })
            .collect::<Result<Vec<f32>, D::Error>>()?;
        Genotype::new(genes).map_err(|e| D::Error::custom(e.to_string()))
    }
}

/// A decoded genotype: the CTRNN's parameters, each rounded once to f32.
///
/// Mirrors `Network` in shaders/ctrnn.wgsl. Weight `w_ji` (from neuron j to
/// neuron i, 1-based as in the spec) sits at:
/// - `input_weight[(j-1)*7 + (i-12)]` for an input j ∈ 1..=11, inter i;
/// - `inter_weight[(j-12)*7 + (i-12)]` for inters j and i;
/// - `output_weight[(j-12)*5 + (i-19)]` for an inter j, output i ∈ 19..=23;
///
/// which is also the order of the genes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Network {
    pub input_weight: [f32; INPUT_WEIGHTS],
    pub inter_weight: [f32; INTER_WEIGHTS],
    pub output_weight: [f32; OUTPUT_WEIGHTS],
    /// k = dt/τ of the inters, then of the outputs.
    pub inter_rate: [f32; INTER_NEURONS],
    pub output_rate: [f32; OUTPUT_NEURONS],
    pub inter_bias: [f32; INTER_NEURONS],
    pub output_bias: f32,
    /// The gain g itself; only `input_on` enters the dynamics.
    pub gain: f32,
    /// Firing rate of an input neuron whose input is 1: σ(g·1). A silent one fires at σ(0) = 0.5.
    pub input_on: f32,
}

impl Network {
    /// SPEC §4: each gene is taken exactly into f64, mapped there, rounded once.
    pub fn decode(genotype: &Genotype, controller: &Controller, dt_s: f64) -> Network {
        let x = |i: usize| genotype.genes[i] as f64;
        let lerp = |[lo, hi]: [f64; 2], i: usize| (lo + (hi - lo) * x(i)) as f32;
        let weight = |i: usize| lerp(controller.weight_range, i);
        let [e0, e1] = controller.tau_log10_range;
        let rate = |i: usize| (dt_s / 10f64.powf(e0 + (e1 - e0) * x(i))) as f32;

        let gain = lerp(controller.gain_range, GAIN_GENE);
        Network {
            input_weight: std::array::from_fn(weight),
            inter_weight: std::array::from_fn(|i| weight(INPUT_WEIGHTS + i)),
            output_weight: std::array::from_fn(|i| weight(INPUT_WEIGHTS + INTER_WEIGHTS + i)),
            inter_rate: std::array::from_fn(|i| rate(TAU_GENES + i)),
            output_rate: std::array::from_fn(|i| rate(TAU_GENES + INTER_NEURONS + i)),
            inter_bias: std::array::from_fn(|i| lerp(controller.bias_range, BIAS_GENES + i)),
            output_bias: lerp(controller.output_bias_range, OUTPUT_BIAS_GENE),
            gain,
            input_on: sigmoid(gain),
        }
    }

    /// w_ji for input j ∈ 1..=11 and inter i ∈ 12..=18 (the spec's 1-based numbering).
    pub fn w_input(&self, j: usize, i: usize) -> f32 {
        self.input_weight[(j - 1) * INTER_NEURONS + (i - 12)]
    }
    pub fn w_inter(&self, j: usize, i: usize) -> f32 {
        self.inter_weight[(j - 12) * INTER_NEURONS + (i - 12)]
    }
    pub fn w_output(&self, j: usize, i: usize) -> f32 {
        self.output_weight[(j - 12) * OUTPUT_NEURONS + (i - 19)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(x: f32) -> Genotype {
        Genotype::new(vec![x; GENES]).unwrap()
    }

    #[test]
    fn gene_counts_add_up() {
        assert_eq!(GAIN_GENE + 1, GENES);
        assert_eq!(TAU_GENES, 161);
    }

    #[test]
    fn mapping_reaches_the_ends_of_each_range() {
        let c = Controller::default();
        let dt = 0.2;
        let lo = Network::decode(&uniform(0.0), &c, dt);
        let hi = Network::decode(&uniform(1.0), &c, dt);
        for w in lo
            .input_weight
            .iter()
            .chain(&lo.inter_weight)
            .chain(&lo.output_weight)
        {
            assert_eq!(*w, -6.0);
        }
        for w in hi
            .input_weight
            .iter()
            .chain(&hi.inter_weight)
            .chain(&hi.output_weight)
        {
            assert_eq!(*w, 6.0);
        }
        // τ = 0.2 s = dt at gene 0, so k = 1; τ = 10^1.2 s at gene 1.
        for k in lo.inter_rate.iter().chain(&lo.output_rate) {
            assert_eq!(*k, 1.0);
        }
        for k in hi.inter_rate.iter().chain(&hi.output_rate) {
            assert_eq!(*k, (0.2 / 10f64.powf(1.2)) as f32);
        }
        assert!(lo.inter_bias.iter().all(|&b| b == -4.0) && lo.output_bias == -4.0);
        assert!(hi.inter_bias.iter().all(|&b| b == -2.0) && hi.output_bias == -2.0);
        assert_eq!((lo.gain, hi.gain), (1.0, 10.0));
        assert_eq!(lo.input_on, sigmoid(1.0));
    }

    #[test]
    #[allow(clippy::identity_op)] // the table's formulas, kept as written
    fn each_gene_lands_where_the_table_says() {
        let c = Controller::default();
        let mut genes = vec![0.5f32; GENES];
        // w from input 3 to inter 15, inter 13 to inter 18, inter 17 to output 22.
        genes[(3 - 1) * 7 + (15 - 12)] = 1.0;
        genes[77 + (13 - 12) * 7 + (18 - 12)] = 0.0;
        genes[126 + (17 - 12) * 5 + (22 - 19)] = 1.0;
        genes[161 + 7 + 2] = 1.0; // τ of output 21
        genes[173 + 4] = 1.0; // β of inter 16
        let n = Network::decode(&Genotype::new(genes).unwrap(), &c, 0.2);
        assert_eq!(n.w_input(3, 15), 6.0);
        assert_eq!(n.w_input(3, 14), 0.0);
        assert_eq!(n.w_inter(13, 18), -6.0);
        assert_eq!(n.w_output(17, 22), 6.0);
        assert_eq!(n.output_rate[2], (0.2 / 10f64.powf(1.2)) as f32);
        assert_eq!(n.inter_bias[4], -2.0);
        assert_eq!(n.inter_bias[3], -3.0);
    }

    #[test]
    fn rejects_bad_genotypes() {
        assert!(Genotype::new(vec![0.5; 181]).is_err());
        let mut g = vec![0.5; GENES];
        g[7] = 1.5;
        assert!(Genotype::new(g.clone())
            .unwrap_err()
            .to_string()
            .contains("gene 7"));
        g[7] = f32::NAN;
        assert!(Genotype::new(g).is_err());
    }

    #[test]
    fn json_round_trips_every_f32() {
        let genes: Vec<f32> = (0..GENES)
            .map(|i| (i as f32 * 0.377).fract() / 3.0)
            .collect();
        let g = Genotype::new(genes).unwrap();
        let back: Genotype = serde_json::from_str(&g.to_json()).unwrap();
        assert_eq!(back, g);
        // Parsed to the nearest f32, not through f64: this decimal rounds
        // differently the two ways.
        let above_midpoint = "0.50000002980232238769531250001";
        let nearest: f32 = above_midpoint.parse().unwrap();
        assert_ne!(nearest, above_midpoint.parse::<f64>().unwrap() as f32);
        let text = format!(
            "{{\"genes\": [{above_midpoint}{}]}}",
            ", 0.5".repeat(GENES - 1)
        );
        let g: Genotype = serde_json::from_str(&text).unwrap();
        assert_eq!(g.genes()[0], nearest);
    }
}
