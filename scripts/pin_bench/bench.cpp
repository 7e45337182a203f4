// Pinocchio C++ timing of the default robot (robots/s500-2dof.toml, rebuilt here by hand):
// ABA, CRBA, RNEA, and CRBA + nonLinearEffects + LDLT solve (what uam's forward_dynamics does).
// Build and run: scripts/pin_bench/run.sh (nothing built is committed).
#include <chrono>
#include <cstdio>
#include <limits>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

namespace pin = pinocchio;

static pin::Model default_robot() {
  pin::Model model;
  auto ff = model.addJoint(0, pin::JointModelFreeFlyer(), pin::SE3::Identity(), "base");
  model.appendBodyToJoint(ff, pin::Inertia(2.3, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.03, 0.03, 0.05).asDiagonal()));
  auto j1 = model.addJoint(ff, pin::JointModelRX(), pin::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.10, 0, -0.05)), "joint1");
  model.appendBodyToJoint(j1, pin::Inertia(0.09, Eigen::Vector3d(0, 0, -0.025), Eigen::Vector3d(2.5e-5, 2.5e-5, 1.5e-5).asDiagonal()));
  auto j2 = model.addJoint(j1, pin::JointModelRY(), pin::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.05)), "joint2");
  model.appendBodyToJoint(j2, pin::Inertia(0.12, Eigen::Vector3d(0.15, 0, 0), Eigen::Vector3d(1e-5, 9e-4, 9e-4).asDiagonal()));
  return model;
}

template <class F> static double min_ns(F f) {
  double best = std::numeric_limits<double>::max();
  for (int b = 0; b < 300; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 2000; ++i) f();
    double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / 2000.0;
    if (ns < best) best = ns;
  }
  return best;
}

int main() {
  pin::Model model = default_robot();
  pin::Data data(model);
  Eigen::VectorXd q(model.nq), v(model.nv), tau(model.nv);
  q << 0.3, 0, 1.2, 0.0, 0.0, 0.0, 1.0, 0.3, -0.5;
  q.segment<4>(3) = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())).coeffs();
  v << 0.3, -0.1, 0.2, 0.5, -0.4, 0.3, 1.0, -0.7;
  tau.setZero();
  tau[2] = 25.0;
  volatile double sink = 0;
  double aba = min_ns([&] { pin::aba(model, data, q, v, tau); sink = data.ddq[0]; });
  double crba = min_ns([&] { pin::crba(model, data, q); sink = data.M(0, 0); });
  double rnea = min_ns([&] { pin::nonLinearEffects(model, data, q, v); sink = data.nle[0]; });
  Eigen::LDLT<Eigen::MatrixXd> ldlt(model.nv);
  Eigen::VectorXd a(model.nv);
  double fd = min_ns([&] {
    pin::crba(model, data, q);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    pin::nonLinearEffects(model, data, q, v);
    ldlt.compute(data.M);
    a = ldlt.solve(tau - data.nle);
    sink = a[0];
  });
  std::printf("pinocchio %s, nv = %d (min over 300 batches of 2000 calls)\n", PINOCCHIO_VERSION, model.nv);
  std::printf("aba                         %7.1f ns\n", aba);
  std::printf("crba                        %7.1f ns\n", crba);
  std::printf("nonLinearEffects (rnea)     %7.1f ns\n", rnea);
  std::printf("crba + nle + LDLT solve     %7.1f ns\n", fd);
  (void)sink;
  return 0;
}
