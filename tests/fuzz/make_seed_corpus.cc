// Writes the binary part of the seed corpus (tests/fuzz/corpus/): binary PLY and STL meshes,
// the request harness's serialized requests and the upload harness's inputs. The text mesh
// seeds are hand-written files next to them. The output is committed; rerun after changing
// the requests below:
//   build/tests/fuzz/make_seed_corpus tests/fuzz/corpus
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "fuzzygeo/v1/service.pb.h"
#include "tests/fuzz/fuzz_targets.h"

namespace fuzzygeo::fuzz {
namespace {

namespace v1 = ::fuzzygeo::v1;

// The tetrahedron of the text seeds.
const float kCorners[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const int kFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};

template <typename T>
void Append(std::string* out, T value, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big_endian) std::reverse(b, b + sizeof(T));
  out->append(b, sizeof(T));
}

std::string BinaryPly(bool big_endian) {
  std::string out = std::string("ply\nformat ") +
                    (big_endian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& c : kCorners) {
    for (float x : c) Append(&out, x, big_endian);
  }
  for (const auto& f : kFaces) {
    Append<uint8_t>(&out, 3, big_endian);
    for (int v : f) Append<int32_t>(&out, v, big_endian);
  }
  return out;
}

std::string BinaryStl() {
  std::string out(80, ' ');
  out.replace(0, 11, "tetrahedron");
  Append<uint32_t>(&out, 4, false);
  for (const auto& f : kFaces) {
    for (int k = 0; k < 3; ++k) Append<float>(&out, 0.0f, false);  // normal
    for (int v : f) {
      for (float x : kCorners[v]) Append(&out, x, false);
    }
    Append<uint16_t>(&out, 0, false);  // attribute byte count
  }
  return out;
}

void Write(const std::string& dir, const std::string& name, const std::string& bytes) {
  const std::string path = dir + "/" + name;
  if (absl::Status s = WriteFileAtomically(path, bytes); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    std::exit(1);
  }
  std::printf("%s (%zu bytes)\n", path.c_str(), bytes.size());
}

std::string Record(RequestKind kind, const google::protobuf::Message& m) {
  return RequestRecord(kind, m.SerializeAsString());
}

// The star ("b") has its 8 tips among its first 12 vertices (icosahedron directions).
void PointSet(v1::PointSet* p, const std::string& mesh, std::vector<int> points) {
  p->Clear();
  p->set_mesh_id(mesh);
  for (int v : points) p->add_vertex_ids(v);
}

void WriteRequests(const std::string& dir) {
  v1::GetMeshRequest get;
  get.set_mesh_id("a");
  Write(dir, "get_mesh", Record(RequestKind::kGetMesh, get));
  Write(dir, "list_and_stats", Record(RequestKind::kListMeshes, v1::ListMeshesRequest()) +
                                   Record(RequestKind::kGetServerStats, v1::GetServerStatsRequest()));
  v1::DeleteMeshRequest del;
  del.set_mesh_id("b");
  get.set_mesh_id("b");
  Write(dir, "delete_then_get",
        Record(RequestKind::kDeleteMesh, del) + Record(RequestKind::kGetMesh, get));

  v1::DetectFeaturesRequest features;
  features.set_mesh_id("b");
  features.set_count(8);
  features.set_min_separation(0.05);
  features.set_include_hks_field(true);
  Write(dir, "detect_features", Record(RequestKind::kDetectFeatures, features));

  v1::GetDistanceFieldsRequest distances;
  distances.set_mesh_id("a");
  distances.add_source_vertex_ids(0);
  distances.add_source_vertex_ids(17);
  distances.mutable_distance()->set_method(v1::DISTANCE_METHOD_DIJKSTRA);
  Write(dir, "distances_dijkstra", Record(RequestKind::kGetDistanceFields, distances));
  distances.set_mesh_id("c");
  distances.mutable_distance()->set_method(v1::DISTANCE_METHOD_HEAT);
  distances.mutable_distance()->set_heat_time_factor(2.5);
  Write(dir, "distances_heat_two_components", Record(RequestKind::kGetDistanceFields, distances));

  v1::GetFuzzyGeodesicRequest fuzzy;
  fuzzy.set_mesh_id("a");
  fuzzy.add_vertex_ids(0);
  fuzzy.add_vertex_ids(11);
  fuzzy.mutable_sigma()->set_fraction_of_diameter(0.1);
  Write(dir, "fuzzy_pair", Record(RequestKind::kGetFuzzyGeodesic, fuzzy));
  fuzzy.add_vertex_ids(5);
  fuzzy.set_sum_all_pairs(true);
  fuzzy.mutable_sigma()->set_absolute(0.2);
  Write(dir, "fuzzy_sum", Record(RequestKind::kGetFuzzyGeodesic, fuzzy));

  v1::GetIntersectionConfigurationRequest ic;
  ic.set_mesh_id("b");
  for (int v : {0, 1, 2, 3, 4}) ic.add_vertex_ids(v);
  ic.mutable_ic()->set_p_norm(4);
  ic.mutable_ic()->set_normalization(v1::IC_NORMALIZATION_COSINE);
  ic.mutable_ic()->mutable_sigma()->set_fraction_of_diameter(0.05);
  Write(dir, "intersection_configuration", Record(RequestKind::kGetIntersectionConfiguration, ic));

  v1::RankPermutationsRequest rank;
  PointSet(rank.mutable_source(), "b", {0, 1, 2, 3, 4, 5});
  PointSet(rank.mutable_target(), "b", {0, 1, 2, 3, 4, 5});
  rank.set_top_k(4);
  rank.set_search(v1::SEARCH_METHOD_EXACT);
  // Within the harness's --max-eigenpairs (24): the handler checks the HKS term's eigenpairs
  // (default 100) even when the term is off, and would refuse every ranking (reported).
  rank.mutable_scoring()->mutable_hks()->set_num_eigenpairs(20);
  v1::PointMap* identity = rank.add_rank_of();
  for (int i = 0; i < 6; ++i) identity->add_target_positions(i);
  Write(dir, "rank_exact_icd", Record(RequestKind::kRankPermutations, rank));
  rank.set_search(v1::SEARCH_METHOD_EXHAUSTIVE);
  rank.mutable_scoring()->set_scorer(v1::SCORER_GDD);
  rank.mutable_scoring()->set_gdd_normalize(true);
  PointSet(rank.mutable_target(), "a", {0, 1, 2, 3, 4, 5});
  Write(dir, "rank_exhaustive_gdd", Record(RequestKind::kRankPermutations, rank));

  v1::BeamSearchRequest beam;
  PointSet(beam.mutable_source(), "b", {0, 1, 2, 3, 4});
  PointSet(beam.mutable_target(), "b", {0, 1, 2, 3, 4, 5, 6, 7});
  beam.set_top_k(3);
  beam.set_prune_from_level(3);
  beam.set_beam_width(50);
  beam.mutable_scoring()->mutable_distance()->set_method(v1::DISTANCE_METHOD_DIJKSTRA);
  beam.mutable_scoring()->mutable_hks()->set_num_eigenpairs(20);  // as for rank, above
  Write(dir, "beam_search", Record(RequestKind::kBeamSearch, beam));

  // An upload followed by a question about what it stored.
  v1::UploadHeader header;
  header.set_format(v1::MESH_FORMAT_OFF);
  header.set_name("tetrahedron");
  const std::string h = header.SerializeAsString();
  const std::string tetra = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  Write(dir, "upload_then_list",
        RequestRecord(RequestKind::kUploadMesh, std::string(1, static_cast<char>(h.size())) + h +
                                                    tetra) +
            Record(RequestKind::kListMeshes, v1::ListMeshesRequest()));
}

void WriteUploads(const std::string& corpus) {
  const std::string dir = corpus + "/upload";
  const struct {
    const char* folder;
    char selector;  // FuzzUpload: off, obj, ply, stl
  } kFolders[] = {{"mesh_off", 0}, {"mesh_obj", 1}, {"mesh_ply", 2}, {"mesh_stl", 3}};
  for (const auto& f : kFolders) {
    for (const char* name : {"tetrahedron.off", "tetrahedron.obj", "tetrahedron_ascii.ply",
                             "tetrahedron_ascii.stl", "cube_quads_comments.off",
                             "nonmanifold_edge.off", "quad_colors_extra_element.ply",
                             "tetrahedron_binary_le.ply", "tetrahedron_binary.stl"}) {
      absl::StatusOr<std::string> bytes = ReadFileBytes(corpus + "/" + f.folder + "/" + name);
      if (bytes.ok()) Write(dir, name, std::string(1, f.selector) + *bytes);
    }
  }
}

}  // namespace
}  // namespace fuzzygeo::fuzz

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seed_corpus tests/fuzz/corpus\n");
    return 2;
  }
  using namespace fuzzygeo::fuzz;
  const std::string corpus = argv[1];
  Write(corpus + "/mesh_ply", "tetrahedron_binary_le.ply", BinaryPly(false));
  Write(corpus + "/mesh_ply", "tetrahedron_binary_be.ply", BinaryPly(true));
  Write(corpus + "/mesh_stl", "tetrahedron_binary.stl", BinaryStl());
  WriteRequests(corpus + "/request");
  WriteUploads(corpus);
  return 0;
}
