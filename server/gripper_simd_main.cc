// gripper-simd: the ODE shake-test service (grasp.v1.GripperSim) on its own. See server/server_main.h.
#include "server/server_main.h"

int main(int argc, char** argv) {
  return graspd::server::RunServerMain(argc, argv, graspd::server::ServerKind::kGripperSimd);
}
