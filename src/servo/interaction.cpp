#include "markerservo/servo/interaction.hpp"

namespace markerservo {

Eigen::Matrix<double, 2, 6> point_interaction(const Eigen::Vector2d& s, double Z) {
  const double x = s.x(), y = s.y();
  Eigen::Matrix<double, 2, 6> L;
  L << -1 / Z, 0, x / Z, x * y, -(1 + x * x), y,  //
      0, -1 / Z, y / Z, 1 + y * y, -x * y, -x;
  return L;
}

void stack_interaction(const PointFeatures& current, const PointFeatures& desired, const int* ids,
                       int n, InteractionAt at, Eigen::MatrixXd& L, Eigen::VectorXd& e) {
  L.resize(2 * n, 6);
  e.resize(2 * n);
  for (int k = 0; k < n; ++k) {
    const int i = ids[k];
    switch (at) {
      case InteractionAt::current:
        L.middleRows<2>(2 * k) = point_interaction(current.s[i], current.Z[i]);
        break;
      case InteractionAt::desired:
        L.middleRows<2>(2 * k) = point_interaction(desired.s[i], desired.Z[i]);
        break;
      case InteractionAt::mean:
        L.middleRows<2>(2 * k) = 0.5 * (point_interaction(current.s[i], current.Z[i]) +
                                        point_interaction(desired.s[i], desired.Z[i]));
        break;
    }
    e.segment<2>(2 * k) = current.s[i] - desired.s[i];
  }
}

Vector6d twist_about(const Vector6d& twist_origin, const Eigen::Vector3d& centre) {
  Vector6d t = twist_origin;
  t.head<3>() += twist_origin.tail<3>().cross(centre);
  return t;
}

}  // namespace markerservo
