"""The Python package against the CLI: the same scenes give the same summary, trace, pixels,
sweep rows, GIF bytes and errors. Every comparison is with files the ``jetflex`` binary writes
(see conftest.py), read here independently of the package (json, csv, Pillow)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import jetflex
from conftest import error_line, run_cli


@pytest.fixture(scope="module")
def model_d(root: Path) -> Path:
    return root / "scenes" / "model_d.toml"


@pytest.fixture(scope="module")
def cli_run(cli: Path, model_d: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`jetflex run scenes/model_d.toml --no-render`'s output directory."""
    out = tmp_path_factory.mktemp("cli") / "model_d"
    run_cli(cli, ["run", str(model_d), "--no-render", "--out", str(out)], cwd=out.parent)
    return out


@pytest.fixture(scope="module")
def py_run(model_d: Path) -> jetflex.Result:
    return jetflex.run(jetflex.Scene.load(model_d))


def test_summary_equals_the_clis_field_for_field(py_run: jetflex.Result, cli_run: Path) -> None:
    want = json.loads((cli_run / "summary.json").read_text())
    assert py_run.summary == want
    # Not vacuous: the run oscillates, as the manual's Model D printout says (docs/src/run-outputs.md).
    assert py_run.summary["actuators"][0]["sustained"] is True
    assert 1.0 < py_run.summary["actuators"][0]["frequency_hz"] < 5.0


def test_trace_equals_trace_csv_column_for_column(py_run: jetflex.Result, cli_run: Path) -> None:
    with open(cli_run / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    assert list(py_run.trace) == header
    for k, name in enumerate(header):
        got = py_run.trace[name]
        assert got.dtype == np.float64 and got.shape == (len(body),), name
        text = [r[k] for r in body]
        if name == "t_s":
            # Printed with six decimals.
            assert [f"{x:.6f}" for x in got] == text
        else:
            # Printed as the shortest text of the value's single-precision rounding.
            want = np.array([float(t) for t in text], dtype=np.float32)
            assert np.array_equal(got.astype(np.float32), want), name
    assert py_run.trace_csv() == (cli_run / "trace.csv").read_text()
    assert np.ptp(py_run.trace["model_d_theta_deg"]) > 10.0


def test_the_report_is_the_clis_table(model_d: Path, cli: Path, tmp_path: Path, py_run: jetflex.Result) -> None:
    p = run_cli(cli, ["run", str(model_d), "--no-render", "--out", str(tmp_path / "o")], cwd=tmp_path)
    printed = p.stdout.splitlines()[1:]  # after "scene → out (engine)"
    assert py_run.report.splitlines() == printed
    assert "model_d" in repr(py_run)


def test_snapshot_equals_the_clis_png_pixel_for_pixel(model_d: Path, cli: Path, tmp_path: Path) -> None:
    png = tmp_path / "s.png"
    run_cli(cli, ["snapshot", str(model_d), "--at", "1.0", "--out", str(png)], cwd=tmp_path)
    want = np.asarray(Image.open(png).convert("RGBA"))
    got = jetflex.snapshot(jetflex.Scene.load(model_d), at=1.0)
    assert got.dtype == np.uint8 and got.shape == want.shape == (270, 360, 4)
    assert np.array_equal(got, want)
    # And the CLI's verdict agrees, from an array and from a path.
    c = jetflex.compare(png, got)
    assert c.matches and bool(c) and c.changed == 0 and c.max_level == 0


def test_a_quadruped_snapshot_equals_the_clis(root: Path, cli: Path, tmp_path: Path) -> None:
    scene = root / "scenes" / "quadruped.toml"
    png = tmp_path / "q.png"
    run_cli(cli, ["snapshot", str(scene), "--at", "0.3", "--out", str(png)], cwd=tmp_path)
    want = np.asarray(Image.open(png).convert("RGBA"))
    assert np.array_equal(jetflex.snapshot(scene, at=0.3), want)


def test_compare_gives_the_clis_verdict_and_figures(model_d: Path, cli: Path, tmp_path: Path) -> None:
    a = jetflex.snapshot(model_d, at=1.0)
    b = a.copy()
    b[100:110, 100:110, :3] = 255 - b[100:110, 100:110, :3]
    pa, pb = tmp_path / "a.png", tmp_path / "b.png"
    Image.fromarray(a).save(pa)
    Image.fromarray(b).save(pb)
    p = run_cli(cli, ["compare", str(pa), str(pb)], cwd=tmp_path, check=False)
    c = jetflex.compare(pa, pb)
    assert p.returncode == 1 and not c.matches
    assert c.changed > jetflex.DEFAULT_MAX_PIXELS and c.bbox is not None
    assert f"{pb} vs {pa}: {c.summary}: differs" in p.stdout
    loose = jetflex.compare(pa, pb, max_pixels=100)
    p = run_cli(cli, ["compare", str(pa), str(pb), "--max-pixels", "100"], cwd=tmp_path, check=False)
    assert loose.matches and p.returncode == 0 and loose.summary in p.stdout
    with pytest.raises(jetflex.ImageError):
        jetflex.compare(a, a[:10])


def _value(text: str, column: str = "") -> object:
    """A CSV cell as the test reads it: empty is None, true/false (and yes/no in a sustained
    column) a bool, a number a float, else the text."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    if (column == "sustained" or column.endswith("_sustained")) and text in ("yes", "no", "unknown"):
        return None if text == "unknown" else text == "yes"
    try:
        return float(text)
    except ValueError:
        return text


def _num(v: object) -> object:
    """A value of jetflex.sweep's rows as the test compares it: numbers (not bools) as floats."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    return v


def test_a_flow_sweeps_rows_equal_the_clis_sweep_csv(root: Path, cli: Path, tmp_path: Path) -> None:
    scenes = [root / "scenes" / f"model_{m}.toml" for m in "cd"]
    run_cli(
        cli,
        ["sweep", *map(str, scenes), "--flow", "20:60:10", "--engine", "rod", "--out", str(tmp_path / "s")],
        cwd=tmp_path,
    )
    with open(tmp_path / "s" / "sweep.csv", newline="") as f:
        want = list(csv.DictReader(f))
    got = jetflex.sweep(scenes, flow=(20, 60, 10), engine="rod")
    assert len(got) == len(want) == 10
    for g, w in zip(got, want):
        assert list(g) == list(w)
        # Booleans are bools, not the strings "true"/"false".
        assert isinstance(g["sustained"], bool) and g["sustained"] == (w["sustained"] == "true")
        assert {k: _num(v) for k, v in g.items()} == {k: _value(v, k) for k, v in w.items()}


def test_a_vary_sweeps_rows_equal_the_clis(root: Path, cli: Path, tmp_path: Path) -> None:
    scene = root / "scenes" / "walker4.toml"
    run_cli(
        cli,
        [
            "sweep",
            str(scene),
            "--set",
            "sim.duration=0.4",
            "--vary",
            "ground.friction=0.4:0.6:0.2",
            "--out",
            str(tmp_path / "v"),
        ],
        cwd=tmp_path,
    )
    with open(tmp_path / "v" / "sweep.csv", newline="") as f:
        want = list(csv.DictReader(f))
    s = jetflex.Scene.load(scene).set("sim.duration", 0.4)
    got = jetflex.sweep(s, vary=["ground.friction=0.4:0.6:0.2"])
    assert len(got) == len(want) == 2
    for g, w in zip(got, want):
        assert list(g) == list(w)
        sustained = [k for k in g if k.endswith("_sustained")]
        # yes/no are bools, unknown (too short a run to tell) is None: never a string.
        assert sustained and all(g[k] is None or isinstance(g[k], bool) for k in sustained)
        assert {k: _num(v) for k, v in g.items()} == {k: _value(v, k) for k, v in w.items()}
    with pytest.raises(jetflex.ArgumentError, match="flow"):
        jetflex.sweep(s, vary=["ground.friction=0.4:0.6:0.2"], flow=(10, 20, 5))


BAD_VALUE = """[sim]
duration = 1.0
[[actuator]]
preset = "A"
flow_lpm = -5.0
"""


def test_a_bad_field_raises_scene_error_with_the_clis_message(cli: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_VALUE)
    p = run_cli(cli, ["run", str(bad), "--no-render"], cwd=tmp_path, check=False)
    assert p.returncode == 2
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.load(bad)
    assert str(e.value) == error_line(p)
    assert isinstance(e.value, ValueError)
    assert (e.value.file, e.value.line, e.value.column) == (str(bad), 5, 1)
    assert e.value.field == "actuator[0].flow_lpm"
    assert str(e.value).startswith(f"{bad}:5:1: field `actuator[0].flow_lpm`")


def test_a_syntax_error_raises_scene_error_with_its_line_and_column(cli: Path, tmp_path: Path) -> None:
    bad = tmp_path / "syntax.toml"
    bad.write_text('[sim]\nduration = 1.0\n[[actuator]\npreset = "A"\n')
    p = run_cli(cli, ["run", str(bad), "--no-render"], cwd=tmp_path, check=False)
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.from_toml(bad.read_text(), path=bad)
    assert str(e.value) == error_line(p)
    assert (e.value.line, e.value.field) == (3, None) and e.value.column is not None


def test_set_checks_as_the_clis_set(model_d: Path, cli: Path, tmp_path: Path) -> None:
    p = run_cli(cli, ["run", str(model_d), "--no-render", "--set", "actuator[0].flow_lpm=-3"], cwd=tmp_path, check=False)
    s = jetflex.Scene.load(model_d)
    with pytest.raises(jetflex.SceneError) as e:
        s.set("actuator[0].flow_lpm", -3)
    assert str(e.value) == error_line(p) and e.value.field == "actuator[0].flow_lpm"
    with pytest.raises(jetflex.SceneError):
        s.set("actuator[0].no_such_field", 1.0)
    assert s.sets == []  # a refused set leaves the scene as it was
    s.set("actuator[0].flow_lpm", 30.0).set("sim.duration", 2.0)
    assert s.sets == ["actuator[0].flow_lpm=30.0", "sim.duration=2.0"]
    assert "flow_lpm = 30.0" in s.to_toml() and s.duration == 2.0


def test_a_set_flow_gives_the_clis_numbers(model_d: Path, cli: Path, tmp_path: Path) -> None:
    run_cli(
        cli,
        ["run", str(model_d), "--no-render", "--set", "actuator[0].flow_lpm=30", "--set", "sim.duration=4", "--out", "o"],
        cwd=tmp_path,
    )
    want = json.loads((tmp_path / "o" / "summary.json").read_text())
    got = jetflex.run(jetflex.Scene.load(model_d).set("actuator[0].flow_lpm", 30).set("sim.duration", 4)).summary
    assert got == want and got["actuators"][0]["flow_lpm"] == pytest.approx(30.0)


def test_every_beam_field_is_set_as_the_clis_set(model_d: Path, cli: Path, tmp_path: Path) -> None:
    sets = {
        "actuator[0].model": "beam",
        "actuator[0].segments": 16,
        "actuator[0].beam.source": "material",
        "actuator[0].beam.youngs_modulus_mpa": 1.2,
        "actuator[0].beam.density_kg_m3": 1100.0,
        "actuator[0].beam.shell_mm": 1.1,
        "sim.duration": 1.0,
    }
    args = ["run", str(model_d), "--no-render", "--out", "o"]
    for k, v in sets.items():
        args += ["--set", f"{k}={json.dumps(v)}"]
    run_cli(cli, args, cwd=tmp_path)
    want = json.loads((tmp_path / "o" / "summary.json").read_text())
    scene = jetflex.Scene.load(model_d)
    for k, v in sets.items():
        scene = scene.set(k, v)
    assert jetflex.run(scene).summary == want
    # A bad modulus is refused, naming its field, as the CLI refuses it.
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.load(model_d).set("actuator[0].model", "beam").set("actuator[0].beam.youngs_modulus_mpa", -1.0)
    assert e.value.field == "actuator[0].beam.youngs_modulus_mpa"


def test_every_terrain_field_is_set_as_the_clis_set(root: Path, cli: Path, tmp_path: Path) -> None:
    q = root / "scenes" / "quadruped.toml"
    sets = {
        "ground.slope_deg": 2.0,
        "ground.uphill": [1.0, 0.0, 0.0],
        "sim.duration": 1.0,
    }
    args = ["run", str(q), "--no-render", "--out", "o"]
    for k, v in sets.items():
        args += ["--set", f"{k}={json.dumps(v)}"]
    run_cli(cli, args, cwd=tmp_path)
    want = json.loads((tmp_path / "o" / "summary.json").read_text())
    scene = jetflex.Scene.load(q)
    for k, v in sets.items():
        scene = scene.set(k, v)
    r = jetflex.run(scene)
    assert r.summary == want
    assert r.uphill_speed_mm_s == pytest.approx(want["rig"]["solids"][0]["uphill_speed_mm_s"])
    assert jetflex.run(jetflex.Scene.load(q).set("sim.duration", 0.2)).uphill_speed_mm_s is None
    # Rough ground, stairs and obstacles take their fields the same way (a table at once, as its
    # fields need one another), then one by one, and are checked as the CLI checks them.
    rough = (
        jetflex.Scene.load(q)
        .set("ground.y_mm", -5.0)
        .set("ground.rough", {"rms_mm": 0.5, "correlation_mm": 20.0, "size_mm": [400.0, 400.0]})
        .set("ground.rough.seed", 3)
        .set("sim.duration", 0.2)
    )
    assert jetflex.run(rough).summary["rig"]["solids"][0]["climb_mm"] is not None
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.load(q).set("ground.rough.rms_mm", 0.5)
    assert "ground.rough.correlation_mm" in str(e.value) and "is missing" in str(e.value)
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.load(q).set("ground.stairs", {"rise_mm": 1.0, "count": 0})
    assert "ground.stairs.count" in str(e.value) and "1 to 100 steps" in str(e.value)
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.Scene.load(q).set("obstacle[0].shape", "box")
    assert "no [[obstacle]] table" in str(e.value)


def test_a_blow_up_raises_simulation_error_naming_the_actuator() -> None:
    s = jetflex.Scene.from_toml(
        '[sim]\nduration = 1\n[[actuator]]\nname = "wild"\npreset = "A"\nflow_lpm = 900\nchannel_area = 1e-7\n',
        path="blowup.toml",
    )
    with pytest.raises(jetflex.SimulationError) as e:
        jetflex.run(s)
    assert e.value.actuator == "wild" and "blew up" in str(e.value) and "sim.dt" in str(e.value)


def test_no_adapter_raises_render_error(model_d: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WGPU_BACKEND", "dx12")  # a backend this Linux machine cannot have
    with pytest.raises(jetflex.RenderError, match="no graphics adapter"):
        jetflex.snapshot(model_d, at=0.1)
    with pytest.raises(jetflex.RenderError):
        jetflex.run(model_d, render=True, duration=0.2)


def test_a_rendered_run_gives_the_clis_gif_frames_and_files(model_d: Path, cli: Path, tmp_path: Path) -> None:
    run_cli(cli, ["run", str(model_d), "--duration", "1", "--out", "cli"], cwd=tmp_path)
    r = jetflex.run(model_d, render=True, duration=1.0)
    cli_dir = tmp_path / "cli"
    pngs = sorted((cli_dir / "frames").iterdir())
    assert r.frames is not None and r.frames.shape == (len(pngs), 270, 360, 4) and len(pngs) == 21
    for k in (0, 10, 20):
        assert np.array_equal(r.frames[k], np.asarray(Image.open(pngs[k]).convert("RGBA")))
    assert r.gif() == (cli_dir / "model_d.gif").read_bytes()
    assert "data:image/gif;base64," in r._repr_html_()
    saved = r.save(tmp_path / "py")
    for f in ["summary.json", "trace.csv", "model_d.gif", *[f"frames/{p.name}" for p in pngs]]:
        assert (saved / f).read_bytes() == (cli_dir / f).read_bytes(), f
    # Saved again over its own output: allowed (jetflex wrote it).
    r.save(tmp_path / "py")


def test_gltf_is_the_clis_glb_at_either_rate_and_a_bad_rate_is_refused(model_d: Path, cli: Path, tmp_path: Path) -> None:
    run_cli(cli, ["run", str(model_d), "--duration", "1", "--no-render", "--export", "gltf", "--out", "a"], cwd=tmp_path)
    run_cli(cli, ["run", str(model_d), "--duration", "1", "--no-render", "--export", "gltf", "--export-rate", "100", "--out", "b"], cwd=tmp_path)
    r = jetflex.run(model_d, duration=1.0)
    glb = r.gltf()
    assert glb[:4] == b"glTF" and glb == (tmp_path / "a" / "model_d.glb").read_bytes()
    assert r.gltf(rate=100) == (tmp_path / "b" / "model_d.glb").read_bytes()
    for rate in (0.0, -1.0, float("nan"), 1e9):
        with pytest.raises(jetflex.ArgumentError, match="rate"):
            r.gltf(rate=rate)


def test_the_mp4_decodes_in_ffmpeg_to_the_runs_frames(model_d: Path, cli: Path, tmp_path: Path) -> None:
    """The MP4 read by FFmpeg (PyAV), a decoder and demuxer independent of the ones that wrote
    it: H.264 Constrained Baseline, yuv420p, limited range, BT.601 (SMPTE 170M) at this size,
    every frame at 20 fps, each within 33 dB PSNR of the frame jetflex drew (the bound of
    tests/video.rs); the same bytes as the CLI's ``<scene>.mp4``."""
    av = pytest.importorskip("av")
    import io

    run_cli(cli, ["run", str(model_d), "--duration", "1", "--video", "mp4", "--out", "cli"], cwd=tmp_path)
    r = jetflex.run(jetflex.Scene.load(model_d).set("render.video", "mp4"), render=True, duration=1.0)
    data = r.video()
    assert data == (tmp_path / "cli" / "model_d.mp4").read_bytes()
    assert not (tmp_path / "cli" / "model_d.gif").exists()
    assert 'src="data:video/mp4;base64,' in r._repr_html_()
    assert r.frames is not None
    with av.open(io.BytesIO(data)) as container:
        assert container.metadata["title"].startswith("jetflex: model_d, playback 1× real time")
        stream = container.streams.video[0]
        cc = stream.codec_context
        assert (cc.name, cc.profile, cc.format.name) == ("h264", "Constrained Baseline", "yuv420p")
        assert (cc.width, cc.height) == (360, 270)
        assert stream.average_rate == 20
        assert int(cc.color_range) == 1, "MPEG (limited) range"
        assert (int(cc.colorspace), int(cc.color_primaries), int(cc.color_trc)) == (6, 6, 6), "SMPTE 170M"
        decoded = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
        duration = float(stream.duration * stream.time_base)
    assert len(decoded) == len(r.frames) == 21
    assert abs(duration - 21 / 20) < 1e-3
    for k, (got, want) in enumerate(zip(decoded, r.frames)):
        mse = np.mean((got.astype(np.float64) - want[:, :, :3].astype(np.float64)) ** 2)
        psnr = 10 * np.log10(255.0**2 / max(mse, 1e-12))
        assert psnr >= 33.0, f"frame {k}: {psnr:.1f} dB"
    with pytest.raises(jetflex.ArgumentError, match="webm"):
        r.video("webm")


def test_save_never_replaces_what_jetflex_did_not_write(py_run: jetflex.Result, tmp_path: Path) -> None:
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(jetflex.OutputError) as e:
        py_run.save(mine)
    assert "jetflex replaces only what it wrote" in str(e.value)
    assert sorted(os.listdir(mine)) == ["notes.txt"] and (mine / "notes.txt").read_text() == "keep me"
    with pytest.raises(jetflex.ArgumentError, match="render=True"):
        py_run.gif()
    with pytest.raises(jetflex.ArgumentError, match="render=True"):
        py_run.video()


def _process_state(pid: int) -> str:
    """Each thread of process ``pid`` as Linux sees it (state, signal masks, pending signals,
    where it waits), for a failure message: what a hung child was doing."""
    lines = []
    for task in sorted(Path(f"/proc/{pid}/task").glob("*")):
        try:
            status = dict(
                line.split(":\t", 1) for line in (task / "status").read_text().splitlines() if ":\t" in line
            )
            wchan = (task / "wchan").read_text().strip()
        except OSError:
            continue
        keys = ["Name", "State", "SigPnd", "ShdPnd", "SigBlk", "SigIgn", "SigCgt"]
        lines.append(" ".join(f"{k}={status.get(k, '?').strip()}" for k in keys) + f" wchan={wchan}")
    return "\n".join(lines)


def _interrupt(script: Path) -> "tuple[subprocess.Popen[str], str, str, float]":
    """Starts `script`, waits for its "started" line and a second more (well inside its long
    call), sends SIGINT, and returns the process, its stdout and stderr and how long it took to
    end after the signal (fails with each thread's state if it is still running 30 s later)."""
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)
    assert p.poll() is None
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        state = _process_state(p.pid)
        p.kill()
        out, err = p.communicate()
        raise AssertionError(f"still running 30 s after SIGINT: stdout {out!r}, stderr {err[-2000:]!r}\n{state}")
    return p, out, err, time.monotonic() - sent


def test_sigint_in_a_long_run_raises_keyboard_interrupt_within_a_second(model_d: Path, tmp_path: Path) -> None:
    script = tmp_path / "long.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import signal, sys, jetflex
            # What an interactive Python has. A test run started with SIGINT ignored (under
            # nohup, or as a background job of a script) hands that on, and Python then leaves
            # SIGINT ignored: the run would go on to the end.
            signal.signal(signal.SIGINT, signal.default_int_handler)
            s = jetflex.Scene.load({str(model_d)!r})
            print("started", flush=True)
            try:
                jetflex.run(s, duration=3000.0)
            except KeyboardInterrupt:
                print("interrupted", flush=True)
                raise
            print("finished", flush=True)
            """
        )
    )
    p, out, err, took = _interrupt(script)  # the run: 3000 s simulated take minutes
    assert "interrupted" in out and "KeyboardInterrupt" in err, (out, err)
    assert p.returncode != 0
    assert took < 1.0, f"took {took:.2f} s"


def test_a_run_releases_the_gil(model_d: Path) -> None:
    # A Python thread counts while the run goes on: with the GIL held through the run it would
    # not advance at all between the two readings.
    import threading

    count = [0]
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            count[0] += 1

    th = threading.Thread(target=spin)
    th.start()
    time.sleep(0.05)
    before = count[0]
    jetflex.run(model_d, duration=2.0)
    during = count[0] - before
    stop.set()
    th.join()
    assert during > 10_000, during


def test_help_says_what_every_argument_is() -> None:
    for f, args in [
        (jetflex.run, ["scene", "render", "duration", "uncertainty"]),
        (jetflex.snapshot, ["scene", "at"]),
        (jetflex.sweep, ["scenes", "flow", "engine", "vary", "segments", "spread", "jobs"]),
        (jetflex.compare, ["reference", "new", "tolerance", "max_pixels", "max_mean", "max_p99"]),
        (
            jetflex.design_gait,
            ["scene", "vary", "budget", "out", "objective", "seed", "spread", "duration", "population",
             "max_flow_lpm", "envelope", "jobs", "resume", "sets", "margins", "uncertainty_margins"],
        ),
        (jetflex.Scene.set, ["field", "value"]),
    ]:
        doc = f.__doc__ or ""
        for a in args:
            assert a in doc, f"{f.__name__}: {a}"
    for field in ["summary", "trace", "frames", "theta_deg", "mm", "envelope", "speed_body_lengths_s"]:
        assert field in (jetflex.Result.__doc__ or "")
    for field in ["best_score", "best_values", "best_gait", "candidates", "generations", "restarts", "resumed", "dir", "report"]:
        assert field in (jetflex.Design.__doc__ or "")


def test_mypy_accepts_the_stubs_and_the_example(root: Path, tmp_path: Path) -> None:
    # The installed package by name (as a user's project sees it: py.typed, the stubs), then
    # the example as a user's script.
    for target in (["-p", "jetflex"], [str(root / "python" / "examples" / "figure.py")]):
        p = subprocess.run(
            [sys.executable, "-m", "mypy", "--strict", "--cache-dir", str(tmp_path / "mypy"), *target],
            capture_output=True,
            text=True,
            cwd=tmp_path,
        )
        assert p.returncode == 0, p.stdout + p.stderr


# The envelope and the gait designer.


def law_psi_a(lpm: float) -> float:
    """Model A's Ψ (degrees) above its table by the release law, fitted here with numpy to
    Table II's eight points: Ψ = φ·θ_s + ψ₀·(l/100 mm)², then anchored at its 10° at 60 L/min."""
    table = [  # l (m), k, [(Q L/min, Ψ°)]
        (0.080, 0.0391, [(30, 6), (60, 10)]),
        (0.100, 0.0206, [(20, 10), (60, 19)]),
        (0.120, 0.0173, [(20, 10), (60, 24)]),
        (0.140, 0.0163, [(30, 21), (60, 35)]),
    ]
    th = lambda q, l, k: np.degrees(1.2 * (q / 60e3) ** 2 * l / (2.8e-5 * k))  # noqa: E731
    a = np.array([[th(q, l, k), (l / 0.1) ** 2] for l, k, pts in table for q, _ in pts])
    b = np.array([p for _, _, pts in table for _, p in pts], dtype=float)
    phi = np.linalg.lstsq(a, b, rcond=None)[0][0]
    return 10.0 + phi * (th(lpm, 0.080, 0.0391) - th(60, 0.080, 0.0391))


def test_result_envelope_of_the_quadruped_is_extrapolated(root: Path) -> None:
    r = jetflex.run(root / "scenes" / "quadruped.toml", duration=1.0)
    env = r.envelope
    psi = law_psi_a(137.5)
    assert [e["name"] for e in env] == ["fl", "fr", "rl", "rr"]
    for e in env:
        assert e["status"] == "extrapolated" and e["model"] == "A"
        assert e["flow_lpm"] == [137.5, 137.5] and e["measured_flow_lpm"] == [30.0, 60.0]
        assert e["psi_beyond_deg"] == pytest.approx(psi - 10.0, abs=1e-6)
        assert e["psi_deg"] == pytest.approx(psi, abs=1e-6)
        assert e["psi_rule"] == "law" and 0.0 < e["psi_sigma_deg"] < 5.0
        assert e["startup"]["starts_from_rest"] is True
    assert r.envelope_status == "extrapolated" == r.summary["envelope"]
    assert r.summary["envelope_psi_beyond_deg"] == pytest.approx(psi - 10.0, abs=1e-6)
    assert r.summary["envelope_mode"] == "warn"
    # The same verdicts before any run.
    assert jetflex.Scene.load(root / "scenes" / "quadruped.toml").envelope == env
    # Speed in body lengths per second: the chassis is 100 mm along +X.
    solid = r.summary["rig"]["solids"][0]
    assert solid["body_length_mm"] == pytest.approx(100.0)
    assert r.speed_mm_s is not None and r.speed_mm_s > 50.0
    assert r.speed_mm_s == solid["mean_speed_mm_s"]
    assert r.speed_body_lengths_s == pytest.approx(r.speed_mm_s / 100.0, rel=1e-12)


def test_result_envelope_of_walker60_is_inside(root: Path, py_run: jetflex.Result) -> None:
    r = jetflex.run(root / "scenes" / "walker60.toml", duration=0.5)
    assert r.envelope_status == "inside"
    assert [(e["name"], e["status"], e["psi_beyond_deg"]) for e in r.envelope] == [
        ("left", "inside", 0.0),
        ("right", "inside", 0.0),
    ]
    assert r.speed_body_lengths_s is not None and r.speed_body_lengths_s > 0.0
    # Not a rig: no speed.
    assert py_run.speed_mm_s is None and py_run.speed_body_lengths_s is None


def test_a_strict_envelope_refuses_the_quadruped_as_the_cli_does(root: Path, cli: Path, tmp_path: Path) -> None:
    scene = root / "scenes" / "quadruped.toml"
    p = run_cli(cli, ["run", str(scene), "--no-render", "--set", "sim.envelope=strict"], cwd=tmp_path, check=False)
    assert p.returncode == 2
    s = jetflex.Scene.load(scene)
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.run(s.set("sim.envelope", "strict"))
    msg = str(e.value)
    assert msg == error_line(p) and "\n" not in msg
    assert "actuator `fl`" in msg and "137.5 L/min" in msg and "30–60 L/min" in msg
    assert e.value.field == "supply[0].flow_lpm"
    # The refused set leaves the scene as it was: it runs, with a warning in its summary.
    assert s.sets == []
    # 220 L/min over four legs is 55 each: inside Model A's 30–60, out of its 40–50 stall band,
    # but below the 69.9 L/min Model A's rod needs to start from rest: "no-start", which strict
    # lets run from the legs' 40° bend.
    ok = s.set("supply[0].flow_lpm", 220.0).set("sim.envelope", "strict")
    assert [e["status"] for e in ok.envelope] == ["no-start"] * 4
    assert ok.envelope[0]["startup"]["start_flow_lpm"] == pytest.approx(69.9)


def test_run_with_uncertainty_brackets_walker60_over_table_ii_members(root: Path) -> None:
    r = jetflex.run(root / "scenes" / "walker60.toml", duration=1.0, uncertainty=True)
    sp = r.summary["rig"]["spread"]
    assert sp["members"] == ["nominal", "k +5%", "k −5%", "c +10%", "c −10%", "Ψ +σ", "Ψ −σ"]
    med, lo, hi = sp["solids"][0]["mean_speed_mm_s"]
    assert lo <= r.speed_mm_s <= hi and lo < hi
    assert isinstance(sp["regime_agrees"], bool)


WALKER_DESIGN = dict(budget=8, population=4, spread=1, duration=0.5, seed=3)


def _design_cli_args(scene: Path, out: Path) -> list:
    return [
        "design", "gait", str(scene), "--vary", "body[0].mass_g=40:100", "--budget", "8",
        "--population", "4", "--spread", "1", "--duration", "0.5", "--seed", "3", "--out", str(out),
    ]


def test_design_gait_repeats_and_writes_the_clis_files(root: Path, cli: Path, tmp_path: Path) -> None:
    scene = root / "scenes" / "walker60.toml"
    run_cli(cli, _design_cli_args(scene, tmp_path / "cli"), cwd=tmp_path)
    a = jetflex.design_gait(jetflex.Scene.load(scene), {"body[0].mass_g": (40, 100)}, out=tmp_path / "a", **WALKER_DESIGN)
    b = jetflex.design_gait(scene, ["body[0].mass_g=40:100"], out=tmp_path / "b", **WALKER_DESIGN)
    assert a.best_score == b.best_score and a.best_values == b.best_values
    assert list(a.best_values) == ["body[0].mass_g"] and 40.0 <= a.best_values["body[0].mass_g"] <= 100.0
    assert a.best_score > 0.0 and a.best_infeasible is None and a.feasible == a.candidates == 8
    assert (a.generations, a.population, a.restarts, a.resumed) == (2, 4, 0, 0)
    assert a.convergence == b.convergence and [r["generation"] for r in a.convergence] == [0, 1]
    assert a.convergence[-1]["best_so_far"] == pytest.approx(a.best_score, abs=1e-6)
    assert a.dir == tmp_path / "a" and "jetflex.Design" in repr(a) and "\n" not in repr(a)
    # The CLI's numbers and files, byte for byte.
    cli_dir = tmp_path / "cli"
    want = json.loads((cli_dir / "design.json").read_text())
    assert a.summary == want and want["best"]["score"] == a.best_score
    assert a.best_gait == want["best_gait"] and "mm/s" in a.best_gait and "BL/s" in a.best_gait
    for f in ["best.toml", "convergence.csv", "report.md", "design.json"]:
        assert (a.dir / f).read_bytes() == (cli_dir / f).read_bytes(), f
    assert a.report == (cli_dir / "report.md").read_text() and "8 candidates evaluated, 8 feasible" in a.report
    # The best scene runs, with the best mass in it.
    best = a.best_scene
    assert isinstance(best, jetflex.Scene) and f"mass_g = {a.best_values['body[0].mass_g']}" in best.to_toml()
    r = jetflex.run(best, duration=0.5)
    assert r.speed_mm_s is not None and r.speed_mm_s > 0.0
    # Resumed over its own finished journal: every candidate read back, the same result.
    c = jetflex.design_gait(scene, {"body[0].mass_g": (40, 100)}, out=tmp_path / "a", resume=True, **WALKER_DESIGN)
    assert c.resumed == c.candidates == 8 and (c.best_score, c.best_values) == (a.best_score, a.best_values)
    # Another search's journal is refused.
    with pytest.raises(jetflex.ArgumentError) as e:
        jetflex.design_gait(scene, {"body[0].mass_g": (40, 100)}, out=tmp_path / "a", resume=True, **{**WALKER_DESIGN, "seed": 4})
    assert e.value.argument == "resume" and "another search" in str(e.value)


def test_design_gait_outside_the_envelope_has_no_feasible_candidate(root: Path, tmp_path: Path) -> None:
    # 130–150 L/min split over two legs: 65–75 L/min each, beyond Model C's measured 20–60.
    d = jetflex.design_gait(
        root / "scenes" / "walker60.toml",
        {"supply[0].flow_lpm": (130, 150)},
        budget=4,
        population=4,
        spread=1,
        duration=0.5,
        out=tmp_path / "d",
    )
    assert d.feasible == 0 and d.candidates == 4 and d.best_score <= -1e6
    assert d.best_infeasible is not None and d.best_infeasible.startswith("outside the envelope")
    assert d.best_gait.startswith("infeasible: outside the envelope")
    assert d.summary["best"]["infeasible"] == d.best_infeasible and d.summary["envelope"] == "strict"
    assert "0 feasible" in d.report and "outside the envelope" in d.report
    assert all(60.0 < v / 2 < 80.0 for v in d.best_values.values())


def test_design_gait_errors_are_the_packages_exceptions(root: Path, cli: Path, tmp_path: Path) -> None:
    scene = root / "scenes" / "walker60.toml"
    p = run_cli(
        cli,
        ["design", "gait", str(scene), "--vary", "body[0].nope=1:2", "--budget", "8", "--out", str(tmp_path / "c")],
        cwd=tmp_path,
        check=False,
    )
    assert p.returncode == 2
    with pytest.raises(jetflex.SceneError) as e:
        jetflex.design_gait(scene, {"body[0].nope": (1, 2)}, budget=8, out=tmp_path / "p")
    assert str(e.value) == error_line(p) and "\n" not in str(e.value)
    assert e.value.field == "body[0].nope" and "unknown field `nope`" in str(e.value)
    assert not (tmp_path / "p").exists()  # checked before anything is written
    for kwargs, arg, text in [
        (dict(vary=["body[0].mass_g=100:40"]), "vary", "HI must be above LO"),
        (dict(vary={"body[0].mass_g": (40,)}), "vary", "(LO, HI)"),
        (dict(vary=[], budget=8), "vary", "at least one field"),
        (dict(budget=0), "budget", "between 1 and"),
        (dict(budget=-1), "budget", "negative"),
        (dict(spread=13), "spread", "between 1 and 12"),
        (dict(objective="fast"), "objective", "speed-at-flow"),
        (dict(objective="speed_at_flow"), "max_flow_lpm", "max-flow-lpm"),
        (dict(envelope="loose"), "envelope", "strict"),
        (dict(jobs=0), "jobs", "at least 1"),
    ]:
        args = {"vary": {"body[0].mass_g": (40, 100)}, "budget": 4, **kwargs}
        with pytest.raises(jetflex.ArgumentError) as a:
            jetflex.design_gait(scene, out=tmp_path / "p", **args)
        assert a.value.argument == arg and text in str(a.value), (kwargs, str(a.value))
        assert str(a.value).startswith(f"argument {arg}: ") and "\n" not in str(a.value)
    # A scene that is no file cannot be searched (the search reads the file).
    s = jetflex.Scene.from_toml(scene.read_text(), path=tmp_path / "nowhere.toml")
    with pytest.raises(jetflex.ArgumentError, match="save the scene first"):
        jetflex.design_gait(s, {"body[0].mass_g": (40, 100)}, budget=4, out=tmp_path / "p")
    # Not a rig.
    with pytest.raises(jetflex.ArgumentError, match="not a rig"):
        jetflex.design_gait(root / "scenes" / "model_d.toml", {"actuator[0].flow_lpm": (30, 60)}, budget=4, out=tmp_path / "p")
    # An output jetflex did not write is left alone.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(jetflex.OutputError):
        jetflex.design_gait(scene, {"body[0].mass_g": (40, 100)}, budget=4, spread=1, duration=0.1, out=mine)
    assert sorted(os.listdir(mine)) == ["notes.txt"]


def test_sigint_in_design_gait_raises_keyboard_interrupt_within_a_second(root: Path, tmp_path: Path) -> None:
    script = tmp_path / "design.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import signal, jetflex
            signal.signal(signal.SIGINT, signal.default_int_handler)  # as in the run's test
            print("started", flush=True)
            try:
                jetflex.design_gait({str(root / "scenes" / "walker60.toml")!r}, {{"body[0].mass_g": (40, 100)}},
                                    budget=100000, spread=1, duration=600.0, out={str(tmp_path / "d")!r})
            except KeyboardInterrupt as e:
                print("interrupted", getattr(e, "done", None), getattr(e, "journal", None), flush=True)
                raise
            print("finished", flush=True)
            """
        )
    )
    p, out, err, took = _interrupt(script)
    assert "interrupted" in out and "KeyboardInterrupt" in err, (out, err)
    assert took < 1.0, f"took {took:.2f} s"
    # The journal is left for resume=True, and the exception says so.
    journal = tmp_path / "d" / "journal.jsonl"
    assert journal.is_file()
    assert out.split() == ["interrupted", "0", str(journal)], out
    assert f"the 0 candidate(s) finished are in {journal}; continue with the same call and resume=True" in err, err
