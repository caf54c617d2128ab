#include "core/util/sparse_cholesky.h"

#include <cholmod.h>
#include <dlfcn.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include <Eigen/SparseCholesky>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/util/thread_cpu_time.h"
#include "core/util/workspace_pool.h"

namespace fuzzygeo {
namespace {

// CHOLMOD's large arrays on transparent huge pages: the numeric factorisation at 100k vertices
// takes 385 ms on them against 494 ms on 4 KB pages (in-process, this 2-core machine), fewer
// page faults as it first writes the factor. (They also made the zeroing CHOLMOD does after
// a stop cheaper, 1-45 ms against 130-145 ms; that zeroing is now skipped, NumericStop
// below.) Where the kernel's THP mode is "madvise" (Debian's default) a mapping gets huge
// pages only when asked, so the blocks of at least kHugeAdviceBytes CHOLMOD allocates
// (through SuiteSparse_config's functions) are advised MADV_HUGEPAGE on their 2 MB-aligned
// interior. Where THP is "never" the advice does nothing; nothing computed changes either way.
constexpr uintptr_t kHugePageBytes = uintptr_t{2} << 20;
constexpr size_t kHugeAdviceBytes = size_t{8} << 20;

void AdviseHugePages(void* p, size_t bytes) {
  if (p == nullptr || bytes < kHugeAdviceBytes) return;
  const uintptr_t start = reinterpret_cast<uintptr_t>(p);
  const uintptr_t begin = (start + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  const uintptr_t end = (start + bytes) & ~(kHugePageBytes - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}
void* HugeMalloc(size_t bytes) {
  void* p = std::malloc(bytes);
  AdviseHugePages(p, bytes);
  return p;
}
void* HugeCalloc(size_t count, size_t size) {
  void* p = std::calloc(count, size);
  AdviseHugePages(p, count * size);  // null when count * size overflows
  return p;
}
void* HugeRealloc(void* old, size_t bytes) {
  void* p = std::realloc(old, bytes);
  AdviseHugePages(p, bytes);
  return p;
}

// Before every CHOLMOD factorisation, on its thread. Once per process: CHOLMOD's supernodal
// kernels call BLAS; with OpenBLAS (Debian's libopenblas0-pthread, the thread-safe build) each
// call would otherwise start its own thread team, oversubscribing the cores the server
// already spreads requests over: pin it to one thread per call. And CHOLMOD's allocations as
// above. On every calling thread: CHOLMOD's own OpenMP loops (zeroing a supernodal factor)
// would make libgomp keep a team per calling thread, so every gRPC thread that factored a
// matrix had a team thread too (each new thread touches ~100 KB for its stack and the
// libraries' static TLS, OpenBLAS's 60 KB among them). At max active levels 0 every
// parallel region runs on its calling thread alone; that setting is the calling thread's
// own (an OpenMP 5 ICV per data environment), hence set at every call.
void PrepareCholmod() {
  using SetInt = void (*)(int);
  static const SetInt set_max_active_levels = [] {
    if (auto fn = reinterpret_cast<SetInt>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
      fn(1);
    }
    SuiteSparse_config.malloc_func = HugeMalloc;
    SuiteSparse_config.calloc_func = HugeCalloc;
    SuiteSparse_config.realloc_func = HugeRealloc;
    return reinterpret_cast<SetInt>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
  }();
  if (set_max_active_levels != nullptr) set_max_active_levels(0);
}

// The numeric factorisation's cost per flop, to estimate a factorisation before it starts
// (StopCondition::CheckAhead). Flops are LL' flops, the sum over L's columns of their count
// squared (as CHOLMOD's analysis counts them); the cost is an exponential average over this
// process's factorisations large enough to time well, in the thread's CPU time (a thread
// that waits for a core, e.g. at a low priority, would otherwise make the next estimate
// long), each sample moving it by at most a quarter. Until one is measured it is
// kAssumedSecondsPerFlop, below what this machine measures (about 0.34 ns at 100k vertices),
// so that a first estimate errs short: towards starting work, never refusing it wrongly.
constexpr double kAssumedSecondsPerFlop = 0.2e-9;
constexpr double kTimedFlops = 1e8;  // ~30 ms: smaller factorisations are not timed
std::atomic<double> g_seconds_per_flop{kAssumedSecondsPerFlop};

void RecordFactorisation(double flops, double cpu_seconds) {
  if (flops < kTimedFlops || cpu_seconds <= 0) return;
  const double measured = cpu_seconds / flops;
  const double old = g_seconds_per_flop.load(std::memory_order_relaxed);
  g_seconds_per_flop.store(old == kAssumedSecondsPerFlop ? measured : 0.75 * old + 0.25 * measured,
                           std::memory_order_relaxed);
}


// The numeric factorisation's stop checks. CHOLMOD's supernodal factorisation has no hook of
// its own, but it factors each supernode's diagonal block with LAPACK's dpotrf, and with
// quick_return_if_not_posdef it returns at once when dpotrf reports a failure. So this file
// defines dpotrf_ (the executable's definition comes before liblapack's for libcholmod's
// calls): on a thread inside CholmodCholesky::Init it checks the stop (at the first
// supernode, then after every kSupernodeWorkPerCheck of work) and, when it fires, reports
// "not positive definite" without touching the block; otherwise, and on every other thread,
// it calls liblapack's dpotrf unchanged, so the factor is bit for bit what it was. Init tells
// the stop from a real failure by the status recorded here.
//
// A stopped factorisation is thrown away, so what CHOLMOD does next, zeroing every entry of L
// from the failed supernode to L->xsize (t_cholmod_super_numeric.c; with final_asis nothing
// else reads L before cholmod_factorize returns), is wasted: 58-60 ms at 100k vertices in
// process, 34-114 ms in the server under pressure_bench (two factorisations stopping at once
// beside the cheap lane). When the stop fires, L->xsize is set to the failed supernode's
// offset, so that loop is empty (0.5-1 ms from the check to the return), and Init puts it back
// as soon as cholmod_factorize returns, before anything can free L.
struct NumericStop {
  const StopCondition* stop = nullptr;
  absl::Status status;  // the first check that failed
  double work = 0;      // since the last check
  int checks = 0;
  cholmod_factor* factor = nullptr;  // the factor being computed
  size_t xsize = 0;                  // its L->xsize, while shortened
  bool shortened = false;
};
// A supernode of c columns and r rows costs about c r^2 flops (its columns' counts squared, as
// the factorisation's flop count sums them): a check every 4M of that measure, counted rather
// than timed so that the checks fall at the same supernodes in every run (at 100k vertices:
// 127 checks over the ~0.47 s numeric phase; the longest stretch without one, the analysis
// included, 32 ms).
constexpr double kSupernodeWorkPerCheck = 4e6;
thread_local NumericStop* t_numeric_stop = nullptr;

// Sets this thread's NumericStop for one factorisation and restores the previous one.
class NumericStopScope {
 public:
  explicit NumericStopScope(NumericStop* stop) : previous_(t_numeric_stop) {
    t_numeric_stop = stop;
  }
  ~NumericStopScope() { t_numeric_stop = previous_; }
  NumericStopScope(const NumericStopScope&) = delete;
  NumericStopScope& operator=(const NumericStopScope&) = delete;

 private:
  NumericStop* previous_;
};

using PotrfFn = void (*)(const char*, const int*, double*, const int*, int*);
PotrfFn LapackPotrf() {
  static const PotrfFn fn = [] {
    auto f = reinterpret_cast<PotrfFn>(dlsym(RTLD_NEXT, "dpotrf_"));
    if (f == nullptr) {  // no LAPACK after us: libcholmod could not have been loaded
      std::fprintf(stderr, "fuzzygeo: LAPACK's dpotrf_ not found after our own (dlsym: %s)\n",
                   dlerror());
      std::abort();
    }
    return f;
  }();
  return fn;
}

class EigenLdltCholesky final : public SparseCholesky {
 public:
  explicit EigenLdltCholesky(int rows) : SparseCholesky(rows) {}
  absl::Status Init(const Eigen::SparseMatrix<double>& A, const StopCondition& stop) {
    // compute() is analyzePattern() then factorize(); split for the check between them.
    ldlt_.analyzePattern(A);
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the sparse LDLT factorisation, after its analysis", s);
    }
    ldlt_.factorize(A);
    if (ldlt_.info() != Eigen::Success) {
      return absl::FailedPreconditionError(
          "sparse LDLT factorisation failed: the matrix is not positive definite");
    }
    if ((ldlt_.vectorD().array() <= 0).any()) {
      return absl::FailedPreconditionError(
          "sparse LDLT factorisation found a non-positive pivot: the matrix is not positive "
          "definite");
    }
    return absl::OkStatus();
  }
  void Solve(const Eigen::MatrixXd& B, Eigen::MatrixXd* X) const override {
    *X = ldlt_.solve(B);
  }
  CholeskyBackend backend() const override { return CholeskyBackend::kEigenLdlt; }
  size_t MemoryBytes() const override {
    const auto& L = ldlt_.matrixL().nestedExpression();
    return static_cast<size_t>(L.nonZeros()) * (sizeof(double) + sizeof(int)) +
           static_cast<size_t>(rows()) * 4 * sizeof(int);
  }

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower,
                        Eigen::AMDOrdering<int>>
      ldlt_;
};

// CHOLMOD keeps workspace in its cholmod_common, so a shared common would make solves race.
// The factor is read-only once computed; every Solve takes a common of its own (pooled).
class CholmodCholesky final : public SparseCholesky {
 public:
  CholmodCholesky(int rows, CholeskyBackend backend) : SparseCholesky(rows), backend_(backend) {
    PrepareCholmod();
    cholmod_start(&common_);
  }
  ~CholmodCholesky() override {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }

  // Symbolic analysis (fill-reducing ordering) of the pattern of `lower`, A's lower
  // triangle (compressed); `symbolic` is then copied into each factor that shares it.
  static absl::StatusOr<cholmod_factor*> Analyze(Eigen::SparseMatrix<double>& lower,
                                                 cholmod_common* common) {
    cholmod_sparse a = View(lower);
    cholmod_factor* f = cholmod_analyze(&a, common);
    if (f == nullptr) {
      return absl::InternalError(absl::StrCat("CHOLMOD analysis failed (status ", common->status,
                                              ")"));
    }
    return f;
  }

  static Eigen::SparseMatrix<double> LowerTriangle(const Eigen::SparseMatrix<double>& A) {
    Eigen::SparseMatrix<double> lower = A.triangularView<Eigen::Lower>();
    lower.makeCompressed();
    return lower;
  }

  absl::Status Init(const Eigen::SparseMatrix<double>& A, const cholmod_factor* symbolic,
                    const StopCondition& stop) {
    Configure(backend_, rows(), &common_);
    Eigen::SparseMatrix<double> lower = LowerTriangle(A);
    if (symbolic != nullptr) {
      factor_ = cholmod_copy_factor(const_cast<cholmod_factor*>(symbolic), &common_);
    } else {
      if (absl::Status s = stop.Check(); !s.ok()) {
        return StoppedIn("the sparse Cholesky factorisation, before its analysis", s);
      }
      absl::StatusOr<cholmod_factor*> f = Analyze(lower, &common_);
      if (!f.ok()) return f.status();
      factor_ = *f;
    }
    if (factor_ == nullptr) return absl::InternalError("CHOLMOD could not copy the analysis");
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the sparse Cholesky factorisation, after its analysis", s);
    }
    // Not started when the request would stop before it could end. Inside, only a supernodal
    // factorisation checks (every few million flops, NumericStop); a simplicial one, the
    // choice for small matrices, does not.
    const double flops = Flops(*factor_);
    const auto start = StopCondition::Clock::now();
    const double estimate = flops * g_seconds_per_flop.load(std::memory_order_relaxed);
    if (absl::Status s = stop.CheckAhead(
            start + std::chrono::duration_cast<StopCondition::Clock::duration>(
                        std::chrono::duration<double>(estimate)));
        !s.ok()) {
      return StoppedIn(absl::StrFormat("the sparse Cholesky factorisation, before its numeric "
                                       "phase of about %.0f ms",
                                       1e3 * estimate),
                       s);
    }
    cholmod_sparse a = View(lower);
    NumericStop numeric;
    numeric.stop = &stop;
    numeric.factor = factor_;
    const double cpu_start = ThreadCpuSeconds();
    {
      NumericStopScope scope(stop.active() ? &numeric : nullptr);
      cholmod_factorize(&a, factor_, &common_);
    }
    if (numeric.shortened) factor_->xsize = numeric.xsize;
    const double cpu_seconds = ThreadCpuSeconds() - cpu_start;
    if (!numeric.status.ok()) {
      return StoppedIn(absl::StrCat("the sparse Cholesky factorisation, in its numeric phase "
                                    "(supernode check ",
                                    numeric.checks, ")"),
                       numeric.status);
    }
    RecordFactorisation(flops, cpu_seconds);
    if (common_.status == CHOLMOD_NOT_POSDEF || factor_->minor < factor_->n) {
      return absl::FailedPreconditionError(absl::StrCat(
          "CHOLMOD factorisation failed: the matrix is not positive definite (column ",
          factor_->minor, ")"));
    }
    // A simplicial LDL' factorisation (CHOLMOD's choice for small matrices; final_asis keeps
    // it LDL') succeeds with negative pivots: D, the first entry of each column, must be > 0.
    if (!factor_->is_super && !factor_->is_ll) {
      const int* p = static_cast<const int*>(factor_->p);
      const double* x = static_cast<const double*>(factor_->x);
      for (size_t j = 0; j < factor_->n; ++j) {
        if (!(x[p[j]] > 0)) {
          return absl::FailedPreconditionError(absl::StrCat(
              "CHOLMOD factorisation failed: the matrix is not positive definite (column ", j,
              ", pivot ", x[p[j]], ")"));
        }
      }
    }
    if (common_.status < CHOLMOD_OK) {
      return absl::InternalError(absl::StrCat("CHOLMOD factorisation failed (status ",
                                              common_.status, ")"));
    }
    // From the factor itself: common_.lnz is only set by cholmod_analyze, and is EMPTY (-1)
    // for a factor copied from a shared analysis (FactorSamePattern), whose size it then
    // misreported (the conversion of -1.0 to size_t is undefined; found by the fuzzers).
    const size_t values = factor_->is_super ? factor_->xsize : factor_->nzmax;
    const size_t indices = factor_->is_super ? factor_->ssize : factor_->nzmax;
    factor_bytes_ = values * sizeof(double) + indices * sizeof(int) +
                    static_cast<size_t>(rows()) * 6 * sizeof(int);
    return absl::OkStatus();
  }

  // LL' flops of the numeric factorisation of an analysed factor: sum_j |L_{*j}|^2.
  static double Flops(const cholmod_factor& f) {
    if (f.ColCount == nullptr) return 0;
    const int* count = static_cast<const int*>(f.ColCount);
    double flops = 0;
    for (size_t j = 0; j < f.n; ++j) flops += static_cast<double>(count[j]) * count[j];
    return flops;
  }

  static void Configure(CholeskyBackend backend, int rows, cholmod_common* common) {
    common->final_asis = 1;
    common->supernodal = backend == CholeskyBackend::kCholmodSupernodal ? CHOLMOD_SUPERNODAL
                         : backend == CholeskyBackend::kCholmodSimplicial ||
                                 rows <= kCholmodSimplicialMaxRows
                             ? CHOLMOD_SIMPLICIAL
                             : CHOLMOD_AUTO;
    common->quick_return_if_not_posdef = 1;  // also how a stop leaves the numeric phase
    common->print = 0;  // errors come back as statuses; CHOLMOD would print them to stdout
  }

  // A non-owning CHOLMOD view of the lower triangle of a compressed column matrix.
  static cholmod_sparse View(Eigen::SparseMatrix<double>& lower) {
    cholmod_sparse a{};
    a.nrow = lower.rows();
    a.ncol = lower.cols();
    a.nzmax = lower.nonZeros();
    a.p = lower.outerIndexPtr();
    a.i = lower.innerIndexPtr();
    a.x = lower.valuePtr();
    a.stype = -1;
    a.itype = CHOLMOD_INT;
    a.xtype = CHOLMOD_REAL;
    a.dtype = CHOLMOD_DOUBLE;
    a.sorted = 1;
    a.packed = 1;
    return a;
  }

  void Solve(const Eigen::MatrixXd& B, Eigen::MatrixXd* X) const override {
    // CHOLMOD commons and solve workspaces reused across calls and factors (cholmod_solve2
    // reallocates them only when the shape changes), pooled, not per thread
    // (core/util/workspace_pool.h).
    struct Workspace {
      cholmod_common common;
      cholmod_dense* x = nullptr;
      cholmod_dense* y = nullptr;
      cholmod_dense* e = nullptr;
      Workspace() { cholmod_start(&common); }
      ~Workspace() {
        cholmod_free_dense(&x, &common);
        cholmod_free_dense(&y, &common);
        cholmod_free_dense(&e, &common);
        cholmod_finish(&common);
      }
    };
    static auto* const pool = new WorkspacePool<Workspace>();  // never destroyed
    WorkspacePool<Workspace>::Lease lease = pool->Acquire();
    if (sizeof(double) * 3 * static_cast<size_t>(B.size()) > kMaxKeptWorkspaceBytes) {
      lease.Discard();
    }
    Workspace& ws = *lease;
    cholmod_dense b{};
    b.nrow = B.rows();
    b.ncol = B.cols();
    b.nzmax = B.size();
    b.d = B.rows();
    b.x = const_cast<double*>(B.data());
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    X->resize(B.rows(), B.cols());
    if (!cholmod_solve2(CHOLMOD_A, factor_, &b, nullptr, &ws.x, nullptr, &ws.y, &ws.e,
                        &ws.common) ||
        ws.x == nullptr) {
      X->setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    const double* src = static_cast<const double*>(ws.x->x);
    for (int j = 0; j < B.cols(); ++j) {
      std::copy(src + j * ws.x->d, src + j * ws.x->d + B.rows(), X->col(j).data());
    }
  }
  CholeskyBackend backend() const override { return backend_; }
  bool supernodal() const override { return factor_ != nullptr && factor_->is_super; }
  size_t MemoryBytes() const override { return factor_bytes_; }
  absl::Span<const int> FillReducingOrdering() const override {
    if (factor_ == nullptr || factor_->Perm == nullptr) return {};
    return absl::Span<const int>(static_cast<const int*>(factor_->Perm), factor_->n);
  }

 private:
  CholeskyBackend backend_;
  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
  size_t factor_bytes_ = 0;
};

}  // namespace
}  // namespace fuzzygeo

// LAPACK's Cholesky factorisation of a dense block, as CHOLMOD declares it (32-bit integers).
// Nothing may unwind through CHOLMOD's C frames: a check that throws counts as a failure.
extern "C" void dpotrf_(const char* uplo, const int* n, double* a, const int* lda,
                        int* info) noexcept {
  using fuzzygeo::t_numeric_stop;
  if (fuzzygeo::NumericStop* f = t_numeric_stop; f != nullptr && f->status.ok()) {
    f->work += static_cast<double>(*n) * (*lda) * (*lda);
    if (f->checks == 0 || f->work >= fuzzygeo::kSupernodeWorkPerCheck) {
      ++f->checks;
      f->work = 0;
      absl::Status s;
      try {
        s = f->stop->Check();
      } catch (...) {
        s = absl::InternalError("a stop check threw inside the numeric factorisation");
      }
      if (!s.ok()) {
        f->status = std::move(s);
        if (cholmod_factor* L = f->factor; L != nullptr && L->x != nullptr) {
          const double* x = static_cast<const double*>(L->x);
          if (a >= x && a < x + L->xsize) {
            f->xsize = L->xsize;
            L->xsize = static_cast<size_t>(a - x);
            f->shortened = true;
          }
        }
        *info = 1;
        return;
      }
    }
  }
  fuzzygeo::LapackPotrf()(uplo, n, a, lda, info);
}

namespace fuzzygeo {

absl::StatusOr<CholeskyBackend> ParseCholeskyBackend(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  for (CholeskyBackend b : {CholeskyBackend::kCholmod, CholeskyBackend::kCholmodSimplicial,
                            CholeskyBackend::kCholmodSupernodal, CholeskyBackend::kEigenLdlt}) {
    if (n == CholeskyBackendName(b)) return b;
  }
  if (n == "eigen") return CholeskyBackend::kEigenLdlt;
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown linear solver '", name,
      "': expected cholmod, cholmod-simplicial, cholmod-supernodal or ldlt"));
}

absl::string_view CholeskyBackendName(CholeskyBackend backend) {
  switch (backend) {
    case CholeskyBackend::kCholmod:
      return "cholmod";
    case CholeskyBackend::kCholmodSimplicial:
      return "cholmod-simplicial";
    case CholeskyBackend::kCholmodSupernodal:
      return "cholmod-supernodal";
    case CholeskyBackend::kEigenLdlt:
      break;
  }
  return "ldlt";
}

namespace {
bool IsCholmod(CholeskyBackend backend) { return backend != CholeskyBackend::kEigenLdlt; }
}  // namespace

absl::StatusOr<std::unique_ptr<const SparseCholesky>> SparseCholesky::Factor(
    const Eigen::SparseMatrix<double>& A, CholeskyBackend backend, const StopCondition& stop) {
  if (A.rows() != A.cols() || A.rows() == 0) {
    return absl::InvalidArgumentError("Cholesky factorisation needs a non-empty square matrix");
  }
  if (IsCholmod(backend)) {
    auto chol = std::make_unique<CholmodCholesky>(static_cast<int>(A.rows()), backend);
    if (absl::Status s = chol->Init(A, nullptr, stop); !s.ok()) return s;
    return std::unique_ptr<const SparseCholesky>(std::move(chol));
  }
  auto ldlt = std::make_unique<EigenLdltCholesky>(static_cast<int>(A.rows()));
  if (absl::Status s = ldlt->Init(A, stop); !s.ok()) return s;
  return std::unique_ptr<const SparseCholesky>(std::move(ldlt));
}

absl::StatusOr<std::pair<std::unique_ptr<const SparseCholesky>, std::unique_ptr<const SparseCholesky>>>
SparseCholesky::FactorSamePattern(const Eigen::SparseMatrix<double>& A,
                                  const Eigen::SparseMatrix<double>& B, CholeskyBackend backend,
                                  const StopCondition& stop) {
  if (A.rows() != B.rows() || A.cols() != B.cols()) {
    return absl::InvalidArgumentError("FactorSamePattern needs two matrices of the same shape");
  }
  if (!IsCholmod(backend)) {
    auto a = Factor(A, backend, stop);
    if (!a.ok()) return a.status();
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn("the sparse Cholesky factorisation, between its two systems", s);
    }
    auto b = Factor(B, backend, stop);
    if (!b.ok()) return b.status();
    return std::make_pair(*std::move(a), *std::move(b));
  }
  if (A.rows() != A.cols() || A.rows() == 0) {
    return absl::InvalidArgumentError("Cholesky factorisation needs a non-empty square matrix");
  }
  // Analyse the union of both patterns, so the shared ordering is valid for each.
  Eigen::SparseMatrix<double> pattern =
      CholmodCholesky::LowerTriangle(A.cwiseAbs() + B.cwiseAbs());
  PrepareCholmod();
  cholmod_common common;
  cholmod_start(&common);
  CholmodCholesky::Configure(backend, static_cast<int>(A.rows()), &common);
  absl::StatusOr<cholmod_factor*> symbolic = CholmodCholesky::Analyze(pattern, &common);
  if (!symbolic.ok()) {
    cholmod_finish(&common);
    return symbolic.status();
  }
  const int n = static_cast<int>(A.rows());
  auto a = std::make_unique<CholmodCholesky>(n, backend);
  auto b = std::make_unique<CholmodCholesky>(n, backend);
  absl::Status sa = a->Init(A, *symbolic, stop);
  if (sa.ok()) {
    if (absl::Status s = stop.Check(); !s.ok()) {
      sa = StoppedIn("the sparse Cholesky factorisation, between its two systems", s);
    }
  }
  absl::Status sb = sa.ok() ? b->Init(B, *symbolic, stop) : absl::OkStatus();
  cholmod_free_factor(&*symbolic, &common);
  cholmod_finish(&common);
  if (!sa.ok()) return sa;
  if (!sb.ok()) return sb;
  return std::make_pair(std::unique_ptr<const SparseCholesky>(std::move(a)),
                        std::unique_ptr<const SparseCholesky>(std::move(b)));
}

}  // namespace fuzzygeo
