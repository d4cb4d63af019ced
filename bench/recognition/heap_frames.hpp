// Rendered heap frames for the recognition benchmarks: every <dir>/<name>/{depth.png,camera.json}
// under the folder named by BINPICK_BENCH_FRAMES (e.g. heap_recall.py's cache), in name order.
#pragma once

#include "binpick/core/camera.hpp"
#include "binpick/core/depth_image.hpp"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

namespace binpick::bench {

struct HeapFrame {
  DepthImage depth;
  CameraIntrinsics intrinsics;
  Camera camera;
};

/// Every <dir>/<name>/{depth.png,camera.json} in name order; empty when dir is not a folder.
inline std::vector<HeapFrame> heap_frames_in(const std::filesystem::path& dir) {
  std::vector<HeapFrame> out;
  if (!std::filesystem::is_directory(dir)) return out;
  std::vector<std::filesystem::path> folders;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (std::filesystem::exists(e.path() / "depth.png") && std::filesystem::exists(e.path() / "camera.json"))
      folders.push_back(e.path());
  std::sort(folders.begin(), folders.end());
  for (const auto& f : folders) {
    const CameraFile cam = read_camera_json(f / "camera.json");
    out.push_back({read_depth_with_camera(f / "depth.png", cam), cam.camera.intrinsics, cam.camera});
  }
  return out;
}

/// Loaded once per program; empty when BINPICK_BENCH_FRAMES is unset or not a folder.
inline const std::vector<HeapFrame>& heap_frames() {
  static const std::vector<HeapFrame> all = [] {
    const char* dir = std::getenv("BINPICK_BENCH_FRAMES");
    return dir == nullptr ? std::vector<HeapFrame>{} : heap_frames_in(dir);
  }();
  return all;
}

}  // namespace binpick::bench
