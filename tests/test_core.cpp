// The core library: CSV writing and strict reading, interpolation brackets,
// angles, and the exact zero-order-hold discretisation against analytic answers.
#include "calmride/core/cubic_spline.hpp"
#include "calmride/core/csv.hpp"
#include "calmride/core/discretise.hpp"
#include "calmride/core/input_error.hpp"
#include "calmride/core/interpolate.hpp"
#include "calmride/core/json_fields.hpp"
#include "calmride/core/text.hpp"

#include "scratch.hpp"

#include <gtest/gtest.h>

#include <functional>

#include <cmath>
#include <fstream>

namespace {
using namespace calmride;
namespace fs = std::filesystem;

TEST(Csv, HeaderFixedFormatAndNoNegativeZero) {
  core::CsvTable t({"a", "b"});
  t.add_row({1.0, -0.0});
  t.add_row({0.1234567890123, 1e-12});
  EXPECT_EQ(t.text(), "a,b\n1,0\n0.123456789,1e-12\n");
  EXPECT_THROW(t.add_row({1.0}), std::logic_error);
}

TEST(Csv, ReadsBackWhatItWroteAndNamesBadCells) {
  const fs::path dir = test::scratch_dir();
  core::CsvTable t({"x", "y"});
  t.add_row({1.5, -2.0});
  t.add_row({3.0, 4.25});
  std::ofstream(dir / "t.csv") << t.text();
  const core::NumericCsv back = core::read_numeric_csv(dir / "t.csv", {"x", "y"});
  ASSERT_EQ(back.rows.size(), 2u);
  EXPECT_EQ(back.rows[1][back.index("y")], 4.25);
  EXPECT_EQ(back.lines, (std::vector<int>{2, 3}));
  EXPECT_FALSE(back.find("z").has_value());

  std::ofstream(dir / "bad.csv") << "x,y\n1,2\n3,abc\n";
  try {
    core::read_numeric_csv(dir / "bad.csv", {"x"});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "row 3, column y");
    EXPECT_EQ(e.value(), "abc");
  }
  EXPECT_THROW(core::read_numeric_csv(dir / "bad.csv", {"z"}), InputError);  // missing column
  std::ofstream(dir / "gap.csv") << "x,y,z\n1,,3\n4,5,\n";
  EXPECT_THROW(core::read_numeric_csv(dir / "gap.csv", {}), InputError);  // empty cells need allow_empty
  const core::NumericCsv gaps = core::read_numeric_csv(dir / "gap.csv", {}, true);
  EXPECT_TRUE(std::isnan(gaps.rows[0][1]));
  EXPECT_TRUE(std::isnan(gaps.rows[1][2]));
  EXPECT_EQ(gaps.rows[1][1], 5.0);
}

// The dialects people write: CRLF line ends and spaces after the commas are read;
// a ragged row (more values than the header has columns) is refused, naming it.
TEST(Csv, ReadsCrlfAndSpacedCellsAndRefusesRaggedRows) {
  const fs::path dir = test::scratch_dir();
  std::ofstream(dir / "crlf.csv", std::ios::binary) << "t, fx ,fy\r\n0, 1.5,\t2\r\n1,3 , 4\r\n";
  const core::NumericCsv c = core::read_numeric_csv(dir / "crlf.csv", {"t", "fx", "fy"});
  ASSERT_EQ(c.rows.size(), 2u);
  EXPECT_EQ(c.rows[0][c.index("fx")], 1.5);
  EXPECT_EQ(c.rows[0][c.index("fy")], 2.0);
  EXPECT_EQ(c.rows[1][c.index("fx")], 3.0);
  std::ofstream(dir / "ragged.csv") << "a,b,c\n1,2,3\n1,2,3,4\n";
  try {
    core::read_numeric_csv(dir / "ragged.csv", {"a"});
    FAIL() << "accepted a row of 4 values under 3 columns";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "row 3");
    EXPECT_EQ(e.value(), "4 values");
  }
  std::ofstream(dir / "trailing.csv") << "a,b\n1,2,\n";  // a trailing comma is a third, empty value
  EXPECT_THROW(core::read_numeric_csv(dir / "trailing.csv", {"a"}), InputError);
}

TEST(Text, PrintableEscapesControlCharactersOnly) {
  EXPECT_EQ(core::printable("a\x1b[2Jb\nc\td\x7f"), "a\\x1b[2Jb\\nc\td\\x7f");
  EXPECT_EQ(core::printable("line\nnext\r", true), "line\nnext\\r");
  EXPECT_EQ(core::printable("\xc2\x9b"
                            "31m"),
            "\\u009b31m");  // C1 CSI as UTF-8
  EXPECT_EQ(core::printable("Stra\xc3\x9f"
                            "e \xc2\xb0"),
            "Stra\xc3\x9f"
            "e \xc2\xb0");  // other UTF-8 stays
}

TEST(Interpolate, BracketsHoldTheEndsAndFindTheFraction) {
  const std::vector<double> keys{0.0, 1.0, 3.0};
  const core::Bracket inside = core::bracket(keys, 2.5);
  EXPECT_EQ(inside.lower, 1u);
  EXPECT_EQ(inside.upper, 2u);
  EXPECT_DOUBLE_EQ(inside.fraction, 0.75);
  const core::Bracket before = core::bracket(keys, -1.0), after = core::bracket(keys, 7.0);
  EXPECT_EQ(before.lower + before.upper, 0u);
  EXPECT_EQ(after.lower, 2u);
  EXPECT_EQ(after.upper, 2u);
  EXPECT_EQ(after.fraction, 0.0);
  const core::Bracket at = core::bracket(keys, 1.0);  // on a key: that row exactly
  EXPECT_EQ(at.lower, 1u);
  EXPECT_EQ(at.fraction, 0.0);
}

TEST(Interpolate, AnglesGoTheShortWayAndWrapToHalfOpenInterval) {
  EXPECT_NEAR(core::lerp_angle(3.0, -3.0, 0.5), 3.0 + (2.0 * core::kPi - 6.0) / 2.0, 1e-12);
  EXPECT_NEAR(core::wrap_angle(7.0), 7.0 - 2.0 * core::kPi, 1e-12);
  EXPECT_DOUBLE_EQ(core::wrap_angle(-core::kPi), core::kPi);
  EXPECT_DOUBLE_EQ(core::wrap_angle(core::kPi), core::kPi);
}

TEST(Discretise, ZeroOrderHoldMatchesAnalyticSolutions) {
  // First order x' = -x / tau + u / tau: phi = e^{-dt/tau}, gamma = 1 - e^{-dt/tau}.
  Eigen::MatrixXd a(1, 1), b(1, 1);
  a << -1.0 / 0.3;
  b << 1.0 / 0.3;
  const core::DiscreteSystem first = core::zero_order_hold(a, b, 0.1);
  EXPECT_NEAR(first.phi(0, 0), std::exp(-0.1 / 0.3), 1e-14);
  EXPECT_NEAR(first.gamma(0, 0), 1.0 - std::exp(-0.1 / 0.3), 1e-14);
  // Double integrator: phi = [[1, dt], [0, 1]], gamma = [dt^2 / 2, dt].
  Eigen::MatrixXd a2 = Eigen::MatrixXd::Zero(2, 2), b2 = Eigen::MatrixXd::Zero(2, 1);
  a2(0, 1) = 1.0;
  b2(1, 0) = 1.0;
  const core::DiscreteSystem di = core::zero_order_hold(a2, b2, 0.7);
  EXPECT_NEAR(di.phi(0, 1), 0.7, 1e-14);
  EXPECT_NEAR(di.phi(1, 1), 1.0, 1e-14);
  EXPECT_NEAR(di.gamma(0, 0), 0.245, 1e-14);
  EXPECT_NEAR(di.gamma(1, 0), 0.7, 1e-14);
  // Harmonic oscillator over a long step (large norm): a rotation.
  Eigen::MatrixXd osc(2, 2);
  osc << 0.0, 1.0, -1.0, 0.0;
  const core::DiscreteSystem rot = core::zero_order_hold(osc, b2, 10.0);
  EXPECT_NEAR(rot.phi(0, 0), std::cos(10.0), 1e-12);
  EXPECT_NEAR(rot.phi(0, 1), std::sin(10.0), 1e-12);
  EXPECT_NEAR(rot.gamma(0, 0), 1.0 - std::cos(10.0), 1e-12);
}

}  // namespace

// Deep nesting is bad input, found while parsing (a scenario of 100 000 nested
// arrays overflowed the stack when a message printed it), and values in messages
// are bounded excerpts.
TEST(JsonFields, DeepNestingIsRejectedAndMessagesStayShort) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  try {
    parse_json_text(deep, "deep.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "deep.json");
    EXPECT_NE(std::string(e.what()).find("nested deeper than 64"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(parse_json_text(std::string(60, '[') + std::string(60, ']'), "ok.json"));
  nlohmann::json big = nlohmann::json::array();
  for (int i = 0; i < 10000; ++i) big.push_back(i);
  const nlohmann::json document{{"x", big}};
  const JsonFields f(document, "big.json", "");
  try {
    f.number("x");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_LE(e.value().size(), 80u);
  }
}

// Unknown keys name the nearest known one when it is close (a few edits, or one
// name inside the other); missing fields name a present key that looks like them.
TEST(JsonFields, UnknownAndMissingKeysSuggestTheNearOnes) {
  auto problem_of = [](const nlohmann::json& doc, const std::function<void(const JsonFields&)>& read) {
    const JsonFields f(doc, "t.json", "");
    try {
      read(f);
      f.reject_unknown_keys();
    } catch (const InputError& e) {
      return e.problem();
    }
    return std::string("no error");
  };
  auto speed_and_radius = [](const JsonFields& f) { f.number("speed_limit_kmh", 50.0), f.number("radius", 1.0); };
  EXPECT_EQ(problem_of({{"speed_limt_kmh", 50}}, speed_and_radius), "unknown key (did you mean \"speed_limit_kmh\"?)");
  EXPECT_EQ(problem_of({{"radious", 5}}, speed_and_radius), "unknown key (did you mean \"radius\"?)");
  EXPECT_EQ(problem_of({{"colour", 5}}, speed_and_radius), "unknown key (is it misspelt?)");
  auto angle = [](const JsonFields& f) { f.number("angle_deg"); };
  EXPECT_EQ(problem_of({{"sweep_angle_deg", 90}}, angle),
            "required field is missing (is \"sweep_angle_deg\" a misspelling of it?)");
  EXPECT_EQ(problem_of({{"zz", 90}}, angle), "required field is missing");
}

// A clamped cubic spline reproduces a cubic polynomial given its end slopes (value, slope and curvature).
TEST(CubicSpline, ReproducesACubicExactly) {
  auto p = [](double x) { return 1.0 + 2.0 * x - x * x + 0.5 * x * x * x; };
  auto dp = [](double x) { return 2.0 - 2.0 * x + 1.5 * x * x; };
  const std::vector<double> knots{-1.0, -0.2, 0.5, 0.6, 2.0, 3.5};
  std::vector<double> values;
  for (double x : knots) values.push_back(p(x));
  const calmride::core::CubicSpline spline(knots, values, dp(knots.front()), dp(knots.back()));
  for (double x = -1.0; x <= 3.5; x += 0.0625) EXPECT_NEAR(spline(x), p(x), 1e-12) << x;
  double v, d1, d2;
  spline.at(4, 0.7, v, d1, d2);  // x = 2.7
  EXPECT_NEAR(d1, dp(2.7), 1e-11);
  EXPECT_NEAR(d2, -2.0 + 3.0 * 2.7, 1e-11);
  EXPECT_NEAR(spline(10.0), p(3.5), 1e-12);  // clamped to the knots
  EXPECT_THROW(calmride::core::CubicSpline({0.0}, {1.0}, 0.0, 0.0), std::invalid_argument);
}

// The XML readers' numbers are decimal: strtod's hexadecimal, inf and nan are not numbers of a file.
TEST(Text, FiniteNumbersAreDecimal) {
  for (const char* good : {"100", " -1.5 ", "+.5", "1.", "2e3", "1.25E-2\n", "0"})
    EXPECT_TRUE(core::finite_number(good).has_value()) << good;
  EXPECT_DOUBLE_EQ(*core::finite_number(" -1.5 "), -1.5);
  EXPECT_DOUBLE_EQ(*core::finite_number("1.25E-2\n"), 0.0125);
  for (const char* bad :
       {"0x64", "0X1p3", "inf", "-infinity", "nan", "", " ", ".", "1e", "1e+", "--1", "1,5", "1 2", "1e400", "e5", "+"})
    EXPECT_FALSE(core::finite_number(bad).has_value()) << bad;
}
