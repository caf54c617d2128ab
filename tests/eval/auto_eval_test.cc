// The automatic mode of the evaluation (core/eval/manifest_eval.h, `eval --auto`) in process, on
// generated shapes (tests/eval/generated_benchmark.h): a star against a rigidly moved,
// re-indexed copy, whose correspondence is known exactly, and an ellipsoid with too few
// features. The MatchShapes pipeline must score 0 on the first pair; the failed pairs count
// with error 1 and are listed; a wrong correspondence scores as wrong.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <stdlib.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "core/eval/in_process_backend.h"
#include "core/eval/manifest_eval.h"
#include "core/util/file_util.h"
#include "tests/eval/generated_benchmark.h"

namespace fuzzygeo {
namespace {

using ::testing::DoubleEq;
using ::testing::Each;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;
using ::testing::StartsWith;

std::string TempDir(const std::string& prefix) {
  std::string tmpl = ::testing::TempDir() + "/" + prefix + "XXXXXX";
  return ::mkdtemp(tmpl.data()) == nullptr ? std::string() : tmpl;
}

// Forwards to another backend; `match` may replace MatchShapes' answer.
class Decorated final : public EvalBackend {
 public:
  using Match = std::function<absl::StatusOr<PairCorrespondence>(
      const EvalMesh&, const EvalMesh&, absl::StatusOr<PairCorrespondence>)>;
  Decorated(EvalBackend* inner, Match match) : inner_(inner), match_(std::move(match)) {}
  absl::StatusOr<std::string> AddMesh(const std::string& path) override {
    return inner_->AddMesh(path);
  }
  absl::StatusOr<std::vector<CorrectMapRank>> RankCorrectMaps(
      absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> ap,
      const EvalMesh& b, absl::Span<const VertexId> bp,
      const std::vector<std::vector<int>>& correct) override {
    return inner_->RankCorrectMaps(scorer, a, ap, b, bp, correct);
  }
  absl::StatusOr<std::optional<ScoredMap>> BestBeamMap(absl::string_view scorer,
                                                       const EvalMesh& a,
                                                       absl::Span<const VertexId> ap,
                                                       const EvalMesh& b,
                                                       absl::Span<const VertexId> bp,
                                                       const EvalBeamSettings& beam) override {
    return inner_->BestBeamMap(scorer, a, ap, b, bp, beam);
  }
  absl::StatusOr<PairCorrespondence> MatchShapes(const EvalMesh& a, const EvalMesh& b) override {
    return match_(a, b, inner_->MatchShapes(a, b));
  }
  absl::StatusOr<Eigen::MatrixXd> LandmarkDistanceFields(const EvalMesh& mesh) override {
    return inner_->LandmarkDistanceFields(mesh);
  }
  absl::StatusOr<double> SurfaceArea(const EvalMesh& mesh) override {
    return inner_->SurfaceArea(mesh);
  }

 private:
  EvalBackend* inner_;
  Match match_;
};

class AutoEvalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    absl::StatusOr<testing::GeneratedBenchmark> g =
        testing::WriteGeneratedBenchmark(TempDir("auto_eval"));
    ASSERT_TRUE(g.ok()) << g.status();
    bench_ = new testing::GeneratedBenchmark(*std::move(g));
    absl::StatusOr<Manifest> m = LoadManifest(bench_->manifest);
    ASSERT_TRUE(m.ok()) << m.status();
    manifest_ = new Manifest(*std::move(m));
    data_ = new InMemoryDerivedData();
    backend_ = new InProcessEvalBackend(data_, {});
    // Exact graph distances for the ground truth: on the star's stretched arms the heat
    // method at t = h^2 is flat in places (dense_map_test.cc), which would hide a wrong map.
    DistanceOptions dijkstra;
    dijkstra.method = DistanceMethod::kDijkstra;
    backend_->SetTruthDistance(dijkstra);
    // The HKS scale at which the star's features are exactly its tips, so that every sparse
    // figure is known: at the default, finer scale the bare body between the arms adds two
    // maxima, which are no landmark (MatchShapesServerTest runs the defaults).
    SparseShapeOptions tips;
    tips.features.hks_time_factor = 1.0;
    backend_->SetMatchOptions(tips, SparseMatchOptions());
  }
  static void TearDownTestSuite() {
    delete backend_;
    delete data_;
    delete manifest_;
    delete bench_;
  }
  static absl::StatusOr<ManifestResult> Run(EvalBackend& backend, int* progress_calls = nullptr) {
    EvalOptions o;
    o.automatic = true;
    o.jobs = 2;
    if (progress_calls != nullptr) {
      o.progress = [progress_calls](const std::string&, int, int) { ++*progress_calls; };
    }
    return EvaluateManifest(*manifest_, bench_->root + "/shrec07", backend, o);
  }

  static testing::GeneratedBenchmark* bench_;
  static Manifest* manifest_;
  static InMemoryDerivedData* data_;
  static InProcessEvalBackend* backend_;
};

testing::GeneratedBenchmark* AutoEvalTest::bench_ = nullptr;
Manifest* AutoEvalTest::manifest_ = nullptr;
InMemoryDerivedData* AutoEvalTest::data_ = nullptr;
InProcessEvalBackend* AutoEvalTest::backend_ = nullptr;

TEST_F(AutoEvalTest, TheKnownCorrespondenceScoresZeroAndFailedPairsOneAndAreListed) {
  int progress_calls = 0;
  absl::StatusOr<ManifestResult> r = Run(*backend_, &progress_calls);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->permutation.empty());
  ASSERT_TRUE(r->automatic.has_value());
  const AutoManifestResult& a = *r->automatic;
  ASSERT_THAT(a.pairs, SizeIs(3));
  // 1 -> 2: the six tips matched to their images, error 0 on every figure.
  const AutoPairResult& good = a.pairs[0];
  EXPECT_EQ(good.a, 1);
  EXPECT_EQ(good.b, 2);
  EXPECT_EQ(good.failure, "");
  EXPECT_EQ(good.sparse_matches, 6);
  EXPECT_THAT(good.score.dense_plain, ElementsAre(0, 0, 0, 0, 0, 0));
  EXPECT_THAT(good.score.dense_symmetric, Each(DoubleEq(0)));
  EXPECT_EQ(good.score.dense_group_element, 0) << "the identity, not the swap";
  EXPECT_THAT(good.score.landmarks_plain, ElementsAre(0, 0, 0, 0, 0, 0));
  EXPECT_FALSE(good.score.landmarks_flipped);
  EXPECT_THAT(good.score.sparse_plain, ElementsAre(0, 0, 0, 0, 0, 0));
  // 1 -> 3 and 2 -> 3: the ellipsoid has too few features; error 1, listed with the reason.
  for (int i : {1, 2}) {
    EXPECT_EQ(a.pairs[i].b, 3);
    EXPECT_THAT(a.pairs[i].failure, StartsWith("FAILED_PRECONDITION: "));
    EXPECT_THAT(a.pairs[i].failure, HasSubstr("feature"));
    EXPECT_THAT(a.pairs[i].score.dense_plain, ElementsAre(1, 1, 1, 1, 1, 1));
    EXPECT_THAT(a.pairs[i].score.landmarks_symmetric, ElementsAre(1, 1, 1, 1, 1, 1));
    EXPECT_THAT(a.pairs[i].score.sparse_symmetric, ElementsAre(1, 1, 1, 1, 1, 1));
  }
  const DenseManifestSummary& s = a.summary;
  EXPECT_EQ(s.pairs, 3);
  ASSERT_THAT(s.failed_pairs, SizeIs(2));
  EXPECT_THAT(s.failed_pairs[0], StartsWith("1-3: FAILED_PRECONDITION: "));
  EXPECT_THAT(s.failed_pairs[1], StartsWith("2-3: FAILED_PRECONDITION: "));
  EXPECT_GT(s.seconds_per_pair, 0);
  EXPECT_EQ(progress_calls, 3 + 3 + 3) << "meshes, landmark distances, pairs";

  // The JSON, one object per manifest with exactly its keys.
  const nlohmann::ordered_json j =
      nlohmann::ordered_json::parse(ManifestResultsJson({*r}, "settings", 1.0))["manifests"];
  ASSERT_EQ(j.size(), 1u);
  std::vector<std::string> keys;
  for (const auto& [k, v] : j[0].items()) keys.push_back(k);
  EXPECT_THAT(keys, ElementsAre("name", "mode", "pairs", "failed_pairs", "thresholds", "dense",
                                "dense_landmarks", "sparse", "seconds_per_pair"));
  EXPECT_EQ(j[0]["name"], "stars");
  EXPECT_EQ(j[0]["mode"], "automatic");
  EXPECT_EQ(j[0]["pairs"], 3);
  EXPECT_EQ(j[0]["thresholds"], nlohmann::ordered_json::parse("[0.05, 0.10, 0.25]"));
  for (const char* figure : {"dense", "dense_landmarks", "sparse"}) {
    for (const char* kind : {"within_plain", "within_symmetric"}) {
      ASSERT_EQ(j[0][figure][kind].size(), 3u);
      for (double f : j[0][figure][kind]) EXPECT_DOUBLE_EQ(f, 1.0 / 3) << figure << " " << kind;
    }
  }

  // The table lists the failed pairs; the report writes the curves.
  const std::string table = ManifestResultsTable({*r}, "settings", 1.0);
  EXPECT_THAT(table, HasSubstr("0.333 / 0.333 / 0.333"));
  EXPECT_THAT(table, HasSubstr("failed: stars 1-3: FAILED_PRECONDITION"));
  const std::string dir = TempDir("auto_report");
  ASSERT_TRUE(WriteManifestReport(dir, {*r}, 1.0, "settings").ok());
  EXPECT_THAT(*ReadFileBytes(dir + "/auto-error-curves.svg"), HasSubstr("<svg"));
  EXPECT_THAT(*ReadFileBytes(dir + "/stars-auto-curves.svg"), HasSubstr("<svg"));
  const std::string summary = *ReadFileBytes(dir + "/summary.md");
  EXPECT_THAT(summary, HasSubstr("| stars | 3 | 2 | 0.333"));
  EXPECT_THAT(summary, HasSubstr("- stars 1-3: FAILED_PRECONDITION"));
  EXPECT_THAT(summary, ::testing::Not(HasSubstr("Permutation manifests")));
  const nlohmann::json per_pair = nlohmann::json::parse(*ReadFileBytes(dir + "/stars-auto.json"));
  EXPECT_EQ(per_pair["summary"]["failed_pairs"].size(), 2u);
  EXPECT_EQ(per_pair["pairs"][0]["points_mean_plain"], 0.0);
  EXPECT_THAT(per_pair["pairs"][1]["failed"].get<std::string>(),
              StartsWith("FAILED_PRECONDITION"));
}

TEST_F(AutoEvalTest, AWrongCorrespondenceScoresAsWrong) {
  // Every tip of A sent to the next arm's tip on B: the errors are distances between tips.
  const std::vector<VertexId>& tips = bench_->star.tips;
  const std::vector<VertexId>& perm = bench_->perm;
  Decorated rotated(backend_, [&](const EvalMesh& a, const EvalMesh&,
                                  absl::StatusOr<PairCorrespondence> c) {
    if (!c.ok() || a.id != 1) return c;
    for (size_t i = 0; i < tips.size(); ++i) {
      c->dense[tips[i]] = perm[tips[(i + 1) % tips.size()]];
    }
    for (VertexId& t : c->sparse_target) {
      for (size_t i = 0; i < tips.size(); ++i) {
        if (t == perm[tips[i]]) {
          t = perm[tips[(i + 1) % tips.size()]];
          break;
        }
      }
    }
    return c;
  });
  absl::StatusOr<ManifestResult> r = Run(rotated);
  ASSERT_TRUE(r.ok()) << r.status();
  const AutoPairResult& p = r->automatic->pairs[0];
  EXPECT_EQ(p.failure, "");
  for (double e : p.score.dense_plain) EXPECT_GT(e, 0.10);
  for (double e : p.score.landmarks_plain) EXPECT_GT(e, 0.10);
  for (double e : p.score.sparse_plain) EXPECT_GT(e, 0.10);
  // With the symmetry (the swap of tips 0 and 1) tip 0's image is right, the rest still wrong.
  EXPECT_EQ(p.score.dense_group_element, 1);
  EXPECT_TRUE(p.score.landmarks_flipped);
  EXPECT_EQ(p.score.dense_symmetric[0], 0.0);
  EXPECT_EQ(p.score.landmarks_symmetric[0], 0.0);
  for (const std::vector<double>* e :
       {&p.score.dense_symmetric, &p.score.landmarks_symmetric, &p.score.sparse_symmetric}) {
    EXPECT_EQ(std::count(e->begin(), e->end(), 0.0), 1);
    EXPECT_EQ(std::count_if(e->begin(), e->end(), [](double x) { return x > 0.10; }), 5);
  }
}

TEST_F(AutoEvalTest, ATransportErrorStopsTheEvaluationInsteadOfFailingAPair) {
  Decorated down(backend_, [](const EvalMesh&, const EvalMesh&,
                              absl::StatusOr<PairCorrespondence>) {
    return absl::StatusOr<PairCorrespondence>(absl::UnavailableError("connection refused"));
  });
  absl::StatusOr<ManifestResult> r = Run(down);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("connection refused"));
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("stars pair 1-"));
  EXPECT_TRUE(IsPairFailure(absl::FailedPreconditionError("")));
  EXPECT_FALSE(IsPairFailure(absl::UnavailableError("")));
}

}  // namespace
}  // namespace fuzzygeo
