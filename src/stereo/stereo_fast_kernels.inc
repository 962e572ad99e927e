// Row kernels of the fast CPU stereo path (stereo_fast_cpu.cc), included once per instruction set
// by its own source (fast_kernels_scalar.cc, x86/fast_kernels_avx2.cc, x86/fast_kernels_avx512.cc,
// each compiled with the -m flags of its level) with TN_KERNEL_NS and TN_KERNEL_TARGET defined:
// plain loops over d or x that the compiler vectorises for that target. Only raw pointers and local
// helpers here, so that no inline function of a shared header is ever compiled for a wider
// instruction set than the default one. Every kernel reproduces the reference (stages_cpu.h,
// stages.h) bit for bit.

namespace TN_KERNEL_NS {

#define TN_INLINE TN_KERNEL_TARGET static inline __attribute__((always_inline))

TN_INLINE uint16_t Min16(uint16_t a, uint16_t b) { return a < b ? a : b; }

// GCC vector extensions (lowered to the widest registers of the target).
typedef uint16_t V16u16 __attribute__((vector_size(32)));
typedef int16_t V16i16 __attribute__((vector_size(32)));
typedef uint32_t V16u32 __attribute__((vector_size(64)));
typedef int32_t V16i32 __attribute__((vector_size(64)));

TN_INLINE V16u16 Load16(const uint16_t* p) {
  V16u16 v;
  __builtin_memcpy(&v, p, sizeof(v));
  return v;
}
TN_INLINE V16u16 VMin(V16u16 a, V16u16 b) { return a < b ? a : b; }
TN_INLINE V16u32 VMin(V16u32 a, V16u32 b) { return a < b ? a : b; }
TN_INLINE uint16_t HMin(V16u16 v) {
  v = VMin(v, __builtin_shuffle(v, V16u16{8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7}));
  v = VMin(v, __builtin_shuffle(v, V16u16{4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11}));
  v = VMin(v, __builtin_shuffle(v, V16u16{2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13}));
  v = VMin(v, __builtin_shuffle(v, V16u16{1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14}));
  return v[0];
}
TN_INLINE uint32_t HMin(V16u32 v) {
  v = VMin(v, __builtin_shuffle(v, V16u32{8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7}));
  v = VMin(v, __builtin_shuffle(v, V16u32{4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11}));
  v = VMin(v, __builtin_shuffle(v, V16u32{2, 3, 0, 1, 6, 7, 4, 5, 10, 11, 8, 9, 14, 15, 12, 13}));
  v = VMin(v, __builtin_shuffle(v, V16u32{1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10, 13, 12, 15, 14}));
  return v[0];
}

// Census codes of one row from an edge-replicated padded image: `top` points at the padded row
// y (the top of the window of row y) and column 0 of the window of pixel 0.
TN_KERNEL_TARGET void CensusRow(const uint8_t* top, ptrdiff_t pstride, int w, int ww, int wh,
                                uint64_t* out) {
  const int rw = ww / 2, rh = wh / 2;
  const uint8_t* centre = top + rh * pstride + rw;
  for (int x = 0; x < w; ++x) out[x] = 0;
  for (int dy = 0; dy < wh; ++dy) {
    const uint8_t* row = top + dy * pstride;
    for (int dx = 0; dx < ww; ++dx) {
      if (dy == rh && dx == rw) continue;
      const uint8_t* nb = row + dx;
      for (int x = 0; x < w; ++x) {
        out[x] = (out[x] << 1) | static_cast<uint64_t>(nb[x] < centre[x] ? 1 : 0);
      }
    }
  }
}

// Census cost row: cr_rev is the right code row reversed (cr_rev[k] = codes_right[w - 1 - k]).
// Pixel stride ndp (a multiple of 32 >= nd); the padding lanes [nd, ndp) are set to 0.
// Only the pixels [x0, x1) are written.
TN_KERNEL_TARGET void CensusCostRow(const uint64_t* cl, const uint64_t* cr_rev, int w, int x0,
                                    int x1, int nd, int ndp, int min_d, int max_cost,
                                    uint8_t* out) {
  for (int x = x0; x < x1; ++x) {
    uint8_t* c = out + static_cast<size_t>(x) * ndp;
    // x - min_d - d in [0, w)  <=>  d in [x - min_d - w + 1, x - min_d].
    int d_lo = x - min_d - w + 1, d_hi = x - min_d + 1;
    d_lo = d_lo < 0 ? 0 : (d_lo > nd ? nd : d_lo);
    d_hi = d_hi < d_lo ? d_lo : (d_hi > nd ? nd : d_hi);
    const uint64_t code = cl[x];
    const uint64_t* r = cr_rev + (w - 1 - x + min_d);  // r[d] = codes_right[x - min_d - d]
    if (d_lo == 0 && d_hi == nd) {
      for (int d0 = 0; d0 < nd; d0 += 16) {
        for (int k = 0; k < 16; ++k) {
          c[d0 + k] = static_cast<uint8_t>(__builtin_popcountll(code ^ r[d0 + k]));
        }
      }
    } else {
      for (int d = 0; d < d_lo; ++d) c[d] = static_cast<uint8_t>(max_cost);
      for (int d = d_lo; d < d_hi; ++d)
        c[d] = static_cast<uint8_t>(__builtin_popcountll(code ^ r[d]));
      for (int d = d_hi; d < nd; ++d) c[d] = static_cast<uint8_t>(max_cost);
    }
    for (int d = nd; d < ndp; ++d) c[d] = 0;
  }
}

// One SGM step: lp = C + min(lq, lq(d-1) + P1, lq(d+1) + P1, mq + P2) - mq; returns the
// minimum of lp over [0, nd). With lq == nullptr (first pixel of the path) lp = C. Vectors have
// stride ndp (a multiple of 32); the loop runs over all ndp lanes 16 at a time, masking the
// missing neighbours of d = 0 and d = nd - 1 and keeping the lanes [nd, ndp) (bounded values that
// nothing reads) out of the minimum, which stays in a register (reloading lp would stall on
// store forwarding).
TN_INLINE uint16_t Step(const uint16_t* lq, uint16_t mq, const uint8_t* c, int nd, int ndp,
                        uint16_t p1, uint16_t p2, uint16_t* lp) {
  typedef uint8_t V16u8 __attribute__((vector_size(16)));
  const V16i16 lane = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const V16u16 big = V16u16{} + static_cast<uint16_t>(0xffff);
  const V16i16 nd_v = V16i16{} + static_cast<int16_t>(nd);
  V16u16 acc = big;
  if (lq == nullptr) {
    for (int d0 = 0; d0 < ndp; d0 += 16) {
      V16u8 c8;
      __builtin_memcpy(&c8, c + d0, sizeof(c8));
      const V16u16 v = __builtin_convertvector(c8, V16u16);
      __builtin_memcpy(lp + d0, &v, sizeof(v));
      acc = VMin(acc, (lane + static_cast<int16_t>(d0)) < nd_v ? v : big);
    }
    return HMin(acc);
  }
  const V16u16 p1v = V16u16{} + p1, mqv = V16u16{} + mq;
  const V16u16 jump = V16u16{} + static_cast<uint16_t>(mq + p2);
  const V16i16 last = V16i16{} + static_cast<int16_t>(nd - 1), zero = V16i16{};
  // lq(d-1) and lq(d+1) come from lane shifts of the aligned vectors, never from loads at an
  // offset of one element: lq may be the pixel just stored (horizontal paths).
  const V16u16 shift_down = {15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30};
  const V16u16 shift_up = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  V16u16 prev = big, l0 = Load16(lq);
  for (int d0 = 0; d0 < ndp; d0 += 16) {
    const V16i16 d = lane + static_cast<int16_t>(d0);
    V16u8 c8;
    __builtin_memcpy(&c8, c + d0, sizeof(c8));
    const V16u16 cv = __builtin_convertvector(c8, V16u16);
    const V16u16 next = Load16(lq + d0 + 16);  // padded beyond ndp; those lanes are masked
    const V16u16 lm =
        d > zero ? static_cast<V16u16>(__builtin_shuffle(prev, l0, shift_down) + p1v) : big;
    const V16u16 lpl =
        d < last ? static_cast<V16u16>(__builtin_shuffle(l0, next, shift_up) + p1v) : big;
    const V16u16 v = cv + VMin(VMin(l0, lm), VMin(lpl, jump)) - mqv;
    __builtin_memcpy(lp + d0, &v, sizeof(v));
    acc = VMin(acc, d < nd_v ? v : big);
    prev = l0;
    l0 = next;
  }
  return HMin(acc);
}

// p2_table[|I(p) - I(q)|] = the P2 of the step (stages.h, stage 3), built once per frame: an
// integer division per pixel and path would cost more than the vector work.
TN_INLINE uint16_t P2For(const uint16_t* p2_table, int gp, int gq) {
  return p2_table[gp > gq ? gp - gq : gq - gp];
}

// Horizontal paths of one row: h = L_lr (+ L_rl when both).
// scratch: 2 * ndp + 64 uint16.
TN_KERNEL_TARGET void HorizontalRow(const uint8_t* cost, const uint8_t* grey, int w, int nd,
                                    int ndp, int p1, const uint16_t* p2_table, bool both,
                                    uint16_t* h, uint16_t* scratch) {
  uint16_t m = 0;
  for (int x = 0; x < w; ++x) {
    const uint16_t* lq = x > 0 ? h + static_cast<size_t>(x - 1) * ndp : nullptr;
    const uint16_t p2e = x > 0 ? P2For(p2_table, grey[x], grey[x - 1]) : 0;
    m = Step(lq, m, cost + static_cast<size_t>(x) * ndp, nd, ndp, static_cast<uint16_t>(p1), p2e,
             h + static_cast<size_t>(x) * ndp);
  }
  if (!both) return;
  uint16_t* prev = scratch + 32;
  uint16_t* cur = scratch + 32 + ndp;
  for (int x = w - 1; x >= 0; --x) {
    const uint16_t* lq = x < w - 1 ? prev : nullptr;
    const uint16_t p2e = x < w - 1 ? P2For(p2_table, grey[x], grey[x + 1]) : 0;
    m = Step(lq, m, cost + static_cast<size_t>(x) * ndp, nd, ndp, static_cast<uint16_t>(p1), p2e,
             cur);
    uint16_t* hx = h + static_cast<size_t>(x) * ndp;
    for (int d0 = 0; d0 < ndp; d0 += 16) {  // the granularity of Step's stores
      const V16u16 v = Load16(hx + d0) + Load16(cur + d0);
      __builtin_memcpy(hx + d0, &v, sizeof(v));
    }
    uint16_t* t = prev;
    prev = cur;
    cur = t;
  }
}

// One row of a path with dy != 0, columns [x0, x1): q = (x - dx, previous row). prev_l/prev_m
// are the previous row's L and minima (nullptr on the first row of the path).
TN_KERNEL_TARGET void PathRow(const uint16_t* prev_l, const uint16_t* prev_m, int dx,
                              const uint8_t* cost, const uint8_t* grey, const uint8_t* grey_prev,
                              int x0, int x1, int w, int nd, int ndp, int p1,
                              const uint16_t* p2_table, uint16_t* out_l, uint16_t* out_m) {
  for (int x = x0; x < x1; ++x) {
    const int qx = x - dx;
    const bool has_q = prev_l != nullptr && qx >= 0 && qx < w;
    const uint16_t* lq = has_q ? prev_l + static_cast<size_t>(qx) * ndp : nullptr;
    const uint16_t mq = has_q ? prev_m[qx] : 0;
    const uint16_t p2e = has_q ? P2For(p2_table, grey[x], grey_prev[qx]) : 0;
    out_m[x] = Step(lq, mq, cost + static_cast<size_t>(x) * ndp, nd, ndp, static_cast<uint16_t>(p1),
                    p2e, out_l + static_cast<size_t>(x) * ndp);
  }
}

TN_INLINE int FloorDivK(int a, int b) {
  const int q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

TN_INLINE int SubpixelK(int sm, int sb, int sp) {
  int den = sm + sp - 2 * sb;
  den = den < 1 ? 1 : den;
  return FloorDivK((sm - sp) * 16 + den, 2 * den);
}

// WTA keys (S << kKeyShift) | d in uint32: S is uint16 (stages.h, stage 3) and d < 2^16, so the
// smallest key is the smallest S with ties to the smallest d for any num_disparities (an 8-bit d
// field would hold only D <= 256). The sentinel 0xffffffff is no key: d < kMaxNumDisparities.
constexpr int kKeyShift = 16;
constexpr uint32_t kKeyMask = 0xffffu;

// Left WTA with uniqueness and sub-pixel step for one pixel of S (stages 4-5).
TN_INLINE int16_t WtaPixel(const uint16_t* s, int nd, int min_d, int uniqueness, bool subpixel) {
  // (S << 16) | d (kKeyShift): the minimum is the smallest S, ties the smallest d.
  const V16u32 lane32 = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const V16i16 lane16 = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  V16u32 acc = V16u32{} + 0xffffffffu;
  for (int d0 = 0; d0 < nd; d0 += 16) {
    const V16u32 v = (__builtin_convertvector(Load16(s + d0), V16u32) << kKeyShift) |
                     (lane32 + static_cast<uint32_t>(d0));
    acc = VMin(acc, v);
  }
  const uint32_t key = HMin(acc);
  const int best = static_cast<int>(key & kKeyMask);
  const int sbest = static_cast<int>(key >> kKeyShift);
  V16u16 oth = V16u16{} + static_cast<uint16_t>(0xffff);
  const V16i16 lo = V16i16{} + static_cast<int16_t>(best - 1),
               hi = V16i16{} + static_cast<int16_t>(best + 1);
  for (int d0 = 0; d0 < nd; d0 += 16) {
    const V16i16 d = lane16 + static_cast<int16_t>(d0);
    const V16u16 v = Load16(s + d0);
    oth = (d < lo || d > hi) ? VMin(oth, v) : oth;
  }
  const uint16_t other = HMin(oth);
  const bool has_other = best - 1 > 0 || best + 2 < nd;
  if (has_other && static_cast<int>(other) * (100 - uniqueness) < sbest * 100) {
    return static_cast<int16_t>(-32768);
  }
  int v = (min_d + best) * 16;
  if (subpixel && best > 0 && best < nd - 1) v += SubpixelK(s[best - 1], sbest, s[best + 1]);
  return static_cast<int16_t>(v);
}

// Stages 3 (sum of the paths) to 5 for one row: s_row = sum of parts (pixel stride ndp, lanes
// [0, nd) written), out = the left disparities.
TN_KERNEL_TARGET void SumWtaRow(const uint16_t* const* parts, int num_parts, int w, int nd, int ndp,
                                int min_d, int uniqueness, bool subpixel, uint16_t* s_row,
                                int16_t* out) {
  for (int x = 0; x < w; ++x) {
    const size_t o = static_cast<size_t>(x) * ndp;
    uint16_t* s = s_row + o;
    for (int d0 = 0; d0 < nd; d0 += 16) {
      V16u16 v = Load16(parts[0] + o + d0);
      for (int k = 1; k < num_parts; ++k) v += Load16(parts[k] + o + d0);
      __builtin_memcpy(s + d0, &v, sizeof(v));
    }
    out[x] = WtaPixel(s, nd, min_d, uniqueness, subpixel);
  }
}

// Right map of one row (stage 6). keys: w + 2 * nd uint32 scratch.
TN_KERNEL_TARGET void RightRow(const uint16_t* s_row, int w, int nd, int ndp, int min_d,
                               bool subpixel, uint32_t* keys, int16_t* out) {
  // keys[nd + j] for j = w - 1 - xr: the running min of (S << 16) | d over the left pixels
  // x = xr + min_d + d. For fixed x, j = w - 1 - x + min_d + d rises with d.
  const int n = w + 2 * nd;
  for (int i = 0; i < n; ++i) keys[i] = 0xffffffffu;
  for (int x = 0; x < w; ++x) {
    const int j0 = w - 1 - x + min_d;  // j for d = 0
    int d_lo = -j0, d_hi = w - j0;     // j in [0, w)
    d_lo = d_lo < 0 ? 0 : d_lo;
    d_hi = d_hi > nd ? nd : d_hi;
    const uint16_t* s = s_row + static_cast<size_t>(x) * ndp;
    uint32_t* k = keys + nd + j0;
    if (d_lo == 0 && d_hi == nd) {
      const V16u32 lane32 = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
      for (int d0 = 0; d0 < nd; d0 += 16) {
        const V16u32 v = (__builtin_convertvector(Load16(s + d0), V16u32) << kKeyShift) |
                         (lane32 + static_cast<uint32_t>(d0));
        V16u32 kv;
        __builtin_memcpy(&kv, k + d0, sizeof(kv));
        kv = VMin(kv, v);
        __builtin_memcpy(k + d0, &kv, sizeof(kv));
      }
    } else {
      for (int d = d_lo; d < d_hi; ++d) {
        const uint32_t v = (static_cast<uint32_t>(s[d]) << kKeyShift) | static_cast<uint32_t>(d);
        k[d] = v < k[d] ? v : k[d];
      }
    }
  }
  for (int xr = 0; xr < w; ++xr) {
    const uint32_t key = keys[nd + (w - 1 - xr)];
    if (key == 0xffffffffu) {
      out[xr] = static_cast<int16_t>(-32768);
      continue;
    }
    const int best = static_cast<int>(key & kKeyMask);
    const int sbest = static_cast<int>(key >> kKeyShift);
    const int xb = xr + min_d + best;
    int v = (min_d + best) * 16;
    if (subpixel && best >= 1 && best + 1 < nd && xb - 1 >= 0 && xb + 1 < w) {
      v += SubpixelK(s_row[static_cast<size_t>(xb - 1) * ndp + best - 1], sbest,
                     s_row[static_cast<size_t>(xb + 1) * ndp + best + 1]);
    }
    out[xr] = static_cast<int16_t>(v);
  }
}

#define TN_SORT2(a, b)                 \
  do {                                 \
    const int16_t lo_ = a < b ? a : b; \
    const int16_t hi_ = a < b ? b : a; \
    a = lo_;                           \
    b = hi_;                           \
  } while (0)

// 3x3 median of one row (stage 7): r0, r1, r2 are the rows above, at and below (clamped), each
// padded by one replicated column on both sides (index -1 and w valid).
TN_KERNEL_TARGET void MedianRow(const int16_t* r0, const int16_t* r1, const int16_t* r2, int w,
                                int16_t* out) {
  for (int x = 0; x < w; ++x) {
    int16_t p0 = r0[x - 1], p1 = r0[x], p2 = r0[x + 1];
    int16_t p3 = r1[x - 1], p4 = r1[x], p5 = r1[x + 1];
    int16_t p6 = r2[x - 1], p7 = r2[x], p8 = r2[x + 1];
    const int16_t centre = p4;
    // Median-of-9 exchange network (Paeth 1990, as in Devillard's opt_med9).
    TN_SORT2(p1, p2);
    TN_SORT2(p4, p5);
    TN_SORT2(p7, p8);
    TN_SORT2(p0, p1);
    TN_SORT2(p3, p4);
    TN_SORT2(p6, p7);
    TN_SORT2(p1, p2);
    TN_SORT2(p4, p5);
    TN_SORT2(p7, p8);
    TN_SORT2(p0, p3);
    TN_SORT2(p5, p8);
    TN_SORT2(p4, p7);
    TN_SORT2(p3, p6);
    TN_SORT2(p1, p4);
    TN_SORT2(p2, p5);
    TN_SORT2(p4, p7);
    TN_SORT2(p4, p2);
    TN_SORT2(p6, p4);
    TN_SORT2(p4, p2);
    out[x] = centre == static_cast<int16_t>(-32768) ? centre : p4;
  }
}

#undef TN_SORT2
#undef TN_INLINE

}  // namespace TN_KERNEL_NS
