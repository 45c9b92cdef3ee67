// quadarm_native: the tick's Pinocchio work in one C++ call per stage.
//
// Each kernel is bound to a pinocchio.Model and pinocchio.Data made in Python (the objects the
// pure-Python path uses: the same C++ instances, unwrapped through Boost.Python's registry) and
// calls the same Pinocchio algorithms, in the same order, on them. Pinocchio's algorithms for
// double are explicitly instantiated in libpinocchio_default.so, which this module links and the
// Python bindings use, so the results are the pure-Python path's to the bit
// (tests/test_native.py). What the module saves is the Python between the calls: the bindings'
// argument conversion, the returned arrays, the attribute accessors (d.com[0], d.oMf[i], ...).
//
// Arrays are checked (dtype float64, C-contiguous, size) where they enter; a wrong one raises
// ValueError naming it.

#include <boost/python.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cstdint>
#include <string>
#include <vector>

namespace nb = nanobind;
namespace bp = boost::python;
namespace pin = pinocchio;

using Model = pin::Model;
using Data = pin::Data;
using Arr = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using VecMap = Eigen::Map<Eigen::VectorXd>;
using ConstVecMap = Eigen::Map<const Eigen::VectorXd>;

namespace {

// The C++ object behind a Boost.Python-wrapped Pinocchio object (a TypeError if it is not one).
template <class T> T *unwrap(nb::handle h, const char *what) {
  bp::object o(bp::handle<>(bp::borrowed(h.ptr())));
  bp::extract<T &> e(o);
  if (!e.check()) {
    throw nb::type_error((std::string(what) + ": not a pinocchio object of the expected type").c_str());
  }
  return &e();
}

double *checked(Arr &a, size_t n, const char *name) {
  if (a.size() != n) {
    throw nb::value_error((std::string(name) + " has " + std::to_string(a.size()) +
                           " elements; valid: " + std::to_string(n))
                              .c_str());
  }
  return a.data();
}

// A Model and its Data, kept alive while a kernel holds them.
struct Bound {
  nb::object model_obj, data_obj;
  Model *m;
  Data *d;
  Bound(nb::handle model, nb::handle data)
      : model_obj(nb::borrow(model)), data_obj(nb::borrow(data)),
        m(unwrap<Model>(model, "model")), d(unwrap<Data>(data, "data")) {}
  int frame(int id) const { return in_range(id, m->nframes, "frame id"); }
  int column(int j) const { return in_range(j, m->nv, "velocity index"); }
  int coordinate(int j) const { return in_range(j, m->nq, "configuration index"); }
  static int in_range(int i, int n, const char *what) {
    if (i < 0 || i >= n) {
      throw nb::value_error((std::string(what) + " " + std::to_string(i) +
                             " out of range; valid: 0 to " + std::to_string(n - 1))
                                .c_str());
    }
    return i;
  }
};

// control/state.py model_state: ccrba (the tick's kinematics pass, CoM, centroidal inertia and
// momentum), the joint Jacobians from its placements, the frames, the feet and their
// world-aligned linear Jacobians.
struct StateKernel : Bound {
  std::vector<int> feet;
  std::vector<pin::Data::Matrix6x> J6;  // one per foot: getFrameJacobian fills the support's columns
  StateKernel(nb::handle model, nb::handle data, const std::vector<int> &foot_frames)
      : Bound(model, data) {
    for (int f : foot_frames) feet.push_back(frame(f));
    J6.assign(feet.size(), pin::Data::Matrix6x::Zero(6, m->nv));
  }
  void run(Arr q, Arr v, double mass, Arr com, Arr Ig, Arr com_vel, Arr feet_W, Arr Jc) {
    const size_t nf = feet.size(), nv = m->nv;
    compute(checked(q, m->nq, "q"), checked(v, nv, "v"), mass, checked(com, 3, "com"),
            checked(Ig, 9, "Ig"), checked(com_vel, 3, "com_vel"), checked(feet_W, 3 * nf, "feet_W"),
            checked(Jc, 3 * nf * nv, "Jc"));
  }
  void compute(const double *q, const double *v, double mass, double *c, double *I, double *cv,
               double *p, double *Jc) {
    const int nv = m->nv;
    const size_t nf = feet.size();
    ConstVecMap Q(q, m->nq), V(v, nv);
    Eigen::Map<RowMat> J(Jc, 3 * nf, nv);
    pin::ccrba(*m, *d, Q, V);
    const Eigen::Vector3d &com0 = d->com[0];
    const Eigen::Matrix3d Imat = d->Ig.inertia().matrix();
    const auto hlin = d->hg.linear();
    for (int i = 0; i < 3; ++i) {
      c[i] = com0[i];
      cv[i] = hlin[i] / mass;  // h_lin = m v_com
      for (int j = 0; j < 3; ++j) I[3 * i + j] = Imat(i, j);
    }
    pin::computeJointJacobians(*m, *d);
    pin::updateFramePlacements(*m, *d);
    for (size_t k = 0; k < nf; ++k) {
      const Eigen::Vector3d &t = d->oMf[feet[k]].translation();
      for (int i = 0; i < 3; ++i) p[3 * k + i] = t[i];
      pin::getFrameJacobian(*m, *d, feet[k], pin::LOCAL_WORLD_ALIGNED, J6[k]);
      J.middleRows(3 * k, 3) = J6[k].topRows(3);
    }
  }
};

// estimation/online_payload.py: the model torques without payload (rnea at zero acceleration)
// at the arm joints, then the end effector's world-aligned Jacobian at the arm's columns.
struct PayloadKernel : Bound {
  int ee;
  std::vector<int> cols;
  Eigen::VectorXd zero_a;
  pin::Data::Matrix6x J6;
  PayloadKernel(nb::handle model, nb::handle data, int ee_frame, const std::vector<int> &arm_v)
      : Bound(model, data), ee(frame(ee_frame)), zero_a(Eigen::VectorXd::Zero(m->nv)),
        J6(pin::Data::Matrix6x::Zero(6, m->nv)) {
    for (int j : arm_v) cols.push_back(column(j));
  }
  void run(Arr q, Arr v, Arr tau_id, Arr J_W) {
    const size_t n = cols.size();
    compute(checked(q, m->nq, "q"), checked(v, m->nv, "v"), checked(tau_id, n, "tau_id"),
            checked(J_W, 6 * n, "J_W"));
  }
  void compute(const double *q, const double *v, double *tau, double *J) {
    const size_t n = cols.size();
    ConstVecMap Q(q, m->nq), V(v, m->nv);
    const Eigen::VectorXd &t = pin::rnea(*m, *d, Q, V, zero_a);
    for (size_t i = 0; i < n; ++i) tau[i] = t[cols[i]];
    pin::computeJointJacobians(*m, *d, Q);
    pin::updateFramePlacements(*m, *d);
    pin::getFrameJacobian(*m, *d, ee, pin::LOCAL_WORLD_ALIGNED, J6);
    for (int r = 0; r < 6; ++r)
      for (size_t i = 0; i < n; ++i) J[r * n + i] = J6(r, cols[i]);
  }
};

// control/platform.py: the generalized gravity at q, the given velocity indices gathered (also
// from compiled code: the fused tick, control/platform_tick.py, through qn_gravity_call).
struct GravityKernel : Bound {
  std::vector<int> cols;
  GravityKernel(nb::handle model, nb::handle data, const std::vector<int> &v_idx) : Bound(model, data) {
    for (int j : v_idx) cols.push_back(column(j));
  }
  void run(Arr q, Arr g_full, Arr g_sel) {
    compute(checked(q, m->nq, "q"), checked(g_full, m->nv, "g_full"),
            checked(g_sel, cols.size(), "g_sel"));
  }
  void compute(const double *q, double *gf, double *gs) {
    ConstVecMap Q(q, m->nq);
    const Eigen::VectorXd &g = pin::computeGeneralizedGravity(*m, *d, Q);
    for (int i = 0; i < m->nv; ++i) gf[i] = g[i];
    for (size_t i = 0; i < cols.size(); ++i) gs[i] = g[cols[i]];
  }
};

// control/impedance.py ArmKinematics.update: the arm's second-order forward kinematics at
// zero acceleration, the joint Jacobians from its placements, the frames, then the hand's
// placement, its world-aligned Jacobian at the arm's columns and its classical acceleration
// (J̇ q̇). The configuration and velocity vectors are the Python object's, updated in place;
// the Jacobian is written transposed, (n, 6) row-major: the (6, n) column-major array the
// bindings' fancy indexing returns, whose layout the products that use it depend on.
struct ArmKernel : Bound {
  int ee;
  std::vector<int> qi, vi;
  Eigen::VectorXd zero_a;
  pin::Data::Matrix6x J6;
  ArmKernel(nb::handle model, nb::handle data, int ee_frame, const std::vector<int> &q_idx,
            const std::vector<int> &v_idx)
      : Bound(model, data), ee(frame(ee_frame)), zero_a(Eigen::VectorXd::Zero(m->nv)),
        J6(pin::Data::Matrix6x::Zero(6, m->nv)) {
    if (q_idx.size() != v_idx.size()) throw nb::value_error("q_idx and v_idx differ in length");
    for (int j : q_idx) qi.push_back(coordinate(j));
    for (int j : v_idx) vi.push_back(column(j));
  }
  void run(Arr q_arm, Arr qd_arm, Arr q_work, Arr v_work, Arr p, Arr R, Arr J_out, Arr drift) {
    const size_t n = qi.size();
    const double *qa = checked(q_arm, n, "q"), *va = checked(qd_arm, n, "qd");
    double *qw = checked(q_work, m->nq, "q_work"), *vw = checked(v_work, m->nv, "v_work");
    double *po = checked(p, 3, "p"), *Ro = checked(R, 9, "R"), *J = checked(J_out, 6 * n, "J");
    double *dr = checked(drift, 6, "drift");
    for (size_t i = 0; i < n; ++i) {
      qw[qi[i]] = qa[i];
      vw[vi[i]] = va[i];
    }
    ConstVecMap Q(qw, m->nq), V(vw, m->nv);
    pin::forwardKinematics(*m, *d, Q, V, zero_a);
    pin::computeJointJacobians(*m, *d);
    pin::updateFramePlacements(*m, *d);
    const pin::SE3 &T = d->oMf[ee];
    for (int i = 0; i < 3; ++i) {
      po[i] = T.translation()[i];
      for (int j = 0; j < 3; ++j) Ro[3 * i + j] = T.rotation()(i, j);
    }
    pin::getFrameJacobian(*m, *d, ee, pin::LOCAL_WORLD_ALIGNED, J6);
    for (size_t i = 0; i < n; ++i)  // J_out is (n, 6): the Jacobian's transpose, row-major
      for (int r = 0; r < 6; ++r) J[6 * i + r] = J6(r, vi[i]);
    const pin::Motion a = pin::getFrameClassicalAcceleration(*m, *d, ee, pin::LOCAL_WORLD_ALIGNED);
    for (int i = 0; i < 3; ++i) {
      dr[i] = a.linear()[i];
      dr[3 + i] = a.angular()[i];
    }
  }
};

// model/robot_model.py RobotModel.set_payload: the hand joint's inertia, its payload-free value
// plus a point mass at the hand (``Inertia(mass, lever, 0)``), set in the Model; the bindings'
// Inertia.__add__ is this operator+.
struct PayloadPoint {
  nb::object model_obj;
  Model *m;
  int joint;
  pin::Inertia inertia0;
  Eigen::Vector3d lever;
  PayloadPoint(nb::handle model, int joint_id, Arr lever_xyz)
      : model_obj(nb::borrow(model)), m(unwrap<Model>(model, "model")),
        joint(Bound::in_range(joint_id, m->njoints, "joint id")),
        inertia0(m->inertias[joint]), lever(ConstVecMap(checked(lever_xyz, 3, "lever"), 3)) {}
  void set(double mass) {
    m->inertias[joint] = inertia0 + pin::Inertia(mass, lever, Eigen::Matrix3d::Zero());
  }
};

// The C entry points compiled (Numba) code calls through their addresses (model/native.py's
// call_kernel): a kernel's address and an array of its arrays' addresses in run()'s order,
// whose sizes model/native.py checked when it made that array. Returns 0, or 1 where Pinocchio
// threw (no exception may cross into the caller's frames; the caller raises).
extern "C" int qn_state_call(void *k, double *const *a) noexcept {
  try {
    static_cast<StateKernel *>(k)->compute(a[0], a[1], *a[2], a[3], a[4], a[5], a[6], a[7]);
    return 0;
  } catch (...) {
    return 1;
  }
}
extern "C" int qn_payload_call(void *k, double *const *a) noexcept {
  try {
    static_cast<PayloadKernel *>(k)->compute(a[0], a[1], a[2], a[3]);
    return 0;
  } catch (...) {
    return 1;
  }
}

extern "C" int qn_gravity_call(void *k, double *const *a) noexcept {
  try {
    static_cast<GravityKernel *>(k)->compute(a[0], a[1], a[2]);
    return 0;
  } catch (...) {
    return 1;
  }
}

// The payload point's set (a[0]: the address of the mass [kg]), for a compiled tick that
// updates the controller's model with the payload estimate itself.
extern "C" int qn_payload_point_call(void *k, double *const *a) noexcept {
  try {
    static_cast<PayloadPoint *>(k)->set(*a[0]);
    return 0;
  } catch (...) {
    return 1;
  }
}

template <class K> uintptr_t address_of(K &k) { return reinterpret_cast<uintptr_t>(&k); }

// An array argument: never converted (an output converted to a copy would lose its writes).
auto A(const char *name) { return nb::arg(name).noconvert(); }

}  // namespace

NB_MODULE(quadarm_native, mod) {
  mod.doc() = "quadarm's compiled kernels: Pinocchio's C++ algorithms, one call per tick stage";
  // What model/native.py expects of this module: raised with every change of its interface.
  mod.attr("API_VERSION") = 5;
  mod.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;        // the headers it was compiled with
  mod.attr("PINOCCHIO_PY_VERSION") = QUADARM_PIN_PY_VERSION;  // pinocchio.__version__ at build
  mod.attr("STATE_CALL") = reinterpret_cast<uintptr_t>(&qn_state_call);
  mod.attr("PAYLOAD_CALL") = reinterpret_cast<uintptr_t>(&qn_payload_call);
  mod.attr("GRAVITY_CALL") = reinterpret_cast<uintptr_t>(&qn_gravity_call);
  mod.attr("PAYLOAD_POINT_CALL") = reinterpret_cast<uintptr_t>(&qn_payload_point_call);
  nb::class_<StateKernel>(mod, "StateKernel")
      .def(nb::init<nb::handle, nb::handle, const std::vector<int> &>(), nb::arg("model"),
           nb::arg("data"), nb::arg("foot_frames"))
      .def("run", &StateKernel::run, A("q"), A("v"), nb::arg("mass"), A("com"), A("Ig"),
           A("com_vel"), A("feet_W"), A("Jc"))
      .def_prop_ro("address", &address_of<StateKernel>)
      .def_prop_ro("n_feet", [](const StateKernel &k) { return k.feet.size(); });
  nb::class_<PayloadKernel>(mod, "PayloadKernel")
      .def(nb::init<nb::handle, nb::handle, int, const std::vector<int> &>(), nb::arg("model"),
           nb::arg("data"), nb::arg("ee_frame"), nb::arg("arm_v"))
      .def("run", &PayloadKernel::run, A("q"), A("v"), A("tau_id"), A("J_W"))
      .def_prop_ro("address", &address_of<PayloadKernel>)
      .def_prop_ro("n_arm", [](const PayloadKernel &k) { return k.cols.size(); });
  nb::class_<ArmKernel>(mod, "ArmKernel")
      .def(nb::init<nb::handle, nb::handle, int, const std::vector<int> &, const std::vector<int> &>(),
           nb::arg("model"), nb::arg("data"), nb::arg("ee_frame"), nb::arg("q_idx"), nb::arg("v_idx"))
      .def("run", &ArmKernel::run, A("q"), A("qd"), A("q_work"), A("v_work"), A("p"), A("R"),
           A("J"), A("drift"));
  nb::class_<PayloadPoint>(mod, "PayloadPoint")
      .def(nb::init<nb::handle, int, Arr>(), nb::arg("model"), nb::arg("joint"), A("lever"))
      .def("set", &PayloadPoint::set, nb::arg("mass"))
      .def_prop_ro("address", &address_of<PayloadPoint>);
  nb::class_<GravityKernel>(mod, "GravityKernel")
      .def(nb::init<nb::handle, nb::handle, const std::vector<int> &>(), nb::arg("model"),
           nb::arg("data"), nb::arg("v_idx"))
      .def("run", &GravityKernel::run, A("q"), A("g_full"), A("g_sel"))
      .def_prop_ro("address", &address_of<GravityKernel>);
}
