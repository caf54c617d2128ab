// Helpers shared by the feature tests: meshes and spectra that are expected to build.
#ifndef FUZZYGEO_TESTS_SPECTRAL_SPECTRUM_TEST_UTIL_H_
#define FUZZYGEO_TESTS_SPECTRAL_SPECTRUM_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <memory>
#include <utility>

#include "core/spectral/laplace_beltrami.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo::testing {

// PrepareMesh, failing the test (and returning nullptr) on error.
inline std::shared_ptr<const MeshData> Prepare(Mesh m) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(m));
  EXPECT_TRUE(d.ok()) << d.status();
  return d.ok() ? *d : nullptr;
}

// LaplaceBeltramiSpectrum::Compute, failing the test (and returning nullptr) on error.
inline std::shared_ptr<const LaplaceBeltramiSpectrum> Spectrum(
    std::shared_ptr<const MeshData> data, const SpectrumOptions& options = {}) {
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
      LaplaceBeltramiSpectrum::Compute(std::move(data), options);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *s : nullptr;
}

// The k-eigenpair spectrum of a generated mesh (30: more than the default, so that small
// test times are well resolved too).
inline std::shared_ptr<const LaplaceBeltramiSpectrum> Spectrum(Mesh m, int k = 30) {
  SpectrumOptions o;
  o.num_eigenpairs = k;
  return Spectrum(Prepare(std::move(m)), o);
}

}  // namespace fuzzygeo::testing

#endif  // FUZZYGEO_TESTS_SPECTRAL_SPECTRUM_TEST_UTIL_H_
