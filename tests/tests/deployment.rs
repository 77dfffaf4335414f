//! The deployment files in `deploy/` (Dockerfiles, compose, Kubernetes) cannot be run
//! here: no container runtime, no cluster. This keeps them honest instead: every YAML
//! parses; every command, flag and environment variable they give `mst-server` or
//! `mst-worker` is accepted by the real binary (`--check-config`, `--help`); ports and
//! probe paths are the server's (a real server answers them); the KEDA queue queries run
//! on a real migrated PostgreSQL; and compose and Kubernetes agree with each other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use mst_tests::postgres::Postgres;
use mst_tests::procs::bin;
use mst_tests::{Server, ServerOpts};
use serde::Deserialize;
use serde_json::Value;

fn deploy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy")
}

/// Every document of a YAML file, anchors and merge keys (`<<`) resolved.
fn yaml_docs(path: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_yaml_ng::Deserializer::from_str(&text)
        .map(|doc| {
            let mut v = serde_yaml_ng::Value::deserialize(doc)
                .unwrap_or_else(|e| panic!("{} does not parse: {e}", path.display()));
            v.apply_merge().unwrap_or_else(|e| panic!("{}: merge keys: {e}", path.display()));
            serde_json::to_value(v).expect("YAML as JSON")
        })
        .collect()
}

fn strs(v: &Value) -> Vec<String> {
    v.as_array().map(|a| a.iter().map(|s| s.as_str().expect("a string").to_string()).collect()).unwrap_or_default()
}

/// `${NAME:?message}` and `${NAME}` in compose values, filled with a sample value.
fn substitute(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while let Some(i) = rest.find("${") {
        out.push_str(&rest[..i]);
        let end = rest[i..].find('}').expect("closed ${") + i;
        let name = rest[i + 2..end].split([':', '-']).next().unwrap();
        out.push_str(match name {
            "MST_ADMIN_KEY" => "sample-admin-key-0123456789abcdef",
            _ => "sample-value",
        });
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

/// The environment variables a binary accepts: its flags' (`[env: NAME=]` in `--help`)
/// and those its help lists besides.
fn accepted_env(binary: &str) -> BTreeSet<String> {
    let out = Command::new(bin(binary)).arg("--help").output().expect("--help");
    let help = String::from_utf8_lossy(&out.stdout).to_string();
    let mut names = BTreeSet::new();
    for word in help.split(|c: char| !(c.is_ascii_uppercase() || c == '_' || c.is_ascii_digit())) {
        if (word.starts_with("MST_") || word == "RUST_LOG" || word == "ORT_DYLIB_PATH") && word.len() > 4 {
            names.insert(word.to_string());
        }
    }
    assert!(names.len() >= 4, "{binary} --help lists its environment:\n{help}");
    names
}

/// A container as both files describe it.
#[derive(Debug)]
struct Container {
    origin: String,
    command: Vec<String>,
    env: BTreeMap<String, String>,
}

impl Container {
    fn binary(&self) -> &str {
        &self.command[0]
    }

    /// Runs the binary with `--check-config`, these arguments and only this environment.
    fn check(&self, accepted: &BTreeMap<&str, BTreeSet<String>>) {
        let binary = self.binary();
        let known = accepted.get(binary).unwrap_or_else(|| panic!("{}: unknown binary {binary}", self.origin));
        for name in self.env.keys() {
            let runtime = name.starts_with("NVIDIA_");
            assert!(
                runtime || known.contains(name),
                "{}: {binary} does not read {name} (it reads {known:?})",
                self.origin
            );
        }
        let out = Command::new(bin(binary))
            .args(&self.command[1..])
            .arg("--check-config")
            .env_clear()
            .envs(&self.env)
            .output()
            .expect("run");
        assert!(
            out.status.success(),
            "{}: {binary} {:?} refused its configuration: {}{}",
            self.origin,
            &self.command[1..],
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

fn compose() -> Value {
    let docs = yaml_docs(&deploy().join("compose.yaml"));
    assert_eq!(docs.len(), 1);
    docs.into_iter().next().unwrap()
}

fn compose_containers(c: &Value) -> BTreeMap<String, Container> {
    let mut out = BTreeMap::new();
    for (name, svc) in c["services"].as_object().unwrap() {
        if !svc["image"].as_str().unwrap_or_default().starts_with("mstypography") {
            continue;
        }
        let env = svc["environment"]
            .as_object()
            .unwrap_or_else(|| panic!("compose {name}: environment as a map"))
            .iter()
            .map(|(k, v)| (k.clone(), substitute(v.as_str().unwrap_or(&v.to_string()))))
            .collect();
        out.insert(name.clone(), Container { origin: format!("compose {name}"), command: strs(&svc["command"]), env });
    }
    out
}

fn k8s_docs() -> Vec<(String, Value)> {
    let dir = deploy().join("k8s");
    let kustomization = yaml_docs(&dir.join("kustomization.yaml")).remove(0);
    let mut out = Vec::new();
    for file in strs(&kustomization["resources"]) {
        for doc in yaml_docs(&dir.join(&file)) {
            out.push((file.clone(), doc));
        }
    }
    out
}

fn of_kind<'a>(docs: &'a [(String, Value)], kind: &str) -> Vec<&'a Value> {
    docs.iter().filter(|(_, d)| d["kind"] == kind).map(|(_, d)| d).collect()
}

fn k8s_containers(docs: &[(String, Value)]) -> BTreeMap<String, (Container, Value)> {
    let secret = of_kind(docs, "Secret")[0];
    let mut out = BTreeMap::new();
    for d in of_kind(docs, "Deployment") {
        let name = d["metadata"]["name"].as_str().unwrap().to_string();
        let c = &d["spec"]["template"]["spec"]["containers"][0];
        let mut env = BTreeMap::new();
        for e in c["env"].as_array().unwrap() {
            let key = e["name"].as_str().unwrap().to_string();
            let value = if let Some(v) = e["value"].as_str() {
                v.to_string()
            } else if let Some(r) = e["valueFrom"]["secretKeyRef"].as_object() {
                let (sname, skey) = (r["name"].as_str().unwrap(), r["key"].as_str().unwrap());
                assert_eq!(sname, secret["metadata"]["name"], "{name}: {key} from an unknown secret");
                let v = secret["stringData"][skey].as_str();
                v.unwrap_or_else(|| panic!("{name}: secret key {skey} is not in secret.yaml")).to_string()
            } else {
                assert!(e["valueFrom"]["fieldRef"].is_object(), "{name}: {key} has no value");
                format!("{name}-pod")
            };
            env.insert(key, value);
        }
        let mut command = strs(&c["command"]);
        command.extend(strs(&c["args"]));
        out.insert(name.clone(), (Container { origin: format!("k8s {name}"), command, env }, c.clone()));
    }
    out
}

fn accepted() -> BTreeMap<&'static str, BTreeSet<String>> {
    BTreeMap::from([("mst-server", accepted_env("mst-server")), ("mst-worker", accepted_env("mst-worker"))])
}

fn port_of_bind(env: &BTreeMap<String, String>) -> u16 {
    env.get("MST_BIND").expect("MST_BIND").rsplit(':').next().unwrap().parse().unwrap()
}

#[test]
fn compose_and_kubernetes_run_the_binaries_as_they_accept() {
    let accepted = accepted();
    let c = compose();
    let from_compose = compose_containers(&c);
    assert!(from_compose.len() >= 4, "two servers and two worker pools: {:?}", from_compose.keys());
    for container in from_compose.values() {
        container.check(&accepted);
    }
    let docs = k8s_docs();
    let from_k8s = k8s_containers(&docs);
    assert_eq!(from_k8s.keys().collect::<Vec<_>>(), ["mst-server", "mst-worker-cpu", "mst-worker-gpu"]);
    for (container, _) in from_k8s.values() {
        container.check(&accepted);
    }

    // Compose: servers listen where their ports and health checks say, workers talk to a
    // server service on that port, the GPU worker reserves an NVIDIA device.
    let services = c["services"].as_object().unwrap();
    let servers: Vec<&String> = from_compose.keys().filter(|n| from_compose[*n].binary() == "mst-server").collect();
    assert_eq!(servers.len(), 2, "two server replicas");
    for name in &servers {
        let port = port_of_bind(&from_compose[*name].env);
        let ports = strs(&services[name.as_str()]["ports"]);
        assert!(ports.iter().all(|p| p.ends_with(&format!(":{port}"))), "{name}: {ports:?} vs {port}");
        let check = strs(&services[name.as_str()]["healthcheck"]["test"]).join(" ");
        assert!(check.contains(&format!("127.0.0.1:{port}/readyz")), "{name}: {check}");
        assert!(from_compose[*name].env["MST_DATABASE_URL"].starts_with("postgres://"), "{name} on PostgreSQL");
    }
    for (name, w) in from_compose.iter().filter(|(_, w)| w.binary() == "mst-worker") {
        let server = w.env["MST_SERVER"].trim_start_matches("http://");
        let (host, port) = server.split_once(':').unwrap();
        assert!(servers.iter().any(|s| s.as_str() == host), "{name}: MST_SERVER {host} is a server service");
        assert_eq!(port.parse::<u16>().unwrap(), port_of_bind(&from_compose[host].env), "{name}");
    }
    let gpu = &services["worker-gpu"];
    let devices = &gpu["deploy"]["resources"]["reservations"]["devices"][0];
    assert_eq!(devices["driver"], "nvidia");
    assert!(strs(&devices["capabilities"]).contains(&"gpu".to_string()));
    assert!(from_compose["worker-gpu"].env["NVIDIA_DRIVER_CAPABILITIES"].contains("graphics"), "Vulkan for wgpu");
    assert!(gpu["build"]["dockerfile"].as_str().unwrap().ends_with("Dockerfile.gpu"));
    assert_eq!(services["postgres"]["image"].as_str().map(|i| i.starts_with("postgres:")), Some(true));

    // Kubernetes: probes on the named port the server listens on, the Service targets
    // it, the PDB selects the server pods, the GPU pool asks for GPUs where they are.
    let (server, spec) = &from_k8s["mst-server"];
    let port = port_of_bind(&server.env);
    let ports = spec["ports"].as_array().unwrap();
    assert_eq!(ports[0]["containerPort"], port);
    let port_name = ports[0]["name"].as_str().unwrap();
    assert_eq!(spec["readinessProbe"]["httpGet"]["path"], "/readyz");
    assert_eq!(spec["livenessProbe"]["httpGet"]["path"], "/healthz");
    for probe in ["readinessProbe", "livenessProbe"] {
        assert_eq!(spec[probe]["httpGet"]["port"], port_name, "{probe}");
    }
    let service = of_kind(&docs, "Service")[0];
    assert_eq!(service["spec"]["ports"][0]["targetPort"], port_name);
    let labels = &of_kind(&docs, "Deployment")[0]["spec"]["template"]["metadata"]["labels"];
    assert_eq!(&service["spec"]["selector"], labels);
    assert_eq!(&of_kind(&docs, "PodDisruptionBudget")[0]["spec"]["selector"]["matchLabels"], labels);
    let svc_url =
        format!("http://{}:{}", service["metadata"]["name"].as_str().unwrap(), service["spec"]["ports"][0]["port"]);
    for w in ["mst-worker-cpu", "mst-worker-gpu"] {
        assert_eq!(from_k8s[w].0.env["MST_SERVER"], svc_url, "{w} talks to the Service");
    }
    let (gpu, gpu_spec) = &from_k8s["mst-worker-gpu"];
    assert!(gpu.command.contains(&"--gpu".to_string()) || gpu.env.contains_key("MST_GPU"));
    assert_eq!(gpu_spec["resources"]["limits"]["nvidia.com/gpu"], 1);
    let pod = &of_kind(&docs, "Deployment").into_iter().find(|d| d["metadata"]["name"] == "mst-worker-gpu").unwrap()["spec"]
        ["template"]["spec"];
    assert!(pod["nodeSelector"].as_object().is_some_and(|s| !s.is_empty()), "a node selector");
    assert!(pod["tolerations"].as_array().unwrap().iter().any(|t| t["key"] == "nvidia.com/gpu"), "the GPU taint");
    assert!(gpu.env["NVIDIA_DRIVER_CAPABILITIES"].contains("graphics"));

    // Both describe the same servers: port, store, retention, admin secret.
    let compose_server = &from_compose[servers[0].as_str()];
    assert_eq!(port_of_bind(&compose_server.env), port);
    assert_eq!(compose_server.command[1..], server.command[1..], "the same server flags");
    let names = |c: &Container| c.env.keys().filter(|k| k.starts_with("MST_")).cloned().collect::<BTreeSet<_>>();
    assert_eq!(names(compose_server), names(server), "the same server environment");
    for (compose_w, k8s_w) in [("worker-cpu", "mst-worker-cpu"), ("worker-gpu", "mst-worker-gpu")] {
        assert_eq!(from_compose[compose_w].env["MST_KINDS"], from_k8s[k8s_w].0.env["MST_KINDS"], "{compose_w}");
    }
}

/// The Kubernetes probes and compose health check are routes the server answers.
#[test]
fn probe_paths_are_the_servers() {
    let server = Server::start(ServerOpts::default());
    for path in ["/readyz", "/healthz"] {
        assert_eq!(server.get(path, None).map(|r| r.status), Some(200), "{path}");
    }
    let doc = server.get("/v1/openapi.json", None).unwrap().json();
    for path in ["/readyz", "/healthz", "/metrics"] {
        assert!(doc["paths"][path].is_object(), "{path} documented");
    }
    let metrics = server.get("/metrics", None).unwrap().text();
    assert!(
        metrics.contains("mst_queue_depth{kind=\"global\"}") && metrics.contains("mst_queue_depth{kind=\"local\"}")
    );
}

/// KEDA's queue queries run on the schema the server migrates, and scale deployments
/// that exist.
#[test]
fn autoscaling_queries_run_on_the_real_schema() {
    let docs = k8s_docs();
    let deployments: BTreeSet<&str> =
        of_kind(&docs, "Deployment").iter().map(|d| d["metadata"]["name"].as_str().unwrap()).collect();
    let scaled = of_kind(&docs, "ScaledObject");
    assert_eq!(scaled.len(), 2, "both worker pools scale");
    let pg = Postgres::start();
    let db = pg.new_database();
    let server = Server::start(ServerOpts { database: Some(db.clone()), ..ServerOpts::default() });
    let key = server.create_user("alice", "user");
    server.submit(&key, &serde_json::json!({ "word": "CAT", "shape": "cat", "candidates": 3, "top": 1 }));
    for s in scaled {
        let target = s["spec"]["scaleTargetRef"]["name"].as_str().unwrap();
        assert!(deployments.contains(target), "{target} is a Deployment");
        let trigger = &s["spec"]["triggers"][0];
        assert_eq!(trigger["type"], "postgresql");
        let query = trigger["metadata"]["query"].as_str().unwrap();
        let n: i64 = pg.psql(&db, query).parse().unwrap_or_else(|_| panic!("{query} returns a count"));
        let want = if query.contains("'global'") { 3 } else { 0 };
        assert_eq!(n, want, "{query}");
        assert!(trigger["metadata"]["targetQueryValue"].as_str().unwrap().parse::<u32>().is_ok());
    }
}

/// The Dockerfiles build binaries that exist, copy paths that exist, run as a non-root
/// user, and set only environment the binaries read.
#[test]
fn dockerfiles_name_what_exists() {
    let accepted = accepted();
    let root = deploy().join("..");
    for file in ["Dockerfile", "Dockerfile.gpu"] {
        let text = std::fs::read_to_string(deploy().join("docker").join(file)).unwrap();
        assert!(deploy().join("docker").join(format!("{file}.dockerignore")).exists(), "{file}: context kept small");
        let lines: Vec<String> = text.replace("\\\n", " ").lines().map(str::trim).map(String::from).collect();
        let mut envs = Vec::new();
        for l in &lines {
            if let Some(rest) = l.strip_prefix("COPY ").filter(|r| !r.starts_with("--from")) {
                let parts: Vec<&str> = rest.split_whitespace().collect();
                for src in &parts[..parts.len() - 1] {
                    assert!(root.join(src).exists(), "{file}: COPY {src} does not exist");
                }
            }
            if let Some(rest) = l.strip_prefix("ENV ") {
                envs.extend(rest.split_whitespace().map(|kv| kv.split('=').next().unwrap().to_string()));
            }
            if l.starts_with("RUN cargo build") {
                for b in l.split("--bin ").skip(1).map(|s| s.split_whitespace().next().unwrap()) {
                    assert!(bin(b).exists(), "{file}: builds {b}, a binary of the workspace");
                }
            }
        }
        let user = lines.iter().find_map(|l| l.strip_prefix("USER ")).expect("a USER");
        assert!(!user.starts_with("0") && user != "root", "{file}: non-root");
        let cmd = lines.iter().rev().find_map(|l| l.strip_prefix("CMD ")).expect("a CMD");
        let cmd: Vec<String> = serde_json::from_str(cmd).unwrap();
        let binary = cmd[0].as_str();
        assert!(text.contains("/usr/local/bin/") && text.contains(binary), "{file}: {binary} installed");
        for e in envs {
            let runtime = e.starts_with("NVIDIA_");
            let readers: Vec<&&str> = accepted.keys().filter(|b| accepted[**b].contains(&e)).collect();
            assert!(runtime || !readers.is_empty(), "{file}: ENV {e} is read by no binary");
        }
        if file == "Dockerfile" {
            assert!(text.contains("EXPOSE 8080") && text.contains("MST_BIND=0.0.0.0:8080"), "{file}: the port");
        } else {
            assert!(text.contains("nvidia/cuda:") && text.contains("graphics"), "{file}: CUDA base, Vulkan");
        }
    }
}
