// Linear solvers for the fluid equations: Eigen's CG / BiCGSTAB with Jacobi, incomplete
// factorisation or multigrid preconditioning. Choices (singular systems, ILU for CG, full-matrix CG)
// are documented in linear_solver.hpp.
#include "solver/fluid/linear_solver.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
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

using ColMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// Eigen's LDL^T with its diagonal D readable without a copy (vectorD() returns one).
struct Ldlt : Eigen::SimplicialLDLT<ColMatrix, Eigen::Lower, Eigen::AMDOrdering<int>> {
  [[nodiscard]] const Eigen::VectorXd& diagonal() const noexcept { return m_diag; }
};

/// Sparse direct LDL^T with the pattern analysed once.
struct Direct {
  Ldlt ldlt;
  ColMatrix a;   // the matrix, column-major (for a symmetric matrix: the row-major arrays as they are)
  Eigen::VectorXd work;   // the permuted right-hand side, kept so that a solve allocates nothing
  bool analysed = false;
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
  const Eigen::Index n = a.rows();
  const Eigen::Index nnz = a.nonZeros();
  if (!a.isCompressed()) throw std::invalid_argument("LinearSolver (ldlt): the matrix must be compressed");
  // Row-major storage read as column-major is the transpose: the same matrix when symmetric.
  if (d.analysed && same_pattern(a, d.a)) {
    std::copy(a.valuePtr(), a.valuePtr() + nnz, d.a.valuePtr());
  } else {
    d.a = Eigen::Map<const ColMatrix>(n, n, nnz, a.outerIndexPtr(), a.innerIndexPtr(), a.valuePtr());
    d.a.makeCompressed();
    d.ldlt.analyzePattern(d.a);
    d.analysed = true;
  }
  d.ldlt.factorize(d.a);
  if (d.ldlt.info() != Eigen::Success)
    throw std::runtime_error("LinearSolver (ldlt): factorisation failed (the matrix is not symmetric positive definite)");
  // A zero pivot (a block without a fixed level) does not fail in factorize: refuse it here.
  const auto& dg = d.ldlt.vectorD();
  const double scale = dg.cwiseAbs().maxCoeff();
  if (!(dg.minCoeff() > 1e-13 * scale))
    throw std::runtime_error("LinearSolver (ldlt): the matrix is singular or indefinite (smallest pivot " +
                             std::to_string(dg.minCoeff()) + ", largest " + std::to_string(scale) + ")");
}

LinearSolveReport LinearSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  if (params_.method == Method::ldlt) {
    Direct& d = impl_->direct;
    if (!d.analysed) throw std::logic_error("LinearSolver::solve called before compute");
    if (b.size() != d.a.rows()) throw std::invalid_argument("LinearSolver::solve: rhs size mismatch");
    x.resize(b.size());
    // Eigen's solve step by step, without its temporaries: x = P^T L^-T D^-1 L^-1 P b.
    Eigen::VectorXd& w = impl_->direct.work;
    w.resize(b.size());
    const auto& perm = d.ldlt.permutationP().indices();
    const auto& pinv = d.ldlt.permutationPinv().indices();
    const Eigen::Index n = b.size();
    if (perm.size() > 0)
      for (Eigen::Index i = 0; i < n; ++i) w[perm[i]] = b[i];
    else
      w = b;
    d.ldlt.matrixL().solveInPlace(w);
    const Eigen::VectorXd& dg = d.ldlt.diagonal();
    for (Eigen::Index i = 0; i < n; ++i) w[i] *= 1.0 / dg[i];
    d.ldlt.matrixU().solveInPlace(w);
    if (pinv.size() > 0)
      for (Eigen::Index i = 0; i < n; ++i) x[pinv[i]] = w[i];
    else
      x = w;
    // Residual without temporaries: the column-major arrays read by rows (symmetric matrix).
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
