// Linear solvers for the fluid equations: Eigen's CG / BiCGSTAB with Jacobi, incomplete
// factorisation or multigrid preconditioning. Choices (singular systems, ILU for CG, full-matrix CG)
// are documented in linear_solver.hpp.
#include "solver/fluid/linear_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <cholmod.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <variant>

#include "solver/fluid/bicgstab.hpp"
#include "solver/fluid/residual.hpp"
#include "solver/fluid/stencil_matrix.hpp"

namespace sluice::fluid {

namespace {

// Lower|Upper: CG multiplies by the full row-major matrix, the product Eigen runs in parallel.
constexpr int kFull = Eigen::Lower | Eigen::Upper;
using CgJacobi = Eigen::ConjugateGradient<SparseMatrix, kFull, Eigen::DiagonalPreconditioner<double>>;
using CgIc = Eigen::ConjugateGradient<SparseMatrix, kFull,
                                      Eigen::IncompleteCholesky<double, Eigen::Lower, Eigen::AMDOrdering<int>>>;
using CgMg = Eigen::ConjugateGradient<SparseMatrix, kFull, MultigridPreconditioner>;
using BiJacobi = Eigen::BiCGSTAB<SparseMatrix, Eigen::DiagonalPreconditioner<double>>;
using BiIlut = Eigen::BiCGSTAB<SparseMatrix, Eigen::IncompleteLUT<double, int>>;
using BiMg = Eigen::BiCGSTAB<SparseMatrix, MultigridPreconditioner>;

template <class S>
using Owned = std::unique_ptr<S>;
using AnySolver = std::variant<std::monostate, Owned<CgJacobi>, Owned<CgIc>, Owned<CgMg>, Owned<BiJacobi>,
                               Owned<BiIlut>, Owned<BiMg>>;

/// Sparse direct LDL^T (CHOLMOD, simplicial: its solve runs columns of equal pattern together),
/// the pattern analysed once, the fill-reducing ordering CHOLMOD's choice (AMD or METIS, whichever
/// fills less). The solve reuses CHOLMOD's work arrays, so it allocates nothing after the first.
struct Direct {
  cholmod_common cm{};
  cholmod_factor* factor = nullptr;
  cholmod_dense* x = nullptr;   // CHOLMOD's solution and work arrays (cholmod_solve2)
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;
  SparseMatrix a;               // the matrix, its pattern and values as analysed and factorised
  bool analysed = false;

  Direct() {
    cholmod_start(&cm);
    cm.print = 0;                        // errors are reported by sluice, not printed
    cm.supernodal = CHOLMOD_SIMPLICIAL;  // faster than supernodal on 2D grids (perf/README.md)
    cm.final_ll = 0;                     // keep LDL^T
  }
  ~Direct() { release(); cholmod_finish(&cm); }
  Direct(const Direct&) = delete;
  Direct& operator=(const Direct&) = delete;
  void release() {
    if (factor) cholmod_free_factor(&factor, &cm);
    for (cholmod_dense** d : {&x, &y, &e})
      if (*d) cholmod_free_dense(d, &cm);
  }
  /// A view of `a` for CHOLMOD: the row-major arrays of a symmetric matrix read as columns, its
  /// lower triangle used (stype -1).
  cholmod_sparse view() {
    cholmod_sparse s{};
    s.nrow = s.ncol = static_cast<std::size_t>(a.rows());
    s.nzmax = static_cast<std::size_t>(a.nonZeros());
    s.p = a.outerIndexPtr();
    s.i = a.innerIndexPtr();
    s.x = a.valuePtr();
    s.stype = -1;
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    return s;
  }
};

/// Whether two compressed matrices have the same size and non-zero pattern.
template <class A, class B>
bool same_pattern(const A& a, const B& b) {
  const Eigen::Index n = a.outerSize(), nnz = a.nonZeros();
  return a.isCompressed() && b.isCompressed() && b.outerSize() == n && a.innerSize() == b.innerSize() &&
         b.nonZeros() == nnz && std::equal(a.outerIndexPtr(), a.outerIndexPtr() + n + 1, b.outerIndexPtr()) &&
         std::equal(a.innerIndexPtr(), a.innerIndexPtr() + nnz, b.innerIndexPtr());
}

}  // namespace

Method resolve_method(Method m, GridShape shape, int solves) noexcept {
  if (m != Method::automatic) return m;
  const long cells = static_cast<long>(shape.nx) * shape.ny * shape.nz;
  const bool flat = shape.nx == 1 || shape.ny == 1 || shape.nz == 1;
  const long limit = solves >= 2 ? (flat ? kDirectMaxCells2d : kDirectMaxCells3d)
                                 : (flat ? kDirectMaxCells2dOneSolve : kDirectMaxCells3dOneSolve);
  return cells <= limit ? Method::ldlt : Method::cg;
}

struct LinearSolver::Impl {
  SparseMatrix a;               // own copy: Eigen's solvers keep a reference to the matrix
  SingularComponents singular;  // blocks with the constant as null vector
  AnySolver solver;
  Direct direct;
  Bicgstab bicgstab;            // BiCGSTAB with Jacobi: the fused, allocation-free one
  bool native = false;          // bicgstab holds the current matrix
  StencilMatrix* stencil = nullptr;   // the stencil of the last compute(StencilMatrix&), if that was last
  // Singular blocks of each stencil seen (a property of the pattern and the boundary conditions,
  // found once: linear_solver.hpp); a solver may serve a few stencils in turn (k and epsilon).
  std::vector<std::pair<const StencilMatrix*, SingularComponents>> stencil_singular;
  Eigen::VectorXd bw, xw;       // b and x of a pointer solve on the Eigen paths
};

namespace {
/// Rows from which the native BiCGSTAB shares its passes out over the threads.
constexpr long kParallelRows = 100'000;
}  // namespace

LinearSolver::LinearSolver(LinearSolverParams p, GridShape shape, int solves)
    : params_(p), shape_(shape), impl_(std::make_unique<Impl>()) {
  if (shape.nx < 1 || shape.ny < 1 || shape.nz < 1) throw std::invalid_argument("LinearSolver: empty grid shape");
  if (!(p.tol > 0.0) || p.max_iter < 1) throw std::invalid_argument("LinearSolver: tol must be > 0, max_iter >= 1");
  params_.method = resolve_method(p.method, shape, solves);
}
LinearSolver::~LinearSolver() = default;
LinearSolver::LinearSolver(LinearSolver&&) noexcept = default;
LinearSolver& LinearSolver::operator=(LinearSolver&&) noexcept = default;

int LinearSolver::singular_blocks() const noexcept { return impl_->singular.count(); }

namespace {

template <class S>
void prepare(S& s, const LinearSolverParams& p) {
  s.setTolerance(p.tol);
  s.setMaxIterations(p.max_iter);
}

template <class S>
Owned<S> build(const SparseMatrix& a, const LinearSolverParams& p, GridShape shape) {
  auto s = std::make_unique<S>();
  prepare(*s, p);
  if constexpr (std::is_same_v<S, CgMg> || std::is_same_v<S, BiMg>) {
    s->preconditioner().set_shape(shape);
    s->preconditioner().set_params(p.multigrid);
  }
  if constexpr (std::is_same_v<S, BiIlut>) {
    s->preconditioner().setDroptol(p.ilut_droptol);
    s->preconditioner().setFillfactor(p.ilut_fill);
  }
  s->compute(a);
  if (s->info() != Eigen::Success) throw std::runtime_error("LinearSolver: preconditioner setup failed");
  return s;
}

}  // namespace

void LinearSolver::compute(const SparseMatrix& a) {
  const long n = static_cast<long>(shape_.nx) * shape_.ny * shape_.nz;
  if (a.rows() != n || a.cols() != n)
    throw std::invalid_argument("LinearSolver::compute: matrix is " + std::to_string(a.rows()) + " x " +
                                std::to_string(a.cols()) + ", grid has " + std::to_string(n) + " cells");
  impl_->stencil = nullptr;
  if (params_.method == Method::ldlt) {
    factorise(a);
    return;
  }
  SparseMatrix& own = impl_->a;
  if (params_.method == Method::bicgstab && params_.precond == Preconditioner::jacobi) {
    const bool same = impl_->native && same_pattern(a, own);
    if (same) {
      std::copy(a.valuePtr(), a.valuePtr() + a.nonZeros(), own.valuePtr());
    } else {
      own = a;
      own.makeCompressed();
      impl_->singular = find_singular_components(own);
      impl_->native = true;
    }
    impl_->bicgstab.set_matrix(own, shape_, same);
    return;
  }
  if (!std::holds_alternative<std::monostate>(impl_->solver) && same_pattern(a, own)) {
    // Same pattern: new values, the same solver object (no allocation for Jacobi).
    std::copy(a.valuePtr(), a.valuePtr() + a.nonZeros(), own.valuePtr());
    std::visit(
        [&](auto& s) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(s)>, std::monostate>) {
            s->compute(own);
            if (s->info() != Eigen::Success) throw std::runtime_error("LinearSolver: preconditioner setup failed");
          }
        },
        impl_->solver);
    return;
  }
  impl_->solver = std::monostate{};  // drop the old solver before its matrix changes
  own = a;
  own.makeCompressed();
  impl_->singular = find_singular_components(own);
  const bool cg = params_.method == Method::cg;
  switch (params_.precond) {
    case Preconditioner::jacobi:
      impl_->solver = cg ? AnySolver{build<CgJacobi>(impl_->a, params_, shape_)}
                         : AnySolver{build<BiJacobi>(impl_->a, params_, shape_)};
      break;
    case Preconditioner::ilu:
      impl_->solver = cg ? AnySolver{build<CgIc>(impl_->a, params_, shape_)}
                         : AnySolver{build<BiIlut>(impl_->a, params_, shape_)};
      break;
    case Preconditioner::multigrid:
      impl_->solver = cg ? AnySolver{build<CgMg>(impl_->a, params_, shape_)}
                         : AnySolver{build<BiMg>(impl_->a, params_, shape_)};
      break;
  }
}

void LinearSolver::compute(StencilMatrix& m) {
  const long n = static_cast<long>(shape_.nx) * shape_.ny * shape_.nz;
  if (m.rows() != n)
    throw std::invalid_argument("LinearSolver::compute: matrix has " + std::to_string(m.rows()) + " rows, grid has " +
                                std::to_string(n) + " cells");
  impl_->stencil = &m;
  if (params_.method == Method::bicgstab && params_.precond == Preconditioner::jacobi) {
    // Which rows sum to zero follows from the boundary conditions (linear_solver.hpp): found once.
    auto& seen = impl_->stencil_singular;
    auto it = std::find_if(seen.begin(), seen.end(), [&](const auto& e) { return e.first == &m; });
    if (it == seen.end()) {
      seen.emplace_back(&m, find_singular_components(m.matrix()));
      it = seen.end() - 1;
    }
    if (it->second.count() > 0 || impl_->singular.count() > 0) impl_->singular = it->second;
    impl_->bicgstab.set_matrix(m, shape_);
    impl_->native = true;
    return;
  }
  compute(m.matrix());
  impl_->stencil = &m;
}

LinearSolveReport LinearSolver::solve(const double* b, double* x, InitialResidual* initial) {
  StencilMatrix* m = impl_->stencil;
  if (m == nullptr) throw std::logic_error("LinearSolver::solve (pointers) called before compute(StencilMatrix&)");
  const int n = m->rows();
  const bool native = params_.method == Method::bicgstab && params_.precond == Preconditioner::jacobi;
  if (native && impl_->singular.count() == 0) {
    InitialResidual r0;
    const BicgstabReport r =
        impl_->bicgstab.solve(b, x, params_.tol, params_.max_iter, n >= kParallelRows, initial ? &r0 : nullptr);
    if (initial) *initial = r0;
    return {r.iterations, r.residual, r.converged};
  }
  // Singular or an Eigen solver: through Eigen vectors (allocates).
  Eigen::VectorXd& bw = impl_->bw;
  Eigen::VectorXd& xw = impl_->xw;
  bw = Eigen::Map<const Eigen::VectorXd>(b, n);
  xw = Eigen::Map<const Eigen::VectorXd>(x, n);
  if (initial) {
    const auto [res, norm] = residual_and_norm(m->matrix(), bw, xw);
    *initial = {res, norm};
  }
  const LinearSolveReport r = solve(bw, xw);
  Eigen::Map<Eigen::VectorXd>(x, n) = xw;
  return r;
}

void LinearSolver::factorise(const SparseMatrix& a) {
  Direct& d = impl_->direct;
  const Eigen::Index nnz = a.nonZeros();
  if (!a.isCompressed()) throw std::invalid_argument("LinearSolver (ldlt): the matrix must be compressed");
  if (d.analysed && same_pattern(a, d.a)) {
    std::copy(a.valuePtr(), a.valuePtr() + nnz, d.a.valuePtr());
  } else {
    d.release();
    d.a = a;
    cholmod_sparse v = d.view();
    d.factor = cholmod_analyze(&v, &d.cm);
    if (d.factor == nullptr || d.cm.status < CHOLMOD_OK)
      throw std::runtime_error("LinearSolver (ldlt): CHOLMOD could not analyse the matrix (status " +
                               std::to_string(d.cm.status) + ")");
    d.analysed = true;
  }
  cholmod_sparse v = d.view();
  const int ok = cholmod_factorize(&v, d.factor, &d.cm);
  if (!ok || d.cm.status != CHOLMOD_OK || d.factor->minor < d.factor->n)
    throw std::runtime_error("LinearSolver (ldlt): factorisation failed (the matrix is not symmetric positive definite)");
  // A tiny pivot (a block without a fixed level) does not fail in the factorisation: refuse it
  // here. A simplicial LDL^T keeps D as the first entry of each column of L.
  const auto* lp = static_cast<const int*>(d.factor->p);
  const auto* lx = static_cast<const double*>(d.factor->x);
  double dmin = std::numeric_limits<double>::infinity(), scale = 0.0;
  for (std::size_t j = 0; j < d.factor->n; ++j) {
    dmin = std::min(dmin, lx[lp[j]]);
    scale = std::max(scale, std::abs(lx[lp[j]]));
  }
  if (!(dmin > 1e-13 * scale))
    throw std::runtime_error("LinearSolver (ldlt): the matrix is singular or indefinite (smallest pivot " +
                             std::to_string(dmin) + ", largest " + std::to_string(scale) + ")");
}

LinearSolveReport LinearSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  if (params_.method == Method::ldlt) {
    Direct& d = impl_->direct;
    if (!d.analysed) throw std::logic_error("LinearSolver::solve called before compute");
    if (b.size() != d.a.rows()) throw std::invalid_argument("LinearSolver::solve: rhs size mismatch");
    x.resize(b.size());
    cholmod_dense bd{};
    bd.nrow = bd.d = bd.nzmax = static_cast<std::size_t>(b.size());
    bd.ncol = 1;
    bd.x = const_cast<double*>(b.data());   // read only
    bd.xtype = CHOLMOD_REAL;
    bd.dtype = CHOLMOD_DOUBLE;
    // cholmod_solve2 allocates its work array Y as nr x n (leading dimension nr) but hands it back
    // reshaped to one row, and reallocates it in the next call unless it has the shape it asks
    // for: restore that shape (nzmax = nr n) so that the solve allocates nothing.
    if (d.y != nullptr && d.y->ncol == static_cast<std::size_t>(b.size()) && d.y->ncol > 0)
      d.y->nrow = d.y->d = d.y->nzmax / d.y->ncol;
    if (!cholmod_solve2(CHOLMOD_A, d.factor, &bd, nullptr, &d.x, nullptr, &d.y, &d.e, &d.cm))
      throw std::runtime_error("LinearSolver (ldlt): CHOLMOD solve failed (status " + std::to_string(d.cm.status) + ")");
    std::memcpy(x.data(), d.x->x, sizeof(double) * static_cast<std::size_t>(b.size()));
    // Residual without temporaries.
    const int* outer = d.a.outerIndexPtr();
    const int* inner = d.a.innerIndexPtr();
    const double* val = d.a.valuePtr();
    double rr = 0.0, bb = 0.0;
    for (Eigen::Index i = 0; i < b.size(); ++i) {
      double ax = 0.0;
      for (int k = outer[i]; k < outer[i + 1]; ++k) ax += val[k] * x[inner[k]];
      rr += (b[i] - ax) * (b[i] - ax);
      bb += b[i] * b[i];
    }
    const double r = bb > 0.0 ? std::sqrt(rr / bb) : 0.0;
    return {1, r, std::isfinite(r)};
  }
  if (!impl_->native && std::holds_alternative<std::monostate>(impl_->solver))
    throw std::logic_error("LinearSolver::solve called before compute");
  const Eigen::Index rows = impl_->native && impl_->stencil ? impl_->stencil->rows() : impl_->a.rows();
  if (b.size() != rows) throw std::invalid_argument("LinearSolver::solve: rhs size mismatch");
  if (x.size() != b.size()) x = Eigen::VectorXd::Zero(b.size());

  const SingularComponents& sc = impl_->singular;
  const bool singular = sc.count() > 0;
  Eigen::VectorXd b_range;
  std::vector<double> guess_mean;
  if (singular) {
    b_range = b;
    sc.remove_mean(b_range);
    guess_mean = sc.means(x);
  }
  const Eigen::VectorXd& rhs = singular ? b_range : b;

  LinearSolveReport report{0, 0.0, false};
  if (impl_->native) {
    const BicgstabReport r =
        impl_->bicgstab.solve(rhs, x, params_.tol, params_.max_iter, rows >= kParallelRows);
    report = {r.iterations, r.residual, r.converged};
  } else {
    std::visit(
        [&](auto& s) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(s)>, std::monostate>) {
            x = s->solveWithGuess(rhs, x);
            report.iterations = static_cast<int>(s->iterations());
            report.residual = s->error();
            report.converged = s->info() == Eigen::Success;
          }
        },
        impl_->solver);
  }

  if (singular) {
    // Reset each singular block's mean to the guess's: the null-space part is the caller's choice.
    std::vector<double> shift = sc.means(x);
    for (std::size_t c = 0; c < shift.size(); ++c) shift[c] = guess_mean[c] - shift[c];
    sc.add(x, shift);
  }
  return report;
}

}  // namespace sluice::fluid
