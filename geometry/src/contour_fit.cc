#include "pebbledem/geometry/contour_fit.h"

#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <fmt/format.h>
#include <Eigen/Dense>

#include "pebbledem/core/error.h"

namespace pebbledem::geometry {

std::string_view ToString(FitLoss loss) {
  return kFitLossNames.Name(loss);
}

FitLoss FitLossFromString(std::string_view name) {
  return kFitLossNames.Parse(name);
}

void ContourFitOptions::Validate() const {
  if (!(loss_scale_units > 0.0)) {
    throw Error::BadValue("fit options",
                          "loss_scale_units",
                          fmt::format("{}", loss_scale_units),
                          "a positive number of units");
  }
  if (!(max_rmse_units > 0.0)) {
    throw Error::BadValue("fit options",
                          "max_rmse_units",
                          fmt::format("{}", max_rmse_units),
                          "a positive number of units");
  }
  if (max_iterations < 1) {
    throw Error::BadValue(
        "fit options", "max_iterations", fmt::format("{}", max_iterations), "at least 1");
  }
}

namespace {

// The basis functions t (t - 1)^i, i = 1..7, at x (units).
Eigen::Matrix<double, 1, kContourOrder> Basis(double x) {
  const double t = x / 100.0, u = t - 1.0;
  Eigen::Matrix<double, 1, kContourOrder> row;
  double power = t * u;
  for (int i = 0; i < kContourOrder; ++i) {
    row(i) = power;
    power *= u;
  }
  return row;
}

// One sample's residual z_k - sum_i b_i phi_i(x_k), linear in b: the Jacobian is -phi(x_k).
class SampleResidual final : public ceres::SizedCostFunction<1, kContourOrder> {
 public:
  SampleResidual(double x, double z) : basis_(Basis(x)), z_(z) {}
  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, kContourOrder, 1>> b(parameters[0]);
    residuals[0] = z_ - basis_.dot(b.transpose());
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < kContourOrder; ++i) jacobians[0][i] = -basis_(i);
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 1, kContourOrder> basis_;
  double z_;
};

}  // namespace

ContourFit FitContour(const std::vector<double>& x,
                      const std::vector<double>& z,
                      const ContourFitOptions& options) {
  options.Validate();
  if (x.size() != z.size() || x.size() < 8) {
    throw Error(
        fmt::format("contour fit: {} abscissae and {} ordinates: expected the same "
                    "number, at least 8",
                    x.size(),
                    z.size()));
  }
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXd design(n, kContourOrder);
  Eigen::VectorXd rhs(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    design.row(k) = Basis(x[static_cast<std::size_t>(k)]);
    rhs(k) = z[static_cast<std::size_t>(k)];
  }
  // Plain least squares, by a rank-revealing QR: the start, and the answer without a loss.
  Eigen::Matrix<double, kContourOrder, 1> b = design.colPivHouseholderQr().solve(rhs);

  ContourFit fit;
  if (options.loss != FitLoss::kNone) {
    ceres::Problem problem;
    for (Eigen::Index k = 0; k < n; ++k) {
      ceres::LossFunction* loss = nullptr;
      if (options.loss == FitLoss::kHuber) loss = new ceres::HuberLoss(options.loss_scale_units);
      if (options.loss == FitLoss::kCauchy) loss = new ceres::CauchyLoss(options.loss_scale_units);
      problem.AddResidualBlock(
          new SampleResidual(x[static_cast<std::size_t>(k)], z[static_cast<std::size_t>(k)]),
          loss,
          b.data());
    }
    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::DENSE_QR;
    solver.max_num_iterations = options.max_iterations;
    solver.function_tolerance = 1e-15;
    solver.gradient_tolerance = 1e-15;
    solver.parameter_tolerance = 1e-14;
    solver.logging_type = ceres::SILENT;
    solver.minimizer_progress_to_stdout = false;
    solver.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    fit.iterations = static_cast<int>(summary.iterations.size());
    fit.termination = summary.BriefReport();
  } else {
    fit.termination = "linear least squares (no loss)";
  }
  std::array<double, kContourOrder> coefficients{};
  for (int i = 0; i < kContourOrder; ++i) coefficients[static_cast<std::size_t>(i)] = b(i);
  fit.polynomial = ContourPolynomial::FromScaled(coefficients);

  const Eigen::VectorXd residual = rhs - design * b;
  fit.rmse_units = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  double inlier_sq = 0.0;
  int inliers = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (std::abs(residual(k)) <= 3.0 * options.loss_scale_units) {
      inlier_sq += residual(k) * residual(k);
      ++inliers;
    }
  }
  fit.outliers = static_cast<int>(n) - inliers;
  fit.inlier_rmse_units = inliers > 0 ? std::sqrt(inlier_sq / inliers) : 0.0;
  fit.follows = fit.rmse_units <= options.max_rmse_units;
  return fit;
}

}  // namespace pebbledem::geometry
