// ArmCost for arms of one to three joints (arm_cost.h); arm_cost_large.cpp holds four to six.
#include "arm_cost.h"

namespace smc::identify::detail {

ceres::CostFunction* make_arm_cost_small(int n, const ArmRolloutSetup& setup,
                                         const ArmFitLog& log) {
  switch (n) {
    case 1:
      return new ArmCost<1>(setup, log);
    case 2:
      return new ArmCost<2>(setup, log);
    case 3:
      return new ArmCost<3>(setup, log);
    default:
      return nullptr;
  }
}

ceres::CostFunction* make_arm_cost(int n, const ArmRolloutSetup& setup, const ArmFitLog& log) {
  return n <= 3 ? make_arm_cost_small(n, setup, log) : make_arm_cost_large(n, setup, log);
}

}  // namespace smc::identify::detail
