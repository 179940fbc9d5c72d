// deepsig: fine-tuning a channel's RBM stack as a deep autoencoder (semantic hashing).
//
// Beyond the paper (which skips back-propagation, section 3.3): Hinton & Salakhutdinov (2006)
// unroll a pre-trained RBM stack into an autoencoder (encoder W_1..W_L, decoder W_L^T..W_1^T)
// and fine-tune it by back-propagating the reconstruction error; Salakhutdinov & Hinton,
// "Semantic hashing" (Int. J. Approx. Reasoning 50, 2009), add deterministic Gaussian noise to
// the code layer's input during fine-tuning, which pushes the code units towards 0 or 1 so that
// thresholding them at 0.5 loses little: the codes become binary hash codes whose Hamming
// distance tracks the data's similarity.
//
// The unrolled network of a stack with input size n_0 and hidden sizes n_1..n_L (layer l of the
// stack is RBM l - 1, so layer 1 is the Gaussian bottom()):
//
//   encoder  h_0 = x,   h_l = sigmoid(h_{l-1} W_l + b_l)            l = 1..L  (h_L: the code)
//            during training the code's pre-activation gets + N(0, code_noise_stddev^2)
//   decoder  g_L = h_L, g_{l-1} = sigmoid(g_l D_l^T + c_l)          l = L..2
//            y = g_0 = g_1 D_1^T + c_1                               (linear: Gaussian visibles)
//
// W_l and b_l start as the RBM's weights() and hidden_bias(); the decoder weights D_l start as
// untied copies of the same weights() (stored visible x hidden like them, so the product is
// g_l D_l^T) and c_l as the RBM's visible_bias(). The training objective of a mini-batch of B
// rows is E = 1/(2B) sum_rows ||x - y||^2 (half the squared error per row, averaged over the
// batch; the scale a learning rate for Gaussian units expects), minimised by SGD with momentum:
//   inc = momentum * inc - learning_rate * (dE/dW + weight_decay * W);   W += inc
// (weight decay on weights only, not biases). Rows are shuffled every epoch.
//
// After training the fine-tuned encoder (W_l, b_l) is written back into the stack: RBM l - 1
// gets weights() = W_l and hidden_bias() = b_l, so RbmStack::top_probabilities and every
// encoder built from the stack compute the fine-tuned codes. The decoder is discarded and the
// RBMs' visible biases are left as pre-training set them: the encoding never reads them, and
// pairing the fine-tuned decoder's biases with the encoder's weights would describe neither
// network. (A stack's visible_means() is therefore the pre-trained biases with the fine-tuned
// weights, not the fine-tuned decoder.)
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "deepsig/config.hpp"
#include "deepsig/error.hpp"
#include "deepsig/learn/stack.hpp"
#include "deepsig/math/matrix.hpp"
#include "deepsig/math/random.hpp"

DEEPSIG_BEGIN_NAMESPACE

/// Settings of autoencoder fine-tuning (see the header comment). epochs == 0 means no
/// fine-tuning: the paper's recipe.
///
/// The other defaults were chosen on the CMU -> HDM05 retrieval experiment (positions,
/// 200-128-64-32 pre-trained with 50 epochs of CD-1; P@7 of the 160-bit signatures on 110
/// HDM05 clips, 0.795 without fine-tuning, 0.842 for Euclidean distance on the standardized
/// inputs). With epochs = 10 and these defaults P@7 was 0.854-0.864 over three fine-tuning
/// seeds (mean 0.860). Short fine-tuning is the point: the reconstruction error keeps
/// falling, but 20 epochs at this rate gave about 0.83 and 40 epochs 0.79, and larger steps
/// (rate 0.002, or batches of 50) were worse too. Turn it on with epochs = 10.
struct FinetuneOptions {
  std::uint32_t epochs = 0;
  std::uint32_t batch_size = 100;
  float learning_rate = 0.001f;  ///< SGD step on E = ||x - y||^2 / 2 per row, batch mean
  float momentum = 0.9f;
  float weight_decay = 0.0f;     ///< L2 penalty on weights (not biases); 0.0002 made no difference
  /// Standard deviation of the Gaussian noise added to the code layer's pre-activations during
  /// training (drawn from the rng; none at all when 0). Larger values push the code units
  /// towards 0 or 1 (the semantic-hashing effect the tests check), but on the retrieval
  /// experiment 0 and 1 scored best (P@7 0.858 and 0.860, mean of three seeds), 2 and 3 about
  /// 0.849, 4 about 0.839.
  float code_noise_stddev = 1.0f;
  friend bool operator==(const FinetuneOptions&, const FinetuneOptions&) = default;
};

/// What finetune_autoencoder() reports.
struct FinetuneReport {
  /// Mean squared reconstruction error per value (sum over rows and columns of (x - y)^2,
  /// divided by rows * input size) of the whole data set with the network as it stands after
  /// each completed epoch, computed without code noise. One entry per epoch.
  std::vector<double> epoch_loss;
  /// The same error before the first epoch (the unrolled pre-trained stack); NaN when
  /// options.epochs == 0 (nothing is computed then).
  double initial_loss = std::numeric_limits<double>::quiet_NaN();
  bool stopped = false;  ///< the progress callback asked to stop
};

/// Called after every epoch with the 1-based epoch number and its epoch_loss entry; returning
/// false stops training after that epoch (the stack still receives the weights of the
/// completed epochs).
using FinetuneProgress = std::function<bool(std::uint32_t epoch, double loss)>;

/// Fine-tunes `stack` as the autoencoder described in the header comment on `data`
/// (rows x stack.input_size(), standardized like the data the stack was pre-trained on), for
/// options.epochs epochs of mini-batch SGD with momentum, and writes the encoder back into the
/// stack's weights and hidden biases (visible biases unchanged).
///
/// Randomness (the row order of each epoch, then the code noise of each batch, N(0, 1) draws
/// scaled by code_noise_stddev; none when it is 0) comes from `rng` only: the same stack, data,
/// options and rng state give bit-identical weights (and the same rng state afterwards).
///
/// Throws training_error, leaving `stack` unchanged, when the stack has no layers, data.cols()
/// differs from stack.input_size(), data has no rows, batch_size is 0, or the loss of a batch
/// or epoch is not finite (divergence; the message names the epoch). With options.epochs == 0
/// it validates the arguments and returns an empty report.
///
/// Cost per epoch: about 3x the multiply-adds of one forward pass of encoder and decoder over
/// the data (forward, two products per layer backward), plus one forward pass for the epoch's
/// loss; all products are GEMMs. Allocates the network copy, its gradient and the batch
/// buffers (batch_size rows per layer) once, before the first epoch.
FinetuneReport finetune_autoencoder(RbmStack& stack, MatrixView<const float> data, const FinetuneOptions& options,
                                    Rng& rng, const FinetuneProgress& progress = {});
/// The same reading the rows from `data` a mini-batch or a chunk at a time
/// (learn/row_source.hpp): no copy of the data set. Same rows, same bits.
FinetuneReport finetune_autoencoder(RbmStack& stack, RowSource& data, const FinetuneOptions& options, Rng& rng,
                                    const FinetuneProgress& progress = {});

DEEPSIG_END_NAMESPACE

#include "deepsig/learn/detail/finetune_impl.hpp"
