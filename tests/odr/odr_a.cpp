// ODR test: this file, odr_b.cpp and odr_v4.cpp all include every header; linking them together
// fails if any header defines a non-inline function or a non-inline variable. odr_v4.cpp is
// built with -march=x86-64-v4 where possible (see tests/CMakeLists.txt), this file with default
// flags: a matrix packed there and multiplied here must give the exact product.
#include <deepsig/deepsig.hpp>

#include <gtest/gtest.h>

#include <cstdio>

int deepsig_odr_b();
deepsig::PackedMatrix<float> deepsig_odr_v4_pack(const deepsig::Matrix<float>& b);
deepsig::Matrix<float> deepsig_odr_v4_product(const deepsig::Matrix<float>& a, const deepsig::Matrix<float>& b);
bool deepsig_odr_v4_flags();

TEST(Odr, TwoTranslationUnitsLink) { EXPECT_EQ(deepsig_odr_b(), DEEPSIG_VERSION); }

// Small integers: every partial sum is exact in float, so every kernel set, tile and summation
// order must give exactly the reference product.
TEST(Odr, PackedInAnAvx512FileMultipliedInADefaultFile) {
#if defined(DEEPSIG_ODR_V4_FLAGS)
  EXPECT_TRUE(deepsig_odr_v4_flags());
#else
  std::printf("note: odr_v4.cpp is built with default flags here (no -march=x86-64-v4)\n");
#endif
  const std::size_t m = 37, k = 300, n = 61;  // k > kc, ragged tiles at every set
  deepsig::Matrix<float> a(m, k), b(k, n), want(m, n);
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t p = 0; p < k; ++p) a(i, p) = static_cast<float>(static_cast<int>((i * 7 + p * 3) % 9) - 4);
  for (std::size_t p = 0; p < k; ++p)
    for (std::size_t j = 0; j < n; ++j) b(p, j) = static_cast<float>(static_cast<int>((p * 5 + j * 11) % 7) - 3);
  deepsig::gemm_reference_nn(a, b, want, 1.0f, 0.0f);
  for (const deepsig::KernelSet s :
       {deepsig::KernelSet::baseline, deepsig::KernelSet::avx2, deepsig::KernelSet::avx512}) {
    if (!deepsig::kernel_set_supported(s)) continue;
    const deepsig::KernelSet old = deepsig::set_max_kernel_set(s);
    const deepsig::PackedMatrix<float> packed = deepsig_odr_v4_pack(b);
    deepsig::Matrix<float> got(m, n);
    deepsig::gemm_nn(a, packed, got, 1.0f, 0.0f);
    EXPECT_TRUE(got == want) << "packed in the -march=x86-64-v4 file, multiplied here, kernel set "
                             << deepsig::kernel_set_name(s);
    EXPECT_TRUE(deepsig_odr_v4_product(a, b) == want) << "kernel set " << deepsig::kernel_set_name(s);
    deepsig::set_max_kernel_set(old);
  }
}
