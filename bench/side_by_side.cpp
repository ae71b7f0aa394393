// The side-by-side benchmark (bench/side_by_side.py): Pinocchio's C++ and vdcgen's generated C in
// one process, with the same compiler flags, in interleaved rounds, with inputs that vary per call.
//
// This file is the same for every model and is compiled once (cached): the model comes from a
// data file that bench/side_by_side.py writes from Model.to_pinocchio() (joint kinds and axes,
// placements, inertias, gravity) together with K input sets per function, and the generated C is
// linked in through the table of a small per-model glue file (bench/side_by_side.h).
//
//   side_by_side DATA check C          outputs of every function for the first C input sets
//   side_by_side DATA time R T_US      R interleaved rounds, each function timed for about T_US us
//   side_by_side DATA count N          a few calls, then N calls of each function through
//                                      vdcb_call_<name> (for valgrind --toggle-collect)
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "side_by_side.h"

namespace {

constexpr int K = 64;   // input sets, cycled: call i uses set i % K (a power of two)

struct Reader {
  std::ifstream in;
  explicit Reader(const char* path) : in(path) {
    if (!in) throw std::runtime_error(std::string("cannot open ") + path);
  }
  std::string word() {
    std::string s;
    if (!(in >> s)) throw std::runtime_error("data file ends early");
    return s;
  }
  void expect(const char* w) {
    std::string s = word();
    if (s != w) throw std::runtime_error("data file: expected '" + std::string(w) + "', read '" + s + "'");
  }
  double num() { return std::strtod(word().c_str(), nullptr); }
  long integer() { return std::strtol(word().c_str(), nullptr, 10); }
  Eigen::VectorXd vec(long n) {
    Eigen::VectorXd v(n);
    for (long i = 0; i < n; ++i) v[i] = num();
    return v;
  }
};

pinocchio::JointModel joint_model(const std::string& kind, const Eigen::Vector3d& axis) {
  if (kind == "RX") return pinocchio::JointModelRX();
  if (kind == "RY") return pinocchio::JointModelRY();
  if (kind == "RZ") return pinocchio::JointModelRZ();
  if (kind == "PX") return pinocchio::JointModelPX();
  if (kind == "PY") return pinocchio::JointModelPY();
  if (kind == "PZ") return pinocchio::JointModelPZ();
  if (kind == "RU") return pinocchio::JointModelRevoluteUnaligned(axis[0], axis[1], axis[2]);
  if (kind == "PU") return pinocchio::JointModelPrismaticUnaligned(axis[0], axis[1], axis[2]);
  throw std::runtime_error("unknown joint kind " + kind);
}

// One generated function with its buffers and K argument vectors (one per input set).
struct Generated {
  const vdcb_function* fn = nullptr;
  std::vector<std::vector<double>> inputs;            // per input: K * nnz values
  std::vector<std::vector<const double*>> args;       // per set: the argument pointers
  std::vector<std::vector<double>> outputs;           // per output: nnz values
  std::vector<double*> res;
  std::vector<vdcb_int> iw;
  std::vector<double> w;
  int mem = 0;
};

vdcb_int nnz_of(const vdcb_int* sp) { return sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]]; }

struct Bench {
  pinocchio::Model model;
  std::unique_ptr<pinocchio::Data> data;
  std::vector<Eigen::VectorXd> q, v, a, tau;
  std::vector<pinocchio::Motion, Eigen::aligned_allocator<pinocchio::Motion>> body_v, body_a;
  Eigen::Matrix<double, 6, 10> Y;
  std::vector<Generated> gen;

  explicit Bench(const char* path) {
    Reader r(path);
    r.expect("vdcgen-side-by-side");
    r.expect("1");
    r.expect("gravity");
    Eigen::Vector3d g;
    for (int i = 0; i < 3; ++i) g[i] = r.num();
    model.gravity = pinocchio::Motion(g, Eigen::Vector3d::Zero());
    r.expect("joints");
    long nj = r.integer();
    for (long j = 0; j < nj; ++j) {
      r.expect("joint");
      std::string kind = r.word();
      long parent = r.integer();
      Eigen::Vector3d axis, p, c;
      Eigen::Matrix3d R, I;
      for (int i = 0; i < 3; ++i) axis[i] = r.num();
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) R(i, k) = r.num();
      for (int i = 0; i < 3; ++i) p[i] = r.num();
      double m = r.num();
      for (int i = 0; i < 3; ++i) c[i] = r.num();
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) I(i, k) = r.num();
      auto id = model.addJoint(static_cast<pinocchio::JointIndex>(parent), joint_model(kind, axis),
                               pinocchio::SE3(R, p), "j" + std::to_string(j + 1));
      model.appendBodyToJoint(id, pinocchio::Inertia(m, c, I), pinocchio::SE3::Identity());
    }
    data.reset(new pinocchio::Data(model));
    r.expect("sets");
    if (r.integer() != K) throw std::runtime_error("the data file's set count is not K");
    for (int k = 0; k < K; ++k) {
      q.push_back(r.vec(model.nq));
      v.push_back(r.vec(model.nv));
      a.push_back(r.vec(model.nv));
      tau.push_back(r.vec(model.nv));
      Eigen::VectorXd bv = r.vec(6), ba = r.vec(6);
      body_v.emplace_back(bv);
      body_a.emplace_back(ba);
    }
    r.expect("generated");
    long nf = r.integer();
    for (long f = 0; f < nf; ++f) {
      r.expect("function");
      std::string name = r.word();
      Generated G;
      for (int i = 0; i < vdcb_n_functions; ++i)
        if (name == vdcb_functions[i].name) G.fn = &vdcb_functions[i];
      if (!G.fn) throw std::runtime_error("no generated function " + name + " in the glue table");
      long n_in = r.integer();
      if (n_in != G.fn->n_in()) throw std::runtime_error(name + ": input count differs");
      vdcb_int sz_arg, sz_res, sz_iw, sz_w;
      G.fn->work(&sz_arg, &sz_res, &sz_iw, &sz_w);
      sz_arg = std::max<vdcb_int>(sz_arg, G.fn->n_in());
      sz_res = std::max<vdcb_int>(sz_res, G.fn->n_out());
      for (long i = 0; i < n_in; ++i) {
        long nnz = r.integer();
        if (nnz != nnz_of(G.fn->sparsity_in(i))) throw std::runtime_error(name + ": input size differs");
        std::vector<double> buf(static_cast<size_t>(std::max<long>(1, nnz * K)));
        for (long k = 0; k < nnz * K; ++k) buf[k] = r.num();
        G.inputs.push_back(std::move(buf));
      }
      for (int k = 0; k < K; ++k) {
        std::vector<const double*> av(static_cast<size_t>(sz_arg), nullptr);
        for (long i = 0; i < n_in; ++i) av[i] = G.inputs[i].data() + k * nnz_of(G.fn->sparsity_in(i));
        G.args.push_back(std::move(av));
      }
      G.res.assign(static_cast<size_t>(sz_res), nullptr);
      for (vdcb_int o = 0; o < G.fn->n_out(); ++o) {
        G.outputs.emplace_back(static_cast<size_t>(std::max<vdcb_int>(1, nnz_of(G.fn->sparsity_out(o)))));
        G.res[o] = G.outputs.back().data();
      }
      G.iw.assign(static_cast<size_t>(std::max<vdcb_int>(1, sz_iw)), 0);
      G.w.assign(static_cast<size_t>(std::max<vdcb_int>(1, sz_w)), 0.0);
      G.mem = G.fn->checkout();
      gen.push_back(std::move(G));
    }
    r.expect("end");
  }

  ~Bench() {
    for (auto& G : gen) G.fn->release(G.mem);
  }
};

Bench* B = nullptr;

// The calls, each once per input set k. Pinocchio's templates are instantiated in this file
// (compiled with the same flags as the generated C); the generated C is called as it would be
// from any other translation unit.
inline double call_rnea(int k) {
  pinocchio::rnea(B->model, *B->data, B->q[k], B->v[k], B->a[k]);
  return B->data->tau[0];
}
inline double call_crba(int k) {
  pinocchio::crba(B->model, *B->data, B->q[k]);
  return B->data->M(0, 0);
}
inline double call_aba(int k) {
  pinocchio::aba(B->model, *B->data, B->q[k], B->v[k], B->tau[k]);
  return B->data->ddq[0];
}
inline double call_body_regressor(int k) {
  pinocchio::bodyRegressor(B->body_v[k], B->body_a[k], B->Y);
  return B->Y(0, 0);
}
inline double call_generated(Generated& G, int k) {
  G.fn->eval(G.args[k].data(), G.res.data(), G.iw.data(), G.w.data(), G.mem);
  return G.res[0][0];
}

}  // namespace

// Non-inlined wrappers: what callgrind counts (--toggle-collect=vdcb_call_*).
extern "C" {
__attribute__((noinline)) double vdcb_call_pinocchio_rnea(int k) { return call_rnea(k); }
__attribute__((noinline)) double vdcb_call_pinocchio_crba(int k) { return call_crba(k); }
__attribute__((noinline)) double vdcb_call_pinocchio_aba(int k) { return call_aba(k); }
__attribute__((noinline)) double vdcb_call_pinocchio_body_regressor(int k) { return call_body_regressor(k); }
__attribute__((noinline)) double vdcb_call_vdcgen_inverse_dynamics(int i, int k) { return call_generated(B->gen[i], k); }
__attribute__((noinline)) double vdcb_call_vdcgen_regressor(int i, int k) { return call_generated(B->gen[i], k); }
__attribute__((noinline)) double vdcb_call_vdcgen_controller_step(int i, int k) { return call_generated(B->gen[i], k); }
}

namespace {

volatile double sink = 0;

double now_ns() {
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ns per call over n calls, the callable inlined into the loop.
template <class F>
double loop_ns(F&& f, long n) {
  double acc = 0;
  double t0 = now_ns();
  for (long i = 0; i < n; ++i) acc += f(static_cast<int>(i & (K - 1)));
  double t1 = now_ns();
  sink = sink + acc;
  return (t1 - t0) / static_cast<double>(n);
}

struct Timed {
  std::string name;
  double (*run)(long n, int idx);   // ns per call of n calls
  int idx;                          // the generated function's index in B->gen (-1: Pinocchio)
  long calls = 0;
};

double run_rnea(long n, int) { return loop_ns(call_rnea, n); }
double run_crba(long n, int) { return loop_ns(call_crba, n); }
double run_aba(long n, int) { return loop_ns(call_aba, n); }
double run_body_regressor(long n, int) { return loop_ns(call_body_regressor, n); }
double run_generated(long n, int idx) {
  Generated& G = B->gen[idx];
  return loop_ns([&G](int k) { return call_generated(G, k); }, n);
}

std::vector<Timed> timed_functions() {
  std::vector<Timed> t = {{"pinocchio_rnea", run_rnea, -1},
                          {"pinocchio_crba", run_crba, -1},
                          {"pinocchio_aba", run_aba, -1},
                          {"pinocchio_body_regressor", run_body_regressor, -1}};
  for (size_t i = 0; i < B->gen.size(); ++i) t.push_back({B->gen[i].fn->name, run_generated, static_cast<int>(i)});
  return t;
}

void print_vec(const char* tag, int k, const double* x, long n) {
  std::printf("%s %d", tag, k);
  for (long i = 0; i < n; ++i) std::printf(" %.17g", x[i]);
  std::printf("\n");
}

int check(int count) {
  for (int k = 0; k < count; ++k) {
    call_rnea(k);
    print_vec("rnea", k, B->data->tau.data(), B->model.nv);
    call_crba(k);
    print_vec("crba", k, B->data->M.data(), B->model.nv * B->model.nv);
    call_aba(k);
    print_vec("aba", k, B->data->ddq.data(), B->model.nv);
    call_body_regressor(k);
    print_vec("body_regressor", k, B->Y.data(), 60);
    for (auto& G : B->gen) {
      call_generated(G, k);
      for (vdcb_int o = 0; o < G.fn->n_out(); ++o) {
        std::printf("out %s %lld", G.fn->name, static_cast<long long>(o));
        print_vec("", k, G.res[o], nnz_of(G.fn->sparsity_out(o)));
      }
    }
  }
  return 0;
}

int time_rounds(int rounds, double target_us) {
  std::vector<Timed> t = timed_functions();
  for (auto& f : t) {                     // warm up, then calls per timed loop of about target_us
    long n = 16;
    double ns = f.run(n, f.idx);
    while (ns * n < 2e6 && n < (1L << 26)) {
      n *= 2;
      ns = f.run(n, f.idx);
    }
    f.calls = std::max(16L, static_cast<long>(target_us * 1e3 / ns));
    std::printf("calls %s %ld %.3f\n", f.name.c_str(), f.calls, ns);
  }
  for (int r = 0; r < rounds; ++r)        // interleaved: every function once per round, the start rotating
    for (size_t j = 0; j < t.size(); ++j) {
      Timed& f = t[(j + static_cast<size_t>(r)) % t.size()];
      std::printf("round %d %s %.4f\n", r, f.name.c_str(), f.run(f.calls, f.idx));
    }
  return 0;
}

int count(long n) {
  std::vector<Timed> t = timed_functions();
  for (auto& f : t) f.run(4, f.idx);      // first calls (lazy binding, cold paths) outside the count
  double acc = 0;
  for (long i = 0; i < n; ++i) {
    int k = static_cast<int>(i & (K - 1));
    acc += vdcb_call_pinocchio_rnea(k) + vdcb_call_pinocchio_crba(k) + vdcb_call_pinocchio_aba(k)
           + vdcb_call_pinocchio_body_regressor(k);
    for (size_t g = 0; g < B->gen.size(); ++g) {
      std::string name = B->gen[g].fn->name;
      int gi = static_cast<int>(g);
      if (name == "vdcgen_inverse_dynamics") acc += vdcb_call_vdcgen_inverse_dynamics(gi, k);
      else if (name == "vdcgen_regressor") acc += vdcb_call_vdcgen_regressor(gi, k);
      else if (name == "vdcgen_controller_step") acc += vdcb_call_vdcgen_controller_step(gi, k);
    }
  }
  sink = acc;
  std::printf("counted %ld\n", n);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s DATA check C | time ROUNDS TARGET_US | count N\n", argv[0]);
    return 2;
  }
  try {
    Bench bench(argv[1]);
    B = &bench;
    std::printf("pinocchio %s eigen %d.%d.%d nq %d\n", PINOCCHIO_VERSION, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
                EIGEN_MINOR_VERSION, static_cast<int>(bench.model.nq));
    std::string mode = argv[2];
    int rc = 2;
    if (mode == "check") rc = check(std::min(K, std::atoi(argv[3])));
    else if (mode == "time" && argc >= 5) rc = time_rounds(std::atoi(argv[3]), std::atof(argv[4]));
    else if (mode == "count") rc = count(std::atol(argv[3]));
    else std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
    B = nullptr;
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "side_by_side: %s\n", e.what());
    return 3;
  }
}
