// TiltCorrection against an independent reference: the platform's quasi-static rotation solved
// as a 6-unknown nonlinear system (rotation phi and the three pair splits d_i) with a
// finite-difference Newton method, from the physical conditions themselves:
//   - the cables' moment about M at the rotated pose (RobotModel::cableWrench) balances the
//     gravity moment of the centre of mass;
//   - the two cables of a pair share one free length: L_a(phi) / (1 + t_a / EA) =
//     L_b(phi) / (1 + t_b / EA), with t_a,b = T_w / 2 +- d_i.
// TiltCorrection linearises the stretch in the tension, refines the tilt about x and y on the
// tilted platform and keeps the linear yaw (elastic.h); the comparison is about x and y. Seeded
// random poses and accelerations, with the winch tensions the controller's tension distribution gives
// for them (Eq. 16 and 22), on the model's cables and on cables half as stiff.
#include "lcdr/model/elastic.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/tension/tension_solver.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::model {
namespace {

struct Reference {
  bool ok = false;
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();
  double min_cable_tension_n = 0.0;
};

// The pairs (winches with two cables) in winch order, as TiltCorrection takes them.
std::vector<int> pairWinches(const RobotModel& model) {
  std::vector<int> pairs;
  for (int w = 0; w < model.numWinches(); ++w) {
    if (model.winchCables()[static_cast<std::size_t>(w)].size() == 2) pairs.push_back(w);
  }
  return pairs;
}

Eigen::VectorXd cableTensions(const RobotModel& model, const Eigen::VectorXd& T, const std::vector<int>& pairs,
                              const Eigen::Vector3d& d) {
  Eigen::VectorXd t(model.numCables());
  for (int w = 0; w < model.numWinches(); ++w) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(w)];
    for (int k : cables) t[k] = T[w] / static_cast<double>(cables.size());
  }
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(pairs[i])];
    t[cables[0]] += d[static_cast<Eigen::Index>(i)];
    t[cables[1]] -= d[static_cast<Eigen::Index>(i)];
  }
  return t;
}

Eigen::Matrix<double, 6, 1> conditions(const RobotModel& model, const Eigen::Vector3d& p, const Eigen::VectorXd& T,
                                       double ea_n, const std::vector<int>& pairs,
                                       const Eigen::Matrix<double, 6, 1>& x) {
  const Eigen::Vector3d phi = x.head<3>(), d = x.tail<3>();
  const Eigen::Matrix3d R = rotationOf(phi);
  const Eigen::VectorXd t = cableTensions(model, T, pairs, d);
  Eigen::Matrix<double, 6, 1> f;
  const Eigen::Vector3d r_g = R * model.comOffset();
  f.head<3>() = model.cableWrench(p, R, t).tail<3>() + r_g.cross(model.massKg() * model.gravity());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& cables = model.winchCables()[static_cast<std::size_t>(pairs[i])];
    const int a = cables[0], b = cables[1];
    const double La = (p + R * model.attachments().col(a) - model.anchors().col(a)).norm();
    const double Lb = (p + R * model.attachments().col(b) - model.anchors().col(b)).norm();
    f[3 + static_cast<Eigen::Index>(i)] = La / (1.0 + t[a] / ea_n) - Lb / (1.0 + t[b] / ea_n);
  }
  return f;
}

Reference solveReference(const RobotModel& model, const Eigen::Vector3d& p, const Eigen::VectorXd& T, double ea_n) {
  const std::vector<int> pairs = pairWinches(model);
  Reference r;
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  for (int it = 0; it < 50; ++it) {
    const Eigen::Matrix<double, 6, 1> f = conditions(model, p, T, ea_n, pairs, x);
    Eigen::Matrix<double, 6, 6> J;
    for (int j = 0; j < 6; ++j) {
      const double h = j < 3 ? 1e-7 : 1e-5;   // rad, N
      Eigen::Matrix<double, 6, 1> xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      J.col(j) = (conditions(model, p, T, ea_n, pairs, xp) - conditions(model, p, T, ea_n, pairs, xm)) / (2.0 * h);
    }
    const Eigen::Matrix<double, 6, 1> dx = J.fullPivLu().solve(-f);
    x += dx;
    if (dx.head<3>().norm() < 1e-13 && dx.tail<3>().norm() < 1e-9) {
      r.ok = x.allFinite();
      break;
    }
  }
  r.phi = x.head<3>();
  r.min_cable_tension_n = cableTensions(model, T, pairs, x.tail<3>()).minCoeff();
  return r;
}

struct TiltErrors {
  int used = 0;
  double median = 0.0, p90 = 0.0, worst = 0.0;
  double yaw_median = 0.0;   // |yaw - reference yaw| / (|reference yaw| + 0.1 mrad)
};

// |tilt - reference| about x and y, relative to the reference's size (plus an absolute floor of
// 0.1 mrad for near-level cases), over seeded random poses and accelerations.
TiltErrors relativeTiltErrors(double ea_scale) {
  const config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const RobotModel model(c.robot);
  const double ea = ea_scale * c.robot.cable_axial_stiffness_n;
  TiltCorrection tilt(model, ea);
  tension::TensionSolver solver(model.numCables(), c.limits.t_min_n, c.limits.t_max_n);
  Eigen::VectorXd t = Eigen::VectorXd::Zero(model.numCables()), T;
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int used = 0;
  std::vector<double> errors, yaw_errors;
  for (int trial = 0; trial < 400 && used < 200; ++trial) {   // accelerations up to 2 m/s^2 per axis
    const Eigen::Vector3d p = lcdr::testing::randomWorkspacePoint(c, rng);
    const Eigen::Vector3d a(4.0 * (unit(rng) - 0.5), 4.0 * (unit(rng) - 0.5), 4.0 * (unit(rng) - 0.5));
    if (!solver.solve(model.wrenchMatrix(p), model.requiredWrench(a), t).ok()) continue;
    model.winchTensions(t, T);
    const Reference ref = solveReference(model, p, T, ea);
    // Only physical cases: every cable taut, and a tilt the correction trusts.
    if (!ref.ok || ref.min_cable_tension_n < 5.0 || ref.phi.norm() > 0.5 * TiltCorrection::kMaxTiltRad) continue;
    ++used;
    EXPECT_TRUE(tilt.predict(model, p, T)) << "at " << p.transpose();
    const double err = (tilt.tilt() - ref.phi).head<2>().norm();
    errors.push_back(err / (ref.phi.head<2>().norm() + 1e-4));
    yaw_errors.push_back(std::abs(tilt.tilt().z() - ref.phi.z()) / (std::abs(ref.phi.z()) + 1e-4));
  }
  TiltErrors r;
  r.used = used;
  std::sort(errors.begin(), errors.end());
  if (!errors.empty()) {
    r.worst = errors.back();
    r.median = errors[errors.size() / 2];
    r.p90 = errors[errors.size() * 9 / 10];
    std::sort(yaw_errors.begin(), yaw_errors.end());
    r.yaw_median = yaw_errors[yaw_errors.size() / 2];
  }
  return r;
}

TEST(TiltCorrection, AgreesWithTheFullStaticBalance) {
  for (double ea_scale : {1.0, 0.5}) {
    const TiltErrors e = relativeTiltErrors(ea_scale);
    std::printf("EA x %.1f: %d poses, tilt error about x, y against the full static balance: median %.3g, "
                "90th percentile %.3g, worst %.3g of the tilt (+0.1 mrad); yaw error: median %.3g of the yaw\n",
                ea_scale, e.used, e.median, e.p90, e.worst, e.yaw_median);
    EXPECT_GE(e.used, 100) << "too few physical cases drawn";
    // The linear prediction (the untilted platform's arms) errs by a median 4 % here and 9 % at
    // EA x 0.5 about x and y, and 23 % / 51 % about z: the cables' geometric stiffness. The
    // refinement removes most of it (about z at half a step); what it leaves in a tenth of the
    // poses is up to 0.3 of the tilt.
    EXPECT_LT(e.yaw_median, 0.1) << "EA x " << ea_scale;
    EXPECT_LT(e.median, 0.025) << "EA x " << ea_scale;
  }
}

TEST(TiltCorrection, RefusesWhatItCannotPredict) {
  const config::LcdrConfig c = config::loadConfig(LCDR_DEFAULT_CONFIG);
  const RobotModel model(c.robot);
  TiltCorrection tilt(model, c.robot.cable_axial_stiffness_n);
  const Eigen::Vector3d p(0.0, 0.0, -0.4);
  Eigen::VectorXd T = Eigen::VectorXd::Constant(model.numWinches(), 40.0);
  EXPECT_FALSE(tilt.predict(model, p, T, 0.0));                 // no stiffness
  EXPECT_FALSE(tilt.predict(model, p, T, std::nan("")));
  EXPECT_FALSE(tilt.predict(model, p, T.head(5)));              // a tension missing
  EXPECT_TRUE(tilt.predict(model, p, T));
}

}  // namespace
}  // namespace lcdr::model
