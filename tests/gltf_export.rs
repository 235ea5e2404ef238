//! `--export gltf`: the `.glb` read back by the `gltf` crate's reader (a parser jetflex's writer
//! does not use), its motion against the run's own trace, its bytes against a second export, and
//! its errors. The Khronos validator, three.js and Blender read the same files in
//! scripts/test-gltf.

use std::collections::HashMap;
use std::path::Path;

use crate::cli::{jetflex, stderr};
use crate::common::scene_arg;

/// A parsed `.glb`: the document, its binary chunk, and its nodes by name.
struct Glb {
    doc: gltf::Document,
    bin: Vec<u8>,
    nodes: HashMap<String, usize>,
}

impl Glb {
    fn open(path: &Path) -> Glb {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let g = gltf::Gltf::from_slice(&bytes).expect("a .glb the gltf crate reads");
        let bin = g.blob.clone().expect("one binary chunk");
        let doc = g.document;
        let nodes = doc
            .nodes()
            .map(|n| (n.name().unwrap_or_default().to_string(), n.index()))
            .collect();
        Glb { doc, bin, nodes }
    }

    fn node(&self, name: &str) -> gltf::Node<'_> {
        let k = *self
            .nodes
            .get(name)
            .unwrap_or_else(|| panic!("no node `{name}` in {:?}", self.nodes.keys()));
        self.doc.nodes().nth(k).unwrap()
    }

    /// The largest x of the node's mesh (a segment's half length).
    fn mesh_max_x(&self, name: &str) -> f32 {
        let mesh = self.node(name).mesh().expect("a mesh");
        let p = mesh.primitives().next().unwrap();
        let r = p.reader(|_| Some(&self.bin[..]));
        r.read_positions()
            .unwrap()
            .map(|q| q[0])
            .fold(f32::NEG_INFINITY, f32::max)
    }

    /// The one animation's times, and each animated node's sampled translations and
    /// rotations, by node index.
    fn motion(&self) -> (Vec<f32>, HashMap<usize, (Vec<[f32; 3]>, Vec<[f32; 4]>)>) {
        let anims: Vec<_> = self.doc.animations().collect();
        assert_eq!(anims.len(), 1, "one animation");
        assert_eq!(anims[0].name(), Some("motion"));
        let mut times = Vec::new();
        let mut by_node: HashMap<usize, (Vec<[f32; 3]>, Vec<[f32; 4]>)> = HashMap::new();
        for ch in anims[0].channels() {
            let r = ch.reader(|_| Some(&self.bin[..]));
            let t: Vec<f32> = r.read_inputs().unwrap().collect();
            if times.is_empty() {
                times = t.clone();
            }
            assert_eq!(t, times, "every channel samples the same times");
            let entry = by_node.entry(ch.target().node().index()).or_default();
            match r.read_outputs().unwrap() {
                gltf::animation::util::ReadOutputs::Translations(v) => entry.0 = v.collect(),
                gltf::animation::util::ReadOutputs::Rotations(v) => {
                    entry.1 = v.into_f32().collect()
                }
                _ => {}
            }
        }
        (times, by_node)
    }
}

/// The trace's columns by name, as numbers.
fn trace(path: &Path) -> HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in l.split(',').enumerate() {
            cols[c].push(match v {
                "true" | "yes" => 1.0,
                "false" | "no" => 0.0,
                v => v.parse().unwrap_or(f64::NAN),
            });
        }
    }
    names.into_iter().map(String::from).zip(cols).collect()
}

/// The tip of every actuator at every exported sample (the last segment's node: its
/// translation plus its rotation of half its length along x) equals the trace's at that time
/// within 0.1 mm; returns how many samples were compared.
fn tips_match_trace(glb: &Glb, out: &Path, actuators: &[(&str, usize)]) -> usize {
    let tr = trace(&out.join("trace.csv"));
    let t = &tr["t_s"];
    let (times, motion) = glb.motion();
    for &(name, a) in actuators {
        let segs = (0..)
            .take_while(|j| glb.nodes.contains_key(&format!("actuator {a} segment {j}")))
            .count();
        assert!(segs >= 1, "actuator {a} has segment nodes");
        let last = format!("actuator {a} segment {}", segs - 1);
        let half = glb.mesh_max_x(&last);
        let (ts, rs) = &motion[&glb.node(&last).index()];
        for (k, &time) in times.iter().enumerate() {
            let row = t
                .iter()
                .position(|&x| (x - time as f64).abs() < 1e-6)
                .unwrap_or_else(|| panic!("t = {time} s is a row of the trace"));
            let q = glam::Quat::from_array(rs[k]);
            let tip = glam::Vec3::from(ts[k]) + q * glam::Vec3::new(half, 0.0, 0.0);
            for (c, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let want = tr[&format!("{name}_tip_{axis}_mm")][row];
                let got = tip[c] as f64 * 1e3;
                assert!(
                    (got - want).abs() <= 0.1,
                    "{name} tip {axis} at t = {time} s: glTF {got:.4} mm, trace {want:.4} mm"
                );
            }
        }
    }
    times.len()
}

#[test]
fn a_runs_glb_moves_its_tips_as_its_trace_does_and_is_the_same_bytes_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("model_d.toml");
    let run = |out: &str| {
        let o = jetflex(
            tmp.path(),
            &[
                "run",
                &scene,
                "--no-render",
                "--duration",
                "1",
                "--export",
                "gltf",
                "--out",
                out,
            ],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run("a");
    run("b");
    let a = tmp.path().join("a/model_d.glb");
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(tmp.path().join("b/model_d.glb")).unwrap(),
        "two exports of one run are the same bytes"
    );
    let glb = Glb::open(&a);
    // model_d: 8 segments, one base, two plumes, the ground and the camera.
    let s = jetflex::scene::Scene::load(
        &crate::common::scene("model_d.toml"),
        &jetflex::scene::Overrides::default(),
    )
    .unwrap();
    let n = s.actuators[0].segments;
    assert_eq!(glb.doc.nodes().count(), n + 1 + 2 + 1 + 1);
    assert!(glb.doc.cameras().count() == 1 && glb.node("camera").camera().is_some());
    // The frames' capture rate over one simulated second, both ends.
    let samples = tips_match_trace(&glb, &tmp.path().join("a"), &[("model_d", 0)]);
    assert_eq!(samples, s.render.frame_count(1.0));
    let (times, _) = glb.motion();
    assert!(
        (times.last().copied().unwrap() - 1.0).abs() < 1e-6,
        "{times:?}"
    );
}

#[test]
fn a_rigs_glb_at_its_own_rate_carries_the_body_and_legs_and_leaves_the_frames_as_they_were() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("quadruped.toml");
    let run = |out: &str, export: bool| {
        let mut args = vec![
            "run",
            &scene,
            "--duration",
            "0.3",
            "--video",
            "none",
            "--out",
            out,
        ];
        if export {
            args.extend(["--export", "gltf", "--export-rate", "250"]);
        }
        let o = jetflex(tmp.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    run("plain", false);
    run("exported", true);
    // The frames the renderer drew are the same bytes with the export's extra captures.
    let frames = |d: &str| {
        let mut v: Vec<_> = std::fs::read_dir(tmp.path().join(d).join("frames"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v.into_iter()
            .map(|p| std::fs::read(p).unwrap())
            .collect::<Vec<_>>()
    };
    let (plain, exported) = (frames("plain"), frames("exported"));
    assert!(!plain.is_empty());
    assert!(
        plain == exported,
        "the rendered frames changed with --export"
    );
    let out = tmp.path().join("exported");
    let glb = Glb::open(&out.join("quadruped.glb"));
    let legs = [("fl", 0), ("fr", 1), ("rl", 2), ("rr", 3)];
    // 250 samples a second over 0.3 s, both ends.
    assert_eq!(tips_match_trace(&glb, &out, &legs), 76);
    // The chassis's node is where the trace has its centre.
    let tr = trace(&out.join("trace.csv"));
    let (times, motion) = glb.motion();
    let (ts, _) = &motion[&glb.node("solid 0").index()];
    for (k, &time) in times.iter().enumerate() {
        let row = tr["t_s"]
            .iter()
            .position(|&x| (x - time as f64).abs() < 1e-6)
            .unwrap();
        for (c, axis) in ["x", "y", "z"].into_iter().enumerate() {
            let want = tr[&format!("chassis_{axis}_mm")][row];
            assert!(
                (ts[k][c] as f64 * 1e3 - want).abs() <= 0.1,
                "chassis {axis} at {time}"
            );
        }
    }
}

#[test]
fn an_impossible_export_rate_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("model_d.toml");
    for rate in ["0", "-5", "1e9", "nan"] {
        let arg = format!("--export-rate={rate}");
        let o = jetflex(
            tmp.path(),
            &[
                "run",
                &scene,
                "--no-render",
                "--export",
                "gltf",
                &arg,
                "--out",
                "o",
            ],
        );
        let err = stderr(&o);
        assert!(!o.status.success(), "{rate}: {err}");
        assert!(
            err.contains("--export-rate") && !err.contains("panicked"),
            "{rate}: {err}"
        );
        assert!(!tmp.path().join("o").exists(), "{rate}: nothing written");
    }
    // --export-rate alone is a usage error.
    let o = jetflex(
        tmp.path(),
        &["run", &scene, "--export-rate", "30", "--out", "o"],
    );
    assert!(!o.status.success() && stderr(&o).contains("--export"));
}

#[test]
fn snapshot_exports_the_clip_to_its_time_and_leaves_a_glb_it_did_not_write_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("model_d.toml");
    let o = jetflex(
        tmp.path(),
        &[
            "snapshot", &scene, "--at", "0.62", "--out", "s.png", "--export", "gltf",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(tmp.path().join("s.png").is_file());
    let glb = Glb::open(&tmp.path().join("s.glb"));
    let (times, motion) = glb.motion();
    // Every capture of the clip, then the frame at --at itself.
    assert!(
        (times.last().copied().unwrap() - 0.62).abs() < 1e-6,
        "{times:?}"
    );
    assert!((times[times.len() - 2] - 0.60).abs() < 1e-6, "{times:?}");
    // Its last pose is the run's at that time.
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene,
            "--no-render",
            "--duration",
            "0.62",
            "--export",
            "gltf",
            "--export-rate",
            "1000",
            "--out",
            "r",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let run = Glb::open(&tmp.path().join("r/model_d.glb"));
    let (run_times, run_motion) = run.motion();
    let tip = |g: &Glb, m: &HashMap<usize, (Vec<[f32; 3]>, Vec<[f32; 4]>)>, k: usize| {
        m[&g.node("actuator 0 segment 7").index()].0[k]
    };
    assert_eq!(
        tip(&glb, &motion, times.len() - 1),
        tip(&run, &run_motion, run_times.len() - 1)
    );
    // A .glb jetflex did not write is refused before anything is written, and left as it was.
    std::fs::write(tmp.path().join("mine.glb"), b"a user's model").unwrap();
    let o = jetflex(
        tmp.path(),
        &[
            "snapshot", &scene, "--at", "0.1", "--out", "mine.png", "--export", "gltf",
        ],
    );
    let err = stderr(&o);
    assert!(
        !o.status.success() && err.contains("mine.glb") && err.contains("glTF"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(tmp.path().join("mine.glb")).unwrap(),
        b"a user's model"
    );
    assert!(!tmp.path().join("mine.png").exists());
    // Its own .glb it replaces.
    let o = jetflex(
        tmp.path(),
        &[
            "snapshot", &scene, "--at", "0.3", "--out", "s.png", "--export", "gltf",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
