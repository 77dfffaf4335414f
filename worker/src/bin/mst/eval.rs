//! `mst eval`: the suite through the whole pipeline, read back, reported.

use anyhow::{Context, Result, bail};
use clap::Args;
use mst::eval::{self, EntryResult, EvalSettings, Language, Readers};
use serde_json::json;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub(crate) struct EvalArgs {
    /// A suite file (TOML or JSON: entries of word, language, concept, shape or mask, font);
    /// default: the built-in 6 concepts × 5 languages.
    #[arg(long)]
    pub suite: Option<PathBuf>,
    /// Use DIR/<concept>.png (or .jpg, .jpeg, .webp) as every entry's mask.
    #[arg(long)]
    pub masks: Option<PathBuf>,
    /// Fewer candidates and iterations (8 × 300 global, 2 × 150 local), for CI.
    #[arg(long)]
    pub quick: bool,
    /// Only these languages (english, chinese, japanese, korean, arabic); repeatable.
    #[arg(long = "language", value_parser = parse_language)]
    pub languages: Vec<Language>,
    /// Global candidates per entry (default 32, 8 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub candidates: Option<u32>,
    /// How many of the best are refined (default 4, 2 with --quick).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=256))]
    pub top: Option<u32>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Global-level settings as JSON, merged over the defaults (as for `mst run`).
    #[arg(long)]
    pub settings: Option<String>,
    /// Local-level settings as JSON, merged over the defaults.
    #[arg(long)]
    pub local_settings: Option<String>,
    /// Output folder: report.md, report.json, sheet-<language>.png, finals.png (every final
    /// beside its mask), and lines/ (what the readers saw).
    #[arg(long, default_value = "eval")]
    pub out: PathBuf,
}

fn parse_language(s: &str) -> Result<Language, String> {
    serde_json::from_value(json!(s.to_lowercase()))
        .map_err(|_| format!("unknown language '{s}' (english, chinese, japanese, korean, arabic)"))
}

pub(crate) fn eval(a: EvalArgs) -> Result<()> {
    let mut entries = match &a.suite {
        Some(p) => eval::load_suite(p)?,
        None => eval::default_suite(),
    };
    if !a.languages.is_empty() {
        entries.retain(|e| a.languages.contains(&e.language));
        if entries.is_empty() {
            bail!("the suite has no entries in the languages asked for");
        }
    }
    let mut skipped = Vec::new();
    if let Some(dir) = &a.masks {
        skipped = eval::with_masks_from(&mut entries, dir)?;
        if !skipped.is_empty() {
            eprintln!("note: {} has no mask for {}; those entries are skipped", dir.display(), skipped.join(", "));
        }
    }
    let mut s = if a.quick { EvalSettings::quick() } else { EvalSettings::full() };
    s.candidates = a.candidates.unwrap_or(s.candidates);
    s.top = a.top.unwrap_or(s.top);
    s.seed = a.seed;
    if let Some(j) = &a.settings {
        s.global = merged(&s.global, j).context("--settings is not valid global-settings JSON")?;
    }
    if let Some(j) = &a.local_settings {
        s.local = merged(&s.local, j).context("--local-settings is not valid local-settings JSON")?;
    }
    if s.top > s.candidates {
        bail!("--top must be between 1 and the number of candidates ({})", s.candidates);
    }
    // Every word and mask is checked before anything runs or is written.
    for e in &entries {
        e.input().validate(s.global.resolution).with_context(|| format!("suite entry {}", e.word))?;
    }
    let mut readers = Readers::load().map_err(anyhow::Error::msg).context("mst eval reads results back")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;

    let mut results: Vec<EntryResult> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let r = eval::evaluate(e, &s, &mut readers)?;
        let pp = r.refined.ppocr.as_ref().map_or("—".to_owned(), |p| format!("{:?}", p.text));
        eprintln!(
            "[{}/{}] {} ({}, {}): hull IoU {:.3} -> {:.3} -> {:.3}; final read PP-OCR {pp}, tesseract {:?}; {:.1} s",
            i + 1,
            entries.len(),
            e.word,
            e.language.name(),
            e.concept,
            r.baseline.hull_iou,
            r.global.hull_iou,
            r.refined.hull_iou,
            r.refined.tesseract.text,
            r.times.total_ms / 1e3
        );
        if let Some(kept) = &r.results {
            std::fs::create_dir_all(a.out.join("lines"))?;
            for (stage, line) in ["baseline", "global", "final"].iter().zip(&kept.lines) {
                let name = format!("{}-{}-{stage}.png", e.language.name().to_lowercase(), e.concept);
                line.save(a.out.join("lines").join(name))?;
            }
        }
        results.push(r);
    }

    let command = std::iter::once("mst".to_owned()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ");
    let readers_note = format!("PP-OCRv6 small (rapidocr 3.10.0) through ONNX Runtime; {}", tesseract_version());
    let mut md = eval::markdown(&results, &s, &command, &readers_note);
    if !skipped.is_empty() {
        md.push_str(&format!("\nSkipped (no mask in --masks): {}.\n", skipped.join(", ")));
    }
    std::fs::write(a.out.join("report.md"), md)?;
    let summary = eval::summarise(&results);
    let report = json!({ "command": command, "settings": s, "summary": summary, "entries": results });
    std::fs::write(a.out.join("report.json"), serde_json::to_string_pretty(&report)?)?;
    for lang in Language::ALL {
        let rows: Vec<&EntryResult> = results.iter().filter(|r| r.entry.language == lang).collect();
        if !rows.is_empty() {
            let name = format!("sheet-{}.png", lang.name().to_lowercase());
            std::fs::write(a.out.join(name), eval::language_sheet(&rows, 144))?;
        }
    }
    std::fs::write(a.out.join("finals.png"), eval::finals_sheet(&results, 128, 5))?;
    let all = &summary.all;
    println!(
        "{} entries: final hull IoU {:.3} (baseline {:.3}); tesseract read {:.2} (baseline {:.2}); wrote {}",
        results.len(),
        all.refined.hull_iou,
        all.baseline.hull_iou,
        all.refined.tesseract_exact,
        all.baseline.tesseract_exact,
        a.out.join("report.md").display()
    );
    Ok(())
}

fn tesseract_version() -> String {
    std::process::Command::new("tesseract")
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8_lossy(&o.stdout).lines().next().map(str::to_owned))
        .unwrap_or_else(|| "tesseract".into())
}

/// `base` with the JSON object `patch` merged over it, key by key.
fn merged<T: serde::Serialize + serde::de::DeserializeOwned>(base: &T, patch: &str) -> Result<T> {
    fn merge(a: &mut serde_json::Value, b: serde_json::Value) {
        match (a, b) {
            (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
                for (k, v) in b {
                    merge(a.entry(k).or_insert(serde_json::Value::Null), v);
                }
            }
            (a, b) => *a = b,
        }
    }
    let mut v = serde_json::to_value(base)?;
    merge(&mut v, serde_json::from_str(patch)?);
    Ok(serde_json::from_value(v)?)
}
