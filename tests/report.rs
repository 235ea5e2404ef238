//! report.html beside a run's and a sweep's outputs: self-contained (the video is the run's own
//! GIF, byte for byte, as a data: URI; the figures likewise), with the command and the report
//! table. scripts/test-report opens the pages in headless Chromium.

use base64::Engine as _;

use crate::cli::{jetflex, stderr};
use crate::common::scene_arg;

/// The bytes of the first `data:MIME;base64,…` URI in `html`.
fn data_uri(html: &str, mime: &str) -> Vec<u8> {
    let start = html
        .find(&format!("data:{mime};base64,"))
        .unwrap_or_else(|| panic!("no {mime} data URI"))
        + format!("data:{mime};base64,").len();
    let end = start + html[start..].find('"').unwrap();
    base64::engine::general_purpose::STANDARD
        .decode(&html[start..end])
        .unwrap()
}

#[test]
fn a_runs_page_holds_its_command_table_and_its_own_gif_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("quadruped.toml");
    let o = jetflex(
        tmp.path(),
        &["run", &scene, "--duration", "1", "--out", "q"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tmp.path().join("q");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("Made by <code>jetflex run "), "{html:.400}");
    assert!(html.contains("--duration 1 --out q</code>"));
    // The table `run` printed, line for line (escaped the same way).
    let printed = String::from_utf8_lossy(&o.stdout);
    for line in printed
        .lines()
        .filter(|l| l.trim_start().starts_with("chassis"))
    {
        assert!(
            html.contains(&jetflex::output::report::escape(line)),
            "{line}"
        );
    }
    assert_eq!(
        data_uri(&html, "image/gif"),
        std::fs::read(dir.join("quadruped.gif")).unwrap()
    );
    assert_eq!(
        data_uri(&html, "image/svg+xml"),
        std::fs::read(dir.join("gait.svg")).unwrap(),
        "the first figure, by name, is gait.svg"
    );
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    // The folder, page included, is still jetflex's: a second run replaces it.
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene,
            "--duration",
            "0.5",
            "--no-render",
            "--out",
            "q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("report.html").is_file() && !dir.join("quadruped.gif").exists());
}

#[test]
fn a_sweeps_page_tables_every_row_and_a_failed_run_writes_no_page() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_arg("model_d.toml");
    let o = jetflex(
        tmp.path(),
        &[
            "sweep", &scene, "--flow", "40:60:10", "--engine", "rod", "--out", "s",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let dir = tmp.path().join("s");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let rows = csv.lines().count() - 1;
    assert_eq!(rows, 3);
    assert!(
        html.contains(&format!("sweep.csv: {rows} rows")),
        "{html:.300}"
    );
    assert_eq!(html.matches("<tr>").count(), rows + 1);
    // Swept again over its own folder: allowed.
    let o = jetflex(
        tmp.path(),
        &[
            "sweep", &scene, "--flow", "40:50:10", "--engine", "rod", "--out", "s",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // A run refused before it starts leaves no folder, so no page.
    let o = jetflex(
        tmp.path(),
        &[
            "run",
            &scene,
            "--no-render",
            "--set",
            "actuator[0].flow_lpm=-3",
            "--out",
            "bad",
        ],
    );
    assert!(!o.status.success());
    assert!(!tmp.path().join("bad").exists());
}
