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
// The scale is one state of a scalar Kalman filter: a random walk (EA drifts with temperature
// and creep, it does not jump) updated by the vector measurement r with white noise of
// noise_m per winch. A sample whose projected residual is not explained by a change of c (a
// chi-square gate on P r - h dc, h = P g) is skipped: a stuck or jumping encoder that the
// fault isolation has not excluded yet must not drag the scale. Winches outside the fit
// (excluded by the fault isolation, unusable readings) do not enter. The scale stays within
// [scale_min, scale_max], its variance within [0, prior_sigma^2].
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
};

class ComplianceIdentifier {
 public:
  /// A sample whose residuals left after the best change of c exceed this many sigmas per
  /// degree of freedom (chi-square, m - 4 degrees of freedom for m winches in the fit) does
  /// not feed the scale: 3 sigmas per degree of freedom is a 1e-4 false-alarm rate for two.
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

  double scale() const { return scale_; }
  double sigma() const;
  double variance() const { return variance_; }
  /// Samples that changed the scale, and samples refused by the gate, since reset().
  long used() const { return used_; }
  long gated() const { return gated_; }
  const ComplianceSettings& settings() const { return settings_; }

 private:
  ComplianceSettings settings_;
  Eigen::VectorXd inv_var_;   // 1 / (encoder sigma^2 + noise^2) per winch
  Eigen::VectorXd h_, rp_;    // P g, P r (work space)
  double scale_ = 1.0;
  double variance_ = 0.0;
  long used_ = 0, gated_ = 0;
};

}  // namespace lcdr::estimation
