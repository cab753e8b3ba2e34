// Times Pinocchio's rnea, crba, aba and computeJointJacobians on a URDF with the state scheme
// and timing loop of `gid model bench` (64 seeded random states; median over batches of the
// per-call time; batches scaled to a time budget), and prints one JSON object:
//   {"urdf", "base", "nq", "nv", "<algo>": {"median_ns", "batches", "calls_per_batch"}, ...}
// "crba" and "aba" are timed in both of Pinocchio's conventions ("crba_local", "crba_world",
// "aba_local", "aba_world"); "crba" / "aba" is the faster of the two (the anchor).
//
// Built and run by tools/pinocchio_bench.py (g++ -O3 -march=native against the headers of the
// `pin` wheel: the algorithm templates are instantiated here, at these flags, not taken from the
// wheel's shared library). Nothing is linked from the wheel: a pinocchio::Model built by the
// wheel's library would have the memory layout of the wheel's flags, not of these (Eigen's
// alignment), so the script loads the URDF with the wheel's Python module and writes the model
// as a joint table that this program rebuilds with addJoint / appendBodyToJoint.
// Usage: pinocchio_bench MODEL.txt fixed|free BUDGET_S BATCHES (the table's format: see
// `dump_model` in pinocchio_bench.py).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/multibody.hpp"
#include <fstream>
#include <sstream>

namespace pin = pinocchio;

struct Timing {
  double median_ns;
  int batches;
  int calls;
};

// The loop of gid's `time_median` (crates/cli/src/model_cmd.rs): one cold call estimates the
// cost, then batches of up to n calls (one per state) sized to the budget.
template <typename F>
Timing time_median(int batches, int n, double budget, F f) {
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::duration d) { return std::chrono::duration<double>(d).count(); };
  auto t0 = clk::now();
  f(0);
  double est = std::max(secs(clk::now() - t0), 1e-9);
  double per_batch = budget / batches;
  int calls = std::clamp(static_cast<int>(std::floor(per_batch / est)), 1, n);
  batches = std::clamp(static_cast<int>(std::floor(budget / (calls * est))), 1, batches);
  for (int k = 1; k < calls; ++k) f(k);
  auto start = clk::now();
  std::vector<double> per_call;
  for (int b = 0; b < batches; ++b) {
    auto t = clk::now();
    for (int k = 0; k < calls; ++k) f(k);
    per_call.push_back(secs(clk::now() - t) * 1e9 / calls);
    if (secs(clk::now() - start) > 2 * budget) break;
  }
  std::sort(per_call.begin(), per_call.end());
  return {per_call[per_call.size() / 2], static_cast<int>(per_call.size()), calls};
}

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s URDF fixed|free BUDGET_S BATCHES\n", argv[0]);
    return 2;
  }
  const std::string urdf = argv[1], base = argv[2];
  const double budget = std::atof(argv[3]);
  const int batches = std::atoi(argv[4]);
  pin::Model model;
  {
    std::ifstream in(urdf);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", urdf.c_str());
      return 2;
    }
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string name, kind;
      int parent;
      double r[9], t[3], ax[3], mass, c[3], in6[6], lo, hi;
      ls >> name >> kind >> parent;
      for (double& x : r) ls >> x;
      for (double& x : t) ls >> x;
      for (double& x : ax) ls >> x;
      ls >> mass;
      for (double& x : c) ls >> x;
      for (double& x : in6) ls >> x;
      ls >> lo >> hi;
      if (!ls) {
        std::fprintf(stderr, "bad model line: %s\n", line.c_str());
        return 2;
      }
      Eigen::Matrix3d rot;
      rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
      const pin::SE3 placement(rot, Eigen::Vector3d(t[0], t[1], t[2]));
      const Eigen::Vector3d axis(ax[0], ax[1], ax[2]);
      pin::JointIndex id;
      if (kind == "JointModelFreeFlyer") {
        id = model.addJoint(parent, pin::JointModelFreeFlyer(), placement, name);
      } else if (kind == "JointModelRX") {
        id = model.addJoint(parent, pin::JointModelRX(), placement, name);
      } else if (kind == "JointModelRY") {
        id = model.addJoint(parent, pin::JointModelRY(), placement, name);
      } else if (kind == "JointModelRZ") {
        id = model.addJoint(parent, pin::JointModelRZ(), placement, name);
      } else if (kind == "JointModelRevoluteUnaligned") {
        id = model.addJoint(parent, pin::JointModelRevoluteUnaligned(axis), placement, name);
      } else if (kind == "JointModelPX") {
        id = model.addJoint(parent, pin::JointModelPX(), placement, name);
      } else if (kind == "JointModelPY") {
        id = model.addJoint(parent, pin::JointModelPY(), placement, name);
      } else if (kind == "JointModelPZ") {
        id = model.addJoint(parent, pin::JointModelPZ(), placement, name);
      } else if (kind == "JointModelPrismaticUnaligned") {
        id = model.addJoint(parent, pin::JointModelPrismaticUnaligned(axis), placement, name);
      } else {
        std::fprintf(stderr, "joint %s: kind %s is not handled\n", name.c_str(), kind.c_str());
        return 2;
      }
      Eigen::Matrix3d inertia;
      inertia << in6[0], in6[1], in6[3], in6[1], in6[2], in6[4], in6[3], in6[4], in6[5];
      model.appendBodyToJoint(id, pin::Inertia(mass, Eigen::Vector3d(c[0], c[1], c[2]), inertia),
                              pin::SE3::Identity());
      if (model.joints[id].nq() == 1) {
        model.lowerPositionLimit[model.joints[id].idx_q()] = lo;
        model.upperPositionLimit[model.joints[id].idx_q()] = hi;
      }
    }
  }
  (void)base;
  // Rigid-body terms only, as in gid's comparison fixtures.
  model.armature.setZero();
  model.damping.setZero();
  model.friction.setZero();
  pin::Data data(model);

  // gid's `random_configuration` scheme: bounded 1-DOF joints uniform within their limits,
  // unbounded ones in [-pi, pi]; a free joint's position in [-1, 1]^3 and a uniform unit
  // quaternion (Shoemake); v, a, tau uniform in [-1, 1].
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uni = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const int n = 64;
  std::vector<Eigen::VectorXd> qs, vs, as, taus;
  for (int s = 0; s < n; ++s) {
    Eigen::VectorXd q(model.nq);
    for (pin::JointIndex j = 1; j < model.joints.size(); ++j) {
      const auto& jm = model.joints[j];
      const int iq = jm.idx_q(), nq = jm.nq();
      if (jm.shortname() == "JointModelFreeFlyer") {
        for (int k = 0; k < 3; ++k) q[iq + k] = uni(-1.0, 1.0);
        const double u1 = u01(rng), u2 = u01(rng), u3 = u01(rng), tau = 2.0 * M_PI;
        const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
        q[iq + 3] = a * std::sin(tau * u2);
        q[iq + 4] = a * std::cos(tau * u2);
        q[iq + 5] = b * std::sin(tau * u3);
        q[iq + 6] = b * std::cos(tau * u3);
      } else if (nq == 1) {
        double lo = model.lowerPositionLimit[iq], hi = model.upperPositionLimit[iq];
        if (!std::isfinite(hi - lo) || hi - lo > 1e10) {
          lo = -M_PI;
          hi = M_PI;
        }
        q[iq] = uni(lo, hi);
      } else if (nq == 2 && jm.nv() == 1) {
        const double th = uni(-M_PI, M_PI);
        q[iq] = std::cos(th);
        q[iq + 1] = std::sin(th);
      } else {
        std::fprintf(stderr, "joint %s: kind %s is not handled\n", model.names[j].c_str(),
                     jm.shortname().c_str());
        return 2;
      }
    }
    auto vec = [&]() {
      Eigen::VectorXd x(model.nv);
      for (int k = 0; k < model.nv; ++k) x[k] = uni(-1.0, 1.0);
      return x;
    };
    qs.push_back(q);
    vs.push_back(vec());
    as.push_back(vec());
    taus.push_back(vec());
  }

  std::vector<std::pair<std::string, Timing>> out;
  out.emplace_back("rnea", time_median(batches, n, budget, [&](int k) {
                     pin::rnea(model, data, qs[k], vs[k], as[k]);
                   }));
  out.emplace_back("crba_local", time_median(batches, n, budget, [&](int k) {
                     pin::crba(model, data, qs[k], pin::Convention::LOCAL);
                   }));
  out.emplace_back("crba_world", time_median(batches, n, budget, [&](int k) {
                     pin::crba(model, data, qs[k], pin::Convention::WORLD);
                   }));
  out.emplace_back("aba_local", time_median(batches, n, budget, [&](int k) {
                     pin::aba(model, data, qs[k], vs[k], taus[k], pin::Convention::LOCAL);
                   }));
  out.emplace_back("aba_world", time_median(batches, n, budget, [&](int k) {
                     pin::aba(model, data, qs[k], vs[k], taus[k], pin::Convention::WORLD);
                   }));
  out.emplace_back("jacobians", time_median(batches, n, budget, [&](int k) {
                     pin::computeJointJacobians(model, data, qs[k]);
                   }));
  auto pick = [&](const char* a, const char* b) {
    Timing ta{}, tb{};
    for (auto& [name, t] : out) {
      if (name == a) ta = t;
      if (name == b) tb = t;
    }
    return ta.median_ns <= tb.median_ns ? ta : tb;
  };
  out.emplace_back("crba", pick("crba_local", "crba_world"));
  out.emplace_back("aba", pick("aba_local", "aba_world"));

  std::printf("{\"urdf\": \"%s\", \"base\": \"%s\", \"nq\": %d, \"nv\": %d", urdf.c_str(),
              base.c_str(), model.nq, model.nv);
  for (auto& [name, t] : out) {
    std::printf(", \"%s\": {\"median_ns\": %.1f, \"batches\": %d, \"calls_per_batch\": %d}",
                name.c_str(), t.median_ns, t.batches, t.calls);
  }
  std::printf("}\n");
  std::fflush(stdout);
  return 0;
}
