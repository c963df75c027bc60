#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include "models/metric/lmnn.h"
using namespace graspd::models;
// Fits the diagonal LMNN of models/metric/lmnn.h on rows "group,label,z_0..z_D-1" (a model's stored
// standardized demonstrations) and prints steps, convergence and the loss; for the analyses in README.md.
int main(int argc, char** argv) {
  // argv[1]: csv rows "g,y,z0..zD-1"; argv[2]: max_iterations; argv[3]: tolerance; argv[4]: max pairs; argv[5] out weights
  std::ifstream in(argv[1]); std::string line; std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) { std::stringstream ss(line); std::string c; std::vector<double> r; while (std::getline(ss, c, ',')) r.push_back(std::stod(c)); rows.push_back(r); }
  const int n = rows.size(), D = rows[0].size() - 2;
  Eigen::MatrixXd X(n, D); Eigen::VectorXi y(n), g(n);
  for (int i = 0; i < n; ++i) { g[i] = rows[i][0]; y[i] = rows[i][1]; for (int d = 0; d < D; ++d) X(i, d) = rows[i][2 + d]; }
  LmnnOptions o; o.max_iterations = std::atoi(argv[2]); o.tolerance = std::atof(argv[3]); o.max_impostor_pairs = std::atoll(argv[4]);
  o.seed = 2026 + 1; if (getenv("INC")) o.step_increase = atof(getenv("INC")); if (getenv("DEC")) o.step_decrease = atof(getenv("DEC"));
  auto r = FitLmnnDiagonal(X, y, o, g);
  if (!r.ok()) { std::printf("%s\n", std::string(r.status().message()).c_str()); return 1; }
  std::printf("iterations %d refreshes %d converged %d active %lld losses %zu first %.6g last %.6g\n", r->iterations, r->refreshes,
              (int)r->converged, (long long)r->active_triplets, r->loss_history.size(), r->loss_history.front(), r->loss_history.back());
  for (size_t i = 0; i < r->loss_history.size(); i += std::max<size_t>(1, r->loss_history.size() / 10)) std::printf("  %zu %.6g\n", i, r->loss_history[i]);
  std::ofstream out(argv[5]); for (int d = 0; d < D; ++d) out << r->diagonal[d] << "\n";
}
