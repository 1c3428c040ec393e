//! SPEC §4 "Genotype" and §11 "The network's shape": L genes in [0, 1]
//! and their decoding into a network of I inputs, H inters and O outputs.

use std::path::Path;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

use crate::config::{Config, Controller};
use crate::error::{Error, Result};
use crate::model::sigmoid::sigmoid;

pub const SENSOR_NEURONS: usize = 8;
pub const MESSAGE_NEURONS: usize = 3;
/// The proximity inputs P1..P8 (SPEC §11).
pub const PROXIMITY_NEURONS: usize = 8;
/// The paper's genotype length, L of `Shape::PAPER`.
pub const GENES: usize = 182;

/// SPEC §11 "The network's shape": I inputs (S1..S8, M1..M3, then
/// P1..P8 with proximity), H inter-neurons, O outputs (motor, emit, three
/// message bits, then the speed output where there is one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shape {
    pub inputs: usize,
    pub inters: usize,
    pub outputs: usize,
}

impl Shape {
    /// The paper's 23-neuron network (SPEC §4): L = 182.
    pub const PAPER: Shape = Shape {
        inputs: SENSOR_NEURONS + MESSAGE_NEURONS,
        inters: 7,
        outputs: 5,
    };
    /// The paper's network with the proximity inputs (SPEC §11): L = 238.
    pub const PROXIMITY: Shape = Shape {
        inputs: SENSOR_NEURONS + MESSAGE_NEURONS + PROXIMITY_NEURONS,
        inters: 7,
        outputs: 5,
    };
    /// The most of each a config may ask for.
    pub const LARGEST: Shape = Shape {
        inputs: SENSOR_NEURONS + MESSAGE_NEURONS + PROXIMITY_NEURONS,
        inters: crate::config::MAX_INTER_NEURONS as usize,
        outputs: 6,
    };

    /// The shape a config's network has.
    pub fn of(config: &Config) -> Shape {
        let proximity = config.sensors.proximity();
        Shape {
            inputs: Shape::PAPER.inputs + if proximity { PROXIMITY_NEURONS } else { 0 },
            inters: config.controller.inter_neurons as usize,
            outputs: Shape::PAPER.outputs + usize::from(config.controller.speed_output),
        }
    }

    /// L = I·H + H·H + H·O + (H + O) + H + 1 + 1.
    pub fn genes(&self) -> usize {
        let Shape {
            inputs: i,
            inters: h,
            outputs: o,
        } = *self;
        i * h + h * h + h * o + (h + o) + h + 2
    }

    pub fn neurons(&self) -> usize {
        self.inputs + self.inters + self.outputs
    }

    /// "(I, H, O) = (11, 7, 5)".
    pub fn describe(&self) -> String {
        format!(
            "(I, H, O) = ({}, {}, {}), L = {}",
            self.inputs,
            self.inters,
            self.outputs,
            self.genes()
        )
    }
}

/// L genes, each a finite f32 in [0, 1], and the shape of the network
/// they encode where a file said it (SPEC §11).
///
/// File format: `{"inputs": I, "inters": H, "outputs": O, "genes": [L
/// numbers]}`; a file with genes alone is read as the config's shape when
/// its length fits (`Model::check_genotype`). Numbers are parsed to the
/// nearest f32 (not through f64) and written in the shortest form that
/// parses back to the same f32.
#[derive(Clone, Debug, PartialEq)]
pub struct Genotype {
    shape: Option<Shape>,
    genes: Vec<f32>,
}

impl Serialize for Genotype {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut out = s.serialize_struct("Genotype", 4)?;
        if let Some(shape) = self.shape {
            out.serialize_field("inputs", &shape.inputs)?;
            out.serialize_field("inters", &shape.inters)?;
            out.serialize_field("outputs", &shape.outputs)?;
        }
        out.serialize_field("genes", &self.genes)?;
        out.end()
    }
}

impl Genotype {
    /// Genes of no recorded shape (the config's, where the length fits).
    pub fn new(genes: Vec<f32>) -> Result<Genotype> {
        if genes.is_empty() {
            return Err(Error::Genotype("has no genes".into()));
        }
        if let Some((i, g)) = genes
            .iter()
            .enumerate()
            .find(|(_, g)| !(0.0..=1.0).contains(*g))
        {
            return Err(Error::Genotype(format!("gene {i} is {g}, outside [0, 1]")));
        }
        Ok(Genotype { shape: None, genes })
    }

    /// Genes of a network of `shape`, whose length they must have.
    pub fn shaped(shape: Shape, genes: Vec<f32>) -> Result<Genotype> {
        let genotype = Genotype::new(genes)?.with_shape(shape);
        genotype.check(shape)?;
        Ok(genotype)
    }

    /// The same genes, recorded as of `shape`.
    pub fn with_shape(mut self, shape: Shape) -> Genotype {
        self.shape = Some(shape);
        self
    }

    /// Other genes for a network of this one's shape (a child of the GA).
    pub fn child(&self, genes: Vec<f32>) -> Result<Genotype> {
        Ok(Genotype {
            shape: self.shape,
            ..Genotype::new(genes)?
        })
    }

    /// The shape a file recorded, if it did.
    pub fn shape(&self) -> Option<Shape> {
        self.shape
    }

    /// SPEC §11: refused unless these genes fit a network of `shape`.
    pub fn check(&self, shape: Shape) -> Result<()> {
        let fits = self.shape.is_none_or(|s| s == shape) && self.genes.len() == shape.genes();
        if fits {
            return Ok(());
        }
        let own = match self.shape {
            Some(s) => s.describe(),
            None => format!("{} genes", self.genes.len()),
        };
        Err(Error::Genotype(format!(
            "is a network of {own}, and the config's is {}",
            shape.describe()
        )))
    }

    pub fn genes(&self) -> &[f32] {
        &self.genes
    }

    /// These genes (of the paper's shape where the file recorded none) as
    /// a network of the larger shape `to`, with the same H, that behaves
    /// as this one: every new weight (from a new input, to a new output)
    /// is `zero`, the gene that decodes to weight 0; a new output's τ gene
    /// is 0.5. So a v6 network can seed a run with SPEC §11's proximity
    /// inputs or speed output (`gpu-align lift`, then `ga.start`). A new
    /// output still fires, at σ(β_o): the speed output of a lifted network
    /// starts at that share of f.
    pub fn lifted(&self, to: Shape, zero: f32) -> Result<Genotype> {
        let from = self.shape.unwrap_or(Shape::PAPER);
        self.check(from)?;
        if to.inters != from.inters || to.inputs < from.inputs || to.outputs < from.outputs {
            return Err(Error::Genotype(format!(
                "is a network of {}, which cannot be lifted into {}: lifting adds inputs or outputs, keeping H",
                from.describe(),
                to.describe()
            )));
        }
        let (i0, h, o0) = (from.inputs, from.inters, from.outputs);
        let g = &self.genes;
        let mut out = Vec::with_capacity(to.genes());
        // Input j to inter i, then inter to inter.
        for j in 0..to.inputs {
            out.extend((0..h).map(|i| if j < i0 { g[j * h + i] } else { zero }));
        }
        out.extend_from_slice(&g[i0 * h..i0 * h + h * h]);
        // Inter j to output i.
        let outputs = i0 * h + h * h;
        for j in 0..h {
            out.extend((0..to.outputs).map(|i| {
                if i < o0 {
                    g[outputs + j * o0 + i]
                } else {
                    zero
                }
            }));
        }
        // τ of the inters, then of the outputs; the inter biases, β_o, the gain.
        let taus = outputs + h * o0;
        out.extend_from_slice(&g[taus..taus + h]);
        out.extend((0..to.outputs).map(|i| if i < o0 { g[taus + h + i] } else { 0.5 }));
        out.extend_from_slice(&g[taus + h + o0..]);
        Genotype::shaped(to, out)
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
            inputs: Option<usize>,
            inters: Option<usize>,
            outputs: Option<usize>,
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
        let genotype = Genotype::new(genes).map_err(|e| D::Error::custom(e.to_string()))?;
        Ok(match (raw.inputs, raw.inters, raw.outputs) {
            (Some(inputs), Some(inters), Some(outputs)) => genotype.with_shape(Shape {
                inputs,
                inters,
                outputs,
            }),
            (None, None, None) => genotype,
            _ => {
                return Err(D::Error::custom(
                    "gives part of a shape: a genotype names all of inputs, inters and outputs, or none",
                ))
            }
        })
    }
}

/// A decoded genotype: the CTRNN's parameters, each rounded once to f32.
///
/// Mirrors `Network` in shaders/ctrnn.wgsl, whose arrays src/gpu/shaders.rs
/// sizes by the shape. With 0-based neurons of each kind, the weight from
/// input j to inter i is `input_weight[j·H + i]`, from inter j to inter i
/// `inter_weight[j·H + i]`, from inter j to output i `output_weight[j·O +
/// i]`: the order of the genes (SPEC §4, §11).
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    pub shape: Shape,
    pub input_weight: Vec<f32>,
    pub inter_weight: Vec<f32>,
    pub output_weight: Vec<f32>,
    /// k = dt/τ of the inters, then of the outputs.
    pub inter_rate: Vec<f32>,
    pub output_rate: Vec<f32>,
    pub inter_bias: Vec<f32>,
    pub output_bias: f32,
    /// The gain g itself; only `input_on` enters the dynamics.
    pub gain: f32,
    /// Firing rate of an input neuron whose input is 1: σ(g·1). A silent one fires at σ(0) = 0.5.
    pub input_on: f32,
}

impl Network {
    /// SPEC §4: each gene is taken exactly into f64, mapped there, rounded
    /// once. The genes must fit `shape` (`Genotype::check`).
    pub fn decode(
        genotype: &Genotype,
        shape: Shape,
        controller: &Controller,
        dt_s: f64,
    ) -> Network {
        assert_eq!(
            genotype.genes.len(),
            shape.genes(),
            "a genotype checked against its model"
        );
        let Shape {
            inputs: i,
            inters: h,
            outputs: o,
        } = shape;
        let x = |k: usize| genotype.genes[k] as f64;
        let lerp = |[lo, hi]: [f64; 2], k: usize| (lo + (hi - lo) * x(k)) as f32;
        let weight = |k: usize| lerp(controller.weight_range, k);
        let [e0, e1] = controller.tau_log10_range;
        let rate = |k: usize| (dt_s / 10f64.powf(e0 + (e1 - e0) * x(k))) as f32;
        let genes = |from: usize, count: usize, f: &dyn Fn(usize) -> f32| -> Vec<f32> {
            (from..from + count).map(f).collect()
        };
        let inter_weights = i * h;
        let output_weights = inter_weights + h * h;
        let taus = output_weights + h * o;
        let biases = taus + h + o;
        let output_bias = biases + h;
        let gain = lerp(controller.gain_range, output_bias + 1);
        Network {
            shape,
            input_weight: genes(0, i * h, &weight),
            inter_weight: genes(inter_weights, h * h, &weight),
            output_weight: genes(output_weights, h * o, &weight),
            inter_rate: genes(taus, h, &rate),
            output_rate: genes(taus + h, o, &rate),
            inter_bias: genes(biases, h, &|k| lerp(controller.bias_range, k)),
            output_bias: lerp(controller.output_bias_range, output_bias),
            gain,
            input_on: sigmoid(gain),
        }
    }

    /// The words of the shaders' `Network`, field by field: what the GPU
    /// path uploads.
    pub fn words(&self) -> Vec<f32> {
        let mut words = Vec::with_capacity(Network::words_of(self.shape));
        for part in [
            &self.input_weight,
            &self.inter_weight,
            &self.output_weight,
            &self.inter_rate,
            &self.output_rate,
            &self.inter_bias,
        ] {
            words.extend_from_slice(part);
        }
        words.extend_from_slice(&[self.output_bias, self.gain, self.input_on]);
        words
    }

    /// How many f32 words `words` yields for a network of `shape`: L + 1.
    pub fn words_of(shape: Shape) -> usize {
        shape.genes() + 1
    }

    /// w_ji for input j ∈ 1..=I and inter i ∈ I+1..=I+H (the spec's
    /// 1-based numbering; 12..=18 for the paper's network).
    pub fn w_input(&self, j: usize, i: usize) -> f32 {
        let s = self.shape;
        self.input_weight[(j - 1) * s.inters + (i - 1 - s.inputs)]
    }
    pub fn w_inter(&self, j: usize, i: usize) -> f32 {
        let s = self.shape;
        self.inter_weight[(j - 1 - s.inputs) * s.inters + (i - 1 - s.inputs)]
    }
    pub fn w_output(&self, j: usize, i: usize) -> f32 {
        let s = self.shape;
        self.output_weight[(j - 1 - s.inputs) * s.outputs + (i - 1 - s.inputs - s.inters)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform(x: f32) -> Genotype {
        Genotype::new(vec![x; GENES]).unwrap()
    }

    #[test]
    fn a_lifted_network_is_the_same_network_with_silent_new_neurons() {
        let genes: Vec<f32> = (0..182).map(|k| (k % 97) as f32 / 97.0).collect();
        let paper = Genotype::new(genes).unwrap();
        let to = Shape {
            inputs: 19,
            inters: 7,
            outputs: 6,
        };
        let lifted = paper.lifted(to, 0.5).unwrap();
        assert_eq!(lifted.shape(), Some(to));
        let c = crate::config::Controller::default();
        let (a, b) = (
            Network::decode(&paper, Shape::PAPER, &c, 0.2),
            Network::decode(&lifted, to, &c, 0.2),
        );
        for j in 0..19 {
            for i in 0..7 {
                let w = b.input_weight[j * 7 + i];
                assert_eq!(
                    w,
                    if j < 11 {
                        a.input_weight[j * 7 + i]
                    } else {
                        0.0
                    }
                );
            }
        }
        assert_eq!(a.inter_weight, b.inter_weight);
        for j in 0..7 {
            for i in 0..6 {
                let w = b.output_weight[j * 6 + i];
                assert_eq!(
                    w,
                    if i < 5 {
                        a.output_weight[j * 5 + i]
                    } else {
                        0.0
                    }
                );
            }
        }
        assert_eq!(a.inter_rate, b.inter_rate);
        assert_eq!(a.output_rate[..], b.output_rate[..5]);
        assert_eq!(a.inter_bias, b.inter_bias);
        assert_eq!((a.output_bias, a.gain), (b.output_bias, b.gain));
        // Another H, or fewer inputs, is refused naming both shapes.
        let e = paper
            .lifted(Shape { inters: 8, ..to }, 0.5)
            .unwrap_err()
            .to_string();
        assert!(e.contains("(11, 7, 5)") && e.contains("(19, 8, 6)"), "{e}");
        assert!(lifted.lifted(Shape::PAPER, 0.5).is_err());
    }

    #[test]
    fn gene_counts_add_up() {
        assert_eq!(Shape::PAPER.genes(), GENES);
        let shape = |inputs, inters, outputs| Shape {
            inputs,
            inters,
            outputs,
        };
        // SPEC §11's examples, two shapes of one L included.
        assert_eq!(shape(19, 7, 6).genes(), 246);
        assert_eq!(shape(11, 12, 5).genes(), 367);
        assert_eq!(shape(19, 10, 5).genes(), 367);
    }

    #[test]
    fn a_genotype_of_another_shape_or_length_is_refused_naming_both() {
        let paper = Shape::PAPER;
        let other = Shape {
            inputs: 19,
            inters: 10,
            outputs: 5,
        };
        let g = Genotype::new(vec![0.5; 367]).unwrap();
        assert!(g
            .check(paper)
            .unwrap_err()
            .to_string()
            .contains("367 genes"));
        let g = g.with_shape(other);
        let e = g
            .check(Shape {
                inters: 12,
                ..paper
            })
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("(19, 10, 5)") && e.contains("(11, 12, 5)"),
            "{e}"
        );
        let back: Genotype = serde_json::from_str(&g.to_json()).unwrap();
        assert_eq!(back.shape(), Some(other));
        assert!(uniform(0.5).check(paper).is_ok());
    }

    #[test]
    fn mapping_reaches_the_ends_of_each_range() {
        let c = Controller::default();
        let dt = 0.2;
        let lo = Network::decode(&uniform(0.0), Shape::PAPER, &c, dt);
        let hi = Network::decode(&uniform(1.0), Shape::PAPER, &c, dt);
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
        let n = Network::decode(&Genotype::new(genes).unwrap(), Shape::PAPER, &c, 0.2);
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
        assert!(Genotype::new(vec![]).is_err());
        assert!(Genotype::new(vec![0.5; 181])
            .unwrap()
            .check(Shape::PAPER)
            .is_err());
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
