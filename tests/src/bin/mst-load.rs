//! The load bench: starts a real `mst-server` (with embedded workers kept busy) on
//! loopback and drives it with C concurrent keep-alive clients:
//!
//! 1. submit phase: every client submits jobs back to back → submissions/s;
//! 2. read phase: every client GETs random jobs → GET-job p50/p99 latency;
//! 3. mixed phase: half submit, half GET, at once.
//!
//! `cargo build -p mst-server -p mst-worker && cargo run -p mst-tests --bin mst-load -- [SECS] [CLIENTS]`
//!
//! `MST_LOAD_BACKENDS=sqlite,postgres` runs the phases once per backend in one run: one
//! server on SQLite, then two replicas on one PostgreSQL (`MST_TEST_POSTGRES`, or a
//! throwaway cluster) with the clients spread over both. `MST_LOAD_WORKERS` (embedded
//! workers per server, default 2), `MST_LOAD_K` (candidates per job, default 16) and
//! `MST_LOAD_PG_POOL` (connections per replica, the URL's `max_connections`; default 16).

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use bytes::Bytes;
use http_body_util::{BodyExt, Full};
use hyper_util::client::legacy::Client;
use hyper_util::client::legacy::connect::HttpConnector;
use hyper_util::rt::TokioExecutor;
use mst_tests::{Server, ServerOpts};
use serde_json::json;

type Http = Client<HttpConnector, Full<Bytes>>;

async fn call(http: &Http, method: &str, url: &str, key: &str, body: Option<&'static [u8]>) -> (u16, Bytes) {
    let mut req = hyper::Request::builder().method(method).uri(url).header("authorization", format!("Bearer {key}"));
    if body.is_some() {
        req = req.header("content-type", "application/json");
    }
    let req = req.body(Full::new(Bytes::from_static(body.unwrap_or(b"")))).unwrap();
    match http.request(req).await {
        Ok(res) => {
            let status = res.status().as_u16();
            (status, res.into_body().collect().await.map(|b| b.to_bytes()).unwrap_or_default())
        }
        Err(_) => (0, Bytes::new()),
    }
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() as f64 - 1.0) * p).round() as usize]
}

struct Phase {
    submits: AtomicU64,
    errors: AtomicU64,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let secs: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5.0);
    let clients: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(64);
    let workers: u32 = std::env::var("MST_LOAD_WORKERS").ok().and_then(|s| s.parse().ok()).unwrap_or(2);
    let backends = std::env::var("MST_LOAD_BACKENDS").unwrap_or_else(|_| "sqlite".into());
    for backend in backends.split(',') {
        let opts = ServerOpts {
            embedded_workers: workers,
            max_inflight: 10_000_000,
            lease_ttl_ms: 30_000,
            env: vec![("MST_ADMIN_KEY".into(), "load-bench-admin-key-0123456789abcdef".into())],
            ..ServerOpts::default()
        };
        let (pg, servers) = match backend {
            "sqlite" => (None, vec![Server::start(opts)]),
            "postgres" => {
                let pg = mst_tests::postgres::Postgres::start();
                let mut db = pg.new_database();
                if let Ok(n) = std::env::var("MST_LOAD_PG_POOL") {
                    db.push_str(&format!("?max_connections={n}"));
                }
                let opts = ServerOpts { database: Some(db), ..opts };
                (Some(pg), vec![Server::start(opts.clone()), Server::start(opts)])
            }
            other => panic!("MST_LOAD_BACKENDS: unknown backend '{other}' (sqlite, postgres)"),
        };
        println!("== {backend}: {} server(s), {workers} embedded worker(s) each", servers.len());
        bench(&servers, secs, clients, workers);
        drop(servers);
        drop(pg);
    }
}

fn bench(servers: &[Server], secs: f64, clients: usize, workers: u32) {
    let server = &servers[0];
    let users: Vec<String> = (0..8).map(|i| server.create_user(&format!("load{i}"), "user")).collect();
    let bases: Vec<String> = servers.iter().map(|s| s.url()).collect();
    // A realistic job (default K = 16: 16 task rows per submit); workers stay busy on them.
    let spec: &'static [u8] = Box::leak(
        json!({ "word": "SHARK", "shape": "shark", "candidates": std::env::var("MST_LOAD_K").ok().and_then(|s| s.parse::<u32>().ok()).unwrap_or(16), "top": 1, "iterations": 500 }).to_string().into_bytes().into_boxed_slice(),
    );
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    rt.block_on(async move {
        let http: Http = Client::builder(TokioExecutor::new()).pool_max_idle_per_host(clients).build_http();
        let ids = Arc::new(std::sync::Mutex::new(Vec::<(usize, String)>::new()));

        // 1. Submissions.
        let phase = Arc::new(Phase { submits: AtomicU64::new(0), errors: AtomicU64::new(0) });
        let t0 = Instant::now();
        let end = t0 + Duration::from_secs_f64(secs);
        let mut set = tokio::task::JoinSet::new();
        for c in 0..clients {
            let base = bases[c % bases.len()].clone();
            let (http, users, phase, ids) = (http.clone(), users.clone(), phase.clone(), ids.clone());
            set.spawn(async move {
                let u = c % users.len();
                while Instant::now() < end {
                    let (status, body) = call(&http, "POST", &format!("{base}/v1/jobs"), &users[u], Some(spec)).await;
                    if status == 201 {
                        phase.submits.fetch_add(1, Ordering::Relaxed);
                        if let Ok(v) = serde_json::from_slice::<serde_json::Value>(&body) {
                            ids.lock().unwrap().push((u, v["id"].as_str().unwrap_or_default().to_string()));
                        }
                    } else {
                        phase.errors.fetch_add(1, Ordering::Relaxed);
                    }
                }
            });
        }
        while set.join_next().await.is_some() {}
        let el = t0.elapsed().as_secs_f64();
        let n = phase.submits.load(Ordering::Relaxed);
        println!(
            "submit: {n} jobs in {el:.2}s = {:.0} submissions/s ({} errors), {clients} clients, {workers} busy embedded workers",
            n as f64 / el,
            phase.errors.load(Ordering::Relaxed)
        );

        // 2. Reads.
        let ids: Arc<Vec<(usize, String)>> = Arc::new(ids.lock().unwrap().clone());
        let lat = read_phase(&http, &bases, &users, &ids, clients, secs, None).await;
        println!("get:    {} GETs in {secs:.1}s = {:.0}/s, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms", lat.len(), lat.len() as f64 / secs, pct(&lat, 0.5), pct(&lat, 0.99), pct(&lat, 1.0));

        // 3. Mixed: half the clients submit while the other half read.
        let phase = Arc::new(Phase { submits: AtomicU64::new(0), errors: AtomicU64::new(0) });
        let lat = read_phase(&http, &bases, &users, &ids, clients, secs, Some((spec, phase.clone()))).await;
        let n = phase.submits.load(Ordering::Relaxed);
        println!(
            "mixed:  {:.0} submissions/s with {} GETs/s alongside: GET p50 {:.2} ms, p99 {:.2} ms",
            n as f64 / secs,
            (lat.len() as f64 / secs) as u64,
            pct(&lat, 0.5),
            pct(&lat, 0.99)
        );
        let m = call(&http, "GET", &format!("{}/metrics", bases[0]), &users[0], None).await.1;
        let m = String::from_utf8_lossy(&m);
        for l in m.lines().filter(|l| l.starts_with("mst_queue_depth") || l.starts_with("mst_tasks_leased_total") || l.starts_with("mst_tasks_completed_total")) {
            println!("  {l}");
        }
    });
}

/// GET random jobs for `secs` from `clients` clients (or half of them, the other half
/// submitting, when `submit` is given); returns sorted GET latencies in ms.
async fn read_phase(
    http: &Http,
    bases: &[String],
    users: &[String],
    ids: &Arc<Vec<(usize, String)>>,
    clients: usize,
    secs: f64,
    submit: Option<(&'static [u8], Arc<Phase>)>,
) -> Vec<f64> {
    let end = Instant::now() + Duration::from_secs_f64(secs);
    let mut set = tokio::task::JoinSet::new();
    for c in 0..clients {
        let base = bases[c % bases.len()].clone();
        let (http, users, ids, submit) = (http.clone(), users.to_vec(), ids.clone(), submit.clone());
        set.spawn(async move {
            let mut lat = Vec::new();
            let mut x: u64 = 0x9E3779B97F4A7C15 ^ c as u64;
            while Instant::now() < end {
                if let (Some((spec, phase)), true) = (&submit, c % 2 == 0) {
                    let (status, _) =
                        call(&http, "POST", &format!("{base}/v1/jobs"), &users[c % users.len()], Some(spec)).await;
                    if status == 201 {
                        phase.submits.fetch_add(1, Ordering::Relaxed);
                    }
                    continue;
                }
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let (u, id) = &ids[(x % ids.len() as u64) as usize];
                let t = Instant::now();
                let (status, _) = call(&http, "GET", &format!("{base}/v1/jobs/{id}"), &users[*u], None).await;
                if status == 200 {
                    lat.push(t.elapsed().as_secs_f64() * 1000.0);
                }
            }
            lat
        });
    }
    let mut all = Vec::new();
    while let Some(Ok(l)) = set.join_next().await {
        all.extend(l);
    }
    all.sort_by(|a, b| a.total_cmp(b));
    all
}
