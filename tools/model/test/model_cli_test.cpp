// Library-level tests of lcdr-model (lcdr/model_cli): argument parsing, the JSON writer,
// and each subcommand's computation and output, without a process.
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "json_test_parser.h"
#include "lcdr/config/config.h"
#include "lcdr/model/robot_model.h"
#include "lcdr/model_cli/args.h"
#include "lcdr/model_cli/commands.h"
#include "lcdr/model_cli/json_writer.h"
#include "lcdr/testing/workspace.h"

namespace lcdr::model_cli {
namespace {

using lcdr::testing::randomWorkspacePoint;

using testing::Json;
using testing::JsonParser;

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Every number of a JSON array, bit for bit.
void expectSameBits(const Json& array, const Eigen::VectorXd& expected, const std::string& what) {
  ASSERT_EQ(array.type, Json::Type::kArray) << what;
  ASSERT_EQ(array.size(), static_cast<std::size_t>(expected.size())) << what;
  for (Eigen::Index i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(array[i].type, Json::Type::kNumber) << what << "[" << i << "]";
    EXPECT_EQ(bits(array[i].number), bits(expected[i]))
        << what << "[" << i << "]: printed " << array[i].text << ", value " << expected[i];
  }
}

Eigen::VectorXd toVector(const Json& array) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(array.size()));
  for (std::size_t i = 0; i < array.size(); ++i) v[static_cast<Eigen::Index>(i)] = array[i].number;
  return v;
}

// The message of the ArgumentError that `f` throws ("" if it throws none).
template <typename F>
std::string argumentError(F&& f) {
  try {
    f();
  } catch (const ArgumentError& e) {
    return e.what();
  }
  return "";
}

class ModelCliTest : public ::testing::Test {
 protected:
  ModelCliTest() : config_(config::loadConfig(LCDR_DEFAULT_CONFIG)), model_(config_.robot) {}

  config::LcdrConfig config_;
  model::RobotModel model_;
};

// ---- the "X,Y,Z" parser ----------------------------------------------------------------

TEST(ParseVector3, GoodInput) {
  EXPECT_EQ(parseVector3("0,0,-0.4", "--pos"), Eigen::Vector3d(0, 0, -0.4));
  EXPECT_EQ(parseVector3("-0.1,0.05,-4e-1", "--pos"), Eigen::Vector3d(-0.1, 0.05, -0.4));
  EXPECT_EQ(parseVector3(" 1.5 , +2 ,\t-3 ", "--pos"), Eigen::Vector3d(1.5, 2, -3));
  EXPECT_EQ(parseVector3("0x1p-2,1E3,.5", "--pos"), Eigen::Vector3d(0.25, 1000, 0.5));
  // Full precision survives: the text of a %.17g value gives back the same double.
  const double v = -0.40000000000000002;
  EXPECT_EQ(bits(parseVector3("0,0," + formatNumber(v), "--pos").z()), bits(v));
}

TEST(ParseVector3, NonNumeric) {
  const std::string msg = argumentError([] { parseVector3("a,b,c", "--pos"); });
  EXPECT_NE(msg.find("--pos"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"a\" is not a number"), std::string::npos) << msg;
  EXPECT_NE(msg.find("value 1 of 3"), std::string::npos) << msg;
  EXPECT_NE(argumentError([] { parseVector3("1.5m,0,0", "--pos"); }), "");
  EXPECT_NE(argumentError([] { parseVector3("0,0,-0.4x", "--pos"); }), "");
  EXPECT_NE(argumentError([] { parseVector3("0,0,1 2", "--pos"); }), "");
  EXPECT_NE(argumentError([] { parseVector3("0;0;0", "--pos"); }), "");
}

TEST(ParseVector3, WrongCount) {
  const std::string two = argumentError([] { parseVector3("0,0", "--pos"); });
  EXPECT_NE(two.find("expected 3 comma-separated numbers X,Y,Z, got 2 values in \"0,0\""),
            std::string::npos) << two;
  const std::string four = argumentError([] { parseVector3("0,0,0,0", "--pos"); });
  EXPECT_NE(four.find("got 4 values"), std::string::npos) << four;
  EXPECT_NE(argumentError([] { parseVector3("1", "--pos"); }).find("got 1 value "), std::string::npos);
  EXPECT_NE(argumentError([] { parseNumberList("1,2,3,4,5", 6, "--winch-lengths", "L1,...,L6"); })
                .find("expected 6 comma-separated numbers L1,...,L6, got 5"),
            std::string::npos);
}

TEST(ParseVector3, NaN) {
  for (const char* text : {"nan,0,0", "0,NaN,0", "0,0,-nan", "nan(0x1),0,0"}) {
    const std::string msg = argumentError([&] { parseVector3(text, "--pos"); });
    EXPECT_NE(msg.find("NaN is not allowed"), std::string::npos) << text << ": " << msg;
  }
}

TEST(ParseVector3, Infinity) {
  for (const char* text : {"inf,0,0", "0,-inf,0", "0,0,Infinity", "1e999,0,0", "-1e400,0,0"}) {
    const std::string msg = argumentError([&] { parseVector3(text, "--pos"); });
    EXPECT_NE(msg.find("is not finite"), std::string::npos) << text << ": " << msg;
  }
  EXPECT_NE(argumentError([] { parseVector3("1e999,0,0", "--pos"); }).find("overflows"),
            std::string::npos);
  // An underflow is not an error: it is a (denormal or zero) number.
  EXPECT_EQ(parseVector3("1e-400,0,0", "--pos").x(), 0.0);
}

TEST(ParseVector3, Empty) {
  EXPECT_NE(argumentError([] { parseVector3("", "--pos"); }).find("got an empty string"),
            std::string::npos);
  EXPECT_NE(argumentError([] { parseVector3("   ", "--pos"); }).find("got an empty string"),
            std::string::npos);
  EXPECT_NE(argumentError([] { parseVector3("1,,2", "--pos"); }).find("empty value (value 2 of 3"),
            std::string::npos);
  EXPECT_NE(argumentError([] { parseVector3("1,2,", "--pos"); }).find("value 3 of 3"), std::string::npos);
  EXPECT_NE(argumentError([] { parseVector3(",,", "--pos"); }), "");
}

TEST(ParseNumber, SingleValues) {
  EXPECT_EQ(parseNumber("0.01", "--step"), 0.01);
  EXPECT_EQ(parseNumber(" -0.4 ", "--z"), -0.4);
  EXPECT_NE(argumentError([] { parseNumber("abc", "--z"); }).find("--z: \"abc\" is not a number"),
            std::string::npos);
  EXPECT_NE(argumentError([] { parseNumber("1,2", "--z"); }).find("expected one number"),
            std::string::npos);
  EXPECT_NE(argumentError([] { parseNumber("", "--z"); }), "");
  EXPECT_NE(argumentError([] { parseNumber("nan", "--tmin"); }), "");
  EXPECT_NE(argumentError([] { parseNumber("-inf", "--tmax"); }), "");
}

// ---- the JSON writer -----------------------------------------------------------------

TEST(JsonWriter, NumbersRoundTripBitForBit) {
  std::mt19937_64 rng(20240611);
  std::vector<double> values = {0.0, -0.0, 0.1, 1.0 / 3.0, -0.4, 20.0, 1e-300, DBL_MIN,
                                DBL_MIN / 4, DBL_MAX, -DBL_MAX, std::nextafter(1.0, 2.0),
                                std::numeric_limits<double>::denorm_min()};
  std::uniform_int_distribution<std::uint64_t> any_bits;
  while (values.size() < 2000) {
    const std::uint64_t b = any_bits(rng);
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
  }
  JsonWriter j;
  j.beginArray();
  for (const double v : values) j.value(v);
  j.endArray();
  const Json parsed = JsonParser::parse(j.str());
  ASSERT_EQ(parsed.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(bits(parsed[i].number), bits(values[i])) << parsed[i].text;
  }
}

TEST(JsonWriter, NonFiniteIsNull) {
  EXPECT_EQ(formatNumber(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(formatNumber(std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(formatNumber(-std::numeric_limits<double>::infinity()), "null");
  JsonWriter j;
  j.beginObject().key("x").value(std::nan("")).endObject();
  EXPECT_TRUE(JsonParser::parse(j.str())["x"].isNull());
}

TEST(JsonWriter, ShortestNumberForMessages) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> mantissa(-10.0, 10.0);
  std::uniform_int_distribution<int> exponent(-30, 30);
  for (int i = 0; i < 1000; ++i) {
    const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
    EXPECT_EQ(bits(std::strtod(shortestNumber(v).c_str(), nullptr)), bits(v)) << shortestNumber(v);
  }
  EXPECT_EQ(shortestNumber(1e-5), "1e-05");
  EXPECT_EQ(shortestNumber(0.1), "0.1");
  EXPECT_EQ(shortestNumber(-0.4), "-0.4");
  EXPECT_EQ(shortestNumber(20.0), "20");
  EXPECT_EQ(shortestNumber(-2000.0), "-2000");
  EXPECT_EQ(shortestNumber(1000.5), "1000.5");
  EXPECT_EQ(shortestNumber(123456789.0), "123456789");
  EXPECT_EQ(shortestNumber(1e20), "1e+20");
  EXPECT_EQ(shortestNumber(0.0), "0");
  EXPECT_EQ(shortestNumber(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(shortestNumber(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(shortestNumber(std::nan("")), "nan");
  EXPECT_EQ(shortestNumber(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(JsonWriter, StructureAndEscaping) {
  JsonWriter j;
  j.beginObject();
  j.key("s").value("quote \" backslash \\ newline \n tab \t bell \a");
  j.key("empty_array").beginArray().endArray();
  j.key("empty_object").beginObject().endObject();
  j.key("nested").beginArray().beginArray().value(1).value(2).endArray().beginObject().endObject().endArray();
  j.key("flag").value(true);
  j.key("none").null();
  j.endObject();
  const Json p = JsonParser::parse(j.str());
  EXPECT_EQ(p["s"].text, "quote \" backslash \\ newline \n tab \t bell \a");
  EXPECT_EQ(p["empty_array"].size(), 0u);
  EXPECT_EQ(p["nested"][0][1].number, 2.0);
  EXPECT_TRUE(p["flag"].boolean);
  EXPECT_TRUE(p["none"].isNull());
}

TEST(JsonWriter, MisuseThrows) {
  EXPECT_THROW(JsonWriter().beginObject().value(1.0), std::logic_error);   // no key
  EXPECT_THROW(JsonWriter().beginArray().key("k"), std::logic_error);      // key in array
  EXPECT_THROW(JsonWriter().beginArray().endObject(), std::logic_error);
  EXPECT_THROW(JsonWriter().beginObject().str(), std::logic_error);        // incomplete
  EXPECT_THROW(JsonWriter().value(1.0).value(2.0), std::logic_error);      // two roots
}

TEST(JsonWriter, ErrorObject) {
  const Json p = JsonParser::parse(errorJson("fk_inconsistent", "no \"pose\"\nhas these"));
  EXPECT_EQ(p["error"].text, "fk_inconsistent");
  EXPECT_EQ(p["message"].text, "no \"pose\"\nhas these");
}

// ---- ik --------------------------------------------------------------------------------

TEST_F(ModelCliTest, IkAtTheCircleStartMatchesRobotModel) {
  const Eigen::Vector3d p(0, 0, -0.4);
  const model::InverseKinematics expected = model_.inverseKinematics(p);
  const model::InverseKinematics ik = computeIk(model_, p);
  EXPECT_EQ(ik.cable_lengths_m, expected.cable_lengths_m);
  EXPECT_EQ(ik.winch_lengths_m, expected.winch_lengths_m);
  EXPECT_EQ(ik.unit_vectors, expected.unit_vectors);
  // By hand (docs/model.md §3): upper |(0.262, 0.4)|, lower |(0.602, 0.59)|.
  constexpr double kTol = 1e-12;   // lengths ~0.5 m, a handful of flops
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(ik.cable_lengths_m[k], std::hypot(0.262, 0.4), kTol);
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(ik.cable_lengths_m[k], std::hypot(0.602, 0.59), kTol);
}

TEST_F(ModelCliTest, IkJsonRoundTripsBitForBit) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d p = trial == 0 ? Eigen::Vector3d(0, 0, -0.4) : randomWorkspacePoint(config_, rng);
    const model::InverseKinematics ik = computeIk(model_, p);
    const Json j = JsonParser::parse(ikJson(ik));
    ASSERT_EQ(j.size(), 3u);
    expectSameBits(j["cable_lengths"], ik.cable_lengths_m, "cable_lengths");
    expectSameBits(j["winch_lengths"], ik.winch_lengths_m, "winch_lengths");
    ASSERT_EQ(j["unit_vectors"].size(), 9u);
    for (int k = 0; k < 9; ++k) {
      expectSameBits(j["unit_vectors"][static_cast<std::size_t>(k)],
                     Eigen::VectorXd(ik.unit_vectors.col(k)), "unit_vectors");
    }
  }
}

TEST_F(ModelCliTest, IkRejectsAZeroLengthCable) {
  // M at a_1 - b_1 = (-0.262, 0, 0) puts cables 1 and 2 at their anchors.
  const Eigen::Vector3d p = model_.anchors().col(0) - model_.attachments().col(0);
  try {
    computeIk(model_, p);
    FAIL() << "no error";
  } catch (const ComputationError& e) {
    EXPECT_EQ(e.code(), "ik_degenerate");
    EXPECT_NE(std::string(e.what()).find("cable 1"), std::string::npos) << e.what();
  }
}

// ---- fk --------------------------------------------------------------------------------

TEST_F(ModelCliTest, FkOfIkIsTheIdentityThroughTheToolsOwnFunctions) {
  // p -> computeIk -> ikJson -> parse -> computeFk -> fkJson -> parse -> p.
  constexpr double kTol = 1e-9;   // m; trilateration of ~0.5 m lengths loses a few digits
  constexpr double kResidualTol = 1e-12;   // m; the lengths are exact IK lengths
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d p = trial == 0 ? Eigen::Vector3d(0, 0, -0.4) : randomWorkspacePoint(config_, rng);
    const Json ik = JsonParser::parse(ikJson(computeIk(model_, p)));
    const Eigen::VectorXd lengths = toVector(ik["winch_lengths"]);
    const model::ForwardKinematics fk = computeFk(model_, lengths, nullptr, kDefaultMaxResidualM);
    const Json out = JsonParser::parse(fkJson(fk));
    ASSERT_EQ(out.size(), 2u);
    expectSameBits(out["position"], Eigen::VectorXd(fk.p_OM), "position");
    EXPECT_EQ(bits(out["residual_rms"].number), bits(fk.residual_rms_m));
    EXPECT_LT((toVector(out["position"]) - p).norm(), kTol) << p.transpose();
    EXPECT_LT(out["residual_rms"].number, kResidualTol);
    // --near picks the same (lower) solution when it is near it.
    const Eigen::Vector3d near = p + Eigen::Vector3d(0.01, -0.01, 0.02);
    EXPECT_LT((computeFk(model_, lengths, &near, kDefaultMaxResidualM).p_OM - p).norm(), kTol);
  }
}

TEST_F(ModelCliTest, FkRejectsInconsistentLengths) {
  auto expectInconsistent = [&](const Eigen::VectorXd& lengths, const std::string& needle) {
    try {
      computeFk(model_, lengths, nullptr, kDefaultMaxResidualM);
      FAIL() << "no error for " << lengths.transpose();
    } catch (const ComputationError& e) {
      EXPECT_EQ(e.code(), "fk_inconsistent");
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  // The three FK spheres (radius 0.1 m, centres 0.262 m from the axis) do not meet.
  expectInconsistent(Eigen::VectorXd::Constant(6, 0.1), "do not meet");
  // The upper lengths are consistent, the redundant lower ones are 1 cm off.
  Eigen::VectorXd l = model_.inverseKinematics(Eigen::Vector3d(0, 0, -0.4)).winch_lengths_m;
  l.tail<3>().array() += 0.01;
  expectInconsistent(l, "residual");
  // ... which a larger --max-residual accepts.
  const model::ForwardKinematics fk = computeFk(model_, l, nullptr, 0.02);
  EXPECT_LT((fk.p_OM - Eigen::Vector3d(0, 0, -0.4)).norm(), 1e-9);
  EXPECT_NEAR(fk.residual_rms_m, 0.01 / std::sqrt(2.0), 1e-9);   // sqrt(3 * 0.01^2 / 6)
}

TEST_F(ModelCliTest, FkRejectsBadArguments) {
  EXPECT_THROW(computeFk(model_, Eigen::VectorXd::Constant(5, 0.5), nullptr, 1e-4), ArgumentError);
  Eigen::VectorXd l = Eigen::VectorXd::Constant(6, 0.5);
  l[3] = 0.0;
  EXPECT_NE(argumentError([&] { computeFk(model_, l, nullptr, 1e-4); }).find("length 4"), std::string::npos);
  l[3] = -0.5;
  EXPECT_THROW(computeFk(model_, l, nullptr, 1e-4), ArgumentError);
  EXPECT_THROW(computeFk(model_, Eigen::VectorXd::Constant(6, 0.5), nullptr, -1.0), ArgumentError);
}

// ---- tensions ----------------------------------------------------------------------------

TEST_F(ModelCliTest, TensionsAtTheCircleStart) {
  // docs/model.md §5: 20 N in each upper cable, 38.461 N in each lower cable.
  const TensionsResult r = computeTensions(model_, Eigen::Vector3d(0, 0, -0.4), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d::Zero(), config_.limits.t_min_n,
                                           config_.limits.t_max_n);
  ASSERT_EQ(r.status, tension::Status::kOk);
  constexpr double kTol = 1e-3;   // N: the design note gives 38.461
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(r.tensions_n[k], 20.0, kTol) << k;
  for (int k = 6; k < 9; ++k) EXPECT_NEAR(r.tensions_n[k], 38.461, kTol) << k;
  for (int w = 0; w < 3; ++w) EXPECT_NEAR(r.winch_tensions_n[w], 40.0, kTol);
  for (int w = 3; w < 6; ++w) EXPECT_NEAR(r.winch_tensions_n[w], 38.461, kTol);
  EXPECT_EQ(r.at_min, (std::vector<int>{1, 2, 3, 4, 5, 6}));
  EXPECT_TRUE(r.at_max.empty());

  const Json j = JsonParser::parse(tensionsJson(r));
  EXPECT_EQ(j["status"].text, "ok");
  expectSameBits(j["tensions"], r.tensions_n, "tensions");
  expectSameBits(j["winch_tensions"], r.winch_tensions_n, "winch_tensions");
  EXPECT_EQ(j["at_min"].size(), 6u);
  EXPECT_EQ(j["at_min"][5].number, 6.0);
  EXPECT_EQ(j["at_max"].size(), 0u);
  EXPECT_EQ(j["t_min"].number, 20.0);
}

TEST_F(ModelCliTest, TensionsBalanceTheRequestedWrench) {
  // W t = m (acc - g) - force, with zero moment (Eq. 16), and the bounds hold.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  constexpr double kForceTol = 1e-9;   // N; tensions ~100 N, W entries <= 1
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d p = randomWorkspacePoint(config_, rng);
    const Eigen::Vector3d a(n(rng), n(rng), n(rng));
    const Eigen::Vector3d f(5 * n(rng), 5 * n(rng), 5 * n(rng));
    const TensionsResult r = computeTensions(model_, p, a, f, 20.0, 2000.0);
    if (r.status != tension::Status::kOk) continue;
    const model::Vector6d w = model_.requiredWrench(a, f);
    EXPECT_LT((model_.wrenchMatrix(p) * r.tensions_n - w).norm(), kForceTol);
    EXPECT_GE(r.tensions_n.minCoeff(), 20.0);
    EXPECT_LE(r.tensions_n.maxCoeff(), 2000.0);
    EXPECT_NEAR(w.head<3>().z(), 2.0 * (a.z() + 9.81) - f.z(), 1e-12);
  }
}

TEST_F(ModelCliTest, TensionsInfeasibleForAHugeForce) {
  const TensionsResult r = computeTensions(model_, Eigen::Vector3d(0, 0, -0.4), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d(0, 0, 1e6), 20.0, 2000.0);
  EXPECT_EQ(r.status, tension::Status::kInfeasible);
  const Json j = JsonParser::parse(tensionsJson(r));
  EXPECT_EQ(j["status"].text, "infeasible");
  EXPECT_TRUE(j["tensions"].isNull());
  EXPECT_TRUE(j["winch_tensions"].isNull());
  EXPECT_TRUE(j["at_min"].isNull());
  EXPECT_TRUE(j["at_max"].isNull());
}

TEST_F(ModelCliTest, TensionsCustomBoundsAndBadBounds) {
  const TensionsResult r = computeTensions(model_, Eigen::Vector3d(0, 0, -0.4), Eigen::Vector3d::Zero(),
                                           Eigen::Vector3d::Zero(), 30.0, 2000.0);
  ASSERT_EQ(r.status, tension::Status::kOk);
  EXPECT_NEAR(r.tensions_n[0], 30.0, 1e-9);
  const Eigen::Vector3d p(0, 0, -0.4), zero = Eigen::Vector3d::Zero();
  EXPECT_NE(argumentError([&] { computeTensions(model_, p, zero, zero, -1.0, 2000.0); }).find("--tmin"),
            std::string::npos);
  EXPECT_NE(argumentError([&] { computeTensions(model_, p, zero, zero, 50.0, 50.0); }).find("--tmax"),
            std::string::npos);
  EXPECT_THROW(computeTensions(model_, p, zero, zero, 0.0, std::nan("")), ArgumentError);
  // A zero-length cable: a computation error, not a silent NaN.
  const Eigen::Vector3d at_anchor = model_.anchors().col(0) - model_.attachments().col(0);
  EXPECT_THROW(computeTensions(model_, at_anchor, zero, zero, 20.0, 2000.0), ComputationError);
}

// ---- workspace -----------------------------------------------------------------------------

class WorkspaceTest : public ModelCliTest {
 protected:
  WorkspaceSlice slice(double z, double step) const {
    WorkspaceRequest request;
    request.z_m = z;
    request.step_m = step;
    request.t_min_n = config_.limits.t_min_n;
    request.t_max_n = config_.limits.t_max_n;
    return computeWorkspace(model_, config_.limits, request);
  }
};

TEST_F(WorkspaceTest, TheCircleIsFeasibleAtItsHeight) {
  const WorkspaceSlice s = slice(-0.4, 0.01);
  // The box is [-0.3, 0.3]^2 in x and y: 61 x 61 points including both edges.
  EXPECT_EQ(s.nx, 61);
  EXPECT_EQ(s.ny, 61);
  EXPECT_EQ(s.points.size(), 61u * 61u);
  EXPECT_NEAR(s.grid.x_max, 0.3, 1e-12);
  EXPECT_GT(s.feasible, 0);

  // The paper's circle, point by point (360 samples), all feasible...
  ASSERT_TRUE(s.circle.has_value());
  EXPECT_EQ(s.circle->samples, kCircleSamples);
  EXPECT_EQ(s.circle->feasible_samples, s.circle->samples);
  EXPECT_GT(s.circle->min_capacity_margin_n, 0.0);
  // ... and so is every grid point within a cell of the circle, and the box covers it.
  int near_circle = 0;
  for (const GridPoint& g : s.points) {
    const double r = std::hypot(g.x_m + 0.1, g.y_m);
    if (std::abs(r - 0.1) <= s.step_m) {
      ++near_circle;
      EXPECT_TRUE(g.f.feasible) << g.x_m << ", " << g.y_m;
    }
  }
  EXPECT_GT(near_circle, 100);
  ASSERT_TRUE(s.feasible_box.has_value());
  EXPECT_LE(s.feasible_box->x_min, -0.2);
  EXPECT_GE(s.feasible_box->x_max, 0.0);
  EXPECT_LE(s.feasible_box->y_min, -0.1);
  EXPECT_GE(s.feasible_box->y_max, 0.1);
}

TEST_F(WorkspaceTest, PointsAgreeWithTheTensionsCommand) {
  // Feasibility of each grid point, recomputed one by one through computeTensions at rest.
  const WorkspaceSlice s = slice(-0.7, 0.05);
  int feasible = 0;
  for (const GridPoint& g : s.points) {
    const TensionsResult r = computeTensions(model_, Eigen::Vector3d(g.x_m, g.y_m, -0.7),
                                             Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                             s.t_min_n, s.t_max_n);
    EXPECT_EQ(r.status == tension::Status::kOk, g.f.feasible) << g.x_m << ", " << g.y_m;
    if (!g.f.feasible) continue;
    ++feasible;
    const double margin = std::min(r.tensions_n.minCoeff() - s.t_min_n, s.t_max_n - r.tensions_n.maxCoeff());
    EXPECT_NEAR(g.f.tension_margin_n, std::max(0.0, margin), 1e-9);
    // The capacity margin m: feasible with bounds [t_min + m, t_max - m], not with 1e-3 N more.
    const double m = g.f.capacity_margin_n;
    EXPECT_GE(m, g.f.tension_margin_n);
    EXPECT_EQ(computeTensions(model_, Eigen::Vector3d(g.x_m, g.y_m, -0.7), Eigen::Vector3d::Zero(),
                              Eigen::Vector3d::Zero(), s.t_min_n + m, s.t_max_n - m).status,
              tension::Status::kOk);
    EXPECT_EQ(computeTensions(model_, Eigen::Vector3d(g.x_m, g.y_m, -0.7), Eigen::Vector3d::Zero(),
                              Eigen::Vector3d::Zero(), s.t_min_n + m + 1e-3, s.t_max_n - m - 1e-3).status,
              tension::Status::kInfeasible);
  }
  EXPECT_EQ(feasible, s.feasible);
}

TEST_F(WorkspaceTest, SummaryJson) {
  const WorkspaceSlice s = slice(-0.4, 0.05);
  const std::string png = "/tmp/x.png";
  const Json j = JsonParser::parse(workspaceJson(s, &png));
  EXPECT_EQ(bits(j["z"].number), bits(-0.4));
  EXPECT_EQ(j["grid"]["step"].number, 0.05);
  EXPECT_EQ(j["grid"]["nx"].number, 13.0);
  EXPECT_EQ(j["grid"]["x"][0].number, -0.3);
  EXPECT_EQ(bits(j["grid"]["x"][1].number), bits(s.grid.x_max));
  EXPECT_EQ(j["points"].number, 169.0);
  EXPECT_EQ(j["feasible"].number, static_cast<double>(s.feasible));
  EXPECT_EQ(bits(j["feasible_fraction"].number), bits(s.feasible / 169.0));
  EXPECT_EQ(bits(j["feasible_box"]["x"][0].number), bits(s.feasible_box->x_min));
  EXPECT_EQ(bits(j["min_tension_margin"].number), bits(*s.min_tension_margin_n));
  EXPECT_EQ(bits(j["capacity_margin"]["min"].number), bits(*s.min_capacity_margin_n));
  EXPECT_EQ(bits(j["capacity_margin"]["max"].number), bits(*s.max_capacity_margin_n));
  EXPECT_EQ(j["circle"]["feasible_samples"].number, j["circle"]["samples"].number);
  EXPECT_EQ(j["png"].text, png);
  // Away from z = -0.4 there is no circle check and no "png" without a plot.
  const Json other = JsonParser::parse(workspaceJson(slice(-0.6, 0.1)));
  EXPECT_FALSE(other.has("circle"));
  EXPECT_FALSE(other.has("png"));
}

TEST_F(WorkspaceTest, NothingFeasibleGivesNulls) {
  // t_min far above anything the pretension can reach with t_max close to it.
  WorkspaceRequest request;
  request.z_m = -0.4;
  request.step_m = 0.1;
  request.t_min_n = 1000.0;
  request.t_max_n = 1000.5;
  const WorkspaceSlice s = computeWorkspace(model_, config_.limits, request);
  EXPECT_EQ(s.feasible, 0);
  const Json j = JsonParser::parse(workspaceJson(s));
  EXPECT_EQ(j["feasible_fraction"].number, 0.0);
  EXPECT_TRUE(j["feasible_box"].isNull());
  EXPECT_TRUE(j["min_tension_margin"].isNull());
  EXPECT_TRUE(j["capacity_margin"].isNull());
  EXPECT_EQ(j["circle"]["feasible_samples"].number, 0.0);
}

TEST_F(WorkspaceTest, BadArguments) {
  EXPECT_NE(argumentError([&] { slice(0.5, 0.01); }).find("--z must lie in the workspace box"),
            std::string::npos);
  EXPECT_THROW(slice(-0.81, 0.01), ArgumentError);
  EXPECT_THROW(slice(-0.4, 0.0), ArgumentError);
  EXPECT_THROW(slice(-0.4, -0.01), ArgumentError);
  EXPECT_NE(argumentError([&] { slice(-0.4, 1e-5); }).find("grid points"), std::string::npos);
  // A step larger than the box: one point per axis, at the lower corner.
  const WorkspaceSlice one = slice(-0.4, 1.0);
  EXPECT_EQ(one.points.size(), 1u);
}

}  // namespace
}  // namespace lcdr::model_cli
