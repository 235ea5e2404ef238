"""One line of scripts/test-gltf's report from a reader's JSON result.

    python3 scripts/gltf_report.py three RESULT.json SCENE T
    python3 scripts/gltf_report.py blender BLENDER.log SCENE
"""

import json
import sys


def three(path, scene, t):
    d = json.load(open(path))
    problems = f"; page errors: {d['problems']}" if d["problems"] else ""
    print(
        f"  three.js {scene:20} t = {t} s: IoU {d['iou']:.3f} ({d['three']} px three.js, "
        f"{d['jetflex']} px jetflex, {d['nodes']} nodes){problems}"
    )


def blender(path, scene):
    lines = [l for l in open(path) if l.startswith("CHECK ")]
    if not lines:
        sys.exit(f"  Blender {scene}: no result; its log:\n" + "".join(open(path).readlines()[-20:]))
    d = json.loads(lines[-1][len("CHECK "):])
    worst = max(abs(e) for e in d["tip_error_mm"])
    print(
        f"  Blender {d['blender']} {scene:20} t = {d['t']} s: {d['objects_imported']} objects for "
        f"{d['nodes_in_file']} nodes, animation {d['duration_blender_s']:.3f} s "
        f"(file {d['duration_file_s']:.3f} s), {d['actuator']}'s tip off the trace by {worst:.1e} mm"
    )


if __name__ == "__main__":
    kind, *rest = sys.argv[1:]
    {"three": three, "blender": blender}[kind](*rest)
