#include "markerservo/servo_controller.hpp"

#include "markerservo/core/error.hpp"
#include "markerservo/shaping/twist_shaping.hpp"

namespace markerservo {

ServoController::ServoController(const Config& config)
    : ServoController(config, make_detector(config.board, config.camera)) {}

ServoController::ServoController(const Config& config, std::unique_ptr<Detector> detector)
    : config_(config),
      detector_(std::move(detector)),
      law_(make_control_law(config.servo, config.camera, config.board)) {}

ServoOutput ServoController::update(const cv::Mat& frame) {
  if (!detector_) throw Error("ServoController: made without a detector; give it detections");
  return update(detector_->detect(frame));
}

ServoOutput ServoController::update(const Detection& detection) {
  ServoOutput out;
  out.detection = detection;
  const LawResult r = law_->displacement(detection);
  out.status = r.status;
  out.points = r.points;
  if (r.status == LawStatus::ok && r.displacement.allFinite()) {
    out.displacement = r.displacement;
    out.twist = shape_twist(r.displacement, config_.servo, config_.limits);
  } else if (r.status == LawStatus::ok) {
    out.status = LawStatus::singular;  // never pass a NaN on
  }
  do_set_target_ = out.valid();
  last_ = out;
  return out;
}

bool ServoController::arm() { return arm(last_.detection); }

bool ServoController::arm(const Detection& detection) {
  if (!law_->arm(detection)) return false;
  armed_detection_ = detection;
  return true;
}

void ServoController::disarm() {
  law_->disarm();
  armed_detection_.reset();
}

bool ServoController::armed() const { return law_->armed(); }

Vector6d ServoController::to_robot(const Vector6d& twist_camera) const {
  return map_axes(config_.axes, twist_camera);
}

Eigen::Isometry3d ServoController::new_position(const cv::Mat& frame,
                                                const Eigen::Isometry3d& current, double period_s) {
  const ServoOutput out = update(frame);
  if (!out.valid() || !(period_s > 0)) {
    do_set_target_ = false;
    return current;
  }
  Vector6d t = to_robot(out.twist);
  const double v = t.head<3>().norm(), w = t.tail<3>().norm();
  if (v > config_.limits.linear_speed) t.head<3>() *= config_.limits.linear_speed / v;
  if (w > config_.limits.angular_speed) t.tail<3>() *= config_.limits.angular_speed / w;
  Eigen::Isometry3d target = current;
  target.translation() += t.head<3>() * period_s;
  target.linear() = exp_so3(t.tail<3>() * period_s) * current.linear();
  return target;
}

}  // namespace markerservo
