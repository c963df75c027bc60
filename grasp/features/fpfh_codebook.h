#pragma once
// FPFH bag of words (paper 002 §2.2: "a Bag of Words model over the FPFH using a small set of 30
// keywords"): k-means codebooks and word assignment. The public entry points
// (FpfhCodebook::Default, BuildFpfhCodebook) are declared in feature_extractor.h.
//
// FpfhCodebook::Default() is learnt at first use, deterministically: the FPFH (radius 15 mm,
// 12 neighbours, the FeatureOptions defaults) of every point of six analytic shapes sampled at
// 3 mm with 0.3 mm noise (sphere r 40 mm; closed cylinder r 30 x 120 mm; box 60 x 40 x 100 mm;
// cup r 40 x 100 mm with a 4 mm wall; torus 30 / 8 mm; plane 100 mm; codebook_shapes.h), at most
// 4000 of them chosen with seed 2, clustered by k-means (k = 30, k-means++ with seed 1, <= 100
// Lloyd iterations). It costs tens of milliseconds once per process; a trained model replaces it
// with a codebook learnt on real clouds (BuildFpfhCodebook).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace grasp {

/// k-means of the rows of `data` (n x d, n >= k): k-means++ seeding with `seed`, then Lloyd
/// iterations until no assignment changes or `max_iterations`. An emptied cluster is re-seeded
/// with the point farthest from its centre. Returns k x d centres. Deterministic.
Eigen::MatrixXd KMeans(const Eigen::MatrixXd& data, int k, std::uint64_t seed, int max_iterations = 100);

/// Index of the nearest row of `words` (squared Euclidean distance; ties -> lowest index).
int NearestWord(const Eigen::MatrixXd& words, const float* descriptor);

/// A codebook laid out for fast repeated NearestWord queries (row-major floats).
class WordIndex {
 public:
  explicit WordIndex(const Eigen::MatrixXd& words);
  /// Same answer as NearestWord(words, descriptor) up to float rounding of the distances.
  int Nearest(const float* descriptor) const;

 private:
  int num_words_ = 0, dim_ = 0;
  std::vector<float> data_;
};

}  // namespace grasp
