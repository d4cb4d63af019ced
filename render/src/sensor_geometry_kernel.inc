// The geometry pass's kernel, included once per lane width by sensor_geometry.cpp, which defines
// N (lanes), F and I (float and int32 vectors of N lanes), sqrt_lanes and movemask_lanes, and
// BINPICK_KERNEL_INLINE; its functions are compiled for the target in force where it is included.
struct Kernel {
  static BINPICK_KERNEL_INLINE F splat(float x) { return F{} + x; }
  static BINPICK_KERNEL_INLINE F load(const float* p) {
    F x;
    std::memcpy(&x, p, sizeof(F));
    return x;
  }
  static BINPICK_KERNEL_INLINE void store(float* p, F x) { std::memcpy(p, &x, sizeof(F)); }
  static BINPICK_KERNEL_INLINE F abs(F x) { return reinterpret_cast<F>(reinterpret_cast<I>(x) & 0x7fffffff); }
  static BINPICK_KERNEL_INLINE F select(I mask, F a, F b) {
    return reinterpret_cast<F>((mask & reinterpret_cast<I>(a)) | (~mask & reinterpret_cast<I>(b)));
  }
  static BINPICK_KERNEL_INLINE bool any(I mask) { return movemask_lanes(mask) != 0; }
  static BINPICK_KERNEL_INLINE F min(F a, F b) { return select(a < b, a, b); }
  static BINPICK_KERNEL_INLINE F max(F a, F b) { return select(a > b, a, b); }
  // floor(x + 0.5) as a float and as an integer; |x| is clamped to 1e9 first, so the conversion
  // is defined and far pixels still fail the bounds tests.
  static BINPICK_KERNEL_INLINE F round_half_up(F x, I& as_int) {
    const F y = min(max(x, splat(-1e9f)), splat(1e9f)) + 0.5f;
    I t = __builtin_convertvector(y, I);  // towards zero
    const F tf = __builtin_convertvector(t, F);
    const I below = tf > y;  // -1 where truncation went up (negative non-integers)
    t += below;
    as_int = t;
    return tf + __builtin_convertvector(below, F);
  }
  // arccos(x) for x in [0, 1] within 2e-8 rad plus float rounding (Abramowitz & Stegun 4.4.46).
  static BINPICK_KERNEL_INLINE F acos01(F x) {
    const F p =
        1.5707963050f +
        x * (-0.2145988016f +
             x * (0.0889789874f +
                  x * (-0.0501743046f + x * (0.0308918810f + x * (-0.0170881256f + x * (0.0066700901f - x * 0.0012624911f))))));
    return sqrt_lanes(max(1.0f - x, splat(0.0f))) * p;
  }
  // The grazing ramp at the angle whose cosine is dot/|len|: 1 when the face turns away.
  static BINPICK_KERNEL_INLINE F drop(const GeometryArgs& a, F dot, F len2) {
    const F c = min(dot / sqrt_lanes(len2), splat(1.0f));
    const F p =
        min(max((acos01(max(c, splat(0.0f))) - a.grazing_start) / (a.grazing_end - a.grazing_start), splat(0.0f)), splat(1.0f));
    return select(dot > 0.0f, p, splat(1.0f));
  }

  static BINPICK_KERNEL_INLINE void row(const GeometryArgs& a, int padded_width, const float* su_row, const float* sv_row,
                                        float* z_out, float* keep_out, float* cos_c_out) {
    const float inf = std::numeric_limits<float>::infinity();
    const F nan = splat(std::numeric_limits<float>::quiet_NaN());
    for (int u0 = 0; u0 < padded_width; u0 += N) {
      const F su = load(su_row + u0), sv = load(sv_row + u0);
      I iu, iv;
      const F fu = round_half_up(su, iu), fv = round_half_up(sv, iv);
      I ok = (iu >= 0) & (iu < a.width) & (iv >= 0) & (iv < a.height);
      const I index = ok & (iv * a.width + iu);
      F z0, nx, ny, nz;
      I on_edge = I{};
      for (int l = 0; l < N; ++l) {
        const std::size_t i = static_cast<std::size_t>(index[l]);
        z0[l] = a.depth[i];
        nx[l] = a.normals[3 * i];
        ny[l] = a.normals[3 * i + 1];
        nz[l] = a.normals[3 * i + 2];
        if (a.edge != nullptr) on_edge[l] = a.edge[i];
      }
      ok &= (z0 < inf) & (z0 > -inf);  // false for NaN
      ok &= on_edge == 0;
      if (!any(ok)) {  // outside the bin, in holes: nothing more to compute
        store(z_out + u0, nan);
        store(keep_out + u0, splat(1.0f));
        if (a.cos_c) store(cos_c_out + u0, F{});
        continue;
      }
      const F rx = (su - a.cx) * a.inv_fx, ry = (sv - a.cy) * a.inv_fy;  // the ray, z = 1
      const F r2 = rx * rx + ry * ry + 1.0f;
      const F n_c = -(nx * rx + ny * ry + nz);  // cos to the camera times |r|
      F z = z0;
      if (a.jitter) {
        // The sample point on the nearest pixel's face plane n·p = z0·(n·r0): exact on every face;
        // across a depth jump the nearest pixel's depth stands.
        const F n_r0 = -(nx * ((fu - a.cx) * a.inv_fx) + ny * ((fv - a.cy) * a.inv_fy) + nz);
        const F z_plane = z0 * n_r0 / n_c;
        z = select((z_plane > 0.0f) & (abs(z_plane - z0) < a.interp_jump), z_plane, z0);
      }
      const F px = rx * z, py = ry * z, pz = z;
      F wx = F{}, wy = F{}, wz = F{}, n_w = splat(1.0f), w2 = splat(1.0f);  // w: from the point to the emitter
      if (a.emitter_angle) {
        wx = a.ex - px;
        wy = a.ey - py;
        wz = a.ez - pz;
        w2 = wx * wx + wy * wy + wz * wz;
        n_w = nx * wx + ny * wy + nz * wz;
      }
      if (a.shadow) {
        ok &= n_w > 0.0f;                                        // faces away from the emitter
        const F qx = px - a.ex, qy = py - a.ey, qz = pz - a.ez;  // p in the emitter frame
        ok &= qz > static_cast<float>(kNear);
        if (a.emitter_depth == nullptr) ok = I{};
        const F inv_qz = 1.0f / qz;
        I qu, qv;
        const F fqu = round_half_up(a.efx * qx * inv_qz + a.ecx, qu), fqv = round_half_up(a.efy * qy * inv_qz + a.ecy, qv);
        ok &= (qu >= 0) & (qu < a.emitter_width) & (qv >= 0) & (qv < a.emitter_height);
        // Masked before the product: a lane off the emitter image may hold a huge qv.
        const I e_index = (ok & qv) * a.emitter_width + (ok & qu);
        F d;
        for (int l = 0; l < N; ++l)
          d[l] = a.emitter_depth != nullptr ? a.emitter_depth[static_cast<std::size_t>(e_index[l])] : 1.0f;
        ok &= d < 1.0f;  // something lit there
        // The emitter's z (z_from_window_depth), in lanes.
        const F ez = static_cast<float>(kNear) / (1.0f - d * static_cast<float>((kFar - kNear) / kFar));
        // Against this face's plane through the emitter pixel centre (a slanted face changes depth
        // within one emitter pixel by more than the tolerance): depth t = num/den, tests times |den|.
        const F erx = (fqu - a.ecx) * a.inv_efx, ery = (fqv - a.ecy) * a.inv_efy;
        const F den = nx * erx + ny * ery + nz;
        const F limit = ez + a.shadow_tolerance;
        const F t = nx * qx + ny * qy + nz * qz;
        const F t_num = select(den < 0.0f, -t, t), t_den = abs(den);
        const I on_plane = (t_den > 1e-9f) & (t_num > 0.0f) & (abs(t_num - qz * t_den) < 0.05f * qz * t_den);
        const I shadowed = (on_plane & (t_num > limit * t_den)) | (~on_plane & (qz > limit));
        ok &= ~shadowed;
      }
      F keep = splat(1.0f);
      if (a.grazing) {
        // Below cos(grazing_start) (>= 0), compared in squares; the angle only where the ramp may act.
        const I ramp_c = (n_c < 0.0f) | (n_c * n_c < a.cos2_start * r2);
        const I ramp_e = (n_w < 0.0f) | (n_w * n_w < a.cos2_start * w2);
        if (any(ok & (ramp_c | ramp_e))) {
          const F pc = select(ramp_c, drop(a, n_c, r2), F{});
          const F pe = select(ramp_e, drop(a, n_w, w2), F{});
          keep = (1.0f - pc) * (1.0f - pe);
        }
        ok &= keep > 0.0f;
      }
      if (a.specular) {
        // Mirror of the emitter ray about the normal against the direction to the camera, times
        // |w| |r|: near the camera direction the spot saturates.
        const F m_c = wx * rx + wy * ry + wz + 2.0f * n_w * n_c;
        ok &= ~((m_c > 0.0f) & (m_c * m_c > a.cos2_cone * w2 * r2));
      }
      store(z_out + u0, select(ok, z, nan));
      store(keep_out + u0, keep);
      if (a.cos_c) store(cos_c_out + u0, n_c / sqrt_lanes(r2));
    }
  }

  // Standard normals by the ziggurat (noise_stream.hpp) on N words: the accepted lanes here, the
  // rare rejected ones through the scalar retry streams of their pixels.
  static BINPICK_KERNEL_INLINE F normals(const std::uint32_t* words, const NoiseKey& key, std::uint32_t first_pixel,
                                         std::uint32_t which) {
    I w;
    std::memcpy(&w, words, sizeof(I));
    const I hz = w >> 8;  // arithmetic: [-2^23, 2^23)
    const I iz = w & 255;
    const I mag = reinterpret_cast<I>(select(hz < 0, reinterpret_cast<F>(-hz), reinterpret_cast<F>(hz)));
    I k;
    F scale;
    for (int l = 0; l < N; ++l) {
      k[l] = static_cast<std::int32_t>(kZiggurat.k[iz[l]]);
      scale[l] = kZiggurat.w_float[iz[l]];
    }
    F x = __builtin_convertvector(hz, F) * scale;
    const I rejected = ~(mag < k);
    if (any(rejected))
      for (int l = 0; l < N; ++l)
        if (rejected[l] != 0)
          x[l] = static_cast<float>(ziggurat_normal_retry(hz[l], iz[l], key, first_pixel + static_cast<std::uint32_t>(l), which));
    return x;
  }

  static BINPICK_KERNEL_INLINE void jitter(const NoiseArgs& a, int v, int padded_width, const std::uint32_t* w0,
                                           const std::uint32_t* w1, float* su, float* sv) {
    F lane;
    for (int l = 0; l < N; ++l) lane[l] = static_cast<float>(l);
    for (int u0 = 0; u0 < padded_width; u0 += N) {
      const std::uint32_t pixel = a.first + static_cast<std::uint32_t>(u0);
      const F u = lane + static_cast<float>(u0);
      F x = u, y = splat(static_cast<float>(v));
      if (a.sigma_lateral > 0.0f) {
        x += a.sigma_lateral * normals(w0 + u0, a.key, pixel, 0);
        y += a.sigma_lateral * normals(w1 + u0, a.key, pixel, 1);
      }
      store(su + u0, select(u < static_cast<float>(a.width), x, splat(static_cast<float>(a.width))));
      store(sv + u0, y);
    }
  }

  static BINPICK_KERNEL_INLINE void noise(const NoiseArgs& a, int padded_width, const float* z_row, const float* keep_row,
                                          const float* cos_c_row, const std::uint32_t* w2, const std::uint32_t* w3,
                                          const float* bias_row, float* out) {
    const F nan = splat(std::numeric_limits<float>::quiet_NaN());
    for (int u0 = 0; u0 < padded_width; u0 += N) {
      F z = load(z_row + u0);
      I ok = z == z;  // false for NaN
      if (a.grazing) {
        // u in (0, 1) on 2^24 levels against the survival probability.
        I w;
        std::memcpy(&w, w3 + u0, sizeof(I));
        const F uniform = (__builtin_convertvector((w >> 8) & 0xFFFFFF, F) + 0.5f) * 0x1.0p-24f;
        const F keep = load(keep_row + u0);
        ok &= ~((keep < 1.0f) & (uniform >= keep));
      }
      if (a.axial) {
        F sigma;
        if (a.nguyen) {
          // Nguyen, Izadi, Lovell 2012 (Kinect v1), z in m, theta in rad.
          const F c = min(max(load(cos_c_row + u0), splat(0.0f)), splat(1.0f));
          const F t = min(acos01(c), splat(1.55f));
          const F r = t / (1.5707963267948966f - t);
          const F dz = z - 0.4f;
          sigma = 0.0012f + 0.0019f * dz * dz + 0.0001f / sqrt_lanes(max(z, splat(1e-6f))) * r * r;
        } else {
          sigma = a.axial_k * z * z;
        }
        z += sigma * normals(w2 + u0, a.key, a.first + static_cast<std::uint32_t>(u0), 2);
      }
      if (bias_row != nullptr) z += a.outlier_bias * load(bias_row + u0);
      if (a.quantization) {
        I unused;
        z = round_half_up(z * a.inv_step, unused) * a.step;
      }
      ok &= z > static_cast<float>(kNear);
      store(out + u0, select(ok, z, nan));
    }
  }

  // Per-lane running bounds of the points' emitter-plane coordinates (x/z, y/z in the emitter
  // frame) over one row, for points in front of the emitter and within tan = max_tan.
  static BINPICK_KERNEL_INLINE void emitter_bounds(const float* z_row, int width, float v_ray, float cx, float inv_fx, float ex,
                                                   float ey, float ez, float max_tan, float bounds[4]) {
    const float inf = std::numeric_limits<float>::infinity();
    F xmin = splat(inf), xmax = splat(-inf), ymin = splat(inf), ymax = splat(-inf);
    F lane;
    for (int l = 0; l < N; ++l) lane[l] = static_cast<float>(l);
    int u0 = 0;
    for (; u0 < width; u0 += N) {
      F z;
      if (u0 + N <= width) {
        z = load(z_row + u0);
      } else {
        z = splat(std::numeric_limits<float>::quiet_NaN());
        for (int l = 0; u0 + l < width; ++l) z[l] = z_row[u0 + l];
      }
      const F qz = z - ez;
      const F inv_qz = 1.0f / qz;
      const F x = (((lane + static_cast<float>(u0)) - cx) * inv_fx * z - ex) * inv_qz, y = (v_ray * z - ey) * inv_qz;
      const I ok = (z < inf) & (qz > static_cast<float>(kNear)) & (abs(x) <= max_tan) & (abs(y) <= max_tan);  // NaN fails
      xmin = select(ok, min(xmin, x), xmin);
      xmax = select(ok, max(xmax, x), xmax);
      ymin = select(ok, min(ymin, y), ymin);
      ymax = select(ok, max(ymax, y), ymax);
    }
    for (int l = 0; l < N; ++l) {
      bounds[0] = xmin[l] < bounds[0] ? xmin[l] : bounds[0];
      bounds[1] = xmax[l] > bounds[1] ? xmax[l] : bounds[1];
      bounds[2] = ymin[l] < bounds[2] ? ymin[l] : bounds[2];
      bounds[3] = ymax[l] > bounds[3] ? ymax[l] : bounds[3];
    }
  }
};
