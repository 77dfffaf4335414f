//! `mst shapes`: the built-in silhouettes, all of them or those a word finds.

use anyhow::{Result, bail};
use mst::mask::shapes;

#[derive(clap::Args)]
pub(crate) struct ShapesArgs {
    /// Only the shapes this word or phrase finds, best first: by name, synonym,
    /// or CLDR name or keyword in English, Chinese, Japanese, Korean or Arabic.
    #[arg(long, value_name = "WORD")]
    pub search: Option<String>,
    /// At most this many results of a search.
    #[arg(long, default_value_t = 20)]
    pub limit: usize,
}

pub(crate) fn shapes(a: ShapesArgs) -> Result<()> {
    let Some(q) = a.search else {
        for s in shapes::all() {
            println!("{:<28} {}  {}", s.name, s.emoji, s.synonyms.join(", "));
        }
        return Ok(());
    };
    let hits = shapes::search(&q);
    if hits.is_empty() {
        let close = match shapes::concept(&q) {
            Ok(h) => format!("; as a concept it would be '{}'", h.shape.name),
            Err(e) => format!(" ({e})"),
        };
        bail!("no built-in shape matches '{}'{close}", q.trim());
    }
    for h in hits.iter().take(a.limit) {
        let names: Vec<String> =
            h.shape.labels.iter().filter(|l| !l.name.is_empty()).map(|l| format!("{}:{}", l.lang, l.name)).collect();
        println!("{:<28} {}  {:<8} {}", h.shape.name, h.shape.emoji, h.matched.as_str(), names.join("  "));
    }
    if hits.len() > a.limit {
        println!("… {} more (--limit)", hits.len() - a.limit);
    }
    Ok(())
}
