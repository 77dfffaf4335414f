//! Finding a shape through the API: `/v1/shapes` pages and searches the library in
//! five languages, and a job may name a free-text `concept` instead of a shape.

use mst_tests::{Server, ServerOpts, ellipse_png, multipart};
use serde_json::{Value, json};
use std::collections::HashSet;

/// `s` percent-encoded for a query string (UTF-8 bytes; unreserved characters kept).
fn enc(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

fn page(server: &Server, query: &str) -> Value {
    let r = server.get(&format!("/v1/shapes{query}"), None).unwrap();
    assert_eq!(r.status, 200, "{query}: {}", r.text());
    r.json()
}

/// Every page of `path` (which already has a `?`), following `next_cursor`.
fn every_page(server: &Server, path: &str) -> (Vec<Value>, u64, usize) {
    let (mut all, mut pages, mut cursor) = (Vec::new(), 0, None::<String>);
    let mut total;
    loop {
        let c = cursor.as_deref().map(|c| format!("&cursor={c}")).unwrap_or_default();
        let p = page(server, &format!("{path}{c}"));
        total = p["total"].as_u64().unwrap();
        all.extend(p["shapes"].as_array().unwrap().iter().cloned());
        pages += 1;
        match p["next_cursor"].as_str() {
            Some(next) => cursor = Some(next.to_string()),
            None => break,
        }
    }
    (all, total, pages)
}

fn names(shapes: &[Value]) -> Vec<&str> {
    shapes.iter().map(|s| s["name"].as_str().unwrap()).collect()
}

#[test]
fn the_catalogue_pages_through_a_thousand_shapes_and_searches_five_languages() {
    let server = Server::start(ServerOpts::default());
    let first = page(&server, "");
    assert_eq!(first["shapes"].as_array().unwrap().len(), 50, "the default page");
    assert_eq!(first["shapes"][0]["name"], "shark", "the hand-picked shapes come first");
    assert_eq!(first["next_cursor"], "50");
    assert!(first["shapes"][0]["names"]["zh"].is_string() && first["shapes"][0]["keywords"]["ar"].is_array());

    let (all, total, pages) = every_page(&server, "?limit=200");
    assert!(total >= 1000, "{total} shapes");
    assert_eq!(all.len() as u64, total);
    assert_eq!(pages, (total as usize).div_ceil(200));
    let unique: HashSet<&str> = names(&all).into_iter().collect();
    assert_eq!(unique.len(), all.len(), "each shape once over the pages");

    for (q, want) in [("狐狸", "fox"), ("고양이", "cat"), ("teapot", "teapot"), ("サメ", "shark"), ("قطة", "cat")]
    {
        let p = page(&server, &format!("?q={}", enc(q)));
        assert_eq!(p["shapes"][0]["name"], want, "{q}: {p}");
        assert_eq!(p["shapes"][0]["matched"], "name", "{q}");
    }

    // A search pages like the list: small pages add up to the one large page, in order.
    let (small, total, pages) = every_page(&server, "?q=cat&limit=3");
    let big = page(&server, "?q=cat&limit=200");
    assert_eq!(names(&small), names(big["shapes"].as_array().unwrap()));
    assert_eq!(total as usize, small.len());
    assert!(pages >= 3, "{pages} pages of {total}");
    let order = ["name", "synonym", "keyword", "prefix", "partial"];
    let kinds: Vec<usize> =
        small.iter().map(|s| order.iter().position(|k| *k == s["matched"].as_str().unwrap()).unwrap()).collect();
    assert!(kinds.is_sorted(), "ranked by how each matched: {kinds:?}");
    assert_eq!(small[0]["name"], "cat");

    // Thumbnails of names with spaces and apostrophes work through their links.
    let shoes = page(&server, "?q=shoe&limit=200");
    let odd: Vec<&Value> =
        shoes["shapes"].as_array().unwrap().iter().filter(|s| s["name"].as_str().unwrap().contains('\'')).collect();
    assert!(!odd.is_empty(), "a name with an apostrophe: {shoes}");
    for s in odd {
        let t = server.get(s["thumbnail"].as_str().unwrap(), None).unwrap();
        assert_eq!(t.status, 200, "{s}");
        assert!(t.body.starts_with(b"\x89PNG"));
    }

    assert_eq!(page(&server, "?q=qqqqzzzz")["shapes"], json!([]));
    assert_eq!(page(&server, "?q=qqqqzzzz")["total"], 0);
    for (query, code) in [
        ("?limit=0", "invalid_query"),
        ("?limit=201", "invalid_query"),
        ("?limit=ten", "invalid_query"),
        ("?cursor=abc", "invalid_cursor"),
        ("?cursor=0", "invalid_cursor"),
        ("?colour=red", "invalid_query"),
    ] {
        let r = server.get(&format!("/v1/shapes{query}"), None).unwrap();
        assert_eq!((r.status, r.code().as_str()), (400, code), "{query}");
    }
    let long = "a".repeat(101);
    assert_eq!(server.get(&format!("/v1/shapes?q={long}"), None).unwrap().status, 400);
    // Past the end: an empty last page.
    let past = page(&server, "?cursor=100000");
    assert_eq!((past["shapes"].as_array().unwrap().len(), past["next_cursor"].is_null()), (0, true));

    let doc = server.get("/v1/openapi.json", None).unwrap().json();
    let params: Vec<&str> = doc["paths"]["/v1/shapes"]["get"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(params, ["q", "cursor", "limit"]);
    assert!(doc["components"]["schemas"]["JobSpec"]["properties"]["concept"].is_object());
}

#[test]
fn a_job_may_name_a_concept_and_says_which_shape_it_got() {
    let server = Server::start(ServerOpts::default());
    let key = server.create_user("alice", "user");
    let base = json!({ "word": "TEA", "candidates": 2, "top": 1, "iterations": 10 });
    let with = |extra: Value| {
        let mut s = base.clone();
        s.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
        s
    };
    let job = server.submit(&key, &with(json!({ "concept": "a big teapot" })));
    assert_eq!(job["mask"], "shape:teapot", "{job}");
    let id = job["id"].as_str().unwrap();
    assert_eq!(server.job(id, &key)["mask"], "shape:teapot");
    let mask = server.call("GET", &format!("/v1/jobs/{id}/mask.png"), Some(&key), &[], b"");
    assert_eq!(mask.status, 200);
    let fox = server.submit(&key, &with(json!({ "concept": "一只狐狸" })));
    assert_eq!(fox["mask"], "shape:fox");

    let jobs = server.stats()["jobs"].clone();
    let refused = |spec: Value, status: u16, code: &str| {
        let r = server.post_json("/v1/jobs", &key, &spec);
        assert_eq!((r.status, r.code().as_str()), (status, code), "{spec}: {}", r.text());
        r.json()["error"]["message"].as_str().unwrap().to_string()
    };
    let msg = refused(with(json!({ "concept": "sharkk qqzz" })), 422, "unknown_shape");
    assert!(msg.contains("close names") && msg.contains("shark"), "{msg}");
    refused(with(json!({ "concept": "qqqqzzzz" })), 422, "unknown_shape");
    let msg = refused(with(json!({ "concept": "teapot", "shape": "shark" })), 422, "invalid_field");
    assert!(msg.contains("'concept'"), "{msg}");
    refused(with(json!({ "concept": "  " })), 422, "invalid_field");
    refused(with(json!({ "concept": "x".repeat(101) })), 422, "invalid_field");
    // A concept and an uploaded mask: one too many as well.
    let spec = json!({ "word": "TEA", "concept": "teapot" }).to_string();
    let png = ellipse_png(64);
    let (ct, body) =
        multipart(&[("spec", None, "application/json", spec.as_bytes()), ("mask", Some("m.png"), "image/png", &png)]);
    let r = server.call("POST", "/v1/jobs", Some(&key), &[("Content-Type", &ct)], &body);
    assert_eq!((r.status, r.code().as_str()), (422, "invalid_field"), "{}", r.text());
    assert_eq!(server.stats()["jobs"], jobs, "refused jobs store nothing");

    // `shape` still takes exact names and synonyms only.
    assert_eq!(server.submit(&key, &with(json!({ "shape": "bunny" })))["mask"], "shape:rabbit");
    let r = server.post_json("/v1/jobs", &key, &with(json!({ "shape": "a big teapot" })));
    assert_eq!((r.status, r.code().as_str()), (422, "unknown_shape"));
}
