#!/usr/bin/env python3
"""jetflex against MuJoCo on the same two jobs, whole processes, alternated: the manual's table (docs/src/mujoco.md).

    pip install mujoco==4.0.1 pillow numpy
    cargo build --release
    python3 benches/mujoco_compare.py [--reps 5] [--jobs physics,run,figure]

Jobs (both sides do the same work):
  physics  12 Model D actuators of 10 segments, 10 s simulated at dt = 1 ms, the jet's
           hysteresis switch every step, no frames. jetflex: `jetflex run
           benches/scenes/chains_12x10.toml --no-render` (it also writes trace.csv and
           summary.json). MuJoCo: capsule chains on hinge joints calibrated like jetflex's
           (joint stiffness k(N+1)(2N+1)/(6N), damping in the same ratio, segment masses scaled
           so the first mode is the rod's), Euler integrator, the switch evaluated in Python
           between mj_step1 and mj_step2, the tip thrust through xfrc_applied.
  run      `jetflex run scenes/model_d.toml` (one Model D actuator, N = 8, 10 s, 201 frames at
           360x270 and 20 fps: PNGs, GIF, trace, summary) against the same in MuJoCo: one chain
           of 8 segments, a frame every 50 ms from mujoco.Renderer (default quality: shadows,
           4x MSAA) written as PNG, the GIF from Pillow, the trace as CSV.
  figure   One 640x480 figure frame of 12 Model D actuators x 8 segments, shadows, 4x MSAA,
           render + readback, and the GIF of 100 such frames: timed in-process on both sides
           (the issue's "frame" and "GIF" rows). jetflex: `examples/figure_job.rs` on
           benches/scenes/array12_figure.toml (2 s simulated, a frame every 20 steps, one
           untimed warm-up frame, the median of the 100 render calls, then `write_gif`).
           MuJoCo: the same chains as `physics` with 8 segments, mujoco.Renderer at 640x480
           (default quality: shadows with a 2048 map, 4x MSAA) from a camera that frames the whole
           row three-quarter on, as jetflex's does, update_scene + render of each
           of 100 frames (one warm-up first), the median, then Pillow's GIF of the 100 frames.
           Needs `cargo build --release --example figure_job`.

Each repetition runs jetflex, then MuJoCo, so drifts of the machine's speed hit both; the table
gives the medians and the ratio of medians. This script's own MuJoCo side runs in a child
process (`python3 mujoco_compare.py mujoco-physics|mujoco-run OUT`), timed like jetflex.
Rendering uses EGL (Mesa llvmpipe without a GPU): MUJOCO_GL=egl.
"""
import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Model D of the paper (Table II) at 60 L/min, as in scenes/model_d.toml.
LENGTH, INERTIA, K_ROD, C_ROD = 0.14, 7.90e-5, 0.0163, 2.57e-4
AREA, RHO, Q = 2.8e-5, 1.2, 60.0 / 60000.0
F_JET = RHO * Q * Q / AREA
PSI = math.radians(35.0)
DT = 0.001
RADIUS = 0.005


def chain_mjcf(n_chains, n_seg, width, height):
    import numpy as np

    h = LENGTH / n_seg
    m = 3.0 * INERTIA / (LENGTH ** 2 * n_seg)  # the uniform chain with the rod's inertia
    a = np.array([[h if j < i else (h / 2 if j == i else 0.0) for j in range(n_seg)]
                  for i in range(n_seg)])
    lo = np.tril(np.ones((n_seg, n_seg)))
    mass = lo.T @ (m * a.T @ a + m * h * h / 12.0 * np.eye(n_seg)) @ lo
    kappa = K_ROD * (n_seg + 1) * (2 * n_seg + 1) / (6 * n_seg)
    w1sq = np.min(np.linalg.eigvals(np.linalg.solve(mass, kappa * np.eye(n_seg))).real)
    ms = w1sq * INERTIA / K_ROD * m  # segment mass scaled so the first mode is sqrt(k/I)
    it, ia = ms * h * h / 12.0, 0.5 * ms * RADIUS ** 2
    out = [f"""<mujoco model="chains">
  <option timestep="{DT}" gravity="0 0 0" integrator="Euler"><flag contact="disable"/></option>
  <visual><global offwidth="{width}" offheight="{height}"/><quality shadowsize="2048"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".75 .75 .75" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.9 0.5 0.2 1"/>
    <joint type="hinge" axis="0 1 0" stiffness="{kappa:.10g}" damping="{C_ROD / K_ROD * kappa:.10g}"/>
  </default>
  <worldbody>
    <light pos="0 0 1.2" dir="0 0 -1"/>
    <geom type="plane" size="1 1 0.01" material="grid" pos="0 0 -0.02"/>
    <camera name="cam" pos="0.05 -0.4 0.12" xyaxes="1 0 0 0 0.3 0.95"/>
    <camera name="fig" pos="0.30 -0.42 0.28" xyaxes="0.8137 0.5812 0 -0.2279 0.3191 0.9199"/>
"""]
    for c in range(n_chains):
        y = (c - 0.5 * (n_chains - 1)) * 0.03
        for j in range(n_seg):
            pos = f"0 {y:.4f} 0" if j == 0 else f"0 0 {h:.10g}"
            out.append(f'<body name="c{c}s{j}" pos="{pos}"><joint/>'
                       f'<inertial pos="0 0 {h / 2:.10g}" mass="{ms:.10g}" diaginertia="{it:.10g} {it:.10g} {ia:.10g}"/>'
                       f'<geom type="capsule" fromto="0 0 0 0 0 {h:.10g}" size="{RADIUS}"/>')
        out.append("</body>" * n_seg + "\n")
    out.append("  </worldbody>\n</mujoco>\n")
    return "".join(out)


class Chains:
    """The MuJoCo model and data, and each chain's jet switch."""

    def __init__(self, n_chains, n_seg, width=640, height=480):
        import mujoco
        import numpy as np

        self.mj, self.np = mujoco, np
        self.m = mujoco.MjModel.from_xml_string(chain_mjcf(n_chains, n_seg, width, height))
        self.d = mujoco.MjData(self.m)
        self.n = n_seg
        self.tip = np.array([self.m.body(f"c{c}s{n_seg - 1}").id for c in range(n_chains)])
        self.h = LENGTH / n_seg
        g = (n_seg - np.arange(n_seg)) / n_seg  # static shape under a tip force
        self.d.qpos[:] = np.tile(g / g.sum() * 1.0, n_chains)  # chord angle 1 rad
        self.s = np.full(n_chains, -1.0)
        mujoco.mj_forward(self.m, self.d)
        self.push()

    def tip_and_theta(self):
        rot = self.d.xmat[self.tip]
        tip = self.d.xpos[self.tip] + self.h * rot[:, [2, 5, 8]]
        v = tip - self.d.xpos[self.tip - (self.n - 1)]
        return tip, self.np.arctan2(v[:, 0], v[:, 2])

    def push(self):
        rot = self.d.xmat[self.tip]
        tip = self.d.xpos[self.tip] + self.h * rot[:, [2, 5, 8]]
        f = (self.s * F_JET)[:, None] * rot[:, [0, 3, 6]]
        self.d.xfrc_applied[self.tip, :3] = f
        self.d.xfrc_applied[self.tip, 3:] = self.np.cross(tip - self.d.xipos[self.tip], f)

    def step(self):
        self.mj.mj_step1(self.m, self.d)
        tip, theta = self.tip_and_theta()
        np = self.np
        self.s = np.where(theta >= PSI, -1.0, np.where(theta <= -PSI, 1.0, self.s))
        self.push()
        self.mj.mj_step2(self.m, self.d)
        return tip, theta


def mujoco_physics(out):
    sim = Chains(12, 10)
    for _ in range(int(round(10.0 / DT))):
        sim.step()


def mujoco_run(out):
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco
    import numpy as np
    from PIL import Image

    os.makedirs(os.path.join(out, "frames"), exist_ok=True)
    sim = Chains(1, 8, 360, 270)
    renderer = mujoco.Renderer(sim.m, height=270, width=360)
    steps, every = int(round(10.0 / DT)), int(round(1.0 / (20 * DT)))
    rows, frames = [], []
    for k in range(steps + 1):
        if k % every == 0:
            renderer.update_scene(sim.d, camera="cam")
            img = Image.fromarray(renderer.render())
            img.save(os.path.join(out, "frames", f"frame_{len(frames):05d}.png"))
            frames.append(img)
        tip, theta = sim.step()
        rows.append((k * DT, math.degrees(theta[0]), sim.s[0], *(tip[0] * 1e3)))
    np.savetxt(os.path.join(out, "trace.csv"), np.array(rows), delimiter=",",
               header="t_s,theta_deg,s,tip_x_mm,tip_y_mm,tip_z_mm", comments="", fmt="%.6g")
    frames[0].save(os.path.join(out, "model_d.gif"), save_all=True, append_images=frames[1:],
                   duration=50, loop=0)


def mujoco_figure(out):
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco
    from PIL import Image

    sim = Chains(12, 8, 640, 480)
    renderer = mujoco.Renderer(sim.m, height=480, width=640)
    renderer.update_scene(sim.d, camera="fig")
    renderer.render()
    ms, frames = [], []
    for k in range(2000):
        sim.step()
        if k % 20 == 0:
            t = time.perf_counter()
            renderer.update_scene(sim.d, camera="fig")
            pixels = renderer.render()
            ms.append((time.perf_counter() - t) * 1e3)
            frames.append(Image.fromarray(pixels))
    t = time.perf_counter()
    frames[0].save(os.path.join(out, "figure.gif"), save_all=True, append_images=frames[1:],
                   duration=40, loop=0)
    gif_s = time.perf_counter() - t
    print(f"frame_ms {statistics.median(ms):.2f} gif_s {gif_s:.3f}")


def in_process(cmd):
    """The `frame_ms X gif_s Y` line a figure job prints, as (ms per frame, s for the GIF)."""
    words = subprocess.run(cmd, check=True, capture_output=True, text=True,
                           cwd=ROOT).stdout.split()
    return float(words[words.index("frame_ms") + 1]), float(words[words.index("gif_s") + 1])


def timed(cmd):
    """Wall time (s) and CPU time (user + system, s) of one whole process."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def target_dir():
    """Cargo's target directory: $CARGO_TARGET_DIR, a .cargo/config's build.target-dir, or
    target/, as `cargo metadata` reports it."""
    try:
        meta = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"],
                              cwd=ROOT, capture_output=True, text=True, check=True)
        return json.loads(meta.stdout)["target_directory"]
    except (OSError, subprocess.CalledProcessError, ValueError, KeyError):
        return os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))


def main():
    sides = {"mujoco-physics": mujoco_physics, "mujoco-run": mujoco_run,
             "mujoco-figure": mujoco_figure}
    if len(sys.argv) == 3 and sys.argv[1] in sides:
        sides[sys.argv[1]](sys.argv[2])
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--jobs", default="physics,run")
    ap.add_argument("--jetflex", default=None,
                    help="the jetflex binary (default: release/jetflex in cargo's target directory)")
    args = ap.parse_args()
    if args.jetflex is None:
        args.jetflex = os.path.join(target_dir(), "release", "jetflex")
    me = os.path.abspath(__file__)
    rows, figure = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for job in args.jobs.split(","):
            out = os.path.join(tmp, job)
            if job == "figure":
                ours = [os.path.join(os.path.dirname(args.jetflex), "examples/figure_job")]
                theirs = [sys.executable, me, "mujoco-figure", tmp]
                for _ in range(args.reps):
                    figure.append((in_process(ours), in_process(theirs)))
                    (fa, ga), (fb, gb) = figure[-1]
                    print(f"figure: jetflex {fa:.1f} ms a frame, GIF {ga:.2f} s; "
                          f"MuJoCo {fb:.1f} ms, Pillow GIF {gb:.2f} s", file=sys.stderr)
                continue
            if job == "physics":
                ours = [args.jetflex, "run", "benches/scenes/chains_12x10.toml", "--no-render",
                        "--out", out + "_jetflex"]
                what = "12 Model D × 10 segments, 10 s, no frames"
            else:
                ours = [args.jetflex, "run", "scenes/model_d.toml", "--out", out + "_jetflex"]
                what = "`run scenes/model_d.toml`: 10 s, 201 frames 360×270, PNGs + GIF + trace"
            theirs = [sys.executable, me, "mujoco-" + job, out + "_mujoco"]
            a, b = [], []
            for _ in range(args.reps):
                a.append(timed(ours))
                b.append(timed(theirs))
                print(f"{job}: jetflex {a[-1][0]:.2f} s ({a[-1][1]:.2f} s CPU), "
                      f"MuJoCo {b[-1][0]:.2f} s ({b[-1][1]:.2f} s CPU)", file=sys.stderr)
            med = lambda xs, i: statistics.median(x[i] for x in xs)  # noqa: E731
            rows.append((what, med(a, 0), med(b, 0), med(a, 1), med(b, 1)))
    print(f"\n{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}, {args.reps} alternated "
          "repetitions, medians (CPU = user + system of the whole process)\n")
    if rows:
        print("| job | jetflex wall | MuJoCo wall | ratio | jetflex CPU | MuJoCo CPU | CPU ratio |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
    for what, wa, wb, ca, cb in rows:
        print(f"| {what} | {wa:.2f} s | {wb:.2f} s | **{wa / wb:.2f}** | {ca:.2f} s | {cb:.2f} s | "
              f"{ca / cb:.2f} |")
    if figure:
        med = lambda i, j: statistics.median(x[i][j] for x in figure)  # noqa: E731
        print("\n| figure job (in-process, medians) | jetflex | MuJoCo / Pillow | ratio |")
        print("| --- | --- | --- | --- |")
        print(f"| one 640×480 frame, 12 × 8 segments, shadows, 4× MSAA | {med(0, 0):.1f} ms | "
              f"{med(1, 0):.1f} ms | **{med(0, 0) / med(1, 0):.2f}** |")
        print(f"| GIF of 100 such frames | {med(0, 1):.2f} s | {med(1, 1):.2f} s | "
              f"**{med(0, 1) / med(1, 1):.2f}** |")


if __name__ == "__main__":
    main()
