// Online identification of the cable compliance scale (docs/model.md §10, "Compliance
// identification"), beside the position fit of the Estimator.
//
// With elastic cables the estimator turns each encoder pay-out l_w into a geometric length
// with the model's cable stiffness EA: the stretch l_w T_w / (n_w EA) and the tilt correction
// (docs/model.md §11, itself proportional to 1 / EA). With a compliance scale
// c = EA_model / EA_true both are c times their value at the model's EA, so the compensated
// length is linear in c:
//     z_w(c) = l_w + c g_w,   g_w = l_w T_w / (n_w EA) - tilt_w   (the regressor, at c = 1).
// After the fit at the current estimate c^, the residuals r = z(c^) - L(p^) are, to first
// order, r = (c^ - c) P g + noise, where P = I - J (J^T J)^-1 J^T removes what a shift of the
// position explains (J = dL/dp over the winches in the fit). Six lengths for three coordinates
// leave three redundant directions; a scale is identifiable wherever P g != 0, i.e. wherever
// the stretch pattern is not itself the length change of a translation. Per-winch scales are
// not: six unknowns against three redundant directions.
//
// The scale is a state of a small Kalman filter (its only one without the centre of mass): a random walk (EA drifts with temperature
// and creep, it does not jump) updated by the vector measurement r with white noise of
// noise_m per winch. A sample whose projected residual P r the filter does not expect (a
// chi-square gate on its innovation, h = P g) is skipped: a stuck or jumping encoder that the
// fault isolation has not excluded yet must not drag the scale. Winches outside the fit
// (excluded by the fault isolation, unusable readings) do not enter. The scale stays within
// [scale_min, scale_max], its variance within [0, prior_sigma^2].
//
// The centre of mass (docs/model.md §10, "Centre of mass"). The tilt correction's moment
// balance takes the gravity moment r_g x m g at the configured centre of mass; an offset dr_g
// in x and y (z has no gravity moment) changes the predicted tilt, and with it the compensated
// lengths, by G dr_g to first order (G: n_w x 2, the tilt's length change per metre of offset,
// from the estimator). With com_radius_m > 0 the offset is two more states of the same
// filter, x = (c, dr_x, dr_y), measured by the same residuals: r = -[h, P G] (x - x^) + noise.
// Together they take all three redundant directions, so the gate tests a sample against the
// filter's own prediction instead of its best change of x: the innovation's chi-square,
// P r's weighted norm less what a change of x within its covariance explains, with m - 3
// degrees of freedom. A converged filter thus still refuses a jumping encoder, and with the
// offset off (one state) the test is the same. The offset is constant (no walk) and within
// com_radius_m, which is also its prior std dev per axis.
//
// Cost per update: a few dozen flops on 3x3 and 6-vectors, no allocation after construction.
// Deterministic: the result depends on the inputs only.
#pragma once

#include <Eigen/Core>

namespace lcdr::estimation {

struct ComplianceSettings {
  double scale_min = 0.3;           ///< bounds of c (scale_min <= 1 <= scale_max)
  double scale_max = 3.0;
  double prior_sigma = 0.5;         ///< std dev of c = 1 at start-up (> 0)
  double walk_per_sqrt_s = 0.01;    ///< random walk of c [1/sqrt(s)] (>= 0)
  double noise_m = 2e-5;            ///< residual noise per winch [m] (> 0), with each winch's encoder sigma in quadrature
  /// The centre of mass's x, y offset stays within this radius, also its prior std dev per axis
  /// [m] (>= 0; 0: not identified).
  double com_radius_m = 0.0;
};

class ComplianceIdentifier {
 public:
  /// A sample whose innovation exceeds this many sigmas per degree of freedom (chi-square, m - 3
  /// degrees of freedom for m winches in the fit) does not feed the filter: 3 sigmas per degree
  /// of freedom is a 1e-6 false-alarm rate for three.
  static constexpr double kGateSigmas = 3.0;
  /// A sample with less information than this about c (sum of (h_w / sigma_w)^2: the stretch
  /// pattern is nearly a translation, or the tensions are nearly 0) is not used either; it
  /// would only add rounding.
  static constexpr double kMinInformation = 1e-6;
  /// Longest time step the random walk grows over in one sample [s]: a pause (no usable fit)
  /// does not reset the scale, whose variance is capped at the prior's anyway.
  static constexpr double kMaxStepS = 1.0;

  /// n_w winches, encoder_sigma_m their encoder sigmas [m]. Throws std::invalid_argument for
  /// settings outside the documented ranges.
  ComplianceIdentifier(int n_w, const Eigen::VectorXd& encoder_sigma_m, const ComplianceSettings& settings);

  /// c = 1 with the prior's variance.
  void reset();

  /// One sample after a fit. residual_m: z_w(c^) - L_w(p^) per winch; regressor_m: g_w (dz_w/dc);
  /// J: dL/dp at p^ (n_w x 3); in_fit: 1 for a winch in the fit, 0 otherwise; dt_s: time since
  /// the previous call (clamped to [0, kMaxStepS]). Returns true if the sample changed the scale
  /// (it passed the gate and carried information). Non-finite inputs are skipped.
  bool update(double dt_s, const Eigen::Ref<const Eigen::VectorXd>& residual_m,
              const Eigen::Ref<const Eigen::VectorXd>& regressor_m, const Eigen::Ref<const Eigen::MatrixX3d>& J,
              const Eigen::Ref<const Eigen::VectorXd>& in_fit);
  /// The same with the centre of mass: regressors_m columns dz_w/dc, dz_w/dr_x, dz_w/dr_y (the
  /// last two ignored when the offset is not identified).
  bool updateWithCom(double dt_s, const Eigen::Ref<const Eigen::VectorXd>& residual_m,
                     const Eigen::Ref<const Eigen::MatrixX3d>& regressors_m,
                     const Eigen::Ref<const Eigen::MatrixX3d>& J, const Eigen::Ref<const Eigen::VectorXd>& in_fit);

  double scale() const { return x_[0]; }
  double sigma() const;
  double variance() const { return cov_(0, 0); }
  bool identifiesCom() const { return settings_.com_radius_m > 0.0; }
  /// The identified offset of the centre of mass from the configured one, x and y [m] (0 when
  /// not identified).
  Eigen::Vector2d comOffset() const { return x_.tail<2>(); }
  /// The covariance of (c, dr_x, dr_y).
  const Eigen::Matrix3d& covariance() const { return cov_; }
  /// Samples that changed the scale, and samples refused by the gate, since reset().
  long used() const { return used_; }
  long gated() const { return gated_; }
  const ComplianceSettings& settings() const { return settings_; }

 private:
  ComplianceSettings settings_;
  Eigen::VectorXd inv_var_;   // 1 / (encoder sigma^2 + noise^2) per winch
  Eigen::MatrixX3d h_;        // P [g, G] (work space)
  Eigen::MatrixX3d g_;        // the regressors of the one-state overload (work space)
  Eigen::VectorXd rp_;        // P r (work space)
  Eigen::Vector3d x_ = Eigen::Vector3d(1.0, 0.0, 0.0);   // c, dr_x, dr_y
  Eigen::Matrix3d cov_ = Eigen::Matrix3d::Zero();
  long used_ = 0, gated_ = 0;
};

}  // namespace lcdr::estimation
