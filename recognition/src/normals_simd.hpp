// AVX2 builds of the hot loops of the normal estimation (normals.cpp), run when simd_level() allows:
// eight pixels where the SSE2 loops do four, with the same IEEE operations in the same order in every
// lane (never FMA), so each gives the SSE2 loop's bits and the portable path stays the reference.
#pragma once

#include <cstddef>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define BINPICK_NORMALS_AVX2 1
#endif

namespace binpick::recognition::detail::avx2 {

/// back_project() of a row's pixels 0.. eight at a time: ((u - cx)·ifx·z, yv·z, z), NaN where z is
/// not finite or not positive, as (x, y, z) triples. Returns the first pixel not done.
int back_project_row(const float* z, int W, float cx, float ifx, float yv, float* points_xyz);

/// n points (x, y, z triples) split into x, y and z planes.
void split_xyz(const float* xyz, std::size_t n, float* x, float* y, float* z);

/// The x, y, z planes of an image row (c) and of the rows `h` below (d) and above (up) it, for the
/// tangents of its inner pixels (those with all four neighbours `h` away inside the image).
struct TangentRows {
  const float *xc, *yc, *zc, *xd, *yd, *zd, *xu, *yu, *zu;
  int h;
  float ifx;
};

/// Tangents of pixels u.. eight at a time, up to hi, into L (eight channels a pixel: du xyz, dv xyz,
/// du count, dv count). Returns the first pixel not done.
int tangents(const TangentRows& rows, int u, int hi, float* L);

/// The horizontal box sum out[u] = L[u-h] + .. + L[u+h] (inside the row) of eight-channel pixels,
/// as normals.cpp's sliding sum, under way: out[0..u) are done, s is the running sum.
struct BoxChain {
  float s[8] = {};
  int u = 0;
  bool started = false;
};

/// tangents() fused with the sliding sum: after each eight pixels the sliding sum advances as far as
/// the tangents allow, so its chain of dependent additions overlaps the tangent arithmetic.
/// L[0..u) must be done. box_finish() completes the row once every pixel's tangents are in L.
int tangents_boxed(const TangentRows& rows, int u, int hi, int W, float* L, float* out, BoxChain& chain);
void box_finish(const float* L, int W, int h, float* out, BoxChain& chain);

/// tangents_boxed() and box_finish() for two rows at once (tangents into La and Lb, sums into
/// outa and outb), their sliding sums advancing side by side.
int tangents_boxed2(const TangentRows& a, const TangentRows& b, int u, int hi, int W, float* La, float* Lb, float* outa,
                    float* outb, BoxChain& ca, BoxChain& cb);
void box_finish2(const float* La, const float* Lb, int W, int h, float* outa, float* outb, BoxChain& ca, BoxChain& cb);

/// a = (a - s) + e, a += e and a -= s over n floats.
void slide(float* a, const float* s, const float* e, std::size_t n);
void add(float* a, const float* e, std::size_t n);
void sub(float* a, const float* s, std::size_t n);

/// Unit normals (NaN where undefined) of a row's pixels 0.. eight at a time from the box sums `a`
/// and the points (x, y, z triples), each pixel's sums then slid to the next row's window as
/// slide(), add() or sub() would (sub_row, add_row: null when absent). Returns the first pixel not done.
int normals_row(float* a, const float* sub_row, const float* add_row, const float* points_xyz, int W, float min_count,
                float* normals_xyz);

/// One row of 2×2 cells from two rows of points and their normals (x, y, z triples), `cells`
/// cells from cell 0 eight at a time: the cell's point and normal as compute_binned_normals()
/// defines them. Returns the first cell not done.
int bin_row(const float* r0, const float* r1, const float* n0, const float* n1, int cells, float ifx, float* points_xyz,
            float* normals_xyz);

}  // namespace binpick::recognition::detail::avx2
