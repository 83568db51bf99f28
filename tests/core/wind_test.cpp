#include "core/wind.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"

namespace touchdown::core {
namespace {

using ::testing::HasSubstr;

constexpr double kTol_mps = 1e-12;  // linear interpolation of exactly representable values: rounding only

WindProfile three_point_profile() {
  WindProfile p;
  p.altitude_m = {0.0, 1000.0, 3000.0};
  p.v_wind_N_mps = {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(10.0, -4.0, 0.0),
                    Eigen::Vector3d(30.0, 0.0, 2.0)};
  return p;
}

TEST(WindProfile, CalmIsZeroEverywhere) {
  const WindProfile p = WindProfile::calm();
  EXPECT_NO_THROW(p.validate("test"));
  EXPECT_EQ(p.at(-100.0), Eigen::Vector3d::Zero());
  EXPECT_EQ(p.at(12345.0), Eigen::Vector3d::Zero());
}

TEST(WindProfile, SteadyIsConstant) {
  const Eigen::Vector3d v_wind_N_mps(3.0, -7.0, 0.5);
  const WindProfile p = WindProfile::steady(v_wind_N_mps);
  EXPECT_NO_THROW(p.validate("test"));
  EXPECT_EQ(p.at(-5000.0), v_wind_N_mps);
  EXPECT_EQ(p.at(0.0), v_wind_N_mps);
  EXPECT_EQ(p.at(80000.0), v_wind_N_mps);
}

TEST(WindProfile, InterpolatesLinearlyBetweenPoints) {
  const WindProfile p = three_point_profile();
  EXPECT_TRUE(p.at(500.0).isApprox(Eigen::Vector3d(5.0, -2.0, 0.0), kTol_mps));
  EXPECT_TRUE(p.at(2000.0).isApprox(Eigen::Vector3d(20.0, -2.0, 1.0), kTol_mps));
  EXPECT_TRUE(p.at(2500.0).isApprox(Eigen::Vector3d(25.0, -1.0, 1.5), kTol_mps));
}

TEST(WindProfile, ReturnsPointValuesAtBreakpoints) {
  const WindProfile p = three_point_profile();
  for (std::size_t i = 0; i < p.altitude_m.size(); ++i) {
    EXPECT_TRUE(p.at(p.altitude_m[i]).isApprox(p.v_wind_N_mps[i], kTol_mps)) << i;
  }
}

TEST(WindProfile, HoldsEndValuesBeyondTheEnds) {
  const WindProfile p = three_point_profile();
  EXPECT_EQ(p.at(-1.0), p.v_wind_N_mps.front());
  EXPECT_EQ(p.at(-1.0e6), p.v_wind_N_mps.front());
  EXPECT_EQ(p.at(3000.001), p.v_wind_N_mps.back());
  EXPECT_EQ(p.at(1.0e6), p.v_wind_N_mps.back());
}

TEST(WindProfile, FindsTheSegmentOfEveryAltitudeOfADozenPointProfile) {
  // The segment is found by counting the points at or below the altitude (session 21; a binary
  // search before): on a 12-point profile, at every point, just above and below each, and midway,
  // the value is the segment's linear interpolation; a NaN altitude gives NaN.
  WindProfile p;
  for (int k = 0; k < 12; ++k) {
    p.altitude_m.push_back(k == 0 ? 0.0 : 10.0 * std::pow(2.3, k));
    p.v_wind_N_mps.emplace_back(3.0 * k, -1.0 * k * k, 0.5);
  }
  for (std::size_t k = 0; k + 1 < p.altitude_m.size(); ++k) {
    const double z0 = p.altitude_m[k], z1 = p.altitude_m[k + 1];
    for (const double f : {0.0, 1e-9, 0.5, 1.0 - 1e-9}) {
      const double z = z0 + f * (z1 - z0);
      const Eigen::Vector3d expected = p.v_wind_N_mps[k] + (z - z0) / (z1 - z0) * (p.v_wind_N_mps[k + 1] - p.v_wind_N_mps[k]);
      EXPECT_TRUE(p.at(z).isApprox(expected, 1e-12)) << k << " " << f;
    }
  }
  EXPECT_EQ(p.at(p.altitude_m.back()), p.v_wind_N_mps.back());
  EXPECT_TRUE(p.at(std::numeric_limits<double>::quiet_NaN()).array().isNaN().all());
}

TEST(WindProfile, RejectsSizeMismatchNamingWhere) {
  WindProfile p = three_point_profile();
  p.v_wind_N_mps.pop_back();
  try {
    p.validate("campaign.toml: wind");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("campaign.toml: wind"));
    EXPECT_THAT(e.what(), HasSubstr("altitude_m has 3 entries but v_wind_N_mps has 2"));
  }
}

TEST(WindProfile, RejectsNonIncreasingAltitudes) {
  WindProfile p = three_point_profile();
  p.altitude_m[2] = 1000.0;
  try {
    p.validate("wind.csv");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("wind.csv: altitude_m[2] = 1000 is not greater than altitude_m[1] = 1000"));
  }
}

TEST(WindProfile, RejectsNonFiniteValuesAndListsAllProblems) {
  WindProfile p = three_point_profile();
  p.altitude_m[0] = std::numeric_limits<double>::quiet_NaN();
  p.v_wind_N_mps[2].y() = std::numeric_limits<double>::infinity();
  try {
    p.validate("wind.csv");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("2 problems"));
    EXPECT_THAT(e.what(), HasSubstr("altitude_m[0] = nan: expected a finite number"));
    EXPECT_THAT(e.what(), HasSubstr("v_wind_N_mps[2] = (30, inf, 2): expected finite components"));
  }
}

TEST(WindProfile, RejectsEmptyProfile) {
  const WindProfile p;
  EXPECT_THROW(p.validate("wind"), InputError);
  EXPECT_THROW(p.at(0.0), std::logic_error);
}

TEST(WindFromMeteorological, WindFromNorthBlowsSouth) {
  const Eigen::Vector3d v_wind_N_mps = wind_N_from_meteorological(10.0, 0.0);
  EXPECT_LT(v_wind_N_mps.x(), 0.0);
  EXPECT_TRUE(v_wind_N_mps.isApprox(Eigen::Vector3d(-10.0, 0.0, 0.0), kTol_mps));
}

TEST(WindFromMeteorological, CompassDirections) {
  constexpr double kDirTol_mps = 1e-12;  // cos(90 deg) = 6e-17 in double precision, times 5 m/s, with margin
  // From the east (090): toward the west, v_e < 0. From the south (180): toward the north.
  const Eigen::Vector3d from_east = wind_N_from_meteorological(5.0, 90.0);
  EXPECT_NEAR(from_east.x(), 0.0, kDirTol_mps);
  EXPECT_NEAR(from_east.y(), -5.0, kDirTol_mps);
  const Eigen::Vector3d from_south = wind_N_from_meteorological(5.0, 180.0);
  EXPECT_NEAR(from_south.x(), 5.0, kDirTol_mps);
  const Eigen::Vector3d from_southwest = wind_N_from_meteorological(std::sqrt(2.0), 225.0);
  EXPECT_NEAR(from_southwest.x(), 1.0, kDirTol_mps);  // toward the north-east
  EXPECT_NEAR(from_southwest.y(), 1.0, kDirTol_mps);
  EXPECT_EQ(from_southwest.z(), 0.0);
}

TEST(WindFromMeteorological, RejectsNegativeSpeed) {
  EXPECT_THROW(wind_N_from_meteorological(-1.0, 0.0), std::logic_error);
  EXPECT_THROW(wind_N_from_meteorological(1.0, std::numeric_limits<double>::quiet_NaN()), std::logic_error);
}

}  // namespace
}  // namespace touchdown::core
