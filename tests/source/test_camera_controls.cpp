#include <gtest/gtest.h>

#include <map>
#include <opencv2/videoio.hpp>
#include <vector>

#include "markerservo/source/camera_controls.hpp"

namespace markerservo {
namespace {

/// A camera driver as V4L2 drivers behave: it refuses a manual exposure, white balance or
/// focus while the automatic mode is on, clamps values to its range and rounds the white
/// balance to its step; unknown properties are refused and read 0.
class FakeDriver final : public CaptureProperties {
 public:
  FakeDriver() {
    values_ = {{cv::CAP_PROP_AUTO_EXPOSURE, 3},
               {cv::CAP_PROP_EXPOSURE, 156},
               {cv::CAP_PROP_GAIN, 0},
               {cv::CAP_PROP_AUTO_WB, 1},
               {cv::CAP_PROP_WB_TEMPERATURE, 4600}};
  }
  bool set(int id, double value) override {
    sets.push_back(id);
    const auto it = values_.find(id);
    if (it == values_.end()) return false;
    if (id == cv::CAP_PROP_EXPOSURE && values_[cv::CAP_PROP_AUTO_EXPOSURE] != 1) return false;
    if (id == cv::CAP_PROP_WB_TEMPERATURE && values_[cv::CAP_PROP_AUTO_WB] != 0) return false;
    if (id == cv::CAP_PROP_EXPOSURE) value = std::clamp(value, 3.0, 2047.0);
    if (id == cv::CAP_PROP_WB_TEMPERATURE) value = 10 * std::round(value / 10);
    it->second = value;
    return true;
  }
  double get(int id) const override {
    const auto it = values_.find(id);
    return it == values_.end() ? 0 : it->second;
  }
  std::vector<int> sets;

 private:
  std::map<int, double> values_;
};

TEST(CameraControls, NothingSetLeavesTheDriverAlone) {
  FakeDriver driver;
  EXPECT_TRUE(apply_camera_controls(driver, {}).empty());
  EXPECT_TRUE(driver.sets.empty());
  EXPECT_EQ(describe_controls({}), "");
}

// Automatic modes go first, so the manual values that follow are taken; each is read back.
TEST(CameraControls, AutomaticModesOffFirstThenTheValuesReadBack) {
  FakeDriver driver;
  CameraControls c;
  c.exposure = 5000;  // beyond the driver's range: clamped
  c.auto_exposure = false;
  c.white_balance_k = 4603;
  c.auto_white_balance = false;
  c.gain = 12;
  const std::vector<ControlOutcome> out = apply_camera_controls(driver, c);
  EXPECT_EQ(driver.sets, (std::vector<int>{cv::CAP_PROP_AUTO_EXPOSURE, cv::CAP_PROP_AUTO_WB,
                                           cv::CAP_PROP_EXPOSURE, cv::CAP_PROP_GAIN,
                                           cv::CAP_PROP_WB_TEMPERATURE}));
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[0].key, "camera.auto_exposure");
  EXPECT_DOUBLE_EQ(out[0].read_back, 1);  // V4L2_EXPOSURE_MANUAL
  EXPECT_TRUE(out[0].accepted && out[0].matches);
  EXPECT_TRUE(out[2].accepted);
  EXPECT_FALSE(out[2].matches);
  EXPECT_DOUBLE_EQ(out[2].read_back, 2047);
  EXPECT_EQ(describe_controls(out),
            "camera.auto_exposure = off: accepted (reads 1); camera.auto_white_balance = off: "
            "accepted (reads 0); camera.exposure = 5000: accepted, but the driver changed it "
            "(reads 2047); camera.gain = 12: accepted (reads 12); camera.white_balance_k = "
            "4603 K: accepted, but the driver changed it (reads 4600)");
}

// A manual value while the automatic mode stays on, and a control the driver lacks, are
// refused and said so, with what the driver reads.
TEST(CameraControls, RefusalsAreReported) {
  FakeDriver driver;
  CameraControls c;
  c.exposure = 100;
  c.autofocus = false;
  const std::vector<ControlOutcome> out = apply_camera_controls(driver, c);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out[0].accepted);
  EXPECT_FALSE(out[1].accepted);
  EXPECT_EQ(describe_controls(out),
            "camera.autofocus = off: refused (reads 0); camera.exposure = 100: refused (reads "
            "156)");
  CameraControls on;
  on.auto_exposure = true;
  const std::vector<ControlOutcome> auto_on = apply_camera_controls(driver, on);
  ASSERT_EQ(auto_on.size(), 1u);
  EXPECT_DOUBLE_EQ(auto_on[0].read_back, 3);  // V4L2_EXPOSURE_APERTURE_PRIORITY
  EXPECT_TRUE(auto_on[0].matches);
}

}  // namespace
}  // namespace markerservo
