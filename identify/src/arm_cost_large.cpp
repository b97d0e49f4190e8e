// ArmCost for arms of four to six joints (arm_cost.h); arm_cost_small.cpp holds one to three.
#include "arm_cost.h"

namespace smc::identify::detail {

ceres::CostFunction* make_arm_cost_large(int n, const ArmRolloutSetup& setup,
                                         const ArmFitLog& log) {
  switch (n) {
    case 4:
      return new ArmCost<4>(setup, log);
    case 5:
      return new ArmCost<5>(setup, log);
    case 6:
      return new ArmCost<6>(setup, log);
    default:
      return nullptr;
  }
}

}  // namespace smc::identify::detail
