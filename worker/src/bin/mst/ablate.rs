//! `mst ablate`: the local level with every term and without each, read back.

use anyhow::{Context, Result, bail};
use clap::Args;
use mst::eval::{self, Readers};
use mst::global::GlobalSettings;
use mst::local::LocalSettings;
use serde_json::json;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub(crate) struct AblateArgs {
    /// A suite file (as for `mst eval`); default: SHARK, 鲨鱼, うさぎ, 고양이, جمل.
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Seeds per word (0, 1, …): one global candidate each.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(1..=64))]
    pub seeds: u64,
    /// Fewer iterations (300 global, 150 local), for a quick look.
    #[arg(long)]
    pub quick: bool,
    /// Output folder: ablation.md and ablation.json.
    #[arg(long, default_value = "eval/ablation")]
    pub out: PathBuf,
}

pub(crate) fn ablate(a: AblateArgs) -> Result<()> {
    let entries = match &a.suite {
        Some(p) => eval::load_suite(p)?,
        None => eval::engine_words(),
    };
    if entries.is_empty() {
        bail!("the suite has no entries");
    }
    let (mut g, mut l) = (GlobalSettings::default(), LocalSettings::default());
    if a.quick {
        g.iterations = 300;
        l.iterations = 150;
        l.check_every = 50;
    }
    let mut readers = Readers::load().map_err(anyhow::Error::msg).context("mst ablate reads results back")?;
    let mut rows = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let row = eval::ablate(e, a.seeds, &g, &l, &mut readers)
            .map_err(anyhow::Error::msg)
            .with_context(|| e.word.clone())?;
        let exact = |v: usize| row.seeds.iter().filter(|s| s.refined[v].read.exact).count();
        eprintln!(
            "[{}/{}] {}: read {}/{} global, {} with every term",
            i + 1,
            entries.len(),
            e.word,
            row.seeds.iter().filter(|s| s.global_read.exact).count(),
            a.seeds,
            exact(0)
        );
        rows.push(row);
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let command = std::iter::once("mst".to_owned()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
    std::fs::write(a.out.join("ablation.md"), eval::ablation_markdown(&rows, &command))?;
    let report = json!({ "command": command, "global": g, "local": l, "variants": eval::VARIANTS, "rows": rows });
    std::fs::write(a.out.join("ablation.json"), serde_json::to_string_pretty(&report)?)?;
    println!("wrote {}", a.out.join("ablation.md").display());
    Ok(())
}
