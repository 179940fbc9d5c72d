// deepsig: the GEMM kernels of one kernel set (internal; included once per set by
// gemm_impl.hpp through ks_each.hpp, inside the target region of the set, hence no include
// guard). Everything here lives in detail::gemm::DEEPSIG_KS_NS_ and may use only the set's
// constants below, never ISA macros such as __AVX2__ (Clang does not define them inside a
// target region). The shared pieces (Op, AMode, BSource, scratch, check_shapes) are in
// gemm_impl.hpp.

DEEPSIG_BEGIN_NAMESPACE
namespace detail::gemm::DEEPSIG_KS_NS_ {

/// This copy's kernel set.
inline constexpr KernelSet kSet = DEEPSIG_KS_SET_;
/// Widest vector register of the set, in bytes.
inline constexpr std::size_t kVectorBytes = DEEPSIG_KS_VBYTES_;

/// x86 without AVX has no broadcast load: splatting one element of A into a vector is a
/// scalar load plus a shuffle, and the shuffle competes with the multiplies and adds for
/// the same FP pipes. There the vector kernel's A panels are stored pre-broadcast (every
/// element `lanes` times, i.e. one whole vector), so the kernel reads each with a plain
/// vector load. With AVX the broadcast is a load-port operation (free) and A is packed once.
inline constexpr bool kPreBroadcastA = DEEPSIG_KS_PREBROADCAST_ != 0;

/// Where the vector kernel reads op(A) from: packed micro-panels (the classic layout, and the
/// only one for pre-broadcast A and the plain-loop kernel), or straight from the caller's
/// matrix, row-major (`rows`: element (i, p) at a[i * lda + p], Op::n) or transposed (`cols`:
/// a[p * lda + i], Op::t). With AVX the broadcast of an A element is a load from any address,
/// so packing A buys nothing but a copy of A per depth block. Only whole MR-row tiles are read in place (the edge tile is
/// packed, zero-padded), and only when the row stride is not a multiple of 256 bytes: such
/// strides put the rows of a tile into a few L1 cache sets, where packing avoids the conflicts.

template <bool Vector>
inline constexpr bool kDirectA = Vector && !kPreBroadcastA;


/// Blocking of one kernel flavour for scalar type S. All sizes in elements.
template <class S, bool Vector>
struct Tiles {
  static constexpr std::size_t lanes = Vector ? kVectorBytes / sizeof(S) : 1;
  // Copies of each A element in a packed A panel (lanes when pre-broadcast, see above).
  static constexpr std::size_t a_lanes = Vector && kPreBroadcastA ? lanes : 1;
  // Register tile: mr rows x nr columns of accumulators. Two vectors per row; as many rows
  // as the register file holds (16 registers without AVX-512: 6 x 2 accumulators + 2 B
  // vectors + 2 temporaries; 32 with it: 10 x 2 + 2 + 1, and 10 rows divide the RBM shapes
  // m = 100 and 750 exactly, where 8 left a 4-row edge tile with too few independent
  // accumulators to keep both FMA pipes busy). At SSE2, in one run of bench_gemm: 6 x 8 with pre-broadcast A 1.1-1.35x faster than 4 x 8 without it (the
  // tile used before), 6 x 8 without pre-broadcast and 4 x 8 with it in between.
  static constexpr std::size_t mr = Vector ? (kVectorBytes == 64 ? 10 : 6) : 6;
  static constexpr std::size_t nr = Vector ? 2 * lanes : 16;
  // Depth of a packed panel: the kc x nr B micro-panel stays in L1 while A streams.
  // kc also fixes the summation order (see the determinism note at the top): changing it
  // changes the last bits of every product with k > kc, and so trained models.
  static constexpr std::size_t kc = 256;
  // Rows of A per packed block (mc x kc in L2), columns of B per packed panel.
  static constexpr std::size_t mc = mr * (96 / mr > 0 ? 96 / mr : 1);
  static constexpr std::size_t nc = nr * (1024 / nr > 0 ? 1024 / nr : 1);
  static_assert(mc % mr == 0 && nc % nr == 0);
};

#if DEEPSIG_GEMM_HAVE_SHUFFLE_
// Transposes the 4 x 4 float block at src (row stride lds) into dst (row stride ldd):
// dst[q * ldd + r] = src[r * lds + q]. Two rounds of 16-byte shuffles (unpcklps /
// unpckhps / movlhps / movhlps on x86), for any vector ISA the flags allow.
inline void transpose4x4(const float* src, std::size_t lds, float* dst, std::size_t ldd) noexcept {
  typedef float F4 __attribute__((vector_size(16)));  // NOLINT(modernize-use-using)
  F4 r0, r1, r2, r3;
  std::memcpy(&r0, src, 16);
  std::memcpy(&r1, src + lds, 16);
  std::memcpy(&r2, src + 2 * lds, 16);
  std::memcpy(&r3, src + 3 * lds, 16);
  const F4 t0 = __builtin_shufflevector(r0, r1, 0, 4, 1, 5);
  const F4 t1 = __builtin_shufflevector(r0, r1, 2, 6, 3, 7);
  const F4 t2 = __builtin_shufflevector(r2, r3, 0, 4, 1, 5);
  const F4 t3 = __builtin_shufflevector(r2, r3, 2, 6, 3, 7);
  const F4 o0 = __builtin_shufflevector(t0, t2, 0, 1, 4, 5);
  const F4 o1 = __builtin_shufflevector(t0, t2, 2, 3, 6, 7);
  const F4 o2 = __builtin_shufflevector(t1, t3, 0, 1, 4, 5);
  const F4 o3 = __builtin_shufflevector(t1, t3, 2, 3, 6, 7);
  std::memcpy(dst, &o0, 16);
  std::memcpy(dst + ldd, &o1, 16);
  std::memcpy(dst + 2 * ldd, &o2, 16);
  std::memcpy(dst + 3 * ldd, &o3, 16);
}
#endif

// Packs rows [0, mb) x depth [0, kb) of op(A) (a already offset to the block) into
// micro-panels of MR rows, each element stored AL times (AL > 1: pre-broadcast, see
// kPreBroadcastA): panel q holds dst[(q*MR*kb + p*MR + i)*AL + l] = op(A)(q*MR + i, p),
// rows past mb zero-filled. Writes go in increasing address order in both forms (the reads
// are MR short unit-stride streams for Op::n, one contiguous run per p for Op::t).
template <class S, std::size_t MR, std::size_t AL>
void pack_a(const S* a, std::size_t lda, Op op, std::size_t mb, std::size_t kb, S* DEEPSIG_RESTRICT dst) noexcept {
  for (std::size_t i0 = 0; i0 < mb; i0 += MR) {
    const std::size_t rows = (std::min)(MR, mb - i0);
    if (op == Op::n) {
      const S* src[MR] = {};
      for (std::size_t i = 0; i < rows; ++i) src[i] = a + (i0 + i) * lda;
      if (rows == MR) {
        std::size_t p = 0;
#if DEEPSIG_GEMM_HAVE_SHUFFLE_
        if constexpr (std::is_same_v<S, float> && AL == 1 && MR >= 4) {
          // 4 x 4 blocks through vector shuffles; rows past the last multiple of 4 below.
          constexpr std::size_t R4 = MR / 4 * 4;
          for (; p + 4 <= kb; p += 4) {
            for (std::size_t i = 0; i < R4; i += 4) transpose4x4(src[i] + p, lda, dst + p * MR + i, MR);
            for (std::size_t q = 0; q < 4; ++q)
              for (std::size_t i = R4; i < MR; ++i) dst[(p + q) * MR + i] = src[i][p + q];
          }
        }
#endif
        for (; p < kb; ++p) {
          S* out = dst + p * MR * AL;
          DEEPSIG_GEMM_UNROLL_ for (std::size_t i = 0; i < MR; ++i) {
            const S x = src[i][p];
            DEEPSIG_GEMM_UNROLL_ for (std::size_t l = 0; l < AL; ++l) out[i * AL + l] = x;
          }
        }
      } else {
        for (std::size_t p = 0; p < kb; ++p) {
          S* out = dst + p * MR * AL;
          for (std::size_t i = 0; i < MR; ++i) {
            const S x = i < rows ? src[i][p] : S(0);
            for (std::size_t l = 0; l < AL; ++l) out[i * AL + l] = x;
          }
        }
      }
    } else {
      for (std::size_t p = 0; p < kb; ++p) {
        const S* in = a + p * lda + i0;
        S* out = dst + p * MR * AL;
        if (rows == MR) {
          DEEPSIG_GEMM_UNROLL_ for (std::size_t i = 0; i < MR; ++i) {
            const S x = in[i];
            DEEPSIG_GEMM_UNROLL_ for (std::size_t l = 0; l < AL; ++l) out[i * AL + l] = x;
          }
        } else {
          for (std::size_t i = 0; i < MR; ++i) {
            const S x = i < rows ? in[i] : S(0);
            for (std::size_t l = 0; l < AL; ++l) out[i * AL + l] = x;
          }
        }
      }
    }
    dst += MR * AL * kb;
  }
}

// Packs depth [0, kb) x columns [0, nb) of op(B) into micro-panels of NR columns:
// dst[q*NR*kb + p*NR + j] = op(B)(p, q*NR + j), columns past nb zero-filled.
// Op::n walks B row by row (one sequential read of each row, scattered into the panels:
// the prefetchers see plain streams) and copies NR-wide pieces with a fixed-size memcpy
// (inline vector moves, no library call).
// Op::t is a transpose: 4 x 4 blocks through vector shuffles for float (scalar otherwise),
// reading 4 source rows at a time.
// `panel_stride` is the distance between panels in dst (NR * kb when the call packs whole
// panels; larger when it refreshes a few depth rows of panels that are deeper, see
// PackedMatrix::repack_rows).
template <class S, std::size_t NR>
void pack_b(const S* b, std::size_t ldb, Op op, std::size_t kb, std::size_t nb, S* DEEPSIG_RESTRICT dst,
            std::size_t panel_stride = 0) noexcept {
  if (panel_stride == 0) panel_stride = NR * kb;
  const std::size_t full = nb / NR;  // panels without padding
  const std::size_t tail = nb - full * NR;
  if (op == Op::n) {
    for (std::size_t p = 0; p < kb; ++p) {
      const S* src = b + p * ldb;
      for (std::size_t q = 0; q < full; ++q) std::memcpy(dst + q * panel_stride + p * NR, src + q * NR, NR * sizeof(S));
      if (tail != 0) {
        S* out = dst + full * panel_stride + p * NR;
        for (std::size_t j = 0; j < tail; ++j) out[j] = src[full * NR + j];
        for (std::size_t j = tail; j < NR; ++j) out[j] = S(0);
      }
    }
    return;
  }
  for (std::size_t q = 0; q * NR < nb; ++q) {
    const std::size_t cols = (std::min)(NR, nb - q * NR);
    S* panel = dst + q * panel_stride;
    std::size_t j = 0;
#if DEEPSIG_GEMM_HAVE_SHUFFLE_
    if constexpr (std::is_same_v<S, float>) {
      for (; j + 4 <= cols; j += 4) {
        const S* src = b + (q * NR + j) * ldb;
        std::size_t p = 0;
        for (; p + 4 <= kb; p += 4) transpose4x4(src + p, ldb, panel + p * NR + j, NR);
        for (; p < kb; ++p)
          for (std::size_t r = 0; r < 4; ++r) panel[p * NR + j + r] = src[r * ldb + p];
      }
    }
#endif
    for (; j < cols; ++j) {
      const S* src = b + (q * NR + j) * ldb;
      for (std::size_t p = 0; p < kb; ++p) panel[p * NR + j] = src[p];
    }
    if (cols < NR)
      for (std::size_t p = 0; p < kb; ++p)
        for (std::size_t jj = cols; jj < NR; ++jj) panel[p * NR + jj] = S(0);
  }
}

// ---- micro-kernels -------------------------------------------------------------------

// Writes an MR x NR accumulator tile (row-major in `acc`) into the top-left rows x cols of
// C. first: C = alpha * acc + beta * C (beta == 0: C is not read); else C += alpha * acc.
template <class S, std::size_t NR>
void store_tile(const S* acc, std::size_t rows, std::size_t cols, S* c, std::size_t ldc, S alpha, S beta,
                bool first) noexcept {
  for (std::size_t i = 0; i < rows; ++i) {
    S* ci = c + i * ldc;
    const S* ai = acc + i * NR;
    if (!first) {
      for (std::size_t j = 0; j < cols; ++j) ci[j] += alpha * ai[j];
    } else if (beta == S(0)) {
      for (std::size_t j = 0; j < cols; ++j) ci[j] = alpha * ai[j];
    } else {
      for (std::size_t j = 0; j < cols; ++j) ci[j] = alpha * ai[j] + beta * ci[j];
    }
  }
}

// Plain-loop kernel: acc[i][j] += a[p][i] * b[p][j] for p < kb.
template <class S, std::size_t MR, std::size_t NR>
void kernel_loops(std::size_t kb, const S* DEEPSIG_RESTRICT ap, const S* DEEPSIG_RESTRICT bp, S* c, std::size_t ldc,
                  std::size_t rows, std::size_t cols, S alpha, S beta, bool first) noexcept {
  S acc[MR][NR] = {};
  for (std::size_t p = 0; p < kb; ++p) {
    const S* a = ap + p * MR;
    const S* b = bp + p * NR;
    DEEPSIG_GEMM_UNROLL_ for (std::size_t i = 0; i < MR; ++i) {
      DEEPSIG_GEMM_UNROLL_ for (std::size_t j = 0; j < NR; ++j) acc[i][j] += a[i] * b[j];
    }
  }
  store_tile<S, NR>(&acc[0][0], rows, cols, c, ldc, alpha, beta, first);
}

#if defined(__GNUC__)
// Vector kernel: the accumulators are an R x NV array of compiler vectors, the top-left
// R rows x NV * lanes columns of an MR x NR tile (R < MR, NV * lanes < NR only for edge
// tiles at the bottom or right border, so that e.g. the last 8 columns of n = 200 cost a
// quarter of a 32-wide tile rather than a whole one; each element's summation order is
// the same in every variant). The panels keep their MR / NR strides.
// memcpy expresses unaligned loads and stores without aliasing questions; it compiles to
// single vector moves. `x - V{}` is the broadcast: exact for every x (x - (+0) == x, also
// for -0 and NaN), so the compiler folds it into one broadcast; `V{} + x` is not exact
// (-0 + +0 == +0) and cost one scalar add per broadcast.
template <class S, std::size_t MR, std::size_t NR, std::size_t AL, std::size_t R, std::size_t NV, AMode M>
void kernel_vector(std::size_t kb, const S* DEEPSIG_RESTRICT ap, std::size_t lda, const S* DEEPSIG_RESTRICT bp, S* c,
                   std::size_t ldc, std::size_t rows, std::size_t cols, S alpha, S beta, bool first) noexcept {
  typedef S V __attribute__((vector_size(kVectorBytes)));  // NOLINT(modernize-use-using)
  constexpr std::size_t L = kVectorBytes / sizeof(S);
  static_assert(R >= 1 && R <= MR && NV >= 1 && NV * L <= NR && NR % L == 0);
  static_assert(AL == 1 || AL == L);
  static_assert(M == AMode::packed || AL == 1);
  V acc[R][NV];
  for (std::size_t i = 0; i < R; ++i)
    for (std::size_t j = 0; j < NV; ++j) acc[i][j] = V{};
  for (std::size_t p = 0; p < kb; ++p) {
    V b[NV];
    for (std::size_t j = 0; j < NV; ++j) std::memcpy(&b[j], bp + p * NR + j * L, sizeof(V));
    for (std::size_t i = 0; i < R; ++i) {
      V a;
      if constexpr (M == AMode::rows) {
        a = ap[i * lda + p] - V{};
      } else if constexpr (M == AMode::cols) {
        a = ap[p * lda + i] - V{};
      } else if constexpr (AL == 1) {
        a = ap[p * MR + i] - V{};
      } else {
        std::memcpy(&a, ap + (p * MR + i) * AL, sizeof(V));
      }
      for (std::size_t j = 0; j < NV; ++j) acc[i][j] += a * b[j];
    }
  }
  if (rows == R && cols == NV * L) {
    const V va = alpha - V{};
    const V vb = beta - V{};
    for (std::size_t i = 0; i < R; ++i) {
      S* ci = c + i * ldc;
      for (std::size_t j = 0; j < NV; ++j) {
        V cv;
        if (!first) {
          std::memcpy(&cv, ci + j * L, sizeof(V));
          cv += va * acc[i][j];
        } else if (beta == S(0)) {
          cv = va * acc[i][j];
        } else {
          std::memcpy(&cv, ci + j * L, sizeof(V));
          cv = va * acc[i][j] + vb * cv;
        }
        std::memcpy(ci + j * L, &cv, sizeof(V));
      }
    }
  } else {
    // Partial tile: spill and store the valid part.
    alignas(kVectorBytes) S tile[R * NV * L];
    for (std::size_t i = 0; i < R; ++i)
      for (std::size_t j = 0; j < NV; ++j) std::memcpy(tile + (i * NV + j) * L, &acc[i][j], sizeof(V));
    store_tile<S, NV * L>(tile, rows, cols, c, ldc, alpha, beta, first);
  }
}
#endif

// One micro-tile of C: rows x cols (<= MR x NR) from an A panel and a B panel of depth kb.
// Picks the narrowest vector-kernel variant that covers the tile (half height / half width
// at the borders); all variants give the same bits for the same element. `mode` says where
// A is (see AMode; the plain-loop kernel always reads packed panels).
template <class S, bool Vector>
void micro_tile(std::size_t kb, const S* ap, std::size_t lda, AMode mode, const S* bp, S* c, std::size_t ldc,
                std::size_t rows, std::size_t cols, S alpha, S beta, bool first) noexcept {
  using T = Tiles<S, Vector>;
  constexpr std::size_t MR = T::mr, NR = T::nr, AL = T::a_lanes;
  if constexpr (Vector) {
#if defined(__GNUC__)
    constexpr std::size_t NV = NR / T::lanes;
    constexpr std::size_t MH = MR / 2 > 0 ? MR / 2 : 1;
    constexpr std::size_t NH = NV / 2 > 0 ? NV / 2 : 1;
    const bool short_rows = MH < MR && rows <= MH;
    const bool narrow = NH < NV && cols <= NH * T::lanes;
    auto run = [&]<std::size_t R, std::size_t W>() {
      if constexpr (AL == 1) {
        if (mode == AMode::rows) {
          kernel_vector<S, MR, NR, AL, R, W, AMode::rows>(kb, ap, lda, bp, c, ldc, rows, cols, alpha, beta, first);
          return;
        }
        if (mode == AMode::cols) {
          kernel_vector<S, MR, NR, AL, R, W, AMode::cols>(kb, ap, lda, bp, c, ldc, rows, cols, alpha, beta, first);
          return;
        }
      }
      kernel_vector<S, MR, NR, AL, R, W, AMode::packed>(kb, ap, lda, bp, c, ldc, rows, cols, alpha, beta, first);
    };
    if (!short_rows && !narrow)
      run.template operator()<MR, NV>();
    else if (!narrow)
      run.template operator()<MH, NV>();
    else if (!short_rows)
      run.template operator()<MR, NH>();
    else
      run.template operator()<MH, NH>();
#else
    static_assert(!Vector, "the vector kernel needs GCC-style vector extensions");
#endif
  } else {
    DEEPSIG_ASSERT(mode == AMode::packed);
    (void)lda;
    (void)mode;
    kernel_loops<S, MR, NR>(kb, ap, bp, c, ldc, rows, cols, alpha, beta, first);
  }
}

// C (m x n) = beta * C + alpha * op(A) * op(B), on the calling thread. a and src.b point
// at element (0, 0) of op's operand; lda, ldb, ldc are row strides in elements.
template <class S, bool Vector>
void run_single(const S* a, std::size_t lda, Op ta, const BSource<S>& src, S* c, std::size_t ldc, std::size_t m,
                std::size_t n, std::size_t k, S alpha, S beta) {
  using T = Tiles<S, Vector>;
  constexpr std::size_t MR = T::mr, NR = T::nr, AL = T::a_lanes;
  if (m == 0 || n == 0) return;
  if (k == 0) {
    // Nothing to multiply: C = beta * C (beta == 0 clears without reading).
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < n; ++j) c[i * ldc + j] = beta == S(0) ? S(0) : beta * c[i * ldc + j];
    return;
  }
  const bool prepacked = src.packed != nullptr;
  const bool direct = kDirectA<Vector> && direct_a_stride_ok<S>(lda);
  const std::size_t kcap = (std::min)(k, T::kc);
  // Packed A: the whole mc-row block, or with direct A only the edge tile.
  const std::size_t a_elems = (direct ? MR : round_up<S>((std::min)(m, T::mc), MR)) * kcap * AL;
  const std::size_t b_elems = prepacked ? 0 : round_up<S>((std::min)(n, T::nc), NR) * kcap;
  const std::size_t bytes = (a_elems + b_elems) * sizeof(S);
  // Not value-initialised: packing writes every element the kernels read.
  alignas(64) unsigned char stack[kStackScratchBytes];
  unsigned char* raw = bytes <= kStackScratchBytes ? stack : thread_scratch(bytes);
  S* pa = reinterpret_cast<S*>(raw);
  S* pb = pa + a_elems;
  // Element (i, p) of op(A) and (p, j) of op(B) as pointers.
  auto a_at = [&](std::size_t i, std::size_t p) { return ta == Op::n ? a + i * lda + p : a + p * lda + i; };
  auto b_at = [&](std::size_t p, std::size_t j) {
    return src.op == Op::n ? src.b + p * src.ldb + j : src.b + j * src.ldb + p;
  };

  for (std::size_t jc = 0; jc < n; jc += T::nc) {
    const std::size_t nb = (std::min)(T::nc, n - jc);
    for (std::size_t pc = 0; pc < k; pc += T::kc) {
      const std::size_t kb = (std::min)(T::kc, k - pc);
      const bool first = pc == 0;
      const S* bblock = pb;
      if (prepacked)
        bblock = src.packed + pc * src.packed_width + (src.panel0 + jc / NR) * NR * kb;
      else
        pack_b<S, NR>(b_at(pc, jc), src.ldb, src.op, kb, nb, pb);
      for (std::size_t ic = 0; ic < m; ic += T::mc) {
        const std::size_t mb = (std::min)(T::mc, m - ic);
        const std::size_t full_rows = mb / MR * MR;  // rows in whole MR-row tiles
        if (!direct)
          pack_a<S, MR, AL>(a_at(ic, pc), lda, ta, mb, kb, pa);
        else if (full_rows < mb)
          pack_a<S, MR, AL>(a_at(ic + full_rows, pc), lda, ta, mb - full_rows, kb, pa);  // the edge tile
        for (std::size_t jr = 0; jr < nb; jr += NR) {
          const std::size_t cols = (std::min)(NR, nb - jr);
          const S* bpanel = bblock + (jr / NR) * NR * kb;
          for (std::size_t ir = 0; ir < mb; ir += MR) {
            const std::size_t rows = (std::min)(MR, mb - ir);
            S* ctile = c + (ic + ir) * ldc + jc + jr;
            if (direct && ir < full_rows) {
              micro_tile<S, Vector>(kb, a_at(ic + ir, pc), lda, ta == Op::n ? AMode::rows : AMode::cols, bpanel,
                                    ctile, ldc, rows, cols, alpha, beta, first);
            } else {
              const S* apanel = direct ? pa : pa + (ir / MR) * MR * AL * kb;
              micro_tile<S, Vector>(kb, apanel, 0, AMode::packed, bpanel, ctile, ldc, rows, cols, alpha, beta,
                                    first);
            }
          }
        }
      }
    }
  }
}

// Splits C's micro-tiles over opt.threads workers and runs run_single on each part.
// op(A) is m x k; `src` describes op(B) (k x n) for column 0 of C.
template <class S, bool Vector>
void drive(MatrixView<const S> a, Op ta, const BSource<S>& src, MatrixView<S> c, std::size_t k, S alpha, S beta,
           GemmOptions opt) {
  using T = Tiles<S, Vector>;
  const std::size_t m = c.rows(), n = c.cols();
  auto run = [&](std::size_t i0, std::size_t mi, std::size_t j0, std::size_t nj) {
    const S* pa = mi == 0 ? a.data() : (ta == Op::n ? a.data() + i0 * a.stride() : a.data() + i0);
    BSource<S> part = src;
    if (nj != 0 && j0 != 0) {
      if (src.packed != nullptr)
        part.panel0 = src.panel0 + j0 / T::nr;  // j0 is a multiple of nr
      else
        part.b = src.op == Op::n ? src.b + j0 : src.b + j0 * src.ldb;
    }
    run_single<S, Vector>(pa, a.stride(), ta, part, c.data() + i0 * c.stride() + j0, c.stride(), mi, nj, k, alpha,
                          beta);
  };
  const std::size_t tiles_m = (m + T::mr - 1) / T::mr;
  const std::size_t tiles_n = (n + T::nr - 1) / T::nr;
  const bool split_rows = tiles_m >= tiles_n;
  const std::size_t tiles = split_rows ? tiles_m : tiles_n;
  const std::size_t want = opt.workers != nullptr
                               ? (opt.threads > 1 ? (std::min)(opt.threads, opt.workers->size()) : opt.workers->size())
                               : opt.threads;
  std::size_t workers = (std::min)(want, tiles);
  if (m * n * k < (opt.workers != nullptr ? kMinParallelMacs : kMinParallelMacsPerCallThreads)) workers = 1;
  if (workers <= 1) {
    run(0, m, 0, n);
    return;
  }
  parallel_products().fetch_add(1, std::memory_order_relaxed);
  // Whole micro-tiles per worker, as even as possible; worker 0 is the calling thread.
  auto range = [&](std::size_t w) {
    const std::size_t t0 = tiles * w / workers, t1 = tiles * (w + 1) / workers;
    const std::size_t unit = split_rows ? T::mr : T::nr;
    const std::size_t extent = split_rows ? m : n;
    const std::size_t begin = t0 * unit;
    return std::pair<std::size_t, std::size_t>{begin, (std::min)(t1 * unit, extent) - begin};
  };
  auto part = [&](std::size_t w) {
    // (Plain variables: Clang 14 cannot capture structured bindings.)
    const std::pair<std::size_t, std::size_t> r = range(w);
    if (split_rows)
      run(r.first, r.second, 0, n);
    else
      run(0, m, r.first, r.second);
  };
  if (opt.workers != nullptr) {
    opt.workers->run(workers, part);
    return;
  }
  {
    std::vector<std::jthread> pool;
    pool.reserve(workers - 1);
    for (std::size_t w = 1; w < workers; ++w) pool.emplace_back([&part, w] { part(w); });
    part(0);
  }  // jthreads join here
}

/// Packs all of op(B) (k x n) into `out` in run_single's layout for the default kernel
/// (kUseVectorKernel) of this set.
template <class S>
void pack_all(const S* b, std::size_t ldb, Op op, std::size_t k, std::size_t n, S* out) noexcept {
  using T = Tiles<S, kUseVectorKernel<S>>;
  const std::size_t width = round_up<S>(n, T::nr);
  for (std::size_t pc = 0; pc < k; pc += T::kc) {
    const std::size_t kb = (std::min)(T::kc, k - pc);
    const S* from = op == Op::n ? b + pc * ldb : b + pc;
    pack_b<S, T::nr>(from, ldb, op, kb, n, out + pc * width);
  }
}

/// PackedMatrix::repack_rows for this set's layout: rows [first, first + count) of b
/// (op(B) = b, or b^T when `transposed`; op(B) is `rows` x `cols`) into `panels`.
template <class S>
void repack_rows(const S* b, std::size_t ldb, bool transposed, std::size_t rows, std::size_t cols,
                 std::size_t first, std::size_t count, S* panels) noexcept {
  using T = Tiles<S, kUseVectorKernel<S>>;
  constexpr std::size_t NR = T::nr;
  const std::size_t width = round_up<S>(cols, NR);
  if (transposed) {
    // Rows of b are columns of op(B): whole panels, so `first` must start one.
    DEEPSIG_ASSERT(first % NR == 0);
    DEEPSIG_ASSERT(count % NR == 0 || first + count == cols);
    for (std::size_t pc = 0; pc < rows; pc += T::kc) {
      const std::size_t kb = (std::min)(T::kc, rows - pc);
      pack_b<S, NR>(b + first * ldb + pc, ldb, Op::t, kb, count, panels + pc * width + first * kb);
    }
    return;
  }
  // Rows of b are depth rows of op(B): a few rows of every panel of their depth block.
  for (std::size_t p = first; p < first + count;) {
    const std::size_t pc = p / T::kc * T::kc;
    const std::size_t kb = (std::min)(T::kc, rows - pc);
    const std::size_t len = (std::min)(first + count, pc + kb) - p;
    pack_b<S, NR>(b + p * ldb, ldb, Op::n, len, cols, panels + pc * width + (p - pc) * NR, NR * kb);
    p += len;
  }
}

/// Copies packed panels (pack_all's layout) back into op(B), row-major k x n with stride n.
template <class S>
void unpack_all(const S* panels, std::size_t k, std::size_t n, S* out) noexcept {
  using T = Tiles<S, kUseVectorKernel<S>>;
  constexpr std::size_t NR = T::nr;
  const std::size_t width = round_up<S>(n, NR);
  for (std::size_t pc = 0; pc < k; pc += T::kc) {
    const std::size_t kb = (std::min)(T::kc, k - pc);
    for (std::size_t p = 0; p < kb; ++p)
      for (std::size_t j = 0; j < n; ++j) out[(pc + p) * n + j] = panels[pc * width + (j / NR) * NR * kb + p * NR + j % NR];
  }
}

/// Columns per packed panel of this set's default kernel.
template <class S>
constexpr std::size_t panel_width() noexcept {
  return Tiles<S, kUseVectorKernel<S>>::nr;
}

}  // namespace detail::gemm::DEEPSIG_KS_NS_
DEEPSIG_END_NAMESPACE
