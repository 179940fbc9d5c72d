// FAISS itself reads deepsig's IndexBinaryFlat files (io/faiss.hpp): faiss::read_index_binary
// loads them, faiss::write_index_binary of the same codes gives the same bytes, deepsig parses
// FAISS's own file, and FAISS's k-NN distances for 100 queries equal MotionDatabase::knn's.
// Not named test_*.cpp: tests/CMakeLists.txt would glob it into a binary without FAISS.
#include <deepsig/io/faiss.hpp>

#include <faiss/IndexBinaryFlat.h>
#include <faiss/index_io.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

deepsig::MotionDatabase random_db(std::size_t channels, std::size_t bits, std::size_t segments, std::uint32_t seed) {
  std::vector<std::string> names;
  for (std::size_t c = 0; c < channels; ++c) names.push_back(std::string(1, 'c').append(std::to_string(c)));
  deepsig::MotionDatabase db(channels, bits, names);
  std::mt19937 rng(seed);
  const std::size_t w = db.words_per_signature();
  const std::size_t total = channels * bits;
  const std::uint32_t last_mask = total % 32 == 0 ? 0xffffffffu : (1u << (total % 32)) - 1u;
  // Three clips, so segment ids cross clip boundaries.
  for (std::size_t clip = 0; clip < 3; ++clip) {
    const std::size_t n = segments / 3 + (clip == 0 ? segments % 3 : 0);
    std::vector<deepsig::FrameRange> ranges(n, deepsig::FrameRange{0, 9});
    std::vector<std::uint32_t> words(n * w);
    for (std::size_t i = 0; i < words.size(); ++i) {
      words[i] = static_cast<std::uint32_t>(rng());
      if (i % w == w - 1) words[i] &= last_mask;
    }
    (void)db.add_clip({"clip" + std::to_string(clip), 120.0, 10}, ranges, words);
  }
  return db;
}

fs::path tmp_file(const std::string& name) {
  const fs::path dir = fs::path(DEEPSIG_TEST_TMP_DIR) / "faiss-roundtrip";
  fs::create_directories(dir);
  return dir / name;
}

void check_shape(std::size_t channels, std::size_t bits) {
  SCOPED_TRACE(std::to_string(channels) + " x " + std::to_string(bits));
  const deepsig::MotionDatabase db = random_db(channels, bits, 3000, static_cast<std::uint32_t>(channels * 100 + bits));
  const fs::path ours = tmp_file("ours-" + std::to_string(channels) + "x" + std::to_string(bits) + ".index");
  deepsig::save_faiss_binary_flat(db, ours);

  // 1. FAISS loads our file as an IndexBinaryFlat with the database's codes.
  std::unique_ptr<faiss::IndexBinary> loaded(faiss::read_index_binary(ours.c_str()));
  auto* flat = dynamic_cast<faiss::IndexBinaryFlat*>(loaded.get());
  ASSERT_NE(flat, nullptr);
  const deepsig::BinaryCodes codes = deepsig::database_codes(db);
  EXPECT_EQ(flat->ntotal, static_cast<faiss::IndexBinary::idx_t>(db.size()));
  EXPECT_EQ(static_cast<std::size_t>(flat->code_size), codes.code_size);
  EXPECT_EQ(flat->d, 8 * flat->code_size);
  EXPECT_TRUE(flat->is_trained);
  EXPECT_EQ(flat->xb, codes.codes);

  // 2. FAISS's own file of the same codes is byte for byte ours, and deepsig reads it.
  faiss::IndexBinaryFlat theirs(static_cast<faiss::IndexBinary::idx_t>(8 * codes.code_size));
  theirs.add(static_cast<faiss::IndexBinary::idx_t>(codes.count()), codes.codes.data());
  const fs::path theirs_path = tmp_file("faiss-" + std::to_string(channels) + "x" + std::to_string(bits) + ".index");
  faiss::write_index_binary(&theirs, theirs_path.c_str());
  EXPECT_EQ(deepsig::read_file(theirs_path), deepsig::read_file(ours));
  EXPECT_EQ(deepsig::load_faiss_binary_flat(theirs_path), codes);

  // 3. The same k-NN distances for 100 queries (segments of the database and random codes).
  constexpr std::size_t kQueries = 100;
  constexpr std::size_t k = 10;
  std::mt19937 rng(7);
  std::vector<std::uint8_t> qcodes(kQueries * codes.code_size);
  std::vector<std::vector<std::uint32_t>> qwords(kQueries);
  for (std::size_t q = 0; q < kQueries; ++q) {
    if (q % 2 == 0) {
      qwords[q] = db.signature_words((q * 37) % db.size());
    } else {
      qwords[q] = random_db(channels, bits, 3, static_cast<std::uint32_t>(q)).signature_words(0);
    }
    for (std::size_t b = 0; b < codes.code_size; ++b) {
      qcodes[q * codes.code_size + b] = static_cast<std::uint8_t>(qwords[q][b / 4] >> (8 * (b % 4)));
    }
  }
  std::vector<std::int32_t> dist(kQueries * k);
  std::vector<faiss::IndexBinary::idx_t> labels(kQueries * k);
  loaded->search(static_cast<faiss::IndexBinary::idx_t>(kQueries), qcodes.data(),
                 static_cast<faiss::IndexBinary::idx_t>(k), dist.data(), labels.data());
  for (std::size_t q = 0; q < kQueries; ++q) {
    const auto ours_nn = db.knn(qwords[q], k);
    ASSERT_EQ(ours_nn.size(), k);
    std::vector<std::uint32_t> ours_ids, their_ids;
    const double kth = ours_nn.back().distance;
    for (std::size_t j = 0; j < k; ++j) {
      EXPECT_EQ(static_cast<double>(dist[q * k + j]), ours_nn[j].distance) << "query " << q << " rank " << j;
      // Ties at the k-th distance may be broken differently; nearer ones are the same segments.
      if (ours_nn[j].distance < kth) ours_ids.push_back(ours_nn[j].id);
      if (static_cast<double>(dist[q * k + j]) < kth) their_ids.push_back(static_cast<std::uint32_t>(labels[q * k + j]));
    }
    std::sort(ours_ids.begin(), ours_ids.end());
    std::sort(their_ids.begin(), their_ids.end());
    EXPECT_EQ(ours_ids, their_ids) << "query " << q;
    if (q % 2 == 0) {
      EXPECT_EQ(dist[q * k], 0) << "a segment finds itself at distance 0";
    }
  }
}

}  // namespace

TEST(FaissRoundTrip, PaperShape160Bits) { check_shape(5, 32); }
TEST(FaissRoundTrip, NotAMultipleOf8Bits) { check_shape(3, 13); }
TEST(FaissRoundTrip, OneWideChannel) { check_shape(1, 64); }
TEST(FaissRoundTrip, ManySmallChannels) { check_shape(31, 5); }
