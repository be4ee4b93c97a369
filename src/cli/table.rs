//! `heatplan eval --table`: the paper's Table 1 reproduced.
//!
//! Runs every method on the same episodes and writes `docs/results.md` (ours beside the
//! paper's, 95% confidence intervals, run time), the bar charts `docs/img/fig4.{png,svg}` and
//! one plan picture per method and setting under `docs/img/table/`. A hand-written reading below
//! the marker line of `results.md` is kept when the table is made again. Every output path is
//! checked before the run, and every file is written whole or not at all.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use heatplan::evaluation::eval::Suite;
use heatplan::evaluation::table::{paper_kl_signed, run_table, Cell, Method, Nets, Protocol, Record, TableSpec};
use heatplan::learned::generate::Setting;
use heatplan::learned::model::{LearnedField, Target};
use heatplan::params::OnCollision;

use super::charts::{fig4, ChartRow};
use super::{check_output, escape_controls, progress, write_picture};

/// The marker after which `results.md` holds hand-written text that a new run keeps.
pub const READING_MARKER: &str = "<!-- reading: everything below this line is kept when the table is made again -->";

/// What `--table` needs from `heatplan eval`'s arguments.
pub struct TableArgs {
    pub episodes: usize,
    pub samples: usize,
    pub seed: u64,
    pub settings: Vec<Setting>,
    pub methods: Vec<Method>,
    pub on_collision: OnCollision,
    pub out: PathBuf,
    pub weights_dir: Option<PathBuf>,
    pub picture_episode: usize,
    pub json: bool,
    /// The command line, quoted in the report.
    pub command: String,
}

/// The three networks: embedded, or `heat.bpk`, `gaussian.bpk`, `bc.bpk` from a directory.
pub fn load_nets(dir: Option<&Path>) -> Result<Nets, String> {
    let load = |t: Target| -> Result<LearnedField, String> {
        match dir {
            Some(d) => {
                let p = d.join(format!("{}.bpk", t.name()));
                let shown = escape_controls(&p.display().to_string());
                let bytes = heatplan::learned::model::weights::read_file(&p).map_err(|e| format!("--weights-dir: {shown}: {e}"))?;
                LearnedField::from_bytes_for(&bytes, t).map_err(|e| format!("--weights-dir: {shown}: {e}"))
            }
            None => LearnedField::pretrained_for(t).map_err(|e| format!("{} weights: {e}", t.name())),
        }
    };
    Ok(Nets { heat: load(Target::Heat)?, gaussian: load(Target::Gaussian)?, bc: load(Target::Bc)? })
}

/// Run the table and write the report.
pub fn run(a: &TableArgs) -> Result<(), String> {
    if a.episodes == 0 || a.samples == 0 {
        return Err("--episodes and --samples must be at least 1".into());
    }
    if a.picture_episode >= a.episodes {
        return Err(format!("--picture-episode {} is not among the {} episodes", a.picture_episode, a.episodes));
    }
    let nets = load_nets(a.weights_dir.as_deref())?;
    let outputs = Outputs::new(&a.out);
    outputs.check(a)?;
    let protocol = Protocol::new(a.samples, a.on_collision);
    let spec = TableSpec {
        settings: a.settings.clone(),
        methods: a.methods.clone(),
        episodes: a.episodes,
        seed: a.seed,
        record: Record::Episode(a.picture_episode),
    };
    let t0 = Instant::now();
    // One progress bar per setting, replaced when the next setting starts.
    let mut bar: Option<(Setting, indicatif::ProgressBar)> = None;
    let table = run_table(&spec, &nets, &protocol, |setting, _| {
        if bar.as_ref().is_none_or(|(s, _)| *s != setting) {
            if let Some((_, pb)) = bar.take() {
                pb.finish_and_clear();
            }
            bar = Some((setting, progress(a.episodes as u64, Suite::Paper(setting).name())));
        }
        if let Some((_, pb)) = &bar {
            pb.inc(1);
        }
    });
    if let Some((_, pb)) = bar.take() {
        pb.finish_and_clear();
    }
    let table = table?;
    let secs = t0.elapsed().as_secs_f64();
    let cells: Vec<Cell> = table.iter().flat_map(|s| s.cells()).collect();

    if a.json {
        let out = serde_json::json!({ "command": a.command, "seconds": secs, "protocol": protocol, "cells": cells });
        println!("{}", serde_json::to_string(&out).map_err(|e| e.to_string())?);
    } else {
        print!("{}", text_table(&cells));
        eprintln!("{} episodes x {} samples per setting, {:.1} s", a.episodes, a.samples, secs);
    }

    outputs.fig4(&chart_rows(&cells))?;
    let mut pictures = Vec::new();
    for s in &table {
        let Some((pic, ep)) = s.recorded.first() else { continue };
        for (method, runs) in &s.runs {
            let Some(t) = runs[*pic].trace.as_ref() else { continue };
            let setting = &s.setting;
            let big = super::draw::trace_picture(&ep.scene, ep.seed, &t.starts, &t.positions, &t.paths)?;
            let small = image::imageops::resize(&big, 256, 256, image::imageops::FilterType::Triangle);
            write_picture(&outputs.picture(*setting, *method), &small, image::ImageFormat::Png)?;
            pictures.push((*setting, *method, format!("img/table/{}", Outputs::picture_name(*setting, *method))));
        }
    }
    let kept = std::fs::read_to_string(&outputs.results).ok().and_then(|old| old.find(READING_MARKER).map(|i| old[i..].to_string()));
    let md = markdown(a, &protocol, &cells, &pictures, secs, kept.as_deref());
    heatplan::files::write_atomic(&outputs.results, md.as_bytes())?;
    eprintln!(
        "wrote {}, {}/fig4.{{png,svg}} and {} pictures in {}",
        outputs.results.display(),
        outputs.img.display(),
        pictures.len(),
        outputs.pictures.display()
    );
    Ok(())
}

/// The files the table writes under its report directory.
struct Outputs {
    /// `results.md` (read too: the reading below its marker is kept).
    results: PathBuf,
    /// `img/`, with `fig4.png` and `fig4.svg`.
    img: PathBuf,
    /// `img/table/`, with one plan picture per setting and method.
    pictures: PathBuf,
}

impl Outputs {
    fn new(out: &Path) -> Outputs {
        let img = out.join("img");
        Outputs { results: out.join("results.md"), pictures: img.join("table"), img }
    }

    fn picture_name(setting: Setting, method: Method) -> String {
        format!("{}-{}.png", setting.name(), method.name())
    }

    fn picture(&self, setting: Setting, method: Method) -> PathBuf {
        self.pictures.join(Outputs::picture_name(setting, method))
    }

    /// Creates the directories and checks every file the run may write
    /// ([`heatplan::files::check_output`]), none of them one of the weight files it reads.
    fn check(&self, a: &TableArgs) -> Result<(), String> {
        std::fs::create_dir_all(&self.pictures).map_err(|e| format!("--out: {}: {e}", self.pictures.display()))?;
        let weights: Vec<PathBuf> = match &a.weights_dir {
            Some(d) => [Target::Heat, Target::Gaussian, Target::Bc].iter().map(|t| d.join(format!("{}.bpk", t.name()))).collect(),
            None => Vec::new(),
        };
        let inputs: Vec<&Path> = weights.iter().map(PathBuf::as_path).collect();
        let mut files = vec![self.results.clone(), self.img.join("fig4.png"), self.img.join("fig4.svg")];
        for &s in &a.settings {
            files.extend(a.methods.iter().map(|&m| self.picture(s, m)));
        }
        files.iter().try_for_each(|f| check_output("--out", f, &inputs))
    }

    /// Fig. 4 as `img/fig4.png` and `img/fig4.svg`: drawn into a temporary directory beside
    /// them, then each written whole ([`heatplan::files::write_atomic`]).
    fn fig4(&self, rows: &[ChartRow]) -> Result<(), String> {
        let tmp = tempfile::Builder::new()
            .prefix(".heatplan-fig4-")
            .tempdir_in(&self.img)
            .map_err(|e| format!("{}: cannot create a temporary directory: {e}", self.img.display()))?;
        let (png, svg) = (tmp.path().join("fig4.png"), tmp.path().join("fig4.svg"));
        fig4(rows, &png, &svg)?;
        for (from, to) in [(png, self.img.join("fig4.png")), (svg, self.img.join("fig4.svg"))] {
            let bytes = std::fs::read(&from).map_err(|e| format!("{}: {e}", from.display()))?;
            heatplan::files::write_atomic(&to, &bytes)?;
        }
        Ok(())
    }
}

fn setting_index(s: Setting) -> usize {
    match s {
        Setting::Uni => 0,
        Setting::Multi => 1,
        Setting::Unreachable => 2,
    }
}

fn chart_rows(cells: &[Cell]) -> Vec<ChartRow> {
    cells
        .iter()
        .map(|c| {
            let paper = c.method.paper().map(|p| p[setting_index(c.setting)]);
            ChartRow {
                method: c.method.label().into(),
                setting: c.setting.name().into(),
                success: c.summary.success_rate.map(|v| 100.0 * v),
                success_ci: c.summary.success_ci95.map(|v| 100.0 * v),
                kl: c.summary.kl,
                kl_ci: c.summary.kl_ci95,
                paper_success: paper.map(|p| p.0),
                paper_kl: paper.map(|p| paper_kl_signed(p.1)),
            }
        })
        .collect()
}

fn pct(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |v| format!("{:.2}", 100.0 * v))
}

/// The table as plain text for the terminal.
fn text_table(cells: &[Cell]) -> String {
    let mut s = format!(
        "{:<38} {:<12} {:>9} {:>7} {:>8} {:>6} {:>9} {:>8} {:>9}\n",
        "method", "setting", "success%", "+-95%", "kl", "+-95%", "collide%", "noplan%", "s/episode"
    );
    for c in cells {
        let m = &c.summary;
        let _ = writeln!(
            s,
            "{:<38} {:<12} {:>9} {:>7} {:>8.3} {:>6.3} {:>9.2} {:>8.2} {:>9.3}",
            c.method.label(),
            c.setting.name(),
            pct(m.success_rate),
            pct(m.success_ci95),
            m.kl,
            m.kl_ci95,
            100.0 * m.collision_rate,
            100.0 * c.failed_plan_rate,
            c.secs_per_episode
        );
    }
    s
}

fn markdown(a: &TableArgs, p: &Protocol, cells: &[Cell], pictures: &[(Setting, Method, String)], secs: f64, kept: Option<&str>) -> String {
    let mut md = String::new();
    let suites = &a.settings;
    let methods = &a.methods;
    let find = |m: Method, s: Setting| cells.iter().find(|c| c.method == m && c.setting == s);
    let _ = writeln!(md, "# The paper's Table 1, reproduced\n");
    let _ = writeln!(md, "Made by\n\n```sh\n{}\n```\n", a.command);
    let _ = writeln!(
        md,
        "in **{:.1} s** ({:.1} min) on this project's 2-core machine: {} episodes x {} samples per setting, seed {}, \
         every method on the same episodes with the same starting particles. Collision rule: `{}` for every method.\n",
        secs,
        secs / 60.0,
        a.episodes,
        a.samples,
        a.seed,
        p.on_collision.name()
    );
    let _ = writeln!(md, "## Success rate (%) and KL, with 95% confidence intervals\n");
    let _ = writeln!(md, "Ours (mean over episodes, ± the half-width of the 95% interval). KL is signed: about -6.48 when every particle is on a goal, +23.03 when none is near one.\n");
    let mut head = "| method |".to_string();
    let mut rule = "|---|".to_string();
    for s in suites {
        let _ = write!(head, " {0} success | {0} KL |", s.name());
        rule.push_str("---:|---:|");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    for &m in methods {
        let _ = write!(md, "| {} |", m.label());
        for &s in suites {
            match find(m, s) {
                Some(c) => {
                    let su = &c.summary;
                    let _ = write!(md, " {} ± {} | {:.2} ± {:.2} |", pct(su.success_rate), pct(su.success_ci95), su.kl, su.kl_ci95);
                }
                None => md.push_str(" | |"),
            }
        }
        md.push('\n');
    }
    let _ = writeln!(
        md,
        "\nThe paper's Table 1 (its KL is printed without the sign; its heat-kernel row is its learned model with its sampler):\n"
    );
    let _ = writeln!(md, "| method | uni success | uni KL | multi success | multi KL | unreachable success | unreachable KL |\n|---|---:|---:|---:|---:|---:|---:|");
    for &m in methods {
        if let Some(row) = m.paper() {
            let _ = write!(md, "| {} |", m.label());
            for (succ, kl) in row {
                let _ = write!(md, " {succ} | {kl} |");
            }
            md.push('\n');
        }
    }
    let _ = writeln!(md, "\n## What else happened to the particles\n");
    let _ = writeln!(md, "Collisions: particles that tried at least once to enter an obstacle. No plan: particles RRT* found no path for (they stay at their start). Stranded: particles whose start has no reachable goal (not scored). Both goals (multi): the share of the multi-goal episodes in which each goal got at least {:.0}% of the successful particles. Time: field (network or solver) plus planning, per episode of {} particles.\n", 100.0 * heatplan::evaluation::table::MODE_FLOOR, a.samples);
    let mut head = "| method | reads at inference |".to_string();
    let mut rule = "|---|---|".to_string();
    for s in suites {
        let _ = write!(head, " {0} collisions % | {0} no plan % | {0} stranded | {0} ms |", s.name());
        rule.push_str("---:|---:|---:|---:|");
    }
    let multi = suites.contains(&Setting::Multi);
    if multi {
        head.push_str(" multi: both goals % |");
        rule.push_str("---:|");
    }
    let _ = writeln!(md, "{head}\n{rule}");
    for &m in methods {
        let _ = write!(md, "| {} | {} |", m.label(), m.inputs());
        for &s in suites {
            match find(m, s) {
                Some(c) => {
                    let _ = write!(
                        md,
                        " {:.2} | {:.2} | {} | {:.1} |",
                        100.0 * c.summary.collision_rate,
                        100.0 * c.failed_plan_rate,
                        c.summary.stranded,
                        1000.0 * c.secs_per_episode
                    );
                }
                None => md.push_str(" | | | |"),
            }
        }
        if multi {
            match find(m, Setting::Multi).and_then(|c| c.all_modes_reached) {
                Some(v) => {
                    let _ = write!(md, " {:.0} |", 100.0 * v);
                }
                None => md.push_str(" |"),
            }
        }
        md.push('\n');
    }
    let _ = writeln!(md, "\n## Protocol\n");
    let _ = writeln!(md, "- Heat kernel: the paper's sampler (eps {}, k1 {}, k2 {}, 100 iterations per level); robust: drift clip {} px, wall push {}, k2 {}.", p.heat.eps, p.heat.k1, p.heat.k2, p.heat_robust.drift_clip_px.unwrap_or(0.0), p.heat_robust.wall_push.unwrap_or(0.0), p.heat_robust.k2);
    let _ = writeln!(md, "- Gaussian diffusion: Algorithm 2, `x <- x + eps_i/2 s + sqrt(eps_i) z` with eps {} on the same ten annealed levels, 100 iterations each, then the final denoising step `x <- x + sigma_1^2 s`; the U-net trained on the plain Gaussian kernel (`pretrained/gaussian.bpk`).", p.langevin.eps);
    let _ = writeln!(md, "- Gaussian + RRT*: the same update generates one goal per particle (no collision checks), then RRT* ({} samples, step {} px, goal bias {}, rewiring radius up to {} px) plans from the particle's start; a failed plan leaves it at its start.", p.rrt.max_iters, p.rrt.step_px, p.rrt.goal_bias, p.rrt.radius_px);
    let _ = writeln!(md, "- Analytic-kernel rows: the same two Gaussian baselines on the analytic Gaussian score of the true goals (no network), to tell what the kernel does from what the U-net's error does.");
    let _ = writeln!(md, "- BC: `x <- x + BC(y, x)` for {} steps (Algorithm 1), the U-net trained on the expert's 1 px step along a shortest path to one goal picked at random (`pretrained/bc.bpk`).\n", heatplan::params::BC_STEPS);
    let _ = writeln!(md, "## Figures\n\n![Fig. 4: success rate and KL per method and setting](img/fig4.png)\n\n([SVG](img/fig4.svg); the black diamonds are the paper's values.)\n");
    let _ = writeln!(md, "Plans of episode {} of each setting (paths coloured by the goal reached, red = failed, grey = stranded; circles: the 5 px success radius):\n", a.picture_episode);
    let shown: Vec<Method> = methods.iter().copied().filter(|m| pictures.iter().any(|p| p.1 == *m)).collect();
    let _ = writeln!(
        md,
        "| setting | {} |\n|---|{}",
        shown.iter().map(|m| m.label()).collect::<Vec<_>>().join(" | "),
        "---|".repeat(shown.len())
    );
    for &s in suites {
        let _ = write!(md, "| {} |", s.name());
        for &m in &shown {
            match pictures.iter().find(|p| p.0 == s && p.1 == m) {
                Some(p) => {
                    let _ = write!(md, " ![{} on {}]({}) |", m.label(), s.name(), p.2);
                }
                None => md.push_str(" |"),
            }
        }
        md.push('\n');
    }
    md.push('\n');
    md.push_str(kept.unwrap_or(READING_MARKER));
    if kept.is_none() {
        md.push_str("\n\n## Reading\n\n(Write the reading of this table here; it is kept when the table is made again.)\n");
    }
    md
}
