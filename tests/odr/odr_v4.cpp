// ODR test, third translation unit: built with -march=x86-64-v4 when the compiler and the
// machine allow it (tests/CMakeLists.txt defines DEEPSIG_ODR_V4_FLAGS then), with default flags
// otherwise. It packs a matrix and multiplies without packing; odr_a.cpp, built with default
// flags, multiplies with the packed matrix. Before run-time dispatch the two files compiled
// PackedMatrix<float> with different tiles under the same mangled names and the product was
// silently wrong (a maximum error of 414 in issue 9).
#include <deepsig/deepsig.hpp>

deepsig::PackedMatrix<float> deepsig_odr_v4_pack(const deepsig::Matrix<float>& b) {
  deepsig::PackedMatrix<float> p;
  p.pack(b);
  return p;
}

deepsig::Matrix<float> deepsig_odr_v4_product(const deepsig::Matrix<float>& a, const deepsig::Matrix<float>& b) {
  deepsig::Matrix<float> c(a.rows(), b.cols());
  deepsig::gemm_nn(a, b, c, 1.0f, 0.0f);
  return c;
}

bool deepsig_odr_v4_flags() {
#if defined(__AVX512F__)
  return true;
#else
  return false;
#endif
}
