// The only translation unit of lcdr::calibration that includes Ceres (the model and the
// procedure are in calibration.h).
//
// Parameter vector theta (one Ceres block, scaled so that 1 unit is a typical correction and
// theta = 0 is the nominal config): per winch w its offset delta_w = delta_nom + 1e-3 theta
// [m]; per winch the shift of its cables' anchors, a_k = a_k,nom + 1e-3 theta [m] (the
// cables of one drum move together, keeping their own anchors relative to each other and
// their length offsets delta_k, docs/model.md §15: a winch's length is mean_k (L_k - delta_k));
// EA = EA_nom (1 + 1e-2 theta); per winch rho_w = 1 + 1e-4 theta.
#include "lcdr/calibration/calibration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "lcdr/model/robot_model.h"

namespace lcdr::calibration {
namespace {

constexpr double kOffsetScaleM = 1e-3;
constexpr double kAnchorScaleM = 1e-3;
constexpr double kEaScale = 1e-2;
constexpr double kRadiusScale = 1e-4;
constexpr double kPriorWeight = 1e3;   // on a normalised null direction (eigenvalues ~1)
constexpr int kDynamicStride = 8;
constexpr int kLcdrWinches = 6;

struct Layout {
  int n_w = 0;
  int offset(int w) const { return w; }
  int anchor(int w, int axis) const { return n_w + 3 * w + axis; }
  int ea() const { return 4 * n_w; }
  int radius(int w) const { return 4 * n_w + 1 + w; }
  int size() const { return 5 * n_w + 1; }
};

// What every sample's residual shares.
struct Shared {
  Layout layout;
  int m = 0;
  Eigen::Matrix3Xd p_OA, p_MB;
  std::vector<int> cable_winch;
  std::vector<std::vector<int>> winch_cables;
  std::vector<double> delta;   // each cable's length offset delta_k (RobotModel)
  Eigen::VectorXd delta_nom, inv_sigma;
  double ea_nom = 0.0, mass = 0.0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero(), p_MG = Eigen::Vector3d::Zero();
  bool elastic = true;
  double inv_sigma_f = 0.0, inv_sigma_m = 0.0;
  int residuals() const { return layout.n_w + (elastic ? 6 : 0); }
};

struct SampleResidual {
  const Shared* shared;
  const Sample* sample;

  // AutoDiffCostFunction's form (fixed sizes).
  template <class T>
  bool operator()(const T* pose, const T* theta, T* r) const {
    const T* params[2] = {pose, theta};
    return (*this)(params, r);
  }

  template <class T>
  bool operator()(T const* const* params, T* r) const {
    const Shared& s = *shared;
    const Layout& lay = s.layout;
    const T* pose = params[0];
    const T* th = params[1];
    const int n_w = lay.n_w;
    T L[64];
    T l[64][3];
    T b[64][3];
    for (int k = 0; k < s.m; ++k) {
      const int w = s.cable_winch[static_cast<std::size_t>(k)];
      const T bk[3] = {T(s.p_MB(0, k)), T(s.p_MB(1, k)), T(s.p_MB(2, k))};
      if (s.elastic) {
        ceres::AngleAxisRotatePoint(pose + 3, bk, b[k]);
      } else {
        for (int i = 0; i < 3; ++i) b[k][i] = bk[i];
      }
      T sq(0.0);
      for (int i = 0; i < 3; ++i) {
        l[k][i] = pose[i] + b[k][i] - (s.p_OA(i, k) + kAnchorScaleM * th[lay.anchor(w, i)]);
        sq += l[k][i] * l[k][i];
      }
      L[k] = ceres::sqrt(sq);
    }
    const T ea = s.ea_nom * (1.0 + kEaScale * th[lay.ea()]);
    T force[3] = {T(0.0), T(0.0), T(0.0)};
    T moment[3] = {T(0.0), T(0.0), T(0.0)};
    for (int w = 0; w < n_w; ++w) {
      const auto& cables = s.winch_cables[static_cast<std::size_t>(w)];
      const double n = static_cast<double>(cables.size());
      T mean(0.0);
      for (int k : cables) mean += L[k] - s.delta[static_cast<std::size_t>(k)];
      mean /= n;
      const T rho = 1.0 + kRadiusScale * th[lay.radius(w)];
      const T l0 = rho * (sample->length_m[w] - (s.delta_nom[w] + kOffsetScaleM * th[lay.offset(w)]));
      const double tw = std::max(0.0, sample->tension_n[w]);
      if (!s.elastic) {
        r[w] = (mean - l0) * s.inv_sigma[w];
        continue;
      }
      r[w] = (mean - l0 * (1.0 + tw / (n * ea))) * s.inv_sigma[w];
      for (int k : cables) {
        const T t = tw / n + ea * (L[k] - s.delta[static_cast<std::size_t>(k)] - mean) / l0;
        const T f[3] = {-t * l[k][0] / L[k], -t * l[k][1] / L[k], -t * l[k][2] / L[k]};
        T bxf[3];
        ceres::CrossProduct(b[k], f, bxf);
        for (int i = 0; i < 3; ++i) {
          force[i] += f[i];
          moment[i] += bxf[i];
        }
      }
    }
    if (!s.elastic) return true;
    const T rg0[3] = {T(s.p_MG.x()), T(s.p_MG.y()), T(s.p_MG.z())};
    T rg[3];
    ceres::AngleAxisRotatePoint(pose + 3, rg0, rg);
    const T fg[3] = {T(s.mass * (s.g.x() - sample->a_OM.x())), T(s.mass * (s.g.y() - sample->a_OM.y())),
                     T(s.mass * (s.g.z() - sample->a_OM.z()))};
    T rgxfg[3];
    ceres::CrossProduct(rg, fg, rgxfg);
    for (int i = 0; i < 3; ++i) {
      r[n_w + i] = (force[i] + fg[i]) * s.inv_sigma_f;
      r[n_w + 3 + i] = (moment[i] + rgxfg[i]) * s.inv_sigma_m;
    }
    return true;
  }
};

// r = weight * c^T theta: holds theta at nominal along c.
class LinearPrior : public ceres::CostFunction {
 public:
  explicit LinearPrior(Eigen::VectorXd c) : c_(std::move(c)) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(c_.size()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    residuals[0] = 0.0;
    for (int i = 0; i < c_.size(); ++i) residuals[0] += c_[i] * params[0][i];
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < c_.size(); ++i) jacobians[0][i] = c_[i];
    }
    return true;
  }

 private:
  Eigen::VectorXd c_;
};

std::string fmtNumber(double v, int precision = 4) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

struct Information {
  Eigen::MatrixXd H;   // free x free, theta units, poses eliminated
  double cost = 0.0;   // 1/2 sum r^2 over the samples
  ResidualStats stats;
  Eigen::MatrixXd length_residual_m;   // samples x winches
};

Shared makeShared(const config::LcdrConfig& nominal, const model::RobotModel& model, const CalibrationOptions& options) {
  Shared sh;
  sh.layout.n_w = model.numWinches();
  sh.m = model.numCables();
  if (sh.m > 64) throw std::invalid_argument("calibrate: at most 64 cables");
  const int n_w = sh.layout.n_w;
  sh.p_OA = model.anchors();
  sh.p_MB = model.attachments();
  sh.cable_winch = model.cableWinch();
  sh.winch_cables = model.winchCables();
  sh.delta.assign(model.cableLengthOffsets().data(), model.cableLengthOffsets().data() + model.numCables());
  sh.delta_nom.resize(n_w);
  sh.inv_sigma.resize(n_w);
  for (int w = 0; w < n_w; ++w) {
    const auto& winch = nominal.robot.winches[static_cast<std::size_t>(w)];
    sh.delta_nom[w] = winch.length_offset_m;
    // The encoder's quantisation (estimator.encoder_sigma_counts counts), the estimator's sigma.
    sh.inv_sigma[w] = 1.0 / (nominal.estimator.encoder_sigma_counts * 2.0 * M_PI * winch.drum_radius_m /
                             winch.encoder_counts_per_rev);
  }
  sh.ea_nom = nominal.robot.cable_axial_stiffness_n;
  sh.mass = nominal.robot.mass_kg;
  sh.g = nominal.robot.gravity_mps2;
  sh.p_MG = nominal.robot.p_MG;
  sh.elastic = options.cable_model == config::CableModel::kElastic;
  if (!(options.force_sigma_n > 0.0) || !(options.moment_sigma_nm > 0.0) || options.max_iterations < 1) {
    throw std::invalid_argument("calibrate: force and moment sigmas must be > 0 and max_iterations >= 1");
  }
  sh.inv_sigma_f = 1.0 / options.force_sigma_n;
  sh.inv_sigma_m = 1.0 / options.moment_sigma_nm;

  return sh;
}

}  // namespace

Eigen::VectorXd sampleResidual(const config::LcdrConfig& config, const Sample& sample, const Eigen::Vector3d& p_OM,
                               const Eigen::Vector3d& phi, config::CableModel cable_model) {
  const model::RobotModel model(config.robot);
  CalibrationOptions o;
  o.cable_model = cable_model;
  const Shared sh = makeShared(config, model, o);
  const SampleResidual f{&sh, &sample};
  const double pose[6] = {p_OM.x(), p_OM.y(), p_OM.z(), phi.x(), phi.y(), phi.z()};
  const std::vector<double> theta(static_cast<std::size_t>(sh.layout.size()), 0.0);
  Eigen::VectorXd r(sh.residuals());
  f(pose, theta.data(), r.data());
  for (int w = 0; w < sh.layout.n_w; ++w) r[w] /= sh.inv_sigma[w];
  if (sh.elastic) {
    r.segment<3>(sh.layout.n_w) /= sh.inv_sigma_f;
    r.segment<3>(sh.layout.n_w + 3) /= sh.inv_sigma_m;
  }
  return r;
}

CalibrationResult calibrate(const config::LcdrConfig& nominal, const Recording& recording,
                            const CalibrationOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  const model::RobotModel model(nominal.robot);
  Shared sh = makeShared(nominal, model, options);
  const int n_w = sh.layout.n_w;
  const int G = sh.layout.size();

  // ---- The samples the model holds for: none near slack. ----
  std::vector<const Sample*> used;
  std::size_t slack_samples = 0;
  {
    const std::size_t n = recording.samples.size();
    std::vector<std::int64_t> slack_times;
    for (const Sample& s : recording.samples) {
      bool taut = s.tension_n.size() == n_w;
      for (int w = 0; taut && w < n_w; ++w) {
        const double cables = static_cast<double>(sh.winch_cables[static_cast<std::size_t>(w)].size());
        taut = s.tension_n[w] / cables >= kMinTensionFraction * nominal.limits.t_min_n;
      }
      if (!taut) slack_times.push_back(s.utime);
    }
    const auto window_us = static_cast<std::int64_t>(kSlackWindowS * 1e6);
    std::size_t next = 0;   // slack_times is sorted like the samples
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t t = recording.samples[i].utime;
      while (next < slack_times.size() && slack_times[next] < t - window_us) ++next;
      if (next < slack_times.size() && slack_times[next] <= t + window_us) {
        ++slack_samples;
        continue;
      }
      used.push_back(&recording.samples[i]);
    }
  }

  // ---- Excitation: enough samples, spread in every direction. ----
  const std::size_t N = used.size();
  if (N < kMinSamples) {
    throw ExcitationError("too little excitation: " + std::to_string(N) + " usable samples, need at least " +
                          std::to_string(kMinSamples) + " (record the calibration mission)");
  }
  for (const Sample* sp : used) {
    const Sample& s = *sp;
    if (s.length_m.size() != n_w || s.tension_n.size() != n_w) {
      throw std::invalid_argument("calibrate: a sample's size differs from the config's winches");
    }
  }
  {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Sample* s : used) mean += s->p_OM_guess;
    mean /= static_cast<double>(N);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Sample* s : used) cov += (s->p_OM_guess - mean) * (s->p_OM_guess - mean).transpose();
    cov /= static_cast<double>(N);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    const double spread = std::sqrt(std::max(0.0, es.eigenvalues()[0]));
    if (spread < kMinPoseSpreadM) {
      const Eigen::Vector3d v = es.eigenvectors().col(0);
      throw ExcitationError("too little excitation: the platform moved only " + fmtNumber(spread * 1e3, 3) +
                            " mm (std dev) along (" + fmtNumber(v.x(), 3) + ", " + fmtNumber(v.y(), 3) + ", " +
                            fmtNumber(v.z(), 3) + "), need " + fmtNumber(kMinPoseSpreadM * 1e3, 3) +
                            " mm in every direction (record the calibration mission)");
    }
  }

  // ---- Parameters and which are free. ----
  std::vector<Parameter> params(static_cast<std::size_t>(G));
  std::vector<bool> free(static_cast<std::size_t>(G), false), required(static_cast<std::size_t>(G), false);
  const char* axes = "xyz";
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = sh.winch_cables[static_cast<std::size_t>(w)];
    const std::string wname = nominal.robot.winches[static_cast<std::size_t>(w)].name;
    auto& po = params[static_cast<std::size_t>(sh.layout.offset(w))];
    po = {"winch " + std::to_string(w + 1) + " (" + wname + ") offset", "m", sh.delta_nom[w], sh.delta_nom[w], 0, true, true};
    const bool single = cables.size() == 1;
    std::string aname = nominal.robot.cables[static_cast<std::size_t>(cables.front())].name + " anchor";
    if (!single) aname = "winch " + std::to_string(w + 1) + " (" + wname + ") anchors";
    for (int i = 0; i < 3; ++i) {
      auto& pa = params[static_cast<std::size_t>(sh.layout.anchor(w, i))];
      const double a = sh.p_OA(i, cables.front());
      pa = {aname + " " + axes[i], "m", a, a, 0, single || options.free_upper_anchors, single};
    }
    const double r = nominal.robot.winches[static_cast<std::size_t>(w)].drum_radius_m;
    params[static_cast<std::size_t>(sh.layout.radius(w))] = {"winch " + std::to_string(w + 1) + " (" + wname + ") drum radius",
                                                              "m", r, r, 0, options.free_drum_radii, false};
  }
  params[static_cast<std::size_t>(sh.layout.ea())] = {"EA", "N", sh.ea_nom, sh.ea_nom, 0, sh.elastic, sh.elastic};
  for (int i = 0; i < G; ++i) {
    free[static_cast<std::size_t>(i)] = params[static_cast<std::size_t>(i)].free;
    required[static_cast<std::size_t>(i)] = params[static_cast<std::size_t>(i)].required;
  }
  std::vector<int> free_idx, fixed_idx;
  for (int i = 0; i < G; ++i) (free[static_cast<std::size_t>(i)] ? free_idx : fixed_idx).push_back(i);
  const int F = static_cast<int>(free_idx.size());

  // ---- The problem. ----
  std::vector<double> theta(static_cast<std::size_t>(G), 0.0);
  std::vector<std::array<double, 6>> poses(N);
  std::vector<SampleResidual> functors(N);
  // The manifolds outlive the problem that uses them.
  std::unique_ptr<ceres::Manifold> theta_manifold;
  if (!fixed_idx.empty()) theta_manifold = std::make_unique<ceres::SubsetManifold>(G, fixed_idx);
  std::unique_ptr<ceres::Manifold> pose_manifold;
  if (!sh.elastic) pose_manifold = std::make_unique<ceres::SubsetManifold>(6, std::vector<int>{3, 4, 5});
  // One loss for every sample (kHuberScale sigmas), not owned by the problem.
  auto huber = std::make_unique<ceres::HuberLoss>(kHuberScale);
  ceres::Problem::Options popts;
  popts.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popts.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popts);
  std::vector<ceres::CostFunction*> costs(N);
  for (std::size_t s = 0; s < N; ++s) {
    const Sample& smp = *used[s];
    poses[s] = {smp.p_OM_guess.x(), smp.p_OM_guess.y(), smp.p_OM_guess.z(), 0.0, 0.0, 0.0};
    functors[s] = {&sh, &smp};
    ceres::CostFunction* cost = nullptr;
    if (n_w == kLcdrWinches && G == Layout{kLcdrWinches}.size()) {
      // The LCDR: fixed sizes, one pass of the jets (several times faster than the dynamic form).
      if (sh.elastic) {
        cost = new ceres::AutoDiffCostFunction<SampleResidual, kLcdrWinches + 6, 6, 5 * kLcdrWinches + 1>(
            new SampleResidual(functors[s]));
      } else {
        cost = new ceres::AutoDiffCostFunction<SampleResidual, kLcdrWinches, 6, 5 * kLcdrWinches + 1>(
            new SampleResidual(functors[s]));
      }
    } else {
      auto* dynamic = new ceres::DynamicAutoDiffCostFunction<SampleResidual, kDynamicStride>(
          new SampleResidual(functors[s]));
      dynamic->AddParameterBlock(6);
      dynamic->AddParameterBlock(G);
      dynamic->SetNumResiduals(sh.residuals());
      cost = dynamic;
    }
    costs[s] = cost;
    problem.AddResidualBlock(cost, huber.get(), poses[s].data(), theta.data());
    if (pose_manifold) problem.SetManifold(poses[s].data(), pose_manifold.get());
  }
  if (theta_manifold) problem.SetManifold(theta.data(), theta_manifold.get());

  const int nr = sh.residuals();
  // Residuals and the information of the free parameters with the poses eliminated.
  auto information = [&]() {
    Information info;
    info.H = Eigen::MatrixXd::Zero(F, F);
    info.length_residual_m.resize(static_cast<Eigen::Index>(N), n_w);
    Eigen::VectorXd len_sq = Eigen::VectorXd::Zero(n_w);
    double f_sq = 0.0, m_sq = 0.0;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Js(nr, 6), Jg(nr, G);
    Eigen::VectorXd r(nr);
    const int pose_free = sh.elastic ? 6 : 3;
    for (std::size_t s = 0; s < N; ++s) {
      const double* blocks[2] = {poses[s].data(), theta.data()};
      double* jac[2] = {Js.data(), Jg.data()};
      costs[s]->Evaluate(blocks, r.data(), jac);
      info.cost += 0.5 * r.squaredNorm();
      for (int w = 0; w < n_w; ++w) {
        const double res_m = r[w] / sh.inv_sigma[w];
        info.length_residual_m(static_cast<Eigen::Index>(s), w) = res_m;
        len_sq[w] += res_m * res_m;
      }
      if (sh.elastic) {
        f_sq += r.segment<3>(n_w).squaredNorm() / (sh.inv_sigma_f * sh.inv_sigma_f);
        m_sq += r.segment<3>(n_w + 3).squaredNorm() / (sh.inv_sigma_m * sh.inv_sigma_m);
      }
      Eigen::MatrixXd A(nr, F);
      for (int j = 0; j < F; ++j) A.col(j) = Jg.col(free_idx[static_cast<std::size_t>(j)]);
      const Eigen::MatrixXd B = Js.leftCols(pose_free);
      const Eigen::MatrixXd BtB = B.transpose() * B;
      const Eigen::MatrixXd BtA = B.transpose() * A;
      info.H.noalias() += A.transpose() * A - BtA.transpose() * BtB.ldlt().solve(BtA);
    }
    const double n = static_cast<double>(N);
    info.stats.length_rms_m = (len_sq / n).cwiseSqrt();
    info.stats.force_rms_n = std::sqrt(f_sq / (3.0 * n));
    info.stats.moment_rms_nm = std::sqrt(m_sq / (3.0 * n));
    info.stats.cost = info.cost;
    return info;
  };

  CalibrationResult result;
  result.samples = N;
  result.slack_samples = slack_samples;
  result.free_parameters = F;

  // ---- 1. Poses with the nominal parameters: the residuals before. ----
  ceres::Solver::Options sopts;
  sopts.max_num_iterations = options.max_iterations;
  sopts.num_threads = std::max(1, options.threads);
  sopts.function_tolerance = 1e-12;
  sopts.gradient_tolerance = 1e-14;
  sopts.parameter_tolerance = 1e-12;
  sopts.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  sopts.minimizer_progress_to_stdout = options.verbose;
  {
    problem.SetParameterBlockConstant(theta.data());
    ceres::Solver::Options o = sopts;
    o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    o.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    result.iterations += static_cast<int>(summary.iterations.size());
    problem.SetParameterBlockVariable(theta.data());
  }
  Information before = information();
  result.before = before.stats;
  result.residual_before_m = before.length_residual_m;

  // ---- 2. Identifiability at the nominal parameters. ----
  auto normalise = [](const Eigen::MatrixXd& H, Eigen::VectorXd& d) {
    d = H.diagonal().cwiseMax(1e-300).cwiseSqrt();
    return Eigen::MatrixXd(d.asDiagonal().inverse() * H * d.asDiagonal().inverse());
  };
  // Priors (rows c over theta, r = c^T theta): the gauge if the upper anchors are free, then
  // the directions the log does not identify.
  std::vector<Eigen::VectorXd> priors;
  auto toFree = [&](const Eigen::VectorXd& c) {
    Eigen::VectorXd f(F);
    for (int j = 0; j < F; ++j) f[j] = c[free_idx[static_cast<std::size_t>(j)]];
    return f;
  };
  auto withPriors = [&](Eigen::MatrixXd H) {
    for (const auto& c : priors) {
      const Eigen::VectorXd f = toFree(c);
      H += f * f.transpose();
    }
    return H;
  };
  if (options.free_upper_anchors) {
    // The upper anchors define {O}: freed, they keep their centroid (x, y, z) and their mean
    // rotation about z.
    const double weight = kPriorWeight * std::sqrt(before.H.diagonal().maxCoeff());
    Eigen::VectorXd rot = Eigen::VectorXd::Zero(G);
    Eigen::VectorXd tr[3] = {Eigen::VectorXd::Zero(G), Eigen::VectorXd::Zero(G), Eigen::VectorXd::Zero(G)};
    for (int w = 0; w < n_w; ++w) {
      const auto& cables = sh.winch_cables[static_cast<std::size_t>(w)];
      if (cables.size() == 1) continue;
      Eigen::Vector3d a = Eigen::Vector3d::Zero();
      for (int k : cables) a += sh.p_OA.col(k) / static_cast<double>(cables.size());
      for (int i = 0; i < 3; ++i) tr[i][sh.layout.anchor(w, i)] = 1.0;
      rot[sh.layout.anchor(w, 0)] = -a.y();
      rot[sh.layout.anchor(w, 1)] = a.x();
    }
    for (int i = 0; i < 3; ++i) priors.push_back(weight * tr[i] / tr[i].norm());
    if (rot.norm() > 0.0) priors.push_back(weight * rot / rot.norm());
    result.fixed_directions.push_back("gauge: the centroid of the upper anchors (x, y, z) and their rotation about z");
  }
  {
    Eigen::VectorXd d;
    const Eigen::MatrixXd Hn = normalise(withPriors(before.H), d);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hn);
    const double lmax = es.eigenvalues().maxCoeff();
    for (int e = 0; e < F; ++e) {
      const double lambda = es.eigenvalues()[e];
      if (lambda > kNullTolerance * lmax) continue;
      const Eigen::VectorXd v = es.eigenvectors().col(e);
      double req_mass = 0.0;
      for (int j = 0; j < F; ++j) {
        if (required[static_cast<std::size_t>(free_idx[static_cast<std::size_t>(j)])]) req_mass += v[j] * v[j];
      }
      // Its description: the largest components.
      std::vector<int> order(static_cast<std::size_t>(F));
      for (int j = 0; j < F; ++j) order[static_cast<std::size_t>(j)] = j;
      std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v[a]) > std::abs(v[b]); });
      std::string text;
      for (std::size_t i = 0; i < std::min<std::size_t>(6, order.size()); ++i) {
        const int j = order[i];
        if (std::abs(v[j]) < 0.05) break;
        text += (text.empty() ? "" : " + ") + fmtNumber(v[j], 2) + " " +
                params[static_cast<std::size_t>(free_idx[static_cast<std::size_t>(j)])].name;
      }
      text += " (normalised eigenvalue " + fmtNumber(lambda / lmax, 2) + ")";
      if (req_mass > 0.5) {
        throw ExcitationError("too little excitation: the log does not identify " + text +
                              " (record the calibration mission)");
      }
      result.fixed_directions.push_back(text);
      Eigen::VectorXd c = Eigen::VectorXd::Zero(G);
      for (int j = 0; j < F; ++j) c[free_idx[static_cast<std::size_t>(j)]] = kPriorWeight * d[j] * v[j];
      priors.push_back(c);
    }
  }
  for (const auto& c : priors) problem.AddResidualBlock(new LinearPrior(c), nullptr, theta.data());

  // ---- 3. Everything together. ----
  {
    ceres::Solver::Options o = sopts;
    o.linear_solver_type = ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& p : poses) ordering->AddElementToGroup(p.data(), 0);
    ordering->AddElementToGroup(theta.data(), 1);
    o.linear_solver_ordering = ordering;
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    if (options.verbose) std::fprintf(stderr, "%s\n", summary.FullReport().c_str());
    result.iterations += static_cast<int>(summary.iterations.size());
    if (summary.termination_type == ceres::FAILURE) {
      throw std::runtime_error("calibrate: the solver failed: " + summary.message);
    }
  }
  Information after = information();
  result.after = after.stats;
  result.residual_after_m = after.length_residual_m;
  result.sample_time_s.resize(N);
  for (std::size_t s = 0; s < N; ++s) {
    result.sample_time_s[s] = 1e-6 * static_cast<double>(used[s]->utime - recording.samples.front().utime);
  }

  // ---- 4. Rank, condition and covariance at the solution. ----
  const Eigen::MatrixXd H = withPriors(after.H);
  {
    Eigen::VectorXd d;
    const Eigen::MatrixXd Hn = normalise(after.H, d);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hn);
    const double lmax = es.eigenvalues().maxCoeff();
    int rank = 0;
    double lmin = lmax;
    for (int e = 0; e < F; ++e) {
      if (es.eigenvalues()[e] > kNullTolerance * lmax) {
        ++rank;
        lmin = std::min(lmin, es.eigenvalues()[e]);
      }
    }
    result.rank = rank;
    result.condition = lmax / lmin;
    if (result.condition > kMaxCondition && result.fixed_directions.empty()) {
      throw ExcitationError("too little excitation: the normalised information of the parameters has condition " +
                            fmtNumber(result.condition, 3) + " (> " + fmtNumber(kMaxCondition, 3) +
                            "): record the calibration mission");
    }
  }
  const double dof = static_cast<double>(N) * nr - static_cast<double>(N) * (sh.elastic ? 6 : 3) - (F - static_cast<double>(result.fixed_directions.size()));
  result.variance_factor = dof > 0 ? 2.0 * after.cost / dof : 1.0;
  const Eigen::MatrixXd cov = H.ldlt().solve(Eigen::MatrixXd::Identity(F, F)) * result.variance_factor;

  // ---- 5. The estimates, in physical units, and the calibrated config. ----
  auto scale = [&](int i, double& estimate, double& per_unit) {
    const Parameter& p = params[static_cast<std::size_t>(i)];
    const double t = theta[static_cast<std::size_t>(i)];
    if (i < n_w) {
      per_unit = kOffsetScaleM;
    } else if (i < 4 * n_w) {
      per_unit = kAnchorScaleM;
    } else if (i == 4 * n_w) {
      per_unit = kEaScale * sh.ea_nom;
    } else {
      per_unit = kRadiusScale * p.nominal;
    }
    estimate = p.nominal + per_unit * t;
  };
  for (int i = 0; i < G; ++i) {
    double est = 0.0, per_unit = 0.0;
    scale(i, est, per_unit);
    params[static_cast<std::size_t>(i)].estimate = est;
  }
  for (int j = 0; j < F; ++j) {
    const int i = free_idx[static_cast<std::size_t>(j)];
    double est = 0.0, per_unit = 0.0;
    scale(i, est, per_unit);
    params[static_cast<std::size_t>(i)].sigma = per_unit * std::sqrt(std::max(0.0, cov(j, j)));
  }
  result.calibrated = nominal;
  auto& robot = result.calibrated.robot;
  for (int w = 0; w < n_w; ++w) {
    auto& winch = robot.winches[static_cast<std::size_t>(w)];
    winch.length_offset_m = params[static_cast<std::size_t>(sh.layout.offset(w))].estimate;
    winch.drum_radius_m = params[static_cast<std::size_t>(sh.layout.radius(w))].estimate;
    for (int k : sh.winch_cables[static_cast<std::size_t>(w)]) {
      for (int i = 0; i < 3; ++i) {
        robot.cables[static_cast<std::size_t>(k)].p_OA[i] +=
            kAnchorScaleM * theta[static_cast<std::size_t>(sh.layout.anchor(w, i))];
      }
    }
  }
  // The calibration kept each cable's length offset; a moved anchor must not re-derive it.
  for (int w = 0; w < n_w; ++w) {
    const auto& cables = sh.winch_cables[static_cast<std::size_t>(w)];
    for (std::size_t j = 1; j < cables.size(); ++j) {
      const int k = cables[j];
      if (sh.delta[static_cast<std::size_t>(k)] == 0.0) continue;
      robot.cables[static_cast<std::size_t>(k)].has_length_offset = true;
      robot.cables[static_cast<std::size_t>(k)].length_offset_m = sh.delta[static_cast<std::size_t>(k)];
    }
  }
  robot.cable_axial_stiffness_n = params[static_cast<std::size_t>(sh.layout.ea())].estimate;
  result.parameters = params;
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace lcdr::calibration
