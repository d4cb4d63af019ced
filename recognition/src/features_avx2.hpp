// AVX2 builds of hot loops of the region stage (cylinder_regions.cpp), run when simd_level() allows.
// Each gives the portable loop's bits: the same IEEE double operations in the same order (no FMA),
// sums still taken point by point in the pixels' order; only independent work shares a vector.
#pragma once

#include <cstddef>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define BINPICK_FEATURES_AVX2 1
#endif

namespace binpick::recognition::detail::avx2 {

/// The Gauss-Newton normal equations of refine_cylinder() over the points px[0..n) of `points`
/// (x, y, z float triples): A (upper triangle, row by row, 15 terms) and g (5), added to.
/// frame = axis, a1, a2 (unit, orthogonal), c = a point of the axis, r = the radius.
void cylinder_normal_equations(const float* points, const int* px, std::size_t n, const double* axis, const double* a1,
                               const double* a2, const double* c, double r, double* A, double* g);

}  // namespace binpick::recognition::detail::avx2
