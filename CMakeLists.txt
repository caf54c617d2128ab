cmake_minimum_required(VERSION 3.25)
project(fuzzygeo VERSION 0.1.0 LANGUAGES C CXX)

# Debian 12's GCC 12 supports C++20 fully enough for what we use.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FUZZYGEO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FUZZYGEO_BUILD_SERVICE "Build proto/, server/ and client/ (needs gRPC)" ON)
# libFuzzer harnesses (tests/fuzz) instead of the tests and benchmarks. Needs clang, in a build
# folder of its own: scripts/fuzz.sh configures build-fuzz with clang-14.
option(FUZZYGEO_FUZZ "Build the libFuzzer harnesses with ASan and UBSan (clang only)" OFF)
option(FUZZYGEO_BUILD_BENCH "Build the benchmarks in bench/" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(FUZZYGEO_SANITIZE OR FUZZYGEO_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FUZZYGEO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FUZZYGEO_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14); see scripts/fuzz.sh")
  endif()
  # Coverage instrumentation everywhere; only the harness executables link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link -g)
endif()

# Eigen puts a product's temporaries up to this size on the stack (its default, 128 KiB, for
# the packed blocks of a matrix product, one each side): every thread that ever multiplied
# matrices then keeps up to ~250 KiB of stack resident, and the gRPC server runs calls on ~100
# threads (issue 16's load bench: 16 MB of thread stacks). Above 16 KiB they come from the heap.
# One value for every translation unit (Eigen's templates must agree).
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=16384)

# Every dependency is a Debian 12 package (scripts/install-deps.sh); nothing is downloaded.
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)  # no version file in Debian's package
find_package(absl CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(Spectra CONFIG REQUIRED)
find_package(GTest CONFIG REQUIRED)
find_package(benchmark CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(PNG REQUIRED)  # tests: reading browser screenshots

# CHOLMOD ships neither a CMake config nor a .pc file in Debian 12.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(fuzzygeo_cholmod INTERFACE)
target_include_directories(fuzzygeo_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(fuzzygeo_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

# -Wno-maybe-uninitialized: false positives in OpenMesh's VectorT (GCC 12); clang lacks it.
set(FUZZYGEO_WARNINGS -Wall -Wextra $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
    -Wno-unused-parameter)

# The licensed SHREC'07 data is read from here (never copied into the repository).
set(FUZZYGEO_DEFAULT_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Default data root for tests and benchmarks (FUZZYGEO_DATA overrides at run time)")

enable_testing()
add_subdirectory(core)
if(FUZZYGEO_BUILD_SERVICE)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_package(CLI11 CONFIG REQUIRED)
  foreach(dir proto server client)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()
if(FUZZYGEO_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  add_subdirectory(tests)
  if(FUZZYGEO_BUILD_BENCH)  # tests link no bench code
    add_subdirectory(bench)
  endif()
endif()
