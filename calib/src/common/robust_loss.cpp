#include "gantrycal/calib/common/robust_loss.h"

namespace gantrycal::calib {

const char* robustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::none: return "none";
    case RobustLoss::huber: return "huber";
    case RobustLoss::tukey: return "tukey";
  }
  return "unknown";
}

double defaultLossThreshold(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::none: return 0.0;
    case RobustLoss::huber: return 3.0;
    case RobustLoss::tukey: return 6.0;
  }
  return 0.0;
}

double robustWeight(RobustLoss loss, double z, double c) {
  switch (loss) {
    case RobustLoss::none:
      return 1.0;
    case RobustLoss::huber:
      return z <= c ? 1.0 : c / z;
    case RobustLoss::tukey: {
      if (z >= c) return 0.0;
      const double u = 1.0 - (z / c) * (z / c);
      return u * u;
    }
  }
  return 1.0;
}

}  // namespace gantrycal::calib
