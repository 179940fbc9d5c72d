// deepsig: the floating-point parts of Rng::normal for one kernel set (internal; included once
// per set by random.hpp through ks_each.hpp, inside the set's target region, hence no include
// guard). Written as in the Rng class before run-time dispatch, so each set gives the bits the
// matching -march build gave.

DEEPSIG_BEGIN_NAMESPACE
namespace detail::random::DEEPSIG_KS_NS_ {

inline double portable_log(double x) noexcept {
  int e = 0;
  double m = std::frexp(x, &e);  // x = m * 2^e, m in [0.5, 1), exact
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    --e;
  }
  // log(m) = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.1716, so s^2 <= 0.0295 and 12 terms
  // of the odd series reach double precision.
  const double s = (m - 1.0) / (m + 1.0);
  const double s2 = s * s;
  double term = s;
  double sum = 0.0;
  for (int k = 1; k <= 25; k += 2) {
    sum += term / k;
    term *= s2;
  }
  constexpr double kLn2 = 0.693147180559945309417232121458176568;
  return 2.0 * sum + static_cast<double>(e) * kLn2;
}

// One accepted pair of the polar method: returns u * factor, stores v * factor in `spare`.
inline double polar_normal(Rng& rng, double& spare) noexcept {
  for (;;) {
    const double u = 2.0 * rng.uniform_double() - 1.0;
    const double v = 2.0 * rng.uniform_double() - 1.0;
    const double s = u * u + v * v;
    if (s >= 1.0 || s == 0.0) continue;
    const double factor = std::sqrt(-2.0 * portable_log(s) / s);
    spare = v * factor;
    return u * factor;
  }
}

inline double scale_shift(double mean, double stddev, double z) noexcept { return mean + stddev * z; }

// a * b + c as this copy's code computes it: one fused multiply-add where the compiler contracts
// (the FMA sets, in optimized GCC builds and in Clang builds), two roundings otherwise (the
// baseline set always). For tests that depend on the difference.
inline double multiply_add(double a, double b, double c) noexcept { return a * b + c; }

}  // namespace detail::random::DEEPSIG_KS_NS_
DEEPSIG_END_NAMESPACE
