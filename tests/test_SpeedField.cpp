// The curvature measures and their parameters (SpeedField.h).
#include <vdbseg/Error.h>
#include <vdbseg/SpeedField.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace {

using namespace vdbseg;

// Three points at scale R = 1: a concave crease (-k2 R = 0.6), a convex edge
// (k1 R = 1.1) and a smooth convex limb (k1 R = 0.4, k2 R = 0.2).
const std::vector<float> kK1{0.05f, 1.1f, 0.4f};
const std::vector<float> kK2{-0.6f, 0.f, 0.2f};

TEST(SpeedField, CreaseMeasureSubtractsItsOffsets)
{
    const std::vector<float> byDefault =
        computeCurvatureMeasure(CurvatureMeasure::Crease, kK1, kK2, 1.f);
    EXPECT_FLOAT_EQ(byDefault[0], 0.6f - CreaseOffsets{}.concave);
    EXPECT_FLOAT_EQ(byDefault[1], 1.1f - CreaseOffsets{}.convex);
    EXPECT_FLOAT_EQ(byDefault[2], 0.f) << "a limb below the convex offset is smooth";

    const std::vector<float> shifted =
        computeCurvatureMeasure(CurvatureMeasure::Crease, kK1, kK2, 1.f, CreaseOffsets{0.f, 0.3f});
    EXPECT_FLOAT_EQ(shifted[0], 0.6f);
    EXPECT_FLOAT_EQ(shifted[1], 0.8f);
    EXPECT_NEAR(shifted[2], 0.1f, 1e-6f);

    // The other measures do not depend on the offsets.
    EXPECT_EQ(computeCurvatureMeasure(CurvatureMeasure::Concave, kK1, kK2, 1.f, CreaseOffsets{0.f, 0.f}),
              computeCurvatureMeasure(CurvatureMeasure::Concave, kK1, kK2, 1.f));
}

TEST(SpeedField, InvalidCreaseOffsetsAreRefused)
{
    for (const CreaseOffsets offsets : {CreaseOffsets{-0.1f, 0.5f}, CreaseOffsets{0.1f, 2.5f},
                                        CreaseOffsets{NAN, 0.5f}}) {
        EXPECT_THROW(validateCreaseOffsets(offsets), ParameterError);
        EXPECT_THROW(computeCurvatureMeasure(CurvatureMeasure::Crease, kK1, kK2, 1.f, offsets),
                     ParameterError);
    }
    EXPECT_NO_THROW(validateCreaseOffsets(CreaseOffsets{}));
}

} // namespace
