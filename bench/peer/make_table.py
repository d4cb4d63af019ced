#!/usr/bin/env python3
# Assembles scripts/bench's outputs (Google Benchmark JSON, detections.json, the peer's JSON) into
# one Markdown table, prints it and writes docs/PERFORMANCE.md through a temp file and a rename.
import argparse
import json
import os
import re
import statistics
import subprocess


def load(path, default=None):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return default


def gb_medians(path):
    """name -> (median real time ms, median counters) from a --benchmark_repetitions run."""
    res = {}
    for b in (load(path, {}) or {}).get("benchmarks", []):
        if b.get("aggregate_name") != "median":
            continue
        scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        res[b["run_name"].replace("/process_time", "").replace("/real_time", "")] = (b["real_time"] * scale, b)
    return res


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load1, load5, load15 = os.getloadavg()
    return cpu, os.cpu_count(), (load1, load5, load15)


def fmt(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--build-type", default="Release")
    ap.add_argument("--doc", required=True)
    ap.add_argument("--command", default="scripts/bench")
    a = ap.parse_args()
    out = a.out_dir

    # ---- per-stage medians ----
    reco = gb_medians(os.path.join(out, "gb-recognition.json"))
    plan = gb_medians(os.path.join(out, "gb-planning.json"))
    rend = gb_medians(os.path.join(out, "gb-render.json"))
    sim = gb_medians(os.path.join(out, "gb-sim.json"))
    core = gb_medians(os.path.join(out, "gb-core.json"))

    scenes = []
    for line in open(os.path.join(out, "scenes.txt")):
        label, seed, scene, model, d = line.strip().split("|")
        det = load(os.path.join(d, "detections.json"), {})
        scenes.append(dict(label=label, seed=seed, model=model, dir=d, det=det))
    peers = {}
    for m in {s["model"] for s in scenes}:
        name = os.path.splitext(os.path.basename(m))[0]
        p = load(os.path.join(out, f"peer-{name}.json"), {})
        peers[m] = p
        for ps in p.get("scenes", []):
            for s in scenes:
                if s["dir"] == ps["dir"]:
                    s["peer"] = ps

    def stage_ms(key):
        v = [s["det"].get("stats", {}).get("ms", {}).get(key) for s in scenes]
        v = [x for x in v if x is not None]
        return statistics.median(v) if v else None

    def gb(tbl, name):
        return tbl[name][0] if name in tbl else None

    def gb_counter(tbl, name, counter):
        return tbl[name][1].get(counter) if name in tbl else None

    # BM_RecognizeFeatures prints its stage split (of the last iteration) on stdout.
    split = {}
    try:
        import re
        for line in open(os.path.join(out, "gb-recognition.log")):
            if line.startswith("noisy") and " objects 20 " in line:
                split = {k: float(v) for k, v in re.findall(r"(voting|peaks|positions|possible) ([0-9.]+)", line.split("ms:")[1])}
    except (OSError, IndexError):
        pass
    peaks_pos = None
    if stage_ms("peaks") is not None and stage_ms("positions") is not None:
        peaks_pos = statistics.median([s["det"]["stats"]["ms"]["peaks"] + s["det"]["stats"]["ms"]["positions"] for s in scenes
                                       if "stats" in s["det"]])
    rows = [
        ("feature extraction (640×480, 20 objects, 0.5 mm noise)", gb(reco, "BM_ExtractFeatures20Noise05mm"),
         "BM_ExtractFeatures20Noise05mm", stage_ms("features")),
        ("feature extraction (640×480, 20 objects, ideal)", gb(reco, "BM_ExtractFeatures20Ideal"), "BM_ExtractFeatures20Ideal", None),
        ("voting", split.get("voting"), "BM_RecognizeFeatures/20/1 (split of its last iteration)", stage_ms("voting")),
        ("peaks + positions", split["peaks"] + split["positions"] if "peaks" in split else None,
         "BM_RecognizeFeatures/20/1 (split)", peaks_pos),
        ("possible objects", split.get("possible"), "BM_RecognizeFeatures/20/1 (split)", stage_ms("possible")),
        ("voting → possible objects, 20 L-blocks, noisy features", gb(reco, "BM_RecognizeFeatures/20/1"),
         "BM_RecognizeFeatures/20/1", None),
        ("planning, gripper only", gb(plan, "BM_PlanGripperOnly"), "BM_PlanGripperOnly", None),
        ("planning, with arm", gb(plan, "BM_PlanWithArm"), "BM_PlanWithArm", None),
        ("grasp synthesis, casting (132 triangles)", gb(core, "BM_GraspSynthesisCasting"), "BM_GraspSynthesisCasting", None),
        ("grasp synthesis, T-LESS obj_05 (25 614 triangles)", gb(core, "BM_GraspSynthesisTlessObj05/iterations:3"),
         "BM_GraspSynthesisTlessObj05", None),
        ("render, ideal", gb(rend, "BM_RenderIdeal"), "BM_RenderIdeal", None),
        ("render, light-section sensing", gb(rend, "BM_SenseLightSection"), "BM_SenseLightSection", None),
        ("render, default-scene frame (20 castings of models/casting)", gb(rend, "BM_DefaultSceneRender"),
         "BM_DefaultSceneRender", None),
        ("light-section sensing, default-scene frame", gb(rend, "BM_DefaultSceneSense"), "BM_DefaultSceneSense", None),
        ("render + sensing, default-scene frame (target ≤ 10 ms)", gb(rend, "BM_DefaultSceneFrame"), "BM_DefaultSceneFrame",
         None),
        ("ground-truth visibility, 20 objects all moved", gb(rend, "BM_Visibility20AllMoved"), "BM_Visibility20AllMoved", None),
        ("drop & settle, 20-object heap (test-fixture casting)", gb(sim, "BM_HeapDropAndSettle/20/iterations:4"),
         "BM_HeapDropAndSettle/20", None),
        ("drop & settle, 20 castings (models/casting)", gb(sim, "BM_HeapDropAndSettleModelsCasting/20/iterations:4"),
         "BM_HeapDropAndSettleModelsCasting/20", None),
        ("drop & settle, 50 castings (models/casting)", gb(sim, "BM_HeapDropAndSettleModelsCasting/50/iterations:2"),
         "BM_HeapDropAndSettleModelsCasting/50", None),
        ("pick execution, physical (sweep, close, lift, release, resettle; median per pick)",
         gb_counter(sim, "BM_PickExecution/1/iterations:15", "median_ms"), "BM_PickExecution/1 (median_ms)", None),
        ("pick execution, kinematic (sweep, capture, removal, resettle; median per pick)",
         gb_counter(sim, "BM_PickExecution/0/iterations:15", "median_ms"), "BM_PickExecution/0 (median_ms)", None),
        ("paper layout (20 blocks apart)", gb(sim, "BM_PaperSimLayout/iterations:4"), "BM_PaperSimLayout", None),
    ]
    lines = []
    lines.append("### Per-stage medians")
    lines.append("")
    lines.append("| stage | Google Benchmark median (ms) | benchmark | median over the scenes below, `binpick recognize` stats (ms) |")
    lines.append("|---|---:|---|---:|")
    for name, v, bname, sc in rows:
        lines.append(f"| {name} | {fmt(v, 2)} | `{bname}` | {fmt(sc, 2)} |")
    lines.append("")

    # ---- recognition per light-section heap frame (target: total <= 20 ms on one core) ----
    heap = gb_medians(os.path.join(out, "gb-recognition-heap.json")).get("BM_RecognizeHeapFrames")
    if heap:
        c = heap[1]
        level = {0: "SSE2", 1: "AVX2", 2: "AVX-512"}.get(int(c.get("simd_level", -1)), "?")
        lines.append("### Recognition per heap frame")
        lines.append("")
        lines.append(f"`BM_RecognizeHeapFrames`, pinned to one core: the whole `recognize()` (features to poses) on "
                     f"{int(c.get('frames', 0))} light-section frames")
        lines.append("of 20-casting heaps (`scenes/default.yaml`, seeds 1 and up, rendered above), per-frame medians of the")
        lines.append(f"median repetition; vector build {level} (`BINPICK_SIMD` caps it). Target: total ≤ 20 ms.")
        lines.append("")
        lines.append("| features (ms) | votes, peaks, positions, single faces, suppression (ms) | refine + verify (ms) | total (ms) | detected per frame |")
        lines.append("|---:|---:|---:|---:|---:|")
        lines.append(f"| {fmt(c.get('features_ms_med'), 2)} | {fmt(c.get('positions_ms_med'), 2)} | {fmt(c.get('refine_verify_ms_med'), 2)} "
                     f"| {fmt(c.get('total_ms_med'), 2)} | {fmt(c.get('detected_per_frame'), 1)} |")
        lines.append("")

    # ---- the closed loop (one run each, not repeated: a trial is seconds long) ----
    app = {}
    for b in (load(os.path.join(out, "gb-app.json"), {}) or {}).get("benchmarks", []):
        app[b["run_name"].replace("/process_time", "").replace("/real_time", "").split("/iterations")[0]] = b
    trial = app.get("BM_BinClearingTrial")
    if trial:
        lines.append("### Closed loop: bin-clearing trials of the default scene")
        lines.append("")
        lines.append("`BM_BinClearingTrial`, pinned to one core (`taskset -c 0`): trials 0–6 of `scenes/default.yaml`, each")
        lines.append("timed in process CPU time (drop, every frame's render + sensing + recognition + planning + execution")
        lines.append("or shake, and the per-frame ground-truth evaluation). Target: median ≤ 2 s.")
        lines.append("")
        lines.append("| median trial (s) | mean trial (s) | frames per trial | ms per frame | pick attempts | successes | shakes | bins cleared |")
        lines.append("|---:|---:|---:|---:|---:|---:|---:|---:|")
        lines.append(f"| {fmt(trial.get('median_trial_s'), 2)} | {fmt(trial.get('mean_trial_s'), 2)} | {fmt(trial.get('frames_per_trial'), 1)} "
                     f"| {fmt(trial.get('ms_per_frame'), 1)} | {fmt(trial.get('attempts_per_trial'), 1)} | {fmt(trial.get('successes_per_trial'), 1)} "
                     f"| {fmt(trial.get('shakes_per_trial'), 1)} | {fmt(100 * trial.get('cleared_fraction', 0), 0)} % |")
        lines.append("")
    tput = [(k.split("/")[1], b.get("trials_per_hour")) for k, b in app.items() if k.startswith("BM_BatchThroughput/")]
    if tput:
        lines.append("Throughput (`BM_BatchThroughput`, 4 trials, wall clock, not pinned): " +
                     ", ".join(f"{fmt(v, 0)} trials/hour at --jobs {j}" for j, v in sorted(tput)) + ".")
        lines.append("")

    lines.append("### Recognition per scene: ours vs OpenCV PPF (same depth image, same metric, same run)")
    lines.append("")
    lines.append("| scene | seed | objects (visible) | ours ms | peer ms (cloud+match+ICP) | peer / ours | ours recall | peer recall "
                 "match+ICP (match only) | ours precision | peer precision match+ICP (match only) |")
    lines.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    ratios = []
    for s in scenes:
        ev = s["det"].get("evaluation", {})
        ours = s["det"].get("stats", {}).get("ms", {}).get("total")
        p = s.get("peer", {})
        pm = p.get("ms", {}).get("total")
        ratio = pm / ours if (pm and ours) else None
        if ratio:
            ratios.append(ratio)
        objs = p.get("objects", len(ev.get("objects", [])))
        lines.append(f"| {s['label']} | {s['seed']} | {objs} ({ev.get('visible_objects', '—')}) | {fmt(ours)} | {fmt(pm)} | "
                     f"{fmt(ratio, 1)}× | {fmt(ev.get('recall_visible'), 2)} | {fmt(p.get('recall_visible'), 2)} "
                     f"({fmt(p.get('recall_visible_before_icp'), 2)}) | {fmt(ev.get('precision'), 2)} | {fmt(p.get('precision'), 2)} "
                     f"({fmt(p.get('precision_before_icp'), 2)}) |")
    lines.append("")
    for m, p in sorted(peers.items()):
        lines.append(f"Peer training ({os.path.basename(m)}), once: {fmt(p.get('train_ms'))} ms on {p.get('model_points', '—')} mesh points.")
    if ratios:
        lines.append(f"Median peer/ours time ratio: {statistics.median(ratios):.1f}×.")
    lines.append("")
    lines.append("### The paper's figure beside ours")
    lines.append("")
    vt = stage_ms("total")
    lines.append("| | machine | features | orientation + position |")
    lines.append("|---|---|---:|---:|")
    lines.append("| paper (Takenouchi et al.) | 200 MHz SGI Indy | 97 | ~2 s |")
    blocks = [s for s in scenes if "block-paper" in s["label"] and "stats" in s["det"]]
    if blocks:
        feats = statistics.median([s["det"]["stats"].get("planes", 0) + s["det"]["stats"].get("cylinders", 0) for s in blocks])
        after = statistics.median([s["det"]["stats"]["ms"]["total"] - s["det"]["stats"]["ms"]["features"] for s in blocks])
        tot = statistics.median([s["det"]["stats"]["ms"]["total"] for s in blocks])
        lines.append(f"| ours, block paper layout (median) | this machine | {feats:g} | {after:.1f} ms after features ({tot:.1f} ms with feature extraction) |")
    table = "\n".join(lines)
    print(table)

    cpu, n, ld = machine()
    try:
        rev = subprocess.run(["git", "-C", os.path.dirname(a.doc), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True).stdout.strip() or "unknown"
    except OSError:
        rev = "unknown"
    peer_settings = next(iter(peers.values()), {}).get("settings", {})
    doc = f"""# Performance

Written by `scripts/bench`. Do not edit the tables by hand: rerun the script.

## Machine and build

- CPU: {cpu}; `nproc` {n}; load average at the end of the run {ld[0]:.2f} / {ld[1]:.2f} / {ld[2]:.2f} (1/5/15 min) — the
  machine is shared, every benchmark ran under `nice` and the Google Benchmark programs pinned to one
  core (`taskset -c 0`), so absolute times are pessimistic and noisy; the peer/ours ratios are measured in the same run on the same inputs.
- Build: CMake `{a.build_type}` (`-O3 -DNDEBUG`), tests off; commit {rev}.
- Google Benchmark: `--benchmark_repetitions=3 --benchmark_min_time=0.1`, medians of the repetitions
  (benchmarks with a fixed iteration count ignore the minimum time).

## Reproduce

```
{a.command}          # installs libopencv-contrib-dev if missing, builds, renders, runs, writes this file
BINPICK_BENCH_SEEDS="1 2 3" scripts/bench   # more seeds
```

Scenes: `block-paper-*` = 20 blocks on the paper's layout (`scenes/paper-sim20.yaml`, and
`bench/peer/scenes/paper-sim20-ideal.yaml` for the ideal sensor); `casting-heap-*` = 20 castings in a heap
(`scenes/heap-ideal.yaml`, `scenes/default.yaml` with the light-section sensor). Ours =
`binpick recognize --scene SCENE` (its `stats.ms.total`, feature extraction included); peer =
`binpick_ppf_peer` (bench/peer/ppf_peer.cpp). Both are scored by `binpick::recognition::evaluate`
(correct when MSSD ≤ 0.1·diameter; recall over objects ≥ 50 % visible).

{table}

## Peer settings (OpenCV {cv_version()} surface_matching, `cv::ppf_match_3d::PPF3DDetector` + `ICP`)

| setting | value | why |
|---|---|---|
| model points | area-uniform on the same mesh, 1 per mm² (≥ 20000), face normals, averaged on an isotropic voxel grid of relativeSamplingStep·diameter before `trainModel` | OpenCV's own quantization splits each bounding-box axis into 1/step cells, ~1 mm thick for the block: training went quadratic (minutes) |
| relativeSamplingStep | {peer_settings.get('relativeSamplingStep')} | Drost's 0.04–0.05; 4.0 mm (block, diameter 79 mm), 6.1 mm (casting, 122 mm) |
| relativeDistanceStep | {peer_settings.get('relativeDistanceStep')} | PPF distance bin = the sampling step |
| numAngles | {peer_settings.get('numAngles')} | 12° bins (Drost's 30) |
| scene cloud | back-projected valid pixels, normals from ±2 px central differences on the organized image (towards the camera), points within {peer_settings.get('floor_crop_m')} m of the bin floor dropped, then averaged on a voxel grid of 0.05·diameter (4.0 mm block, 6.1 mm casting) | same density as the model; the bin floor is known geometry a user would crop |
| relativeSceneSampleStep | {peer_settings.get('relativeSceneSampleStep')} | every 5th scene point is a reference point (Drost's 1/5) |
| relativeSceneDistance | 0.01 | OpenCV re-quantizes the scene into 100 cells per bounding-box axis (≈ 4–6 mm in x, y here); finer grids cost memory (cells³) |
| pose clustering | position 0.1·diameter (7.9 mm block, 12.2 mm casting), rotation {fmt(peer_settings.get('cluster_rotation_rad'), 3)} rad (two angle bins) — set with `setSearchParams` | OpenCV's defaults are degenerate: the relative sampling step used as an absolute distance and ~30 rad for rotation, so everything merges into one cluster |
| ICP | `cv::ppf_match_3d::ICP(100, 0.005, 2.5, 4)` per candidate: the camera-facing model points (model cloud at half the sampling step) against the scene cropped to a ball of one diameter around the candidate | against the whole bin and with back faces it pulled models onto neighbours; even so its effect is mixed: it helps on some scenes and hurts on others (match-only figures in brackets) |
| kept poses | the {peer_settings.get('candidates_per_object')}·N best-voted clusters are refined by ICP, then the top N by votes (N = objects in the scene, from the ground truth) with duplicates (centres < 0.1·diameter apart) dropped | the peer is told N; ours is not |
| timing | train once per model (not in per-scene time); per scene: cloud + normals + match + ICP + top-N | ours includes feature extraction from the same image |

## Weak points of this comparison

- The peer is told N (the number of objects) and keeps N poses; ours decides itself. The peer's
  precision is therefore bounded by recall and its recall is an upper bound for a fixed threshold.
- OpenCV's matcher pairs every reference point with every scene point (no distance limit), so its time
  grows with the square of the scene size: ideal scenes (more valid pixels) are 5–10× slower than
  light-section ones. The settings were tuned by hand on one scene (block, seed 1), not searched.
- OpenCV's ICP did not reliably improve poses even with the per-candidate crop and camera-facing model
  points; the match-only figures are in brackets so a reader can take the better one.
- Only two seeds per scene type; the machine is shared (load above), times are medians of one run.
"""
    doc += kept_sections(a.doc)
    tmp = a.doc + ".tmp"
    os.makedirs(os.path.dirname(a.doc), exist_ok=True)
    with open(tmp, "w") as f:
        f.write(doc)
    os.replace(tmp, a.doc)
    print(f"\nwrote {a.doc}")


def kept_sections(path):
    """Sections other scripts write into the same file (between "<!-- begin: SCRIPT -->" and
    "<!-- end: SCRIPT -->" lines, e.g. scripts/slurm/bench's), carried over unchanged."""
    try:
        old = open(path).read()
    except OSError:
        return ""
    kept = re.findall(r"\n<!-- begin: [^>]+ -->\n.*?\n<!-- end: [^>]+ -->\n", old, flags=re.S)
    return "".join(kept)


def cv_version():
    try:
        return subprocess.run(["dpkg-query", "-W", "-f=${Version}", "libopencv-contrib-dev"], capture_output=True,
                              text=True).stdout.strip() or "4"
    except OSError:
        return "4"


if __name__ == "__main__":
    main()
