// deepsig: the floating-point loops of RBM training and inference for one kernel set
// (internal; included once per set by rbm_impl.hpp through ks_each.hpp, inside the set's target
// region, hence no include guard). Every product goes to the same set's GEMM, and the
// element-wise passes (sigmoid, sampling, statistics, the momentum and decay update) are
// compiled for the same instructions, so one kernel set gives the bits of the build with the
// matching -march (the FMA sets contract a*b+c like a -march=x86-64-v3 build did).

DEEPSIG_BEGIN_NAMESPACE
namespace detail::rbm::DEEPSIG_KS_NS_ {

inline constexpr KernelSet kSet = DEEPSIG_KS_SET_;
namespace gemm = ::deepsig::detail::gemm;

// out = sigmoid(out + b) row by row (b: one value per column).
inline void add_bias_sigmoid(MatrixView<float> out, const float* b) noexcept {
  for (std::size_t r = 0; r < out.rows(); ++r) {
    float* const row = out.row(r).data();
    for (std::size_t j = 0; j < out.cols(); ++j) row[j] = sigmoid(row[j] + b[j]);
  }
}

// out = E[v | h] from the pre-activations out = h W^T: adds a, then the units' activation.
template <VisibleUnits V>
void add_bias_activate(MatrixView<float> out, std::span<const float> a) noexcept {
  add_row_vector(out, a);
  V::activate(out);
}

// The weight pass of train() for rows [first, first + count) of W:
// inc = inc - rate_decay * W; W += inc.
inline void weight_step(MatrixView<float> w, MatrixView<float> inc, std::size_t first, std::size_t count,
                        float rate_decay) noexcept {
  const std::size_t nh = w.cols();
  for (std::size_t i = first; i < first + count; ++i) {
    float* const wi = w.row(i).data();
    float* const d = inc.row(i).data();
    for (std::size_t j = 0; j < nh; ++j) {
      const float step = d[j] - rate_decay * wi[j];
      d[j] = step;
      wi[j] += step;
    }
  }
}

// The bias pass of train(): inc = momentum * inc + step_rate * sum; bias += inc.
inline void bias_step(std::span<float> inc, std::span<float> bias, std::span<const float> sum, float momentum,
                      float step_rate) noexcept {
  for (std::size_t i = 0; i < inc.size(); ++i) {
    inc[i] = momentum * inc[i] + step_rate * sum[i];
    bias[i] += inc[i];
  }
}

template <VisibleUnits V>
double cd_step(const Rbm<V>& rbm, MatrixView<const float> batch, std::uint32_t k, Rng& rng,
                       RbmWorkspace& work, std::span<float> visible_sum, std::span<float> hidden_sum,
                       CdWeightTarget target, GemmOptions gemm, CdPackedWeights* packed) {
  const std::size_t n = batch.rows(), nv = rbm.visible(), nh = rbm.hidden();
  DEEPSIG_ASSERT(batch.cols() == nv && 2 * n <= work.visible.rows() && n > 0 && k >= 1);
  DEEPSIG_ASSERT(target.dst.rows() == nv && target.dst.cols() == nh);
  DEEPSIG_ASSERT(visible_sum.size() == nv && hidden_sum.size() == nh && work.squared_error.size() == nv);
  const MatrixView<float> v0 = work.visible.view().rows_range(0, n);
  const MatrixView<float> vk = work.visible.view().rows_range(n, n);
  const MatrixView<float> p0 = work.hidden.view().rows_range(0, n);
  const MatrixView<float> pk = work.hidden.view().rows_range(n, n);
  const MatrixView<float> h = work.h.view().rows_range(0, n);
  const float* const a = rbm.visible_bias().data();
  const float* const b = rbm.hidden_bias().data();
  if (batch.data() != v0.data() || batch.stride() != v0.stride()) copy<float>(batch, v0);
  // out = v W (pre-activations; the callers add b and apply the sigmoid in their own pass).
  auto times_w = [&](MatrixView<const float> v, MatrixView<float> out) {
    if (packed != nullptr)
      gemm::packed_product<float>(kSet, v, gemm::Op::n, packed->w, out, 1.0f, 0.0f, gemm);
    else
      gemm::product<float>(kSet, v, gemm::Op::n, rbm.weights(), gemm::Op::n, out, 1.0f, 0.0f, gemm);
  };
  LaneRng lanes(rng);
  // p = sigmoid(x + b) in place for every row of x, and the sampled states into h, row by row
  // while the row is in L1.
  auto probabilities_and_states = [&](MatrixView<float> x) {
    for (std::size_t r = 0; r < n; ++r) {
      float* const row = x.row(r).data();
      for (std::size_t j = 0; j < nh; ++j) row[j] = sigmoid(row[j] + b[j]);
      BernoulliUnits::sample_from(x.rows_range(r, 1), h.rows_range(r, 1), lanes);
    }
  };
  // Per-unit accumulators keep the statistics loops element-wise (vectorizable) instead of one
  // serial sum.
  float* const gv = visible_sum.data();
  float* const gh = hidden_sum.data();
  float* const se = work.squared_error.data();
  std::fill(gv, gv + nv, 0.0f);
  std::fill(gh, gh + nh, 0.0f);
  std::fill(se, se + nv, 0.0f);

  // Positive phase: probabilities for the statistics, sampled states to drive the chain
  // (Hinton's guide, sections 3.1-3.3).
  times_w(v0, p0);
  probabilities_and_states(p0);
  for (std::uint32_t step = 1; step <= k; ++step) {
    if (packed != nullptr)
      gemm::packed_product<float>(kSet, h, gemm::Op::n, packed->wt, vk, 1.0f, 0.0f, gemm);  // h W^T
    else
      gemm::product<float>(kSet, h, gemm::Op::n, rbm.weights(), gemm::Op::t, vk, 1.0f, 0.0f, gemm);
    // Reconstruction, row by row; after the last step the visible statistics and the squared
    // error in the same pass.
    for (std::size_t r = 0; r < n; ++r) {
      float* const y = vk.row(r).data();
      for (std::size_t i = 0; i < nv; ++i) y[i] += a[i];
      V::reconstruct(vk.rows_range(r, 1), rng);
      if (step == k) {
        const float* const x = v0.row(r).data();
        for (std::size_t i = 0; i < nv; ++i) {
          const float d = x[i] - y[i];
          gv[i] += d;
          se[i] += d * d;
        }
      }
    }
    times_w(vk, pk);
    if (step < k) probabilities_and_states(pk);
  }
  // Hidden statistics in the pass that finishes pk; pk is stored negated for the stacked
  // product below.
  for (std::size_t r = 0; r < n; ++r) {
    const float* const q = p0.row(r).data();
    float* const e = pk.row(r).data();
    for (std::size_t j = 0; j < nh; ++j) {
      const float p = sigmoid(e[j] + b[j]);
      gh[j] += q[j] - p;
      e[j] = -p;
    }
  }
  // Weight statistics v0^T p0 - vk^T pk as one product [v0; vk]^T [p0; -pk].
  gemm::product<float>(kSet, work.visible.view().rows_range(0, 2 * n), gemm::Op::t,
                       work.hidden.view().rows_range(0, 2 * n), gemm::Op::n, target.dst, target.alpha, target.beta,
                       gemm);
  double err = 0.0;
  for (std::size_t i = 0; i < nv; ++i) err += se[i];
  return err;
}

}  // namespace detail::rbm::DEEPSIG_KS_NS_
DEEPSIG_END_NAMESPACE
