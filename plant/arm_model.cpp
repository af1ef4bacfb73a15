#include "avatar_telemanip/plant/arm_model.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <Simbody.h>

#include "avatar_telemanip/plant/enum_names.h"
#include "avatar_telemanip/plant/urdf_chain.h"

namespace avatar_telemanip {
namespace plant {

const char* toString(StateStatus status) {
  static constexpr EnumName<StateStatus> kNames[] = {
      {StateStatus::kOk, "ok"},
      {StateStatus::kWrongSize, "wrong size"},
      {StateStatus::kNonFinite, "non-finite value"},
      {StateStatus::kOutOfLimits, "joint position out of limits"},
  };
  return nameOf(status, kNames);
}

namespace {

void requireSize(const Eigen::Ref<Eigen::MatrixXd>& m, int rows, int cols, const char* what) {
  if (m.rows() != rows || m.cols() != cols)
    throw std::invalid_argument(std::string("ArmModel: ") + what + " has the wrong size");
}

void requireSize(const Eigen::Ref<Eigen::VectorXd>& v, int rows, const char* what) {
  if (v.rows() != rows)
    throw std::invalid_argument(std::string("ArmModel: ") + what + " has the wrong size");
}

Eigen::Isometry3d toIsometry(const SimTK::Transform& x) {
  return fromSimTK(x);
}

}  // namespace

// One Simbody system per model. The base frame is Simbody's Ground (the base body is welded to it
// at identity), so "in Ground" below means "in the base frame".
struct ArmModel::Impl {
  UrdfChain chain;
  ArmModelOptions options;
  int dof = 0;
  std::vector<JointDescription> joints;
  std::vector<std::string> link_names;
  Eigen::VectorXd lower, upper, velocity_limits, effort_limits;
  Eigen::Vector3d gravity_in_base = Eigen::Vector3d::Zero();

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  MatterChain bodies;
  SimTK::State state;

  Eigen::VectorXd q, qd;

  // Preallocated work space: nothing below allocates after construction. (Simbody's calcM,
  // calcFrameJacobian and residual-force operators allocate on every call, so the queries read
  // the realized kinematics, hinge columns, composite inertias and velocity-dependent forces.)
  SimTK::Vector_<SimTK::SpatialVec> gravity_forces;  // per body, in Ground, about body origin
  mutable SimTK::Array_<SimTK::SpatialInertia, SimTK::MobilizedBodyIndex> composite_inertias;
  std::vector<SimTK::SpatialVec> hinges;   // per joint
  std::vector<SimTK::Vec3> origins;        // per joint: origin of the body it moves, in Ground
  mutable Eigen::MatrixXd jacobian_block;  // 3 x dof
  mutable Eigen::MatrixXd mass_scratch;    // dof x dof
  mutable Eigen::VectorXd tau_scratch;     // dof
  std::vector<double> body_mass_kg;        // per mobilized body index
  std::vector<SimTK::Vec3> body_com;       // per mobilized body index, body frame

  Impl(const UrdfChain& c, const ArmModelOptions& o) : chain(c), options(o), matter(system) {
    dof = chain.dof();
    lower.resize(dof);
    upper.resize(dof);
    velocity_limits.resize(dof);
    effort_limits.resize(dof);
    for (int i = 0; i < dof; ++i) {
      const JointDescription& d = chain.joints[i].description;
      joints.push_back(d);
      lower(i) = d.lower;
      upper(i) = d.upper;
      velocity_limits(i) = d.max_velocity;
      effort_limits(i) = d.max_effort;
    }
    for (const UrdfChainLink& link : chain.links)
      link_names.push_back(link.name);
    if (options.gravity_in_base) {
      gravity_in_base = *options.gravity_in_base;
      if (!gravity_in_base.allFinite())
        throw std::invalid_argument("ArmModelOptions::gravity_in_base must be finite");
    } else {
      if (!std::isfinite(options.gravity_magnitude) || options.gravity_magnitude < 0.0)
        throw std::invalid_argument(
            "ArmModelOptions::gravity_magnitude must be finite and >= 0 [m/s^2]");
      gravity_in_base = chain.gravityInBase(options.gravity_magnitude);
    }

    bodies = buildChainInMatter(matter, matter.Ground(), SimTK::Transform(), chain);
    system.realizeTopology();
    state = system.getDefaultState();
    system.realizeModel(state);
    // realize() writes joint i straight into Q[i] and U[i].
    for (int i = 0; i < dof; ++i) {
      const SimTK::MobilizedBody& b = matter.getMobilizedBody(bodies.mobilizers[i]);
      if (b.getFirstQIndex(state) != SimTK::QIndex(i) ||
          b.getFirstUIndex(state) != SimTK::UIndex(i))
        throw ArmModelError("joint '" + chain.joints[i].description.name +
                            "': unexpected Simbody coordinate order");
    }

    const int nb = matter.getNumBodies();
    body_mass_kg.assign(nb, 0.0);
    body_com.assign(nb, SimTK::Vec3(0));
    for (SimTK::MobilizedBodyIndex b(1); b < nb; ++b) {
      const SimTK::MassProperties& mp = matter.getMobilizedBody(b).getDefaultMassProperties();
      body_mass_kg[b] = mp.getMass();
      body_com[b] = mp.getMassCenter();
    }
    gravity_forces.resize(nb);
    gravity_forces.setToZero();
    composite_inertias.resize(nb);
    hinges.resize(dof);
    origins.resize(dof);
    jacobian_block.setZero(3, dof);
    mass_scratch.setZero(dof, dof);
    tau_scratch.setZero(dof);

    q = Eigen::VectorXd::Zero(dof);
    for (int i = 0; i < dof; ++i)
      q(i) = std::min(std::max(0.0, lower(i)), upper(i));
    qd = Eigen::VectorXd::Zero(dof);
    realize();
  }

  // Writes q, qd into the state and realizes it through Velocity, then the gravity body forces.
  void realize() {
    SimTK::Vector& sq = state.updQ();
    SimTK::Vector& su = state.updU();
    for (int i = 0; i < dof; ++i) {
      sq[i] = q(i);
      su[i] = qd(i);
    }
    system.realize(state, SimTK::Stage::Velocity);
    for (int i = 0; i < dof; ++i) {
      const SimTK::MobilizedBody& b = mobod(bodies.mobilizers[i]);
      hinges[i] = b.getHCol(state, SimTK::MobilizerUIndex(0));
      origins[i] = b.getBodyOriginLocation(state);
    }
    const SimTK::Vec3 g(gravity_in_base.x(), gravity_in_base.y(), gravity_in_base.z());
    for (SimTK::MobilizedBodyIndex b(1); b < matter.getNumBodies(); ++b) {
      const SimTK::Vec3 force = body_mass_kg[b] * g;
      const SimTK::Vec3 com_in_ground =
          matter.getMobilizedBody(b).getBodyRotation(state) * body_com[b];
      gravity_forces[b] = SimTK::SpatialVec(SimTK::cross(com_in_ground, force), force);
    }
  }

  const SimTK::MobilizedBody& mobod(SimTK::MobilizedBodyIndex b) const {
    return matter.getMobilizedBody(b);
  }

  SimTK::Transform tipTransform() const {
    return mobod(bodies.tip_body).getBodyTransform(state) * bodies.tip_frame;
  }

  // Hinge column of joint i in Ground, [angular; linear] about the origin of body i, and that
  // origin: V_PB_G = H u (Simbody's H*).
  // Both are read once per realization (realize()).
  const SimTK::SpatialVec& hinge(int i) const { return hinges[i]; }
  const SimTK::Vec3& origin(int i) const { return origins[i]; }

  // Zero Jacobian [linear; angular] of the point point_in_ground carried by body `body` (index
  // into the chain's bodies; -1 = base): only the joints up to that body move it.
  void jacobianOfPoint(int body,
                       const SimTK::Vec3& point_in_ground,
                       Eigen::Ref<Eigen::MatrixXd> out) const {
    out.setZero();
    for (int i = 0; i <= body; ++i) {
      const SimTK::SpatialVec h = hinge(i);
      const SimTK::Vec3 v = h[1] + SimTK::cross(h[0], point_in_ground - origin(i));
      for (int r = 0; r < 3; ++r) {
        out(r, i) = v[r];
        out(3 + r, i) = h[0][r];
      }
    }
  }

  // tau_i = H_i^T sum_{b >= i} F_b, the spatial forces F_b (in Ground, about each body origin)
  // accumulated from the tip inwards: J^T F in O(n).
  template <class ForceOfBody>
  void projectForces(ForceOfBody force_of_body, Eigen::Ref<Eigen::VectorXd> tau) const {
    SimTK::SpatialVec accumulated(SimTK::Vec3(0), SimTK::Vec3(0));
    for (int i = dof - 1; i >= 0; --i) {
      if (i < dof - 1) {
        const SimTK::Vec3 arm = origin(i + 1) - origin(i);
        accumulated[0] += SimTK::cross(arm, accumulated[1]);
      }
      accumulated += force_of_body(bodies.mobilizers[i]);
      const SimTK::SpatialVec h = hinge(i);
      tau(i) = SimTK::dot(h[0], accumulated[0]) + SimTK::dot(h[1], accumulated[1]);
    }
  }
};

ArmModel::ArmModel() = default;
ArmModel::~ArmModel() = default;
ArmModel::ArmModel(ArmModel&&) noexcept = default;
ArmModel& ArmModel::operator=(ArmModel&&) noexcept = default;

ArmModel::ArmModel(const std::string& urdf_xml,
                   const std::string& base_link,
                   const std::string& tip_link,
                   const ArmModelOptions& options)
    : impl_(std::make_unique<Impl>(parseUrdfChain(urdf_xml, base_link, tip_link), options)) {}

ArmModel::ArmModel(const UrdfChain& chain, const ArmModelOptions& options)
    : impl_(std::make_unique<Impl>(chain, options)) {}

ArmModel ArmModel::fromFile(const std::string& urdf_path,
                            const std::string& base_link,
                            const std::string& tip_link,
                            const ArmModelOptions& options) {
  std::ifstream in(urdf_path);
  if (!in)
    throw ArmModelError("cannot read URDF file '" + urdf_path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return ArmModel(text.str(), base_link, tip_link, options);
}

std::unique_ptr<ArmModel> ArmModel::clone() const {
  auto copy = std::make_unique<ArmModel>(impl_->chain, impl_->options);
  copy->setState(impl_->q, impl_->qd, false);
  return copy;
}

int ArmModel::dof() const {
  return impl_->dof;
}
const std::vector<JointDescription>& ArmModel::joints() const {
  return impl_->joints;
}
const Eigen::VectorXd& ArmModel::lowerLimits() const {
  return impl_->lower;
}
const Eigen::VectorXd& ArmModel::upperLimits() const {
  return impl_->upper;
}
const Eigen::VectorXd& ArmModel::velocityLimits() const {
  return impl_->velocity_limits;
}
const Eigen::VectorXd& ArmModel::effortLimits() const {
  return impl_->effort_limits;
}
const std::vector<std::string>& ArmModel::linkNames() const {
  return impl_->link_names;
}
const Eigen::Vector3d& ArmModel::gravityInBase() const {
  return impl_->gravity_in_base;
}
const UrdfChain& ArmModel::chain() const {
  return impl_->chain;
}

StateStatus ArmModel::setState(const Eigen::Ref<const Eigen::VectorXd>& q,
                               const Eigen::Ref<const Eigen::VectorXd>& qd,
                               bool check_limits) {
  Impl& m = *impl_;
  if (q.size() != m.dof || qd.size() != m.dof)
    return StateStatus::kWrongSize;
  if (!q.allFinite() || !qd.allFinite())
    return StateStatus::kNonFinite;
  if (check_limits && ((q.array() < m.lower.array()).any() || (q.array() > m.upper.array()).any()))
    return StateStatus::kOutOfLimits;
  m.q = q;
  m.qd = qd;
  m.realize();
  return StateStatus::kOk;
}

const Eigen::VectorXd& ArmModel::q() const {
  return impl_->q;
}
const Eigen::VectorXd& ArmModel::qd() const {
  return impl_->qd;
}

Eigen::Isometry3d ArmModel::tipPose() const {
  return toIsometry(impl_->tipTransform());
}

Eigen::Isometry3d ArmModel::linkPose(int link_index) const {
  const Impl& m = *impl_;
  if (link_index < 0 || link_index >= static_cast<int>(m.link_names.size()))
    throw std::out_of_range("ArmModel::linkPose: link index out of range");
  return toIsometry(m.mobod(m.bodies.link_bodies[link_index]).getBodyTransform(m.state) *
                    m.bodies.link_frames[link_index]);
}

int ArmModel::linkIndex(const std::string& link_name) const {
  return impl_->chain.linkIndex(link_name);
}

void ArmModel::zeroJacobian(Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Impl& m = *impl_;
  requireSize(jacobian, 6, m.dof, "zeroJacobian output");
  m.jacobianOfPoint(m.dof - 1, m.tipTransform().p(), jacobian);
}

void ArmModel::bodyJacobian(Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Impl& m = *impl_;
  requireSize(jacobian, 6, m.dof, "bodyJacobian output");
  const SimTK::Transform tip = m.tipTransform();
  m.jacobianOfPoint(m.dof - 1, tip.p(), jacobian);
  const Eigen::Matrix3d rotation_tip_base = toIsometry(tip).linear().transpose();
  for (int half = 0; half < 2; ++half) {
    m.jacobian_block.noalias() = rotation_tip_base * jacobian.middleRows(3 * half, 3);
    jacobian.middleRows(3 * half, 3) = m.jacobian_block;
  }
}

void ArmModel::linkJacobian(int link_index,
                            const Eigen::Vector3d& point_in_link,
                            Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const Impl& m = *impl_;
  if (link_index < 0 || link_index >= static_cast<int>(m.link_names.size()))
    throw std::out_of_range("ArmModel::linkJacobian: link index out of range");
  requireSize(jacobian, 6, m.dof, "linkJacobian output");
  const SimTK::Vec3 point_in_ground =
      m.mobod(m.bodies.link_bodies[link_index]).getBodyTransform(m.state) *
      (m.bodies.link_frames[link_index] *
       SimTK::Vec3(point_in_link.x(), point_in_link.y(), point_in_link.z()));
  m.jacobianOfPoint(m.chain.links[link_index].body, point_in_ground, jacobian);
}

void ArmModel::massMatrix(Eigen::Ref<Eigen::MatrixXd> mass) const {
  const Impl& m = *impl_;
  requireSize(mass, m.dof, m.dof, "massMatrix output");
  // Composite rigid bodies: M_ij = H_i^T shift(R_j H_j) for i <= j, R_j the inertia of body j
  // and everything outboard of it, welded (Simbody's composite body operator, O(n)).
  m.matter.calcCompositeBodyInertias(m.state, m.composite_inertias);
  for (int j = 0; j < m.dof; ++j) {
    const SimTK::SpatialVec h_j = m.hinge(j);
    const SimTK::SpatialVec momentum = m.composite_inertias[m.bodies.mobilizers[j]] * h_j;
    const SimTK::Vec3& origin_j = m.origin(j);
    for (int i = 0; i <= j; ++i) {
      const SimTK::SpatialVec h_i = m.hinge(i);
      const SimTK::Vec3 angular = momentum[0] + SimTK::cross(origin_j - m.origin(i), momentum[1]);
      mass(i, j) = SimTK::dot(h_i[0], angular) + SimTK::dot(h_i[1], momentum[1]);
      mass(j, i) = mass(i, j);
    }
  }
}

void ArmModel::gravityTorques(Eigen::Ref<Eigen::VectorXd> tau) const {
  const Impl& m = *impl_;
  requireSize(tau, m.dof, "gravityTorques output");
  // g(q) = -J^T F_gravity: the effort that holds the arm still against gravity.
  m.projectForces([&m](SimTK::MobilizedBodyIndex b) { return -m.gravity_forces[b]; }, tau);
}

void ArmModel::coriolisTorques(Eigen::Ref<Eigen::VectorXd> tau) const {
  const Impl& m = *impl_;
  requireSize(tau, m.dof, "coriolisTorques output");
  // C(q, qd) qd = J^T (M_b a_b + b_b): per body the inertial force of its velocity-only (Coriolis)
  // acceleration plus its gyroscopic force, as realized by Simbody at Stage::Velocity.
  m.projectForces(
      [&m](SimTK::MobilizedBodyIndex b) { return m.matter.getTotalCentrifugalForces(m.state, b); },
      tau);
}

StateStatus ArmModel::inverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                      Eigen::Ref<Eigen::VectorXd> tau) const {
  const Impl& m = *impl_;
  requireSize(tau, m.dof, "inverseDynamics output");
  if (qdd.size() != m.dof) {
    tau.setZero();
    return StateStatus::kWrongSize;
  }
  if (!qdd.allFinite()) {
    tau.setZero();
    return StateStatus::kNonFinite;
  }
  massMatrix(m.mass_scratch);
  tau.noalias() = m.mass_scratch * qdd;
  m.projectForces(
      [&m](SimTK::MobilizedBodyIndex b) {
        return m.matter.getTotalCentrifugalForces(m.state, b) - m.gravity_forces[b];
      },
      m.tau_scratch);
  tau += m.tau_scratch;
  return StateStatus::kOk;
}

}  // namespace plant
}  // namespace avatar_telemanip
