//! `gpu-align scaling`: a genotype's polarisation, fitness and negotiation
//! time against group size N, per layout.

use super::args::{refuse_existing, ArenaArgs, CurveArgs, ExperimentArgs, GenotypeArgs};
use gpu_align::config::{value_name, Layout, Setting};
use gpu_align::experiments::polarisation::polarisation_of;
use gpu_align::experiments::scaling::{order_exponent, output_paths, write_results, ScalingRow};
use gpu_align::{Error, Model};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    genotypes: GenotypeArgs,
    /// Group sizes N.
    #[arg(long, value_delimiter = ',', num_args = 1..,
          default_values_t = [2, 3, 4, 6, 8, 12, 16, 24, 32, 64, 128])]
    robots: Vec<u32>,
    /// Layouts, each run at every N.
    #[arg(long, value_enum, value_delimiter = ',', num_args = 1..,
          default_values_t = [Layout::Ring, Layout::Grid, Layout::Line])]
    layouts: Vec<Layout>,
    /// Also when each trial is first ordered: R ≥ 0.9, and under drive C ≥
    /// 0.9 with Φ over the next 100 s ≥ 0.9 (columns hops, ordered_trials,
    /// ordered_s), and per layout the fit t ∝ D^z, D the swarm's diameter
    /// in communication hops.
    #[arg(long)]
    time_to_order: bool,
    #[command(flatten)]
    curve: CurveArgs,
    #[command(flatten)]
    run: ExperimentArgs,
    #[command(flatten)]
    arena: ArenaArgs,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let out = args.run.out("scaling");
    let genotype = args.genotypes.load_one()?;
    let threshold = args.curve.threshold()?;
    if args.arena.sets("arena.layout") {
        return Err(Error::Config {
            key: "layout".into(),
            message: "scaling runs every layout of --layouts".into(),
        }
        .into());
    }
    refuse_existing(&output_paths(&out), args.run.force)?;
    // Every config first: a bad N fails before anything runs.
    let mut configs = vec![];
    for &layout in &args.layouts {
        for &n in &args.robots {
            let layout_flag = Setting::flag("layouts", "arena.layout", value_name(&layout));
            let config = args.arena.config_with_settings(Some(n), &[layout_flag])?;
            configs.push((layout, config));
        }
    }

    let drives = configs
        .iter()
        .any(|(_, c)| c.arena.motion == gpu_align::config::Motion::Drive);
    println!(
        "layout  robots  mean F ± s.e.      final P  order  negotiation  receptions  neighbours{}",
        if drives {
            "  final K  final C      Φ  blocked/robot-s  centroid m/s"
        } else {
            ""
        }
    );
    let mut rows = vec![];
    for (layout, config) in configs {
        let model = Model::new(config)?;
        let mut evaluator = args.run.backend.evaluator(model.clone())?;
        let result = polarisation_of(
            &model,
            evaluator.as_mut(),
            &genotype,
            args.genotypes.seed,
            args.curve.first_trial,
            args.curve.trials,
            threshold,
            0.0,
        )?;
        let mut row = ScalingRow::new(layout, &model, &result, threshold);
        if args.time_to_order {
            row = row.with_time_to_order(&model, &result);
        }
        let drive = result.drive.map_or(String::new(), |d| {
            format!(
                "  {:>7.3}  {:>7.3}  {:.3}  {:>15.3}  {:>12.4}",
                d.final_not_alone,
                d.final_cluster,
                d.travel,
                d.blocked_per_robot_s,
                d.centroid_speed_m_s
            )
        });
        println!(
            "{:<6}  {:>6}  {:.4} ± {:.4}    {:.3}  {:.3}  {:>11}  {:>9.1}%  {:>10.2}{drive}",
            row.layout,
            row.robots,
            row.mean_f,
            row.sem_f,
            row.final_polarisation,
            row.final_order,
            row.negotiation_s
                .map_or("never".to_owned(), |s| format!("{s:.0} s")),
            100.0 * row.reception_rate,
            row.neighbours_in_range
        );
        if let (Some(hops), Some(ordered)) = (row.hops, row.ordered_trials) {
            println!(
                "        {hops} hops across, {ordered} of {} trials ordered{}",
                row.trials,
                row.ordered_s
                    .flatten()
                    .map_or(String::new(), |s| format!(", first at {s:.0} s on average"))
            );
        }
        rows.push(row);
    }
    if args.time_to_order {
        for layout in &args.layouts {
            let name = format!("{layout:?}").to_lowercase();
            match order_exponent(&rows, &name) {
                Some((z, sizes)) => println!("{name}: t ∝ D^z with z = {z:.2} over {sizes} sizes"),
                None => println!("{name}: fewer than two sizes with every trial ordered, no fit"),
            }
        }
    }
    write_results(&out, &rows)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
