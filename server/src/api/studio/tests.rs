//! The embedded file table against the studio folder: a module added to the folder
//! but not to `FILES`, or an import of a file that is not served, fails here rather
//! than as a blank page in the browser.

use super::*;

fn studio_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studio")
}

/// The relative specifiers of a module's static `import … from './x.js'` lines.
fn imports(src: &str) -> Vec<&str> {
    src.lines().filter(|l| l.starts_with("import ")).filter_map(|l| l.split(['\'', '"']).nth(1)).collect()
}

#[test]
fn every_module_in_the_folder_is_served() {
    let mut on_disk: Vec<String> = std::fs::read_dir(studio_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".js"))
        .collect();
    on_disk.sort();
    let mut served: Vec<String> = FILES.iter().filter(|(_, _, ct)| *ct == JS).map(|(n, _, _)| n.to_string()).collect();
    served.sort();
    assert_eq!(on_disk, served);
}

#[test]
fn every_import_names_a_served_module_by_relative_url() {
    let mut seen = 0;
    for (name, body, ct) in FILES {
        if *ct != JS {
            continue;
        }
        for spec in imports(body) {
            seen += 1;
            let file = spec.strip_prefix("./").unwrap_or_else(|| panic!("{name} imports {spec}: not ./NAME"));
            assert!(!file.contains('/') && !file.contains('?'), "{name} imports {spec}: the version is in the path");
            assert!(lookup(&page().version, file).is_some(), "{name} imports {spec}, which is not served");
        }
    }
    assert!(seen >= 10, "the import scan found only {seen} imports");
}

#[test]
fn the_page_names_every_file_under_the_version() {
    let p = page();
    assert_eq!(p.version.len(), 16);
    assert!(!p.html.contains("{{"), "a placeholder is left in the page");
    let prefix = format!("/studio/{}/", p.version);
    let urls: Vec<&str> = p.html.match_indices("/studio/").map(|(i, _)| &p.html[i..]).collect();
    assert!(urls.len() >= FILES.len(), "{} studio URLs in the page", urls.len());
    for u in urls {
        assert!(u.starts_with(&prefix), "unversioned URL in the page: {}", &u[..u.len().min(40)]);
        let file = u[prefix.len()..].split('"').next().unwrap();
        assert!(lookup(&p.version, file).is_some(), "the page names {file}, which is not served");
    }
    for (name, _, ct) in FILES {
        if *ct == JS {
            assert!(p.html.contains(&format!("{prefix}{name}\"")), "{name} is neither loaded nor preloaded");
        }
    }
}

#[test]
fn another_version_or_name_is_not_found() {
    let v = &page().version;
    assert_eq!(lookup(v, "main.js").map(|(_, ct)| ct), Some(JS));
    assert!(lookup("0123456789abcdef", "main.js").is_none());
    assert!(lookup(v, "app.js").is_none());
    assert!(lookup(v, "package.json").is_none(), "node's marker file is not part of the page");
}
