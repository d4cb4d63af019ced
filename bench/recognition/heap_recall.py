#!/usr/bin/env python3
"""Recall/precision of `binpick recognize` on physics-dropped 20-casting heaps over many seeds.

Renders each (preset, seed) once into a cache folder (rendering is deterministic per seed), then runs
recognition on the depth image + camera only; ground truth is used by the evaluation alone.
Usage: bench/recognition/heap_recall.py --binpick BUILD/app/binpick [--seeds 20] [--cache /tmp/heaps]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys

# preset -> (scene, model); the paper layout (§7) is kept apart: run it with --presets paper-sim20.
PRESETS = {"light-section": ("scenes/default.yaml", "models/casting/casting.yaml"),
           "ideal": ("scenes/heap-ideal.yaml", "models/casting/casting.yaml"),
           "paper-sim20": ("scenes/paper-sim20.yaml", "models/block/block.yaml")}


def run(cmd):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--binpick", required=True)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--cache", default="/tmp/binpick-heaps")
    ap.add_argument("--presets", default="light-section,ideal")
    ap.add_argument("--verbose", action="store_true")
    ap.add_argument("--recognition", default="", help="extra recognition keys for experiments, e.g. 'high_threshold: 3; refine: false'")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    for preset in a.presets.split(","):
        scene = render_scene = os.path.join(root, PRESETS[preset][0])
        model = os.path.join(root, PRESETS[preset][1])
        if a.recognition:
            # An experiment: the preset's scene with extra recognition keys, written next to the cache.
            text = open(scene).read().replace("../models/", os.path.join(root, "models") + "/")
            text += "recognition:\n" + "".join(f"  {kv.strip()}\n" for kv in a.recognition.split(";"))
            os.makedirs(a.cache, exist_ok=True)
            scene = os.path.join(a.cache, f"{preset}-experiment.yaml")
            open(scene, "w").write(text)
        recalls, precisions, ms, corrects, falses = [], [], [], [], []
        tot_vis = tot_vis_ok = tot_det = tot_false = 0
        for seed in range(a.first_seed, a.first_seed + a.seeds):
            d = os.path.join(a.cache, preset, str(seed))
            if not os.path.exists(os.path.join(d, "scene_gt.json")):
                run([a.binpick, "render", render_scene, "--seed", str(seed), "--out", d])
            out = os.path.join(d, "reco")
            res = subprocess.run([a.binpick, "recognize", "--depth", os.path.join(d, "depth.png"),
                                  "--camera", os.path.join(d, "camera.json"), "--model", model,
                                  "--gt", os.path.join(d, "scene_gt.json"), "--scene", scene, "--out", out],
                                 check=True, capture_output=True, text=True)
            for line in res.stdout.splitlines():
                if line.startswith("detected ") and " ms" in line:
                    ms.append(float(line.split(",")[-1].split()[0]))
            e = json.load(open(os.path.join(out, "detections.json")))["evaluation"]
            recalls.append(e["recall_visible"])
            precisions.append(e["precision"])
            tot_vis += e["visible_objects"]; tot_vis_ok += e["visible_correct"]
            tot_det += e["detections"]; tot_false += e["false_detections"]
            corrects.append(e["correct"]); falses.append(e["false_detections"])
            if a.verbose:
                print(f"  {preset} seed {seed}: recall {e['recall_visible']:.2f} ({e['visible_correct']}/{e['visible_objects']}) "
                      f"precision {e['precision']:.2f} ({e['detections']} det, {e['false_detections']} false)")
        print(f"{preset}: {len(recalls)} seeds  recall mean {statistics.mean(recalls):.3f} min {min(recalls):.3f} max {max(recalls):.3f}"
              f" | precision mean {statistics.mean(precisions):.3f} min {min(precisions):.3f} max {max(precisions):.3f}"
              f" | pooled recall {tot_vis_ok}/{tot_vis} precision {tot_det - tot_false}/{tot_det}"
              f" | correct per frame median {statistics.median(corrects)} false total {sum(falses)}"
              f" | wall ms mean {statistics.mean(ms) if ms else float('nan'):.1f}")


if __name__ == "__main__":
    sys.exit(main())
