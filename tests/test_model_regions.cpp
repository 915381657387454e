// test_model_regions.cpp: the body regions of the metrics by region (model/regions.hpp): SMPL, SMPL+H
// and SMPL-X joint names map to the regions a reader expects, and every region has a name.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "model/regions.hpp"

using skirt::model::leg_side;
using skirt::model::Region;
using skirt::model::region_name;
using skirt::model::region_of_joint;

TEST(Regions, SmplFamilyJointNames) {
  for (const char* j : {"pelvis", "spine1", "spine2", "spine3", "neck", "left_collar", "right_collar"})
    EXPECT_EQ(region_of_joint(j), Region::kTorso) << j;
  for (const char* j : {"left_hip", "right_hip"}) EXPECT_EQ(region_of_joint(j), Region::kUpperLegs) << j;
  for (const char* j : {"left_knee", "right_ankle", "left_foot", "right_foot"})
    EXPECT_EQ(region_of_joint(j), Region::kLowerLegs) << j;
  for (const char* j : {"left_shoulder", "right_elbow", "left_wrist", "right_hand", "left_index1", "right_thumb3",
                        "left_pinky2", "right_ring1", "left_middle3"})
    EXPECT_EQ(region_of_joint(j), Region::kArms) << j;
  for (const char* j : {"head", "jaw", "left_eye_smplhf", "right_eye"})
    EXPECT_EQ(region_of_joint(j), Region::kHead) << j;
}

TEST(Regions, NamesAreDistinct) {
  std::set<std::string> names;
  for (int r = 0; r < skirt::model::kRegionCount; ++r) names.insert(region_name(static_cast<Region>(r)));
  EXPECT_EQ(names.size(), static_cast<size_t>(skirt::model::kRegionCount));
  EXPECT_EQ(names.count("?"), 0u);
}

TEST(Regions, LegSides) {
  for (const char* j : {"left_hip", "left_knee", "left_ankle", "left_foot"}) EXPECT_EQ(leg_side(j), 1) << j;
  for (const char* j : {"right_hip", "right_knee", "right_ankle", "right_foot"}) EXPECT_EQ(leg_side(j), -1) << j;
  for (const char* j : {"pelvis", "left_shoulder", "right_wrist", "head", "left_collar"})
    EXPECT_EQ(leg_side(j), 0) << j;
}

TEST(Regions, DominantJoint) {
  using skirt::model::dominant_joint;
  const float row[] = {0.1f, 0.6f, 0.3f};
  EXPECT_EQ(dominant_joint(row, 3), 1);
  const float tie[] = {0.2f, 0.4f, 0.4f};
  EXPECT_EQ(dominant_joint(tie, 3), 1);  // the first of equal maxima
  // Channel-first [J=3][Q=2]: query 0's weights are 0.7 0.2 0.1, query 1's 0.1 0.2 0.7.
  const float cols[] = {0.7f, 0.1f, 0.2f, 0.2f, 0.1f, 0.7f};
  EXPECT_EQ(dominant_joint(&cols[0], 3, 2), 0);
  EXPECT_EQ(dominant_joint(&cols[1], 3, 2), 2);
  EXPECT_EQ(dominant_joint(row, 1), 0);
}
