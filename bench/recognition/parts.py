#!/usr/bin/env python3
"""Recognition on each part: heaps of one part type (and one mixed bin) over many seeds.

For every T-LESS part in ../shared/assets/tless_subset the model is built with `binpick model` into
the work folder (never into the tree); the casting and the block use their committed model files.
Each part gets heap scenes like scenes/default.yaml (light-section sensor) and scenes/heap-ideal.yaml
(ideal sensor) with --count parts, rendered once per (part, preset, seed) with `binpick render`
(cached: rendering is deterministic per seed), and recognized with `binpick recognize` from the depth
image and the camera alone; the ground truth is read by the evaluation only. The mixed bin holds
several T-LESS parts and the casting in one scene, recognized with every model at once.

Results are reported on held-out seeds (>= 10000; tuning uses seeds below 10000).
Usage: bench/recognition/parts.py --binpick BUILD/app/binpick [--seeds 20] [--jobs 2] [--markdown]
"""
import argparse
import concurrent.futures
import hashlib
import json
import math
import os
import re
import shlex
import shutil
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TLESS = ["obj_04", "obj_05", "obj_06", "obj_08", "obj_09", "obj_13", "obj_19"]
PROJECT = {"casting": "casting/casting.yaml", "block": "block/block.yaml"}
PRESETS = {"light-section": "scenes/default.yaml", "ideal": "scenes/heap-ideal.yaml"}
MIN_VISIBLE = 0.5  # recall counts objects at least this visible (the evaluation's min_visible)


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def wilson(k, n, z=1.96):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def build_models(a, parts):
    """Model file per part name: T-LESS meshes extracted into the work folder, project models as committed."""
    models, warnings = {}, {}
    for p in parts:
        if p in PROJECT:
            models[p] = os.path.join(a.project_models, PROJECT[p])
            continue
        mesh = os.path.join(a.assets, p + ".stl")
        if not os.path.exists(mesh):
            sys.exit(f"parts.py: {mesh}: not found (--assets names the folder of the T-LESS meshes)")
        out = os.path.join(a.cache, "models", p + ".yaml")
        os.makedirs(os.path.dirname(out), exist_ok=True)
        res = run([a.binpick, "model", mesh, "--scale", "0.001", "--name", p, "--out", out])
        warnings[p] = [l.strip() for l in res.stdout.splitlines() if "WARNING" in l]
        models[p] = out
    return models, warnings


def scene_text(preset, name, objects, count):
    """The preset's scene with its objects replaced (model paths absolute)."""
    text = open(os.path.join(ROOT, PRESETS[preset])).read()
    block = "objects:\n" + "".join(f"  - model: {m}\n    count: {count}\n" for m in objects)
    text, n = re.subn(r"^objects:\n(?:  .*\n)+", block, text, flags=re.M)
    assert n == 1, f"{PRESETS[preset]}: no objects block to replace"
    text, n = re.subn(r"^name: .*$", f"name: {name}", text, flags=re.M)
    assert n == 1
    return text


def write_scene(a, key, preset, objects, count):
    text = scene_text(preset, f"{key}-{preset}", objects, count)
    tag = hashlib.sha256(text.encode()).hexdigest()[:10]
    path = os.path.join(a.cache, "scenes", f"{key}-{preset}-{tag}.yaml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    if not os.path.exists(path):
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    return path, os.path.join(a.cache, "frames", f"{key}-{preset}-{tag}")


def recognition_scene(a, scene):
    """The scene `recognize` reads: the rendered scene plus the --recognition block, if any (rendering
    does not depend on recognition's keys, so both share the rendered frames)."""
    if not a.recognition_text:
        return scene, ""
    text = open(scene).read().rstrip("\n") + "\n" + a.recognition_text
    tag = hashlib.sha256(text.encode()).hexdigest()[:10]
    path = scene[: -len(".yaml")] + f"-recognition-{tag}.yaml"
    if not os.path.exists(path):
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    return path, "-" + tag


def frame(a, scene, frames_dir, models, seed, key, preset):
    """Render (once) and recognize one frame; returns the per-model counts and the time."""
    d = os.path.join(frames_dir, str(seed))
    if not os.path.exists(os.path.join(d, "scene_gt.json")):
        tmp = d + ".rendering"
        shutil.rmtree(tmp, ignore_errors=True)
        run([a.binpick, "render", scene, "--seed", str(seed), "--out", tmp])
        shutil.rmtree(d, ignore_errors=True)
        os.replace(tmp, d)
    reco_scene, tag = recognition_scene(a, scene)
    out = os.path.join(a.cache, "recognized", f"{key}-{preset}{tag}", str(seed))
    cmd = [a.binpick, "recognize", "--depth", os.path.join(d, "depth.png"), "--camera", os.path.join(d, "camera.json")]
    for m in models:
        cmd += ["--model", m]
    cmd += ["--gt", os.path.join(d, "scene_gt.json"), "--scene", reco_scene, "--out", out]
    res = run(cmd)
    ms = float("nan")
    for line in res.stdout.splitlines():
        hit = re.match(r"detected \d+ objects, \d+ possible objects, ([0-9.]+) ms", line)
        if hit:
            ms = float(hit.group(1))
    det = json.load(open(os.path.join(out, "detections.json")))
    gt = json.load(open(os.path.join(d, "scene_gt.json")))["objects"]
    ev = det["evaluation"]
    counts = [dict(visible=0, visible_correct=0, detections=0, correct=0) for _ in models]
    for g, o in zip(gt, ev["objects"]):
        c = counts[g["model"]]
        vis = g["visible_fraction"] >= MIN_VISIBLE
        c["visible"] += vis
        c["visible_correct"] += vis and o["correct"]
        c["correct"] += o["correct"]
    for x in det["detected"]:
        counts[x["model"]]["detections"] += 1
    # The binary's own per-model figures (when it reports them) must agree with the ones counted here.
    for m, pm in enumerate(ev.get("per_model", [])):
        mine = counts[m]
        theirs = dict(visible=pm["visible_objects"], visible_correct=pm["visible_correct"], detections=pm["detections"],
                      correct=pm["correct"])
        if mine != theirs:
            sys.exit(f"parts.py: {out}: model {m}: per-model evaluation {theirs} differs from the objects' {mine}")
    return dict(counts=counts, ms=ms, left=len(json.load(open(os.path.join(d, "scene_gt.json"))).get("left_bin", [])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binpick", required=True, help="the binpick binary")
    ap.add_argument("--parts", default=",".join(TLESS + ["casting", "block", "mixed"]),
                    help="comma-separated: T-LESS ids, casting, block, mixed (default: all)")
    ap.add_argument("--presets", default="light-section,ideal")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=10000, help="results on held-out seeds >= 10000; tune below")
    # 20 as in scenes/default.yaml: the bin holds 20 of even the largest part (obj_08, 168 mm) in about
    # two layers; the table's "left bin" column shows whether any fell out.
    ap.add_argument("--count", type=int, default=20, help="parts per heap (the mixed bin: count // its parts of each)")
    ap.add_argument("--mixed", default="obj_05,obj_08,obj_19", help="the T-LESS parts of the mixed bin (with the casting)")
    ap.add_argument("--cache", default="/tmp/binpick-parts", help="work folder: models, scenes, rendered frames")
    ap.add_argument("--assets", default=os.path.join(ROOT, "..", "shared", "assets", "tless_subset"))
    ap.add_argument("--project-models", default=os.path.join(ROOT, "models"),
                    help="folder of the casting's and the block's model files (those of the binary's own checkout)")
    ap.add_argument("--jobs", type=int, default=1, help="frames in parallel")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown (docs/RESULTS.md)")
    ap.add_argument("--verbose", action="store_true", help="one line per frame")
    ap.add_argument("--recognition", metavar="YAML",
                    help="a file holding a top-level `recognition:` block added to every scene recognize reads "
                         "(scenes/README.md lists its keys); the frames are the same")
    a = ap.parse_args()
    a.recognition_text = ""
    if a.recognition:
        try:
            a.recognition_text = open(a.recognition).read()
        except OSError as e:
            sys.exit(f"parts.py: --recognition: {a.recognition}: {e.strerror}")
        if not re.match(r"^recognition:\s*\n", a.recognition_text):
            sys.exit(f"parts.py: --recognition: {a.recognition}: expected a file starting with 'recognition:'")
    a.binpick = os.path.abspath(a.binpick)
    a.cache = os.path.abspath(a.cache)
    a.project_models = os.path.abspath(a.project_models)
    parts = [p for p in a.parts.split(",") if p]
    presets = [p for p in a.presets.split(",") if p]
    for p in presets:
        if p not in PRESETS:
            sys.exit(f"parts.py: --presets: unknown preset '{p}' (expected {', '.join(PRESETS)})")
    mixed = [p for p in a.mixed.split(",") if p] + ["casting"]
    for p in parts + mixed:
        if p not in TLESS and p not in PROJECT and p != "mixed":
            sys.exit(f"parts.py: unknown part '{p}' (expected one of {', '.join(TLESS + list(PROJECT))}, mixed)")
    if a.seeds < 1 or a.count < 1 or a.jobs < 1:
        sys.exit("parts.py: --seeds, --count and --jobs must be at least 1")

    needed = sorted({p for p in parts if p != "mixed"} | (set(mixed) if "mixed" in parts else set()))
    models, warnings = build_models(a, needed)
    # (row key, preset) -> list of frame results; a mixed bin holds count // len(mixed) of each part.
    jobs = []
    for key in parts:
        names = mixed if key == "mixed" else [key]
        count = max(1, a.count // len(names))
        for preset in presets:
            scene, frames_dir = write_scene(a, key, preset, [models[n] for n in names], count)
            for seed in range(a.first_seed, a.first_seed + a.seeds):
                jobs.append((key, names, preset, scene, frames_dir, seed))
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        futures = {pool.submit(frame, a, j[3], j[4], [models[n] for n in j[1]], j[5], j[0], j[2]): j for j in jobs}
        done = 0
        for f in concurrent.futures.as_completed(futures):
            key, names, preset, _, _, seed = futures[f]
            try:
                r = f.result()
            except subprocess.CalledProcessError as e:
                sys.exit(f"parts.py: {' '.join(map(shlex.quote, e.cmd))} failed ({e.returncode}): {e.stderr.strip()}")
            results.setdefault((key, preset), []).append((seed, r))
            done += 1
            if a.verbose:
                c = [f"{names[m]} {x['visible_correct']}/{x['visible']} found, {x['detections'] - x['correct']} false"
                     for m, x in enumerate(r["counts"])]
                print(f"  {key} {preset} seed {seed}: {'; '.join(c)}, {r['ms']:.1f} ms", file=sys.stderr)
            elif sys.stderr.isatty():
                print(f"\r  {done}/{len(jobs)} frames", end="", file=sys.stderr)
    if sys.stderr.isatty() and not a.verbose:
        print(file=sys.stderr)

    rows = []
    for key in parts:
        names = mixed if key == "mixed" else [key]
        for preset in presets:
            frames = sorted(results[(key, preset)])
            ms = statistics.median(r["ms"] for _, r in frames)
            left = sum(r["left"] for _, r in frames)
            for m, n in enumerate(names + (["all"] if len(names) > 1 else [])):
                tot = dict(visible=0, visible_correct=0, detections=0, correct=0)
                for _, r in frames:
                    for mm, c in enumerate(r["counts"]):
                        if m == len(names) or mm == m:
                            for k in tot:
                                tot[k] += c[k]
                label = n if len(names) == 1 else f"mixed: {n}"
                rows.append(dict(part=label, preset=preset, frames=len(frames), left=left, ms=ms,
                                 warned="yes" if warnings.get(n) else ("no" if n in warnings else "-"), **tot))

    seeds = f"seeds {a.first_seed}..{a.first_seed + a.seeds - 1}"
    command = " ".join(shlex.quote(x) for x in [os.path.relpath(sys.argv[0])] + sys.argv[1:])
    mixed_text = " + ".join(f"{max(1, a.count // len(mixed))} {n}" for n in mixed)
    mixed_text = f" (mixed bin: {mixed_text})" if "mixed" in parts else ""
    head = (f"Recognition per part: {a.count} parts per heap{mixed_text}, {seeds} "
            f"({a.seeds} frames per row), objects >= {MIN_VISIBLE:.0%} visible; Wilson 95 % intervals over objects.")
    cols = ["part", "preset", "visible", "recall", "recall 95 % CI", "detections", "precision", "false", "ms/frame", "left bin",
            "warned"]
    table = []
    for r in rows:
        rec = r["visible_correct"] / r["visible"] if r["visible"] else float("nan")
        prec = r["correct"] / r["detections"] if r["detections"] else float("nan")
        lo, hi = wilson(r["visible_correct"], r["visible"])
        table.append([r["part"], r["preset"], str(r["visible"]), f"{rec:.2f}", f"{lo:.2f}-{hi:.2f}", str(r["detections"]),
                      f"{prec:.2f}" if r["detections"] else "-", str(r["detections"] - r["correct"]), f"{r['ms']:.1f}",
                      str(r["left"]), r["warned"]])
    print(head)
    print(f"binary {a.binpick}; command: {command}")
    if a.recognition_text:
        print("recognition keys added to every scene: " + " ".join(a.recognition_text.split()))
    print("ms/frame: median recognition time per frame as `binpick recognize` reports it (--jobs "
          f"{a.jobs}; the one-core benchmark is bench/recognition); left bin: objects that fell out of the bin while "
          "settling, over all frames of the row; warned: `binpick model` printed a recognizability warning.")
    if a.markdown:
        print()
        print("| " + " | ".join(cols) + " |")
        print("|" + "|".join("---" if i < 2 else "--:" for i in range(len(cols))) + "|")
        for t in table:
            print("| " + " | ".join(t) + " |")
    else:
        w = [max(len(c), *(len(t[i]) for t in table)) for i, c in enumerate(cols)]
        print("  ".join(c.ljust(w[i]) if i < 2 else c.rjust(w[i]) for i, c in enumerate(cols)))
        for t in table:
            print("  ".join(x.ljust(w[i]) if i < 2 else x.rjust(w[i]) for i, x in enumerate(t)))
    for p, ws in warnings.items():
        for w in ws:
            print(f"{p}: {w}")


if __name__ == "__main__":
    sys.exit(main())
