// graspd: grasp synthesis, scoring and shake tests over gRPC. See server/server_main.h.
#include "server/server_main.h"

int main(int argc, char** argv) { return graspd::server::RunServerMain(argc, argv, graspd::server::ServerKind::kGraspd); }
