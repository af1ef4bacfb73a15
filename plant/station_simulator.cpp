#include "avatar_telemanip/plant/station_simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <Simbody.h>
#include <urdf_parser/urdf_parser.h>
#include <yaml-cpp/yaml.h>

#include "avatar_telemanip/plant/urdf_chain.h"

namespace avatar_telemanip {
namespace plant {

using SimTK::MobilizedBody;
using SimTK::MobilizedBodyIndex;
using SimTK::SpatialVec;
using SimTK::Stage;
using SimTK::State;
using SimTK::Transform;
using SimTK::Vec3;

namespace {

// ---------------------------------------------------------------- small conversions

Vec3 toVec3(const Eigen::Vector3d& v) {
  return Vec3(v[0], v[1], v[2]);
}
Eigen::Vector3d toEigen(const Vec3& v) {
  return Eigen::Vector3d(v[0], v[1], v[2]);
}
Eigen::Matrix3d toEigen(const SimTK::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      m(i, j) = r[i][j];
  return m;
}
Eigen::Isometry3d toEigen(const urdf::Pose& pose) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  x.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return x;
}

/// Rotation vector of R_b R_a^T (world axes): the rotation that takes frame a onto frame b.
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& r_a, const Eigen::Matrix3d& r_b) {
  const Eigen::AngleAxisd aa(r_b * r_a.transpose());
  return aa.axis() * aa.angle();
}

/// A rotation that turns z onto `axis` (unit).
Eigen::Matrix3d zOnto(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized())
      .toRotationMatrix();
}

// ---------------------------------------------------------------- mass accumulation

struct MassAccumulator {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();    // [kg m]
  Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();  // [kg m^2] about frame origin

  static Eigen::Matrix3d shift(double m, const Eigen::Vector3d& c) {
    return m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
  void add(double m, const Eigen::Vector3d& com, const Eigen::Matrix3d& inertia_about_com) {
    mass += m;
    first_moment += m * com;
    inertia_origin += inertia_about_com + shift(m, com);
  }
  /// Adds a link's inertial placed at pose_frame_link.
  void addLink(const urdf::Link& link, const Eigen::Isometry3d& pose_frame_link) {
    if (!link.inertial || link.inertial->mass <= 0.0)
      return;
    const urdf::Inertial& in = *link.inertial;
    const Eigen::Isometry3d x = pose_frame_link * toEigen(in.origin);
    Eigen::Matrix3d i_local;
    i_local << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    add(in.mass, x.translation(), x.linear() * i_local * x.linear().transpose());
  }
  UrdfMassProperties result() const {
    UrdfMassProperties p;
    p.mass_kg = mass;
    if (mass > 0.0) {
      p.com_in_body = first_moment / mass;
      p.inertia_about_com = inertia_origin - shift(mass, p.com_in_body);
    }
    return p;
  }
};

// ---------------------------------------------------------------- contact spheres from shapes

struct SphereShape {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // [m] in the body frame
  double radius = 0.0;                               // [m]
};

/// Spheres standing for a link's URDF collision shapes (placed at pose_body_link). With
/// tip_only, a cylinder gives only its sphere at the +z end (finger tips).
void collisionSpheres(const urdf::Link& link,
                      const Eigen::Isometry3d& pose_body_link,
                      bool tip_only,
                      std::vector<SphereShape>& out) {
  for (const auto& collision : link.collision_array) {
    if (!collision || !collision->geometry)
      continue;
    const Eigen::Isometry3d x = pose_body_link * toEigen(collision->origin);
    const urdf::Geometry& g = *collision->geometry;
    if (g.type == urdf::Geometry::SPHERE) {
      const auto& s = static_cast<const urdf::Sphere&>(g);
      if (!tip_only)
        out.push_back({x.translation(), s.radius});
    } else if (g.type == urdf::Geometry::CYLINDER) {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      const double r = c.radius;
      const double half = 0.5 * c.length - r;
      if (half <= 0.0) {
        out.push_back({x.translation(), std::max(r, 0.5 * c.length)});
        continue;
      }
      if (tip_only) {
        out.push_back({x * Eigen::Vector3d(0, 0, half), r});
        continue;
      }
      // Two spheres at the ends (a long link rests on its two ends).
      out.push_back({x * Eigen::Vector3d(0, 0, -half), r});
      out.push_back({x * Eigen::Vector3d(0, 0, half), r});
    } else if (g.type == urdf::Geometry::BOX) {
      if (tip_only)
        continue;
      const auto& b = static_cast<const urdf::Box&>(g);
      double d[3] = {b.dim.x, b.dim.y, b.dim.z};
      int thin = 0;
      for (int i = 1; i < 3; ++i)
        if (d[i] < d[thin])
          thin = i;
      const double r = 0.5 * d[thin];
      const int a = (thin + 1) % 3, c = (thin + 2) % 3;
      const double ha = 0.5 * d[a] - r, hc = 0.5 * d[c] - r;
      if (ha < r || hc < r) {  // a small block: one sphere
        out.push_back({x.translation(), r});
        continue;
      }
      for (int ia = -1; ia <= 1; ia += 2)
        for (int ic = -1; ic <= 1; ic += 2) {
          Eigen::Vector3d p = Eigen::Vector3d::Zero();
          p[a] = ia * ha;
          p[c] = ic * hc;
          out.push_back({x * p, r});
        }
    }
  }
}

// ---------------------------------------------------------------- URDF tree helpers

/// Pose of `link` in `ancestor` with every joint at zero; throws if not below it.
Eigen::Isometry3d poseInAncestor(const urdf::ModelInterface& model,
                                 const std::string& ancestor,
                                 const std::string& link) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  std::string name = link;
  while (name != ancestor) {
    urdf::LinkConstSharedPtr l = model.getLink(name);
    if (!l)
      throw std::invalid_argument("StationSimulator: URDF has no link '" + name + "'");
    if (!l->parent_joint)
      throw std::invalid_argument("StationSimulator: link '" + link + "' is not below '" +
                                  ancestor + "'");
    x = toEigen(l->parent_joint->parent_to_joint_origin_transform) * x;
    name = l->parent_joint->parent_link_name;
  }
  return x;
}

YAML::Node loadYaml(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("StationSimulator: cannot read '" + path + "': " + e.what());
  }
}

Vector7d readVector7(const YAML::Node& node, const std::string& what) {
  if (!node || !node.IsSequence() || node.size() != 7)
    throw std::invalid_argument("StationSimulator: " + what + " must be a list of 7 numbers");
  Vector7d v;
  for (int i = 0; i < 7; ++i)
    v[i] = node[i].as<double>();
  return v;
}

Eigen::Vector3d readVector3(const YAML::Node& node, const std::string& what) {
  if (!node || !node.IsSequence() || node.size() != 3)
    throw std::invalid_argument("StationSimulator: " + what + " must be a list of 3 numbers");
  return Eigen::Vector3d(node[0].as<double>(), node[1].as<double>(), node[2].as<double>());
}

int fingerIndex(const std::string& name) {
  static const char* names[kNumFingers] = {"thumb", "index", "middle", "ring", "pinky"};
  for (int i = 0; i < kNumFingers; ++i)
    if (name == names[i])
      return i;
  return -1;
}

}  // namespace

// ==================================================================== objects and parameters

namespace {

// The bar, the part, the bar's stand and the puzzle pieces are light and touch each other and
// the fingers through small spheres: with the hands' material (2e7 Pa, 1 s/m) the bar dropped
// from 4 cm onto the part made the 1 ms fixed step diverge (NaN) in 8 of 10 drops (test
// PegInHoleWorld.BarDroppedOntoThePart...; at 1e7 Pa in 6, at 5e6 Pa and below in none), and with
// 30 ms of link delay so did the puzzle. Their surfaces take 2e6 Pa (a contact of the fingers
// with them is as soft as that: Simbody combines the two surfaces' stiffnesses in series) and
// the little dissipation of aluminium and printed plastic, which bounce (restitution about 0.85
// at 1 m/s: Hunt-Crossley c = 3 (1 - e) / (2 v) = 0.2 s/m; we take 0.1).
void giveLightObjectMaterial(WorldObject& o) {
  o.stiffness_pa = 2e6;
  o.dissipation_s_per_m = 0.1;
}

}  // namespace

std::vector<WorldObject> defaultWorldObjects() {
  std::vector<WorldObject> objects;
  auto pose = [](double x, double y, double z, double yaw) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(x, y, z);
    return p;
  };
  // Heights: the table top lies 0.35 m below the avatar torso (1.10 m shoulders, 0.75 m top).
  const double top = -0.35;
  {
    // Metal vase: 1.0 kg, 0.22 m tall, a 0.05 m radius body on a foot ring; frame at the foot.
    WorldObject vase;
    vase.name = "vase";
    vase.mass_kg = 1.0;
    vase.com_in_object = Eigen::Vector3d(0, 0, 0.09);
    vase.inertia_diagonal_kg_m2 = Eigen::Vector3d(4.6e-3, 4.6e-3, 1.8e-3);
    for (int i = 0; i < 4; ++i) {
      const double a = M_PI / 2 * i;
      vase.spheres.push_back(
          {Eigen::Vector3d(0.04 * std::cos(a), 0.04 * std::sin(a), 0.008), 0.008});
    }
    vase.spheres.push_back({Eigen::Vector3d(0, 0, 0.08), 0.05});
    vase.spheres.push_back({Eigen::Vector3d(0, 0, 0.17), 0.04});
    // Where the vase tasks place it, clear of the resting hands (at 0.50 m, 0.25 m right it stood
    // under the right hand at its home: 1 kN of contact at start-up, the vase thrown 0.28 m).
    vase.pose_torso_object = pose(0.58, -0.27, top, 0.0);
    objects.push_back(vase);
  }
  {
    // Aluminium bar (peg): 20 x 20 x 150 mm, 0.16 kg, lying along its x; frame at its centre.
    // Its square section is four rows of spheres along the edges (a 20 mm square with 5.5 mm
    // round edges), nine to a row, so it lies on a face and cannot roll as a cylinder would;
    // its corners reach 11.9 mm from the axis, inside the part's 12 mm hole.
    WorldObject bar;
    bar.name = "peg";
    bar.mass_kg = 0.16;
    bar.inertia_diagonal_kg_m2 = Eigen::Vector3d(1.1e-5, 3.0e-4, 3.0e-4);
    giveLightObjectMaterial(bar);
    // Smooth aluminium and printed plastic: little friction against the fingers ("very little
    // friction between the finger and objects", the user study), about 0.35 / 0.3 (combined with
    // the hands' rubber-like 0.9 / 0.7: 0.5 / 0.42).
    bar.static_friction = 0.35;
    bar.dynamic_friction = 0.3;
    constexpr double kEdgeRadius = 0.0055, kEdgeOffset = 0.0045, kEndCentre = 0.075 - kEdgeRadius;
    constexpr int kStations = 9;
    for (int i = 0; i < kStations; ++i) {
      const double x = -kEndCentre + 2.0 * kEndCentre * i / (kStations - 1);
      for (double y : {-kEdgeOffset, kEdgeOffset})
        for (double z : {-kEdgeOffset, kEdgeOffset})
          bar.spheres.push_back({Eigen::Vector3d(x, y, z), kEdgeRadius});
    }
    bar.pose_torso_object = pose(0.45, -0.10, top + 0.010, 0.0);
    objects.push_back(bar);
  }
  {
    // Printed part with a hole: a block 96 mm across and 28 mm high with a 24 mm bore along its z
    // (for the 20 mm bar), 0.12 kg. The bore's wall is two rings of eight spheres (8 mm, touching
    // their neighbours) at 8 and 20 mm height, so the bore is 24 mm wide over most of the depth;
    // the outside a ring of eight 14 mm spheres. A single ring of six 14 mm spheres narrowed the
    // bore to 24 mm only at mid-height and opened it to 52 mm at the top: a bar released 3 deg
    // from upright fell over that rounded lip to 31 deg, tipping the part.
    WorldObject part;
    part.name = "hole_part";
    part.mass_kg = 0.12;
    part.com_in_object = Eigen::Vector3d(0, 0, 0.014);
    part.inertia_diagonal_kg_m2 = Eigen::Vector3d(6.6e-5, 6.6e-5, 1.2e-4);
    giveLightObjectMaterial(part);
    part.static_friction = 0.35;
    part.dynamic_friction = 0.3;
    for (double z : {0.008, 0.020})
      for (int i = 0; i < 8; ++i) {
        const double a = M_PI / 4 * i;
        part.spheres.push_back(
            {Eigen::Vector3d(0.020 * std::cos(a), 0.020 * std::sin(a), z), 0.008});
      }
    for (int i = 0; i < 8; ++i) {
      const double a = M_PI / 4 * (i + 0.5);
      part.spheres.push_back(
          {Eigen::Vector3d(0.034 * std::cos(a), 0.034 * std::sin(a), 0.014), 0.014});
    }
    part.pose_torso_object = pose(0.45, 0.15, top, 0.0);
    objects.push_back(part);
  }
  {
    // A stand for the bar (optional: peg-in-hole), standing on the table: a 48 mm high tube
    // with a weighted foot (0.8 kg), two rings of six spheres, whose 28 mm bore holds the bar
    // upright with play (it leans at most about 5 deg) to be picked from above. A bore as tight
    // as the part's (0.1 mm of play) made the ring and the light bar ring against each other on
    // the 1 ms step. Free, not welded to the table: the hour-long run parks it out of reach in
    // the other tasks (welded where peg_in_hole wants it, the puzzle's fingers met it carrying
    // the first piece, a joint-6 torque stop every cycle).
    WorldObject stand;
    stand.name = "bar_stand";
    stand.mass_kg = 0.8;
    stand.com_in_object = Eigen::Vector3d(0, 0, 0.012);
    stand.inertia_diagonal_kg_m2 = Eigen::Vector3d(4.2e-4, 4.2e-4, 6.8e-4);
    for (double z : {0.012, 0.036})
      for (int i = 0; i < 6; ++i) {
        const double a = M_PI / 3 * i;
        stand.spheres.push_back(
            {Eigen::Vector3d(0.026 * std::cos(a), 0.026 * std::sin(a), z), 0.012});
      }
    giveLightObjectMaterial(stand);
    stand.pose_torso_object = pose(0.42, -0.17, top, 0.0);
    stand.optional = true;
    objects.push_back(stand);
  }
  for (int k = 0; k < 3; ++k) {
    // Puzzle pieces: 60 x 60 x 15 mm, 0.05 kg; three spheres of the half thickness each.
    WorldObject piece;
    piece.name = "puzzle_" + std::to_string(k);
    piece.mass_kg = 0.05;
    piece.inertia_diagonal_kg_m2 = Eigen::Vector3d(1.6e-5, 1.6e-5, 3.0e-5);
    giveLightObjectMaterial(piece);
    for (int i = 0; i < 3; ++i) {
      const double a = 2 * M_PI / 3 * i;
      piece.spheres.push_back(
          {Eigen::Vector3d(0.022 * std::cos(a), 0.022 * std::sin(a), 0.0075), 0.0075});
    }
    piece.pose_torso_object = pose(0.60, 0.05 + 0.09 * k, top, 0.3 * k);
    objects.push_back(piece);
  }
  {
    // A partner's hand for the high five and the handshake: a palm-sized sphere held still.
    WorldObject hand;
    hand.name = "partner_hand";
    hand.mass_kg = 0.5;
    hand.inertia_diagonal_kg_m2 = Eigen::Vector3d(5e-4, 5e-4, 5e-4);
    hand.spheres.push_back({Eigen::Vector3d::Zero(), 0.05});
    hand.pose_torso_object = pose(0.70, -0.25, 0.15, 0.0);
    hand.fixed = true;
    hand.optional = true;
    objects.push_back(hand);
  }
  return objects;
}

const char* StationSimulatorConfig::integratorName(Integrator integrator) {
  return integrator == Integrator::kSemiExplicitEuler ? "semi_explicit_euler"
                                                      : "semi_explicit_euler2";
}

StationSimulatorConfig::Integrator StationSimulatorConfig::parseIntegrator(
    const std::string& name) {
  for (Integrator i : {Integrator::kSemiExplicitEuler2, Integrator::kSemiExplicitEuler})
    if (name == integratorName(i))
      return i;
  throw std::invalid_argument("integrator = '" + name +
                              "' must be semi_explicit_euler2 or semi_explicit_euler");
}

void ContactParameters::validate() const {
  auto require = [](bool ok, const std::string& name, double v, const std::string& range) {
    if (!ok)
      throw std::invalid_argument("ContactParameters." + name + " = " + std::to_string(v) +
                                  " outside " + range);
  };
  require(stiffness_pa >= 1e4 && stiffness_pa <= 1e10, "stiffness_pa", stiffness_pa,
          "[1e4, 1e10] Pa");
  require(dissipation_s_per_m >= 0.0 && dissipation_s_per_m <= 100.0, "dissipation_s_per_m",
          dissipation_s_per_m, "[0, 100] s/m");
  require(static_friction >= 0.0 && static_friction <= 5.0, "static_friction", static_friction,
          "[0, 5]");
  require(dynamic_friction >= 0.0 && dynamic_friction <= static_friction, "dynamic_friction",
          dynamic_friction, "[0, static_friction]");
  require(viscous_friction >= 0.0 && viscous_friction <= 100.0, "viscous_friction",
          viscous_friction, "[0, 100]");
  require(transition_velocity_m_per_s > 0.0 && transition_velocity_m_per_s <= 1.0,
          "transition_velocity_m_per_s", transition_velocity_m_per_s, "(0, 1] m/s");
  require(first_contact_link >= 0 && first_contact_link <= 8, "first_contact_link",
          first_contact_link, "[0, 8]");
  require(grasp_contact_force_n > 0.0 && grasp_contact_force_n <= 100.0, "grasp_contact_force_n",
          grasp_contact_force_n, "(0, 100] N");
  require(grasp_frequency_hz >= 1.0 && grasp_frequency_hz <= 100.0, "grasp_frequency_hz",
          grasp_frequency_hz, "[1, 100] Hz");
  require(grasp_damping_ratio >= 0.0 && grasp_damping_ratio <= 5.0, "grasp_damping_ratio",
          grasp_damping_ratio, "[0, 5]");
  require(grasp_release_ticks >= 1 && grasp_release_ticks <= 10000, "grasp_release_ticks",
          grasp_release_ticks, "[1, 10000] ticks");
}

void FingerServoParameters::validate() const {
  auto require = [](bool ok, const std::string& name, double v, const std::string& range) {
    if (!ok)
      throw std::invalid_argument("FingerServoParameters." + name + " = " + std::to_string(v) +
                                  " outside " + range);
  };
  require(kp_nm_per_rad > 0.0 && kp_nm_per_rad <= 100.0, "kp_nm_per_rad", kp_nm_per_rad,
          "(0, 100] Nm/rad");
  require(ki_nm_per_rad_s >= 0.0 && ki_nm_per_rad_s <= 1000.0, "ki_nm_per_rad_s", ki_nm_per_rad_s,
          "[0, 1000] Nm/(rad s)");
  require(kd_nm_s_per_rad >= 0.0 && kd_nm_s_per_rad <= 10.0, "kd_nm_s_per_rad", kd_nm_s_per_rad,
          "[0, 10] Nms/rad");
  require(torque_constant_nm_per_a > 0.0 && torque_constant_nm_per_a <= 100.0,
          "torque_constant_nm_per_a", torque_constant_nm_per_a, "(0, 100] Nm/A");
  require(rotor_inertia_kg_m2 >= 1e-6 && rotor_inertia_kg_m2 <= 1.0, "rotor_inertia_kg_m2",
          rotor_inertia_kg_m2, "[1e-6, 1] kg m^2");
  require(stop_stiffness_nm_per_rad >= 0.0 && stop_stiffness_nm_per_rad <= 1000.0,
          "stop_stiffness_nm_per_rad", stop_stiffness_nm_per_rad, "[0, 1000] Nm/rad");
  require(coupling_stiffness_nm_per_rad > 0.0 && coupling_stiffness_nm_per_rad <= 1000.0,
          "coupling_stiffness_nm_per_rad", coupling_stiffness_nm_per_rad, "(0, 1000] Nm/rad");
  require(coupling_damping_nm_s_per_rad >= 0.0 && coupling_damping_nm_s_per_rad <= 10.0,
          "coupling_damping_nm_s_per_rad", coupling_damping_nm_s_per_rad, "[0, 10] Nms/rad");
  require(coupling_inertia_kg_m2 >= 1e-6 && coupling_inertia_kg_m2 <= 1.0, "coupling_inertia_kg_m2",
          coupling_inertia_kg_m2, "[1e-6, 1] kg m^2");
}

StationSimulatorConfig StationSimulatorConfig::load(StationKind kind,
                                                    const std::string& source_dir,
                                                    const std::string& urdf_path) {
  StationSimulatorConfig c;
  c.kind = kind;
  c.station = kind == StationKind::kAvatar ? "avatar" : "operator";
  c.source_dir = source_dir;
  std::ifstream in(urdf_path);
  if (!in)
    throw std::invalid_argument("StationSimulator: cannot read URDF '" + urdf_path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  c.urdf_xml = buffer.str();
  const std::string station_file = source_dir + "/config/stations/" + c.station + ".yaml";
  const YAML::Node root = loadYaml(station_file);
  for (int s = 0; s < kNumSides; ++s) {
    const std::string side = toString(static_cast<Side>(s));
    const YAML::Node arm = root["arms"][side];
    // The home joints sit with the arm (avatar) or with the selected mount preset (operator).
    YAML::Node home = arm["home"];
    std::string where = "arms." + side + ".home";
    if (!home && root["default_mount"] && root["mounts"]) {
      const std::string preset = root["default_mount"].as<std::string>();
      home = root["mounts"][preset][side]["home"];
      where = "mounts." + preset + "." + side + ".home";
    }
    c.home_q[s] = readVector7(home, station_file + ": " + where);
    c.end_effector[s] = arm["end_effector"] ? arm["end_effector"].as<std::string>() : "";
    c.ft[s].seed =
        1000 + 17 * static_cast<std::uint64_t>(s) + (kind == StationKind::kAvatar ? 0 : 5);
  }
  if (const YAML::Node reflex = root["reflex"]) {
    // Collision thresholds of the station's arms (FCI setCollisionBehavior), both sides.
    for (int s = 0; s < kNumSides; ++s) {
      ArmInterfaceParameters& a = c.arm[s];
      if (reflex["external_torque_threshold_nm"])
        a.external_torque_threshold_nm =
            readVector7(reflex["external_torque_threshold_nm"],
                        station_file + ": reflex.external_torque_threshold_nm");
      if (reflex["external_force_threshold_n"])
        a.external_force_threshold_n =
            readVector3(reflex["external_force_threshold_n"],
                        station_file + ": reflex.external_force_threshold_n");
      if (reflex["external_moment_threshold_nm"])
        a.external_moment_threshold_nm =
            readVector3(reflex["external_moment_threshold_nm"],
                        station_file + ": reflex.external_moment_threshold_nm");
    }
  }
  if (const YAML::Node couplings = root["finger_couplings"]) {
    try {
      c.finger_couplings = couplings.as<bool>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(station_file + ": finger_couplings must be true or false");
    }
  }
  if (const YAML::Node integrator = root["integrator"]) {
    try {
      c.integrator = parseIntegrator(integrator.as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(station_file + ": " + e.what());
    }
  }
  if (kind == StationKind::kAvatar) {
    const YAML::Node table = root["table"];
    if (table) {
      c.table_top_centre = readVector3(table["top_centre"], station_file + ": table.top_centre");
      c.table_size = readVector3(table["size"], station_file + ": table.size");
    }
    for (const WorldObject& o : defaultWorldObjects())
      if (!o.optional)
        c.objects.push_back(o);
  } else {
    c.table_enabled = false;
  }
  return c;
}

namespace {

/// The default object of that name at the placed pose; nullopt when there is none.
std::optional<WorldObject> placedDefaultObject(const ScenarioObject& placed) {
  for (WorldObject& o : defaultWorldObjects())
    if (o.name == placed.name) {
      o.pose_torso_object = placed.pose_torso_object;
      return o;
    }
  return std::nullopt;
}

}  // namespace

void StationSimulatorConfig::applyScenario(const Scenario& scenario) {
  if (scenario.objects().empty() || kind != StationKind::kAvatar)
    return;
  std::vector<WorldObject> placed_objects;
  for (const ScenarioObject& placed : scenario.objects()) {
    std::optional<WorldObject> object = placedDefaultObject(placed);
    if (!object)
      throw ScenarioError("scenario '" + scenario.name() + "': objects." + placed.name +
                          ": no such object in the avatar world");
    placed_objects.push_back(std::move(*object));
  }
  objects = placed_objects;
}

void StationSimulatorConfig::addObjects(const std::vector<ScenarioObject>& added) {
  for (const ScenarioObject& placed : added) {
    std::optional<WorldObject> object = placedDefaultObject(placed);
    if (!object)
      throw std::invalid_argument("StationSimulatorConfig::addObjects: '" + placed.name +
                                  "': no such object in the avatar world");
    if (std::any_of(objects.begin(), objects.end(),
                    [&](const WorldObject& o) { return o.name == placed.name; }))
      throw std::invalid_argument("StationSimulatorConfig::addObjects: '" + placed.name +
                                  "' is in the world already");
    objects.push_back(std::move(*object));
  }
}

void StationSimulatorConfig::validate() const {
  if (urdf_xml.empty())
    throw std::invalid_argument("StationSimulatorConfig.urdf_xml is empty");
  if (station.empty())
    throw std::invalid_argument("StationSimulatorConfig.station is empty");
  for (int s = 0; s < kNumSides; ++s) {
    arm[s].validate();
    ft[s].validate();
    if (!home_q[s].allFinite())
      throw std::invalid_argument("StationSimulatorConfig.home_q has a non-finite value");
  }
  contact.validate();
  finger_servo.validate();
  human.validate();
  if (!(integrator_accuracy > 1e-8 && integrator_accuracy <= 0.5))
    throw std::invalid_argument("StationSimulatorConfig.integrator_accuracy = " +
                                std::to_string(integrator_accuracy) + " outside (1e-8, 0.5]");
  if (!(gravity_m_per_s2 >= 0.0 && gravity_m_per_s2 <= 20.0))
    throw std::invalid_argument("StationSimulatorConfig.gravity_m_per_s2 = " +
                                std::to_string(gravity_m_per_s2) + " outside [0, 20] m/s^2");
  for (const WorldObject& o : objects) {
    if (o.spheres.empty() || !(o.mass_kg > 0.0))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "' needs a positive mass and at least one sphere");
    if (!(o.stiffness_pa <= 1e12) || (o.stiffness_pa >= 0.0 && o.stiffness_pa < 1e3))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "'.stiffness_pa = " + std::to_string(o.stiffness_pa) +
                                  " must lie in [1e3, 1e12] Pa (negative: the station's)");
    if (!(o.dissipation_s_per_m <= 10.0))  // negative: the station's; NaN refused
      throw std::invalid_argument(
          "StationSimulatorConfig.objects: '" + o.name +
          "'.dissipation_s_per_m = " + std::to_string(o.dissipation_s_per_m) +
          " must be at most 10 s/m (negative: the station's)");
    if (!(o.static_friction <= 5.0) || !(o.dynamic_friction <= 5.0) ||
        (o.static_friction >= 0.0) != (o.dynamic_friction >= 0.0) ||
        (o.static_friction >= 0.0 && o.dynamic_friction > o.static_friction))
      throw std::invalid_argument("StationSimulatorConfig.objects: '" + o.name +
                                  "': static_friction = " + std::to_string(o.static_friction) +
                                  ", dynamic_friction = " + std::to_string(o.dynamic_friction) +
                                  ": both at most 5, dynamic at most static, or both negative "
                                  "(the station's)");
  }
}

// ==================================================================== the simulator

namespace {

enum class Part { kNone, kArmLink, kPalm, kFinger, kObject, kTable };

struct SurfaceRole {
  Part part = Part::kNone;
  int side = -1;    // arm owner
  int finger = -1;  // channel index
  bool thumb = false;
  int object = -1;
  int link = -1;  // arm link number (5, 6, 7; 8 for the sensor mount)
};

struct FingerChannel {
  std::string name;
  MobilizedBodyIndex mobod;
  SimTK::UIndex u_index;
  double lower = 0.0, upper = 0.0;  // [rad]
  double velocity = 1.0;            // [rad/s]
  double effort = 1.0;              // [Nm]
  std::vector<int> fingers;         // the finger(s) the channel moves
  std::vector<int> brake_fingers;   // the glove brake(s) its current drives
  bool thumb = false;
  double target = 0.0;    // commanded [rad]
  double setpoint = 0.0;  // rate-limited toward target [rad]
  double integral = 0.0;  // ki * int(setpoint - q) dt [Nm], within +-effort
  FingerChannelState state;
};

struct Grasp {
  bool active = false;
  int side = -1;
  Transform X_palm_object;
  int low_contact_ticks = 0;
  double stiffness = 0.0, damping = 0.0;  // [N/m], [Ns/m]
  // Per principal axis of the object (its frame's axes): the stiffness of the largest inertia
  // at grasp_frequency_hz on every axis, and on each axis the damping of grasp_damping_ratio for
  // that axis' own inertia. The damping of the largest inertia on every axis made a slender
  // object's step unstable about its long axis (the bar: 27 times its axial inertia, c dt / I = 6
  // on the 1 ms semi-explicit step; NaN within ticks of the grasp).
  Vec3 rot_stiffness{0.0}, rot_damping{0.0};  // [Nm/rad], [Nms/rad]
};

struct ArmSim {
  MatterChain chain;
  std::vector<MobilizedBodyIndex> joints;  // 7
  std::vector<SimTK::UIndex> u;            // 7
  std::vector<Transform> X_BM;             // joint frame on each moving body
  std::vector<MobilizedBodyIndex> link_bodies_for_gravity;
  MobilizedBodyIndex sensor_body;  // link7 body, carries the sensor frame
  Transform X_sensorbody_sensor;
  MobilizedBodyIndex distal;  // end-effector, frame = sensor frame
  Transform X_sensor_hand;
  Transform X_world_base;
  std::unique_ptr<ArmInterface> iface;
  std::unique_ptr<FtSensorModel> ft;
  Vector7d tau_motor = Vector7d::Zero();      // held over the step
  Vector7d gravity_model = Vector7d::Zero();  // at the current state
  Vector7d q = Vector7d::Zero(), qd = Vector7d::Zero();
  Vector6d true_sensor_wrench = Vector6d::Zero();
  Vector7d tau_external = Vector7d::Zero();  // estimate of the last dynamics
  Vector7d qdd = Vector7d::Zero();           // [rad/s^2] of the last dynamics
  Vector6d wrench_external_in_base = Vector6d::Zero();
  Vector6d wrench_external_in_hand = Vector6d::Zero();
  bool ft_ready = false;
  UrdfMassProperties end_effector;
  std::vector<FingerChannel> fingers;
  struct Coupled {
    std::string name;
    MobilizedBodyIndex body, channel_body;
    double multiplier = 1.0, offset = 0.0;
  };
  std::vector<Coupled> coupled;  // with finger_couplings
  std::vector<std::string> finger_names;
  std::vector<std::vector<int>> finger_fingers;
  std::vector<FingerChannelState> finger_states;
  // operator
  MobilizedBodyIndex human;
  SimulatedHuman::Kinematics intended;
  std::array<bool, kNumFingers> brakes{};
  Eigen::Vector3d hand_contact_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d link_contact_force = Eigen::Vector3d::Zero();
  Vector7d limit_lo = Vector7d::Zero(), limit_hi = Vector7d::Zero();
};

}  // namespace

namespace {

struct World {
  StationSimulatorConfig config;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  SimTK::GeneralForceSubsystem forces{system};
  SimTK::ContactTrackerSubsystem tracker{system};
  SimTK::CompliantContactSubsystem contact{system, tracker};
  std::unique_ptr<SimTK::Integrator> integrator;
  std::array<ArmSim, kNumSides> arms;
  SimulatedHuman human{SimulatedHumanParameters()};
  const Scenario* scenario = nullptr;
  double scenario_start_s = 0.0;  // [s] simulator time of the scenario's t = 0
  Eigen::Isometry3d X_world_torso = Eigen::Isometry3d::Identity();
  std::vector<MobilizedBodyIndex> objects;
  std::vector<Grasp> grasps;
  std::vector<SurfaceRole> roles;              // by ContactSurfaceIndex
  mutable std::int64_t force_evaluations = 0;  // StationForces::calcForce calls
  std::int64_t tick = 0;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();

  // Preallocated work space.
  SimTK::Vector_<SpatialVec> body_forces;
  SimTK::Vector_<SpatialVec> reactions;
  SimTK::Vector mobility_forces, residual, generalized, unit, mass_column;
  // Per object per side: finger channels pressing it this tick.
  std::vector<std::array<int, kNumSides>> finger_contacts;
  std::vector<std::array<bool, kNumSides>> thumb_contacts;
  std::vector<std::array<std::uint32_t, kNumSides>> finger_contact_mask;

  explicit World(const StationSimulatorConfig& c) : config(c) {}
  void build();
  void computeGravityModel(const State& s);
  void computeMassMatrix(const State& s, int side, Matrix7d& m);
  void measureDynamics(const State& s);
  void measureKinematics(const State& s, bool end_tick);
  void updateGrasps(const State& s);
};

}  // namespace

namespace {

/// Every force the station's actors apply: the arms' motors and friction and joint stops, the
/// finger servos, the simulated human, and the grasp welds.
class StationForces : public SimTK::Force::Custom::Implementation {
 public:
  explicit StationForces(const World* sim) : sim_(sim) {}

  void calcForce(const State& s,
                 SimTK::Vector_<SpatialVec>& body_forces,
                 SimTK::Vector_<Vec3>&,
                 SimTK::Vector& mobility_forces) const override;
  SimTK::Real calcPotentialEnergy(const State&) const override { return 0.0; }

 private:
  const World* sim_;
};

constexpr double kArmStopStiffness = 2000.0;  // [Nm/rad] hard stop beyond the joint range
constexpr double kArmStopDamping = 5.0;       // [Nms/rad] while moving into the stop

double stopTorque(double q, double u, double lo, double hi, double k, double d) {
  if (q < lo)
    return k * (lo - q) - (u < 0.0 ? d * u : 0.0);
  if (q > hi)
    return k * (hi - q) - (u > 0.0 ? d * u : 0.0);
  return 0.0;
}

SimulatedHuman::Kinematics kinematicsOf(const MobilizedBody& body,
                                        const State& s,
                                        const Transform& X_B_frame) {
  SimulatedHuman::Kinematics k;
  const Transform X_G = body.getBodyTransform(s) * X_B_frame;
  k.pose.linear() = toEigen(X_G.R());
  k.pose.translation() = toEigen(X_G.p());
  k.linear_velocity = toEigen(body.findStationVelocityInGround(s, X_B_frame.p()));
  k.angular_velocity = toEigen(body.getBodyAngularVelocity(s));
  return k;
}

void StationForces::calcForce(const State& s,
                              SimTK::Vector_<SpatialVec>& body_forces,
                              SimTK::Vector_<Vec3>&,
                              SimTK::Vector& mobility_forces) const {
  const World& sim = *sim_;
  ++sim.force_evaluations;
  const SimTK::SimbodyMatterSubsystem& matter = sim.matter;
  for (int side = 0; side < kNumSides; ++side) {
    const ArmSim& arm = sim.arms[side];
    const ArmInterfaceParameters& p = arm.iface->parameters();
    Vector7d qd;
    for (int i = 0; i < kArmDof; ++i)
      qd[i] = s.getU()[arm.u[i]];
    Vector7d friction = Vector7d::Zero();
    if (p.friction_enabled)
      friction = p.friction.torque(qd);
    for (int i = 0; i < kArmDof; ++i) {
      const MobilizedBody& joint = matter.getMobilizedBody(arm.joints[i]);
      const double q = joint.getOneQ(s, 0);
      const double tau = arm.tau_motor[i] - friction[i] +
                         stopTorque(q, qd[i], arm.limit_lo[i], arm.limit_hi[i], kArmStopStiffness,
                                    kArmStopDamping);
      joint.applyOneMobilityForce(s, 0, tau, mobility_forces);
    }
    const FingerServoParameters& servo = sim.config.finger_servo;
    for (const FingerChannel& f : arm.fingers) {
      const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
      const double q = body.getOneQ(s, 0);
      const double u = body.getOneU(s, 0);
      double tau = servo.kp_nm_per_rad * (f.setpoint - q) + f.integral - servo.kd_nm_s_per_rad * u;
      tau = std::max(-f.effort, std::min(f.effort, tau));
      tau += stopTorque(q, u, f.lower, f.upper, servo.stop_stiffness_nm_per_rad, 0.0);
      body.applyOneMobilityForce(s, 0, tau, mobility_forces);
    }
    // The linkages of the coupled joints, elastic: energy k/2 e^2 with e = q_c - m q_ch - c;
    // the channel's joint carries m times the reaction (its drive feels the finger's load).
    for (const ArmSim::Coupled& c : arm.coupled) {
      const MobilizedBody& body = matter.getMobilizedBody(c.body);
      const MobilizedBody& channel = matter.getMobilizedBody(c.channel_body);
      const double e = body.getOneQ(s, 0) - c.multiplier * channel.getOneQ(s, 0) - c.offset;
      const double ed = body.getOneU(s, 0) - c.multiplier * channel.getOneU(s, 0);
      const double tau =
          -servo.coupling_stiffness_nm_per_rad * e - servo.coupling_damping_nm_s_per_rad * ed;
      body.applyOneMobilityForce(s, 0, tau, mobility_forces);
      channel.applyOneMobilityForce(s, 0, -c.multiplier * tau, mobility_forces);
    }
    if (arm.human.isValid()) {
      const MobilizedBody& hand = matter.getMobilizedBody(arm.human);
      const MobilizedBody& glove = matter.getMobilizedBody(arm.distal);
      const SimulatedHuman::Kinematics h = kinematicsOf(hand, s, Transform());
      const SimulatedHuman::Kinematics g = kinematicsOf(glove, s, arm.X_sensor_hand);
      const Vector6d w_arm = sim.human.armWrench(h, arm.intended, sim.gravity);
      const Vector6d w_coupling = sim.human.couplingWrench(h, g);
      hand.applyBodyForce(s,
                          SpatialVec(toVec3(w_arm.tail<3>() + w_coupling.tail<3>()),
                                     toVec3(w_arm.head<3>() + w_coupling.head<3>())),
                          body_forces);
      glove.applyForceToBodyPoint(s, arm.X_sensor_hand.p(), toVec3(-w_coupling.head<3>()),
                                  body_forces);
      glove.applyBodyTorque(s, toVec3(-w_coupling.tail<3>()), body_forces);
    }
  }
  for (std::size_t o = 0; o < sim.grasps.size(); ++o) {
    const Grasp& g = sim.grasps[o];
    if (!g.active)
      continue;
    const MobilizedBody& palm = matter.getMobilizedBody(sim.arms[g.side].distal);
    const MobilizedBody& object = matter.getMobilizedBody(sim.objects[o]);
    const Transform X_G_palm = palm.getBodyTransform(s);
    const Transform X_G_desired = X_G_palm * g.X_palm_object;
    const Transform& X_G_object = object.getBodyTransform(s);
    const Vec3 v_desired = palm.findStationVelocityInGround(s, g.X_palm_object.p());
    const Vec3 v_object = object.getBodyOriginVelocity(s);
    const Vec3 force =
        g.stiffness * (X_G_desired.p() - X_G_object.p()) + g.damping * (v_desired - v_object);
    const Eigen::Vector3d rot = rotationVector(toEigen(X_G_object.R()), toEigen(X_G_desired.R()));
    // In the object's axes, per principal axis, and back to ground.
    const SimTK::Rotation& R_G_object = X_G_object.R();
    const Vec3 rot_in_object = ~R_G_object * toVec3(rot);
    const Vec3 w_in_object =
        ~R_G_object * (palm.getBodyAngularVelocity(s) - object.getBodyAngularVelocity(s));
    Vec3 torque_in_object;
    for (int i = 0; i < 3; ++i)
      torque_in_object[i] =
          g.rot_stiffness[i] * rot_in_object[i] + g.rot_damping[i] * w_in_object[i];
    const Vec3 torque = R_G_object * torque_in_object;
    object.applyBodyForce(s, SpatialVec(torque, force), body_forces);
    palm.applyForceToBodyPoint(s, g.X_palm_object.p(), -force, body_forces);
    palm.applyBodyTorque(s, -torque, body_forces);
  }
}

}  // namespace

struct StationSimulator::Impl : World {
  using World::World;
};

namespace {

void World::build() {
  config.validate();
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(config.urdf_xml);
  if (!model)
    throw std::invalid_argument("StationSimulator: the URDF does not parse");
  const std::string prefix = config.station + "/";
  const std::string root = model->getRoot()->name;
  gravity = Eigen::Vector3d(0, 0, -config.gravity_m_per_s2);
  if (config.gravity_m_per_s2 > 0.0)
    SimTK::Force::Gravity(forces, matter, SimTK::UnitVec3(0, 0, -1), config.gravity_m_per_s2);
  X_world_torso = poseInAncestor(*model, root, prefix + "torso");

  const ContactParameters& cp = config.contact;
  const SimTK::ContactMaterial material(cp.stiffness_pa, cp.dissipation_s_per_m, cp.static_friction,
                                        cp.dynamic_friction, cp.viscous_friction);
  contact.setTransitionVelocity(cp.transition_velocity_m_per_s);
  const bool with_contact = config.kind == StationKind::kAvatar && cp.enabled;
  // Surfaces are numbered by the tracker in the order bodies and surfaces are added; keep the
  // roles in a map from (body, ordinal) and resolve after realizeTopology().
  std::vector<std::pair<std::pair<MobilizedBodyIndex, int>, SurfaceRole>> pending_roles;
  auto addSphere = [&](MobilizedBodyIndex body, const Eigen::Vector3d& centre, double radius,
                       SimTK::ContactCliqueId clique, const SurfaceRole& role,
                       const SimTK::ContactMaterial& sphere_material) {
    SimTK::ContactSurface surface(SimTK::ContactGeometry::Sphere(radius), sphere_material);
    if (clique.isValid())
      surface.joinClique(clique);
    const int ordinal = matter.updMobilizedBody(body).updBody().addContactSurface(
        Transform(toVec3(centre)), surface);
    pending_roles.push_back({{body, ordinal}, role});
  };

  if (with_contact && config.table_enabled) {
    // The table top as a half-space (solid on its +x side, turned to face up).
    const int ordinal = matter.updGround().updBody().addContactSurface(
        Transform(SimTK::Rotation(SimTK::Pi / 2, SimTK::YAxis), toVec3(config.table_top_centre)),
        SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material));
    SurfaceRole role;
    role.part = Part::kTable;
    pending_roles.push_back({{SimTK::GroundIndex, ordinal}, role});
  }

  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    const std::string sp = prefix + toString(static_cast<Side>(side)) + "/";
    const UrdfChain chain = parseUrdfChain(config.urdf_xml, sp + "link0", sp + "ft_sensor");
    if (chain.dof() != kArmDof)
      throw std::invalid_argument("StationSimulator: the chain " + sp + "link0 -> " + sp +
                                  "ft_sensor has " + std::to_string(chain.dof()) +
                                  " movable joints, expected 7");
    arm.X_world_base = toSimTK(chain.pose_root_base);
    arm.chain = buildChainInMatter(matter, matter.Ground(), arm.X_world_base, chain);
    arm.joints = arm.chain.mobilizers;
    arm.sensor_body = arm.chain.tip_body;
    arm.X_sensorbody_sensor = arm.chain.tip_frame;
    for (int i = 0; i < kArmDof; ++i) {
      arm.X_BM.push_back(matter.getMobilizedBody(arm.joints[i]).getDefaultOutboardFrame());
      arm.link_bodies_for_gravity.push_back(arm.joints[i]);
      arm.limit_lo[i] = chain.joints[i].description.lower;
      arm.limit_hi[i] = chain.joints[i].description.upper;
    }
    arm.iface = std::make_unique<ArmInterface>(config.arm[side]);
    arm.ft = std::make_unique<FtSensorModel>(config.ft[side]);

    // ---- the end-effector: everything below the sensor, one welded body (+ finger channels)
    urdf::LinkConstSharedPtr sensor_link = model->getLink(sp + "ft_sensor");
    if (!sensor_link)
      throw std::invalid_argument("StationSimulator: no link " + sp + "ft_sensor");
    arm.X_sensor_hand = toSimTK(poseInAncestor(*model, sp + "ft_sensor", sp + "hand"));

    // Channels of the hand, from config/hands/<end_effector>.yaml (when it exists).
    struct ChannelSpec {
      std::string name;
      double lower, upper, velocity, effort;
      std::vector<int> fingers;
      std::vector<int> brake_fingers;  // `brake_fingers` when given, else `fingers`
    };
    // A coupled joint (`coupled` in the hand file): q = multiplier * q_channel + offset.
    struct CouplingSpec {
      std::string channel_joint;  // full URDF joint name of its channel
      double multiplier = 1.0, offset = 0.0;
    };
    std::map<std::string, ChannelSpec> channel_by_joint;    // full URDF joint name -> spec
    std::map<std::string, CouplingSpec> coupling_by_joint;  // full URDF joint name -> coupling
    std::vector<std::string> channel_order;
    if (config.kind == StationKind::kAvatar && !config.end_effector[side].empty()) {
      const std::string hand_file =
          config.source_dir + "/config/hands/" + config.end_effector[side] + ".yaml";
      std::ifstream probe(hand_file);
      if (probe) {
        const YAML::Node hand = loadYaml(hand_file);
        for (const auto& item : hand["channels"]) {
          ChannelSpec spec;
          spec.name = item.first.as<std::string>();
          const YAML::Node c = item.second;
          spec.lower = c["limits"][0].as<double>();
          spec.upper = c["limits"][1].as<double>();
          spec.velocity = c["velocity"].as<double>();
          spec.effort = c["effort"].as<double>();
          for (const auto& f : c["fingers"])
            spec.fingers.push_back(fingerIndex(f.as<std::string>()));
          spec.brake_fingers = spec.fingers;
          if (const YAML::Node brake = c["brake_fingers"]) {
            spec.brake_fingers.clear();
            for (const auto& f : brake)
              spec.brake_fingers.push_back(fingerIndex(f.as<std::string>()));
          }
          const std::string joint = sp + c["joint"].as<std::string>();
          channel_by_joint[joint] = spec;
          channel_order.push_back(joint);
          if (config.finger_couplings) {
            for (const auto& coupled : c["coupled"]) {
              CouplingSpec coupling;
              coupling.channel_joint = joint;
              coupling.multiplier = coupled["multiplier"].as<double>();
              coupling.offset = coupled["offset"].as<double>();
              const std::string name = sp + coupled["joint"].as<std::string>();
              if (!std::isfinite(coupling.multiplier) || !std::isfinite(coupling.offset))
                throw std::invalid_argument(hand_file + ": coupled joint " + name +
                                            ": multiplier and offset must be finite");
              coupling_by_joint[name] = coupling;
            }
          }
        }
      }
    }

    // Walk the subtree below the sensor: each link belongs to the palm (owner -1) or to the
    // body of its nearest moving ancestor joint: a channel's joint, or with finger_couplings a
    // coupled joint (a body of its own, coupled to its channel's below).
    struct OwnedLink {
      urdf::LinkConstSharedPtr link;
      int owner;
      Eigen::Isometry3d pose_owner_link;
    };
    std::vector<OwnedLink> owned;
    struct ChannelBuild {
      ChannelSpec spec;
      int parent_owner;
      Eigen::Isometry3d pose_parent_joint;  // joint frame in the parent owner's frame
      Eigen::Vector3d axis;                 // in the joint (= child link) frame
      MassAccumulator mass;
      std::string joint;     // full URDF joint name
      bool coupled = false;  // a coupled joint's body (not a channel)
      CouplingSpec coupling;
      int channel = -1;  // the build of its channel (itself for a channel)
    };
    std::vector<ChannelBuild> builds;
    std::map<std::string, int> build_of_joint;
    // A coupling is simulated where it is a finger's own linkage: its joint lies below its
    // channel's. The SVH's cross-finger couplings (palm_cup on the thumb's opposition, the index
    // and ring spread on finger_spread) carry whole fingers on another finger's drive; they
    // stay at zero as without couplings.
    auto belowChannel = [](const std::vector<ChannelBuild>& all, int owner,
                           const std::string& channel_joint) {
      for (int up = owner; up >= 0; up = all[static_cast<std::size_t>(up)].parent_owner)
        if (!all[static_cast<std::size_t>(up)].coupled &&
            all[static_cast<std::size_t>(up)].joint == channel_joint)
          return true;
      return false;
    };
    std::vector<std::pair<urdf::LinkConstSharedPtr, std::pair<int, Eigen::Isometry3d>>> stack;
    for (const auto& child : sensor_link->child_links)
      stack.push_back(
          {child,
           {-1,
            toEigen(model->getLink(child->name)->parent_joint->parent_to_joint_origin_transform)}});
    while (!stack.empty()) {
      auto [link, owner_pose] = stack.back();
      stack.pop_back();
      owned.push_back({link, owner_pose.first, owner_pose.second});
      for (const auto& joint : link->child_joints) {
        urdf::LinkConstSharedPtr child = model->getLink(joint->child_link_name);
        const Eigen::Isometry3d pose_owner_joint =
            owner_pose.second * toEigen(joint->parent_to_joint_origin_transform);
        // A moving body of its own for the child: its links are owned by the new build.
        auto newBody = [&](ChannelBuild b) {
          b.joint = joint->name;
          b.parent_owner = owner_pose.first;
          b.pose_parent_joint = pose_owner_joint;
          b.axis = Eigen::Vector3d(joint->axis.x, joint->axis.y, joint->axis.z);
          build_of_joint[joint->name] = static_cast<int>(builds.size());
          builds.push_back(b);
          stack.push_back(
              {child, {static_cast<int>(builds.size()) - 1, Eigen::Isometry3d::Identity()}});
        };
        auto it = channel_by_joint.find(joint->name);
        if (it != channel_by_joint.end()) {
          ChannelBuild b;
          b.spec = it->second;
          newBody(b);
        } else if (auto c = coupling_by_joint.find(joint->name);
                   c != coupling_by_joint.end() &&
                   belowChannel(builds, owner_pose.first, c->second.channel_joint)) {
          ChannelBuild b;
          b.coupled = true;
          b.coupling = c->second;
          b.spec = channel_by_joint.at(c->second.channel_joint);
          newBody(b);
        } else {
          stack.push_back({child, {owner_pose.first, pose_owner_joint}});
        }
      }
    }
    for (std::size_t b = 0; b < builds.size(); ++b) {
      ChannelBuild& build = builds[b];
      build.channel = static_cast<int>(b);
      if (build.coupled) {
        auto it = build_of_joint.find(build.coupling.channel_joint);
        if (it == build_of_joint.end() || builds[it->second].coupled)
          throw std::invalid_argument("StationSimulator: hand channel joint '" +
                                      build.coupling.channel_joint + "' is not below " + sp +
                                      "ft_sensor in the URDF");
        build.channel = it->second;
      }
    }
    MassAccumulator palm_mass, total_mass;
    for (const OwnedLink& l : owned) {
      if (l.owner < 0)
        palm_mass.addLink(*l.link, l.pose_owner_link);
      else
        builds[l.owner].mass.addLink(*l.link, l.pose_owner_link);
    }
    // Total end-effector mass properties in the sensor frame (fingers at zero).
    {
      std::vector<Eigen::Isometry3d> pose_sensor_owner(builds.size());
      for (std::size_t b = 0; b < builds.size(); ++b) {
        const int parent = builds[b].parent_owner;
        pose_sensor_owner[b] =
            (parent < 0 ? Eigen::Isometry3d::Identity() : pose_sensor_owner[parent]) *
            builds[b].pose_parent_joint;
      }
      for (const OwnedLink& l : owned)
        total_mass.addLink(
            *l.link, (l.owner < 0 ? Eigen::Isometry3d::Identity() : pose_sensor_owner[l.owner]) *
                         l.pose_owner_link);
      arm.end_effector = total_mass.result();
    }
    UrdfMassProperties palm = palm_mass.result();
    if (palm.mass_kg <= 0.0) {
      palm.mass_kg = 1e-3;  // a massless end-effector still needs a body
      palm.inertia_about_com = 1e-8 * Eigen::Matrix3d::Identity();
    }
    SimTK::Body::Rigid palm_body(toSimTK(palm));
    MobilizedBody::Weld distal(matter.updMobilizedBody(arm.sensor_body), arm.X_sensorbody_sensor,
                               palm_body, Transform());
    arm.distal = distal.getMobilizedBodyIndex();

    const SimTK::ContactCliqueId clique = SimTK::ContactSurface::createNewContactClique();
    std::vector<MobilizedBodyIndex> owner_body(builds.size());
    std::vector<FingerChannel> channel_of_build(builds.size());
    for (std::size_t b = 0; b < builds.size(); ++b) {
      ChannelBuild& build = builds[b];
      UrdfMassProperties mass = build.mass.result();
      if (mass.mass_kg <= 0.0) {
        mass.mass_kg = 1e-3;
        mass.inertia_about_com = 1e-8 * Eigen::Matrix3d::Identity();
      }
      // The drive's inertia reflected to the channel's joint; the linkage's to each coupled
      // joint.
      mass.inertia_about_com += (build.coupled ? config.finger_servo.coupling_inertia_kg_m2
                                               : config.finger_servo.rotor_inertia_kg_m2) *
                                Eigen::Matrix3d::Identity();
      const MobilizedBodyIndex parent =
          build.parent_owner < 0 ? arm.distal : owner_body[build.parent_owner];
      Eigen::Isometry3d pose_parent_f = build.pose_parent_joint;
      pose_parent_f.linear() = pose_parent_f.linear() * zOnto(build.axis);
      Eigen::Isometry3d pose_body_m = Eigen::Isometry3d::Identity();
      pose_body_m.linear() = zOnto(build.axis);
      MobilizedBody::Pin pin(matter.updMobilizedBody(parent), toSimTK(pose_parent_f),
                             SimTK::Body::Rigid(toSimTK(mass)), toSimTK(pose_body_m));
      owner_body[b] = pin.getMobilizedBodyIndex();
      if (build.coupled) {
        pin.setDefaultAngle(build.coupling.offset);  // the channels start at 0
        continue;
      }
      FingerChannel f;
      f.name = build.spec.name;
      f.mobod = owner_body[b];
      f.lower = build.spec.lower;
      f.upper = build.spec.upper;
      f.velocity = build.spec.velocity;
      f.effort = build.spec.effort;
      f.fingers = build.spec.fingers;
      f.brake_fingers = build.spec.brake_fingers;
      f.thumb = std::find(f.fingers.begin(), f.fingers.end(), 0) != f.fingers.end();
      channel_of_build[b] = f;
    }
    // The couplings (held by the force element's elastic linkages).
    for (std::size_t b = 0; b < builds.size(); ++b) {
      const ChannelBuild& build = builds[b];
      if (!build.coupled)
        continue;
      arm.coupled.push_back({build.joint, owner_body[b],
                             owner_body[static_cast<std::size_t>(build.channel)],
                             build.coupling.multiplier, build.coupling.offset});
    }
    // Report channels in the hand file's order.
    std::vector<FingerChannel> ordered;
    for (const std::string& joint : channel_order) {
      auto it = build_of_joint.find(joint);
      if (it == build_of_joint.end())
        throw std::invalid_argument("StationSimulator: hand channel joint '" + joint +
                                    "' is not below " + sp + "ft_sensor in the URDF");
      ordered.push_back(channel_of_build[it->second]);
    }
    // Contact surfaces of the end-effector (palm boxes and cylinders, finger tips).
    if (with_contact) {
      SurfaceRole palm_role;
      palm_role.part = Part::kPalm;
      palm_role.side = side;
      std::vector<SphereShape> spheres;
      for (const OwnedLink& l : owned) {
        // A finger body touches with the tip of its most distal phalanx only (with the
        // couplings: the most distal of its channel's bodies).
        const bool palm_link = l.owner < 0;
        bool distal_in_owner = true;
        for (const auto& child : l.link->child_links)
          for (const OwnedLink& other : owned)
            if (other.link == child && other.owner >= 0 && l.owner >= 0 &&
                builds[other.owner].channel == builds[l.owner].channel)
              distal_in_owner = false;
        if (!palm_link && !distal_in_owner)
          continue;
        spheres.clear();
        collisionSpheres(*l.link, l.pose_owner_link, !palm_link, spheres);
        for (const SphereShape& sph : spheres) {
          if (palm_link) {
            addSphere(arm.distal, sph.centre, sph.radius, clique, palm_role, material);
          } else {
            SurfaceRole role;
            role.part = Part::kFinger;
            role.side = side;
            role.thumb =
                builds[l.owner].spec.fingers.size() == 1 && builds[l.owner].spec.fingers[0] == 0;
            // channel index in reporting order
            const MobilizedBodyIndex channel_body =
                owner_body[static_cast<std::size_t>(builds[l.owner].channel)];
            for (std::size_t k = 0; k < ordered.size(); ++k)
              if (ordered[k].mobod == channel_body)
                role.finger = static_cast<int>(k);
            addSphere(owner_body[l.owner], sph.centre, sph.radius, clique, role, material);
          }
        }
      }
      // Lower arm links.
      SurfaceRole link_role;
      link_role.part = Part::kArmLink;
      link_role.side = side;
      for (std::size_t li = 0; li < chain.links.size(); ++li) {
        const std::string& name = chain.links[li].name;
        int link_number = -1;
        const std::string stem = sp + "link";
        if (name.compare(0, stem.size(), stem) == 0)
          link_number = std::atoi(name.c_str() + stem.size());
        const bool is_sensor = name == sp + "ft_sensor";
        if (!is_sensor && link_number < cp.first_contact_link)
          continue;
        link_role.link = is_sensor ? 8 : link_number;
        urdf::LinkConstSharedPtr link = model->getLink(name);
        spheres.clear();
        collisionSpheres(*link, fromSimTK(arm.chain.link_frames[li]), false, spheres);
        for (const SphereShape& sph : spheres)
          addSphere(arm.chain.link_bodies[li], sph.centre, sph.radius, clique, link_role, material);
      }
    }
    arm.fingers = ordered;
    for (const FingerChannel& f : arm.fingers) {
      arm.finger_names.push_back(f.name);
      arm.finger_fingers.push_back(f.brake_fingers);
    }
    arm.finger_states.resize(arm.fingers.size());

    if (config.kind == StationKind::kOperator && config.human_attached) {
      const SimulatedHumanParameters& hp = config.human;
      SimTK::Body::Rigid body(SimTK::MassProperties(
          hp.hand_mass_kg, Vec3(0), SimTK::Inertia(hp.hand_rotational_inertia_kg_m2)));
      MobilizedBody::Free free(matter.Ground(), Transform(), body, Transform());
      arm.human = free.getMobilizedBodyIndex();
    }
  }
  human = SimulatedHuman(config.human);

  // ---- objects
  for (std::size_t o = 0; o < config.objects.size(); ++o) {
    const WorldObject& w = config.objects[o];
    UrdfMassProperties mp;
    mp.mass_kg = w.mass_kg;
    mp.com_in_body = w.com_in_object;
    mp.inertia_about_com = w.inertia_diagonal_kg_m2.asDiagonal();
    if (w.fixed) {
      MobilizedBody::Weld weld(matter.updGround(), toSimTK(X_world_torso * w.pose_torso_object),
                               SimTK::Body::Rigid(toSimTK(mp)), Transform());
      objects.push_back(weld.getMobilizedBodyIndex());
    } else {
      MobilizedBody::Free free(matter.updGround(), Transform(), SimTK::Body::Rigid(toSimTK(mp)),
                               Transform());
      objects.push_back(free.getMobilizedBodyIndex());
    }
    const SimTK::ContactCliqueId clique = SimTK::ContactSurface::createNewContactClique();
    SurfaceRole role;
    role.part = Part::kObject;
    role.object = static_cast<int>(o);
    auto own = [](double value, double station) { return value >= 0.0 ? value : station; };
    const SimTK::ContactMaterial object_material(
        own(w.stiffness_pa, cp.stiffness_pa), own(w.dissipation_s_per_m, cp.dissipation_s_per_m),
        own(w.static_friction, cp.static_friction), own(w.dynamic_friction, cp.dynamic_friction),
        cp.viscous_friction);
    for (const WorldObject::Sphere& sph : w.spheres)
      addSphere(objects.back(), sph.centre_in_object, sph.radius_m, clique, role, object_material);
    Grasp g;
    const double w_grasp = 2.0 * M_PI * cp.grasp_frequency_hz;
    g.stiffness = w.mass_kg * w_grasp * w_grasp;
    g.damping = 2.0 * cp.grasp_damping_ratio * w.mass_kg * w_grasp;
    const double largest_inertia = w.inertia_diagonal_kg_m2.maxCoeff();
    for (int i = 0; i < 3; ++i) {
      const double inertia = w.inertia_diagonal_kg_m2[i];
      g.rot_stiffness[i] = largest_inertia * w_grasp * w_grasp;
      g.rot_damping[i] = 2.0 * cp.grasp_damping_ratio * std::sqrt(g.rot_stiffness[i] * inertia);
    }
    grasps.push_back(g);
  }
  finger_contacts.assign(objects.size(), {0, 0});
  thumb_contacts.assign(objects.size(), {false, false});
  finger_contact_mask.assign(objects.size(), {0u, 0u});

  SimTK::Force::Custom(forces, new StationForces(this));

  // ---- initial state
  system.realizeTopology();
  State state = system.getDefaultState();
  system.realizeModel(state);
  roles.assign(static_cast<std::size_t>(tracker.getNumSurfaces()), SurfaceRole());
  for (const auto& pr : pending_roles)
    roles[tracker.getContactSurfaceIndex(pr.first.first, pr.first.second)] = pr.second;
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    for (int i = 0; i < kArmDof; ++i) {
      const MobilizedBody& joint = matter.getMobilizedBody(arm.joints[i]);
      joint.setOneQ(state, 0, config.home_q[side][i]);
      arm.u.push_back(joint.getFirstUIndex(state));
    }
    for (FingerChannel& f : arm.fingers)
      f.u_index = matter.getMobilizedBody(f.mobod).getFirstUIndex(state);
  }
  system.realize(state, Stage::Position);
  const Transform X_world_torso_sim = toSimTK(X_world_torso);
  std::array<Transform, kNumSides> X_G_glove_hand;
  for (int side = 0; side < kNumSides; ++side)
    X_G_glove_hand[side] = matter.getMobilizedBody(arms[side].distal).getBodyTransform(state) *
                           arms[side].X_sensor_hand;
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    if (arm.human.isValid()) {
      matter.getMobilizedBody(arm.human).setQToFitTransform(state, X_G_glove_hand[side]);
      arm.intended.pose = fromSimTK(X_G_glove_hand[side]);
    }
  }
  for (std::size_t o = 0; o < objects.size(); ++o)
    if (!config.objects[o].fixed)
      matter.getMobilizedBody(objects[o])
          .setQToFitTransform(state,
                              X_world_torso_sim * toSimTK(config.objects[o].pose_torso_object));

  body_forces.resize(matter.getNumBodies());
  reactions.resize(matter.getNumBodies());
  mobility_forces.resize(state.getNU());
  residual.resize(state.getNU());
  generalized.resize(state.getNU());
  unit.resize(state.getNU());
  mass_column.resize(state.getNU());

  if (config.integrator == StationSimulatorConfig::Integrator::kSemiExplicitEuler) {
    integrator = std::make_unique<SimTK::SemiExplicitEulerIntegrator>(system, kControlPeriodS);
  } else {
    auto integ = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system);
    integ->setAccuracy(config.integrator_accuracy);
    integ->setMaximumStepSize(kControlPeriodS);
    integrator = std::move(integ);
  }
  integrator->setAllowInterpolation(false);
  integrator->setReturnEveryInternalStep(false);
  integrator->initialize(state);

  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    if (config.arm_load_from_end_effector)
      arm.iface->setLoad(arm.end_effector.mass_kg, arm.end_effector.com_in_body);
  }
  const State& s = integrator->getState();
  system.realize(s, Stage::Acceleration);
  // The finger servos start holding their fingers' weight (their integrators preloaded), so the
  // hand's centre of mass is where the configured load says from the first tick on.
  body_forces.setToZero();
  const Vec3 g = toVec3(gravity);
  for (SimTK::MobilizedBodyIndex b(1); b < matter.getNumBodies(); ++b) {
    const MobilizedBody& body = matter.getMobilizedBody(b);
    const SimTK::MassProperties& mp = body.getBodyMassProperties(s);
    body.applyForceToBodyPoint(s, mp.getMassCenter(), mp.getMass() * g, body_forces);
  }
  matter.multiplyBySystemJacobianTranspose(s, body_forces, generalized);
  for (ArmSim& arm : arms)
    for (FingerChannel& f : arm.fingers)
      f.integral = std::max(-f.effort, std::min(f.effort, -generalized[f.u_index]));
  measureKinematics(s, false);
  measureDynamics(s);
}

void World::computeGravityModel(const State& s) {
  // G(q): torques that hold the arm's links and the configured load against gravity.
  body_forces.setToZero();
  const Vec3 g = toVec3(gravity);
  for (const ArmSim& arm : arms) {
    for (MobilizedBodyIndex b : arm.link_bodies_for_gravity) {
      const MobilizedBody& body = matter.getMobilizedBody(b);
      const SimTK::MassProperties& mp = body.getBodyMassProperties(s);
      body.applyForceToBodyPoint(s, mp.getMassCenter(), mp.getMass() * g, body_forces);
    }
    const ArmInterfaceParameters& p = arm.iface->parameters();
    if (p.load_mass_kg > 0.0) {
      const MobilizedBody& body = matter.getMobilizedBody(arm.sensor_body);
      body.applyForceToBodyPoint(s, arm.X_sensorbody_sensor * toVec3(p.load_com_in_sensor_m),
                                 p.load_mass_kg * g, body_forces);
    }
  }
  matter.multiplyBySystemJacobianTranspose(s, body_forces, generalized);
  for (ArmSim& arm : arms)
    for (int i = 0; i < kArmDof; ++i)
      arm.gravity_model[i] = -generalized[arm.u[i]];
}

void World::computeMassMatrix(const State& s, int side, Matrix7d& m) {
  const ArmSim& arm = arms[side];
  for (int j = 0; j < kArmDof; ++j) {
    unit.setToZero();
    unit[arm.u[j]] = 1.0;
    matter.multiplyByM(s, unit, mass_column);
    for (int i = 0; i < kArmDof; ++i)
      m(i, j) = mass_column[arm.u[i]];
  }
}

void World::measureDynamics(const State& s) {
  // s is realized through Acceleration with the inputs of the tick being taken: the dynamics
  // of this tick, which the robot's estimator and the wrist sensors see.
  matter.calcMobilizerReactionForces(s, reactions);
  mobility_forces.setToZero();
  for (ArmSim& arm : arms) {
    Vector7d qd0;
    for (int i = 0; i < kArmDof; ++i)
      qd0[i] = s.getU()[arm.u[i]];
    Vector7d friction = Vector7d::Zero();
    if (arm.iface->parameters().friction_enabled)
      friction = arm.iface->parameters().friction.torque(qd0);
    for (int i = 0; i < kArmDof; ++i)
      mobility_forces[arm.u[i]] = arm.tau_motor[i] - friction[i];  // tau_J, link side
  }
  body_forces.setToZero();
  matter.calcResidualForceIgnoringConstraints(s, mobility_forces, body_forces, s.getUDot(),
                                              residual);
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = arms[side];
    // The residual with only the link-side torques applied is g_true + f_ext; the robot's
    // model adds its gravity torques: f_ext + (g_true - g_model), exact when the load is right.
    for (int i = 0; i < kArmDof; ++i) {
      arm.tau_external[i] = residual[arm.u[i]] + arm.gravity_model[i];
      arm.qdd[i] = s.getUDot()[arm.u[i]];
    }

    // Zero Jacobian at the hand origin (world axes) from the joint axes.
    const MobilizedBody& distal = matter.getMobilizedBody(arm.distal);
    const Transform X_G_hand = distal.getBodyTransform(s) * arm.X_sensor_hand;
    const Eigen::Vector3d p_hand = toEigen(X_G_hand.p());
    Jacobian6x7 j_world;
    for (int i = 0; i < kArmDof; ++i) {
      const Transform X_G_M =
          matter.getMobilizedBody(arm.joints[i]).getBodyTransform(s) * arm.X_BM[i];
      const Eigen::Vector3d axis = toEigen(X_G_M.R().z().asVec3());
      j_world.block<3, 1>(0, i) = axis.cross(p_hand - toEigen(X_G_M.p()));
      j_world.block<3, 1>(3, i) = axis;
    }
    const Eigen::Matrix3d r_world_base = toEigen(arm.X_world_base.R());
    Jacobian6x7 j_base;
    j_base.topRows<3>().noalias() = r_world_base.transpose() * j_world.topRows<3>();
    j_base.bottomRows<3>().noalias() = r_world_base.transpose() * j_world.bottomRows<3>();
    // The wrench that explains tau_ext in the least-squares sense: F = (J J^T)^-1 J tau.
    Matrix6d jjt;
    jjt.noalias() = j_base * j_base.transpose();
    jjt.diagonal().array() += 1e-9;
    Vector6d j_tau;
    j_tau.noalias() = j_base * arm.tau_external;
    arm.wrench_external_in_base = jjt.ldlt().solve(j_tau);
    const Eigen::Matrix3d r_base_hand = r_world_base.transpose() * toEigen(X_G_hand.R());
    arm.wrench_external_in_hand.head<3>() =
        r_base_hand.transpose() * arm.wrench_external_in_base.head<3>();
    arm.wrench_external_in_hand.tail<3>() =
        r_base_hand.transpose() * arm.wrench_external_in_base.tail<3>();

    // Wrist sensor: what the end-effector exerts on the sensor = -(reaction on the distal body
    // at its mobilizer frame M, which is the sensor frame).
    const SpatialVec& reaction = reactions[arm.distal];
    const SimTK::Rotation& r_g_sensor = distal.getBodyRotation(s);
    const Vec3 force_s = ~r_g_sensor * (-reaction[1]);
    const Vec3 moment_s = ~r_g_sensor * (-reaction[0]);
    arm.true_sensor_wrench << force_s[0], force_s[1], force_s[2], moment_s[0], moment_s[1],
        moment_s[2];

    // Finger channels: the servo torque of this tick and the motor current behind it.
    const FingerServoParameters& servo = config.finger_servo;
    for (std::size_t k = 0; k < arm.fingers.size(); ++k) {
      FingerChannel& f = arm.fingers[k];
      const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
      const double q = body.getOneQ(s, 0), u = body.getOneU(s, 0);
      double tau = servo.kp_nm_per_rad * (f.setpoint - q) + f.integral - servo.kd_nm_s_per_rad * u;
      tau = std::max(-f.effort, std::min(f.effort, tau));
      f.state.target_rad = f.target;
      f.state.effort_nm = tau;
      f.state.current_a = tau / servo.torque_constant_nm_per_a;
    }
    arm.hand_contact_force.setZero();
    arm.link_contact_force.setZero();
  }

  // Contact forces by role.
  for (auto& c : finger_contacts)
    c = {0, 0};
  for (auto& c : thumb_contacts)
    c = {false, false};
  for (auto& c : finger_contact_mask)
    c = {0u, 0u};
  if (tracker.getNumSurfaces() == 0)
    return;
  const SimTK::ContactSnapshot& snapshot = tracker.getActiveContacts(s);
  const int n = contact.getNumContactForces(s);
  for (int i = 0; i < n; ++i) {
    const SimTK::ContactForce& cf = contact.getContactForce(s, i);
    const SimTK::Contact& c = snapshot.getContactById(cf.getContactId());
    const SurfaceRole& r1 = roles[c.getSurface1()];
    const SurfaceRole& r2 = roles[c.getSurface2()];
    const Eigen::Vector3d f_on_2 = toEigen(cf.getForceOnSurface2()[1]);
    auto account = [&](const SurfaceRole& self, const SurfaceRole& other,
                       const Eigen::Vector3d& f_on_self) {
      if (self.side < 0)
        return;
      ArmSim& arm = arms[self.side];
      if (self.part == Part::kPalm || self.part == Part::kFinger)
        arm.hand_contact_force += f_on_self;
      else if (self.part == Part::kArmLink)
        arm.link_contact_force += f_on_self;
      if (self.part == Part::kFinger && other.part == Part::kObject &&
          f_on_self.norm() > config.contact.grasp_contact_force_n && self.finger >= 0) {
        std::uint32_t& mask = finger_contact_mask[other.object][self.side];
        const std::uint32_t bit = 1u << self.finger;
        if (!(mask & bit)) {
          mask |= bit;
          ++finger_contacts[other.object][self.side];
        }
        if (self.thumb)
          thumb_contacts[other.object][self.side] = true;
      }
    };
    account(r1, r2, -f_on_2);
    account(r2, r1, f_on_2);
  }
}

void World::measureKinematics(const State& s, bool end_tick) {
  // s is the state at the end of the tick, realized through Velocity.
  computeGravityModel(s);
  for (ArmSim& arm : arms) {
    ArmMeasurement m;
    for (int i = 0; i < kArmDof; ++i) {
      m.q[i] = matter.getMobilizedBody(arm.joints[i]).getOneQ(s, 0);
      m.qd[i] = s.getU()[arm.u[i]];
    }
    arm.q = m.q;
    arm.qd = m.qd;
    if (arm.iface->parameters().friction_enabled)
      m.tau_friction = arm.iface->parameters().friction.torque(m.qd);
    m.tau_external = arm.tau_external;
    m.wrench_external_in_base = arm.wrench_external_in_base;
    m.wrench_external_in_hand = arm.wrench_external_in_hand;
    const Transform X_G_hand =
        matter.getMobilizedBody(arm.distal).getBodyTransform(s) * arm.X_sensor_hand;
    m.pose_base_hand = fromSimTK(~arm.X_world_base * X_G_hand);
    if (end_tick) {
      arm.iface->endTick(m);
      arm.ft_ready = arm.ft->update(arm.true_sensor_wrench);
    } else {
      arm.iface->reset(m);
      arm.ft_ready = false;
    }
    for (std::size_t k = 0; k < arm.fingers.size(); ++k) {
      FingerChannel& f = arm.fingers[k];
      const MobilizedBody& body = matter.getMobilizedBody(f.mobod);
      f.state.position_rad = body.getOneQ(s, 0);
      f.state.velocity_rad_per_s = body.getOneU(s, 0);
      arm.finger_states[k] = f.state;
    }
  }
}

void World::updateGrasps(const State& s) {
  if (!config.contact.grasp_enabled)
    return;
  for (std::size_t o = 0; o < grasps.size(); ++o) {
    Grasp& g = grasps[o];
    if (g.active) {
      if (finger_contacts[o][g.side] < 2)
        ++g.low_contact_ticks;
      else
        g.low_contact_ticks = 0;
      if (g.low_contact_ticks >= config.contact.grasp_release_ticks)
        g.active = false;
      continue;
    }
    if (config.objects[o].fixed)
      continue;
    for (int side = 0; side < kNumSides; ++side) {
      if (finger_contacts[o][side] >= 2 && thumb_contacts[o][side]) {
        const Transform X_G_palm = matter.getMobilizedBody(arms[side].distal).getBodyTransform(s);
        const Transform X_G_object = matter.getMobilizedBody(objects[o]).getBodyTransform(s);
        g.active = true;
        g.side = side;
        g.X_palm_object = ~X_G_palm * X_G_object;
        g.low_contact_ticks = 0;
        break;
      }
    }
  }
}

}  // namespace

// ==================================================================== public interface

StationSimulator::StationSimulator(const StationSimulatorConfig& config)
    : impl_(std::make_unique<Impl>(config)) {
  impl_->build();
}

StationSimulator::~StationSimulator() = default;

const StationSimulatorConfig& StationSimulator::config() const {
  return impl_->config;
}

ArmInterface& StationSimulator::arm(Side side) {
  return *impl_->arms[static_cast<int>(side)].iface;
}

bool StationSimulator::setFingerTargets(Side side,
                                        const Eigen::Ref<const Eigen::VectorXd>& targets) {
  ArmSim& arm = impl_->arms[static_cast<int>(side)];
  if (targets.size() != static_cast<Eigen::Index>(arm.fingers.size()) || !targets.allFinite())
    return false;
  for (std::size_t k = 0; k < arm.fingers.size(); ++k) {
    FingerChannel& f = arm.fingers[k];
    f.target = std::max(f.lower, std::min(f.upper, targets[static_cast<Eigen::Index>(k)]));
  }
  return true;
}

void StationSimulator::setGloveBrakes(Side side, const std::array<bool, kNumFingers>& brakes) {
  impl_->arms[static_cast<int>(side)].brakes = brakes;
}

void StationSimulator::setScenario(const Scenario* scenario, double start_time_s) {
  if (!std::isfinite(start_time_s))
    throw std::invalid_argument("StationSimulator::setScenario: start_time_s is not finite");
  impl_->scenario = scenario;
  impl_->scenario_start_s = start_time_s;
}

void StationSimulator::step() {
  Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  const double t = sim.tick * kControlPeriodS;
  // 1. The robots turn the commands of this tick into motor torques.
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    Matrix7d mass;
    const Matrix7d* mass_ptr = nullptr;
    if (arm.iface->braking()) {
      sim.computeMassMatrix(s, side, mass);
      mass_ptr = &mass;
    }
    arm.tau_motor = arm.iface->beginTick(arm.q, arm.qd, arm.gravity_model, mass_ptr);
    const FingerServoParameters& servo = sim.config.finger_servo;
    for (FingerChannel& f : arm.fingers) {
      const double max_step = f.velocity * kControlPeriodS;
      f.setpoint += std::max(-max_step, std::min(max_step, f.target - f.setpoint));
      f.integral += servo.ki_nm_per_rad_s * (f.setpoint - f.state.position_rad) * kControlPeriodS;
      f.integral = std::max(-f.effort, std::min(f.effort, f.integral));
    }
    // 2. The operator's intention for this tick.
    if (arm.human.isValid() && sim.scenario != nullptr) {
      const IntendedHand intended =
          sim.scenario->sample(static_cast<Side>(side), t - sim.scenario_start_s);
      if (intended.scripted) {
        arm.intended.pose = sim.X_world_torso * intended.pose_torso_hand;
        arm.intended.linear_velocity =
            sim.X_world_torso.linear() * intended.linear_velocity_in_torso;
        arm.intended.angular_velocity =
            sim.X_world_torso.linear() * intended.angular_velocity_in_torso;
        sim.human.updateFingers(static_cast<Side>(side), intended.finger_closure, arm.brakes,
                                kControlPeriodS);
      }
    }
  }
  sim.updateGrasps(s);
  // 3. The dynamics of this tick (the inputs above changed, so the cached dynamics are stale):
  //    what the estimator and the sensors see; the integrator reuses this evaluation.
  sim.integrator->updAdvancedState().invalidateAllCacheAtOrAbove(Stage::Dynamics);
  sim.system.realize(sim.integrator->getAdvancedState(), Stage::Acceleration);
  sim.measureDynamics(sim.integrator->getAdvancedState());
  // 4. Physics for one tick.
  const double t_next = (sim.tick + 1) * kControlPeriodS;
  while (sim.integrator->getTime() < t_next - 1e-12) {
    const SimTK::Integrator::SuccessfulStepStatus status = sim.integrator->stepTo(t_next);
    if (status == SimTK::Integrator::EndOfSimulation)
      throw std::runtime_error("StationSimulator: the integrator ended the simulation");
  }
  ++sim.tick;
  const State& after = sim.integrator->getState();
  sim.system.realize(after, Stage::Velocity);
  // 5. The robots measure.
  sim.measureKinematics(after, true);
}

std::int64_t StationSimulator::tick() const {
  return impl_->tick;
}
double StationSimulator::timeS() const {
  return impl_->tick * kControlPeriodS;
}
const ArmState& StationSimulator::armState(Side side) const {
  return impl_->arms[static_cast<int>(side)].iface->state();
}
bool StationSimulator::ftSampleReady(Side side) const {
  return impl_->arms[static_cast<int>(side)].ft_ready;
}
const Vector6d& StationSimulator::ftSample(Side side) const {
  return impl_->arms[static_cast<int>(side)].ft->sample();
}
const FtSensorModel& StationSimulator::ftSensor(Side side) const {
  return *impl_->arms[static_cast<int>(side)].ft;
}
const std::vector<std::string>& StationSimulator::fingerChannelNames(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_names;
}
const std::vector<FingerChannelState>& StationSimulator::fingerChannels(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_states;
}
const std::vector<std::vector<int>>& StationSimulator::fingerChannelFingers(Side side) const {
  return impl_->arms[static_cast<int>(side)].finger_fingers;
}
GloveReadings StationSimulator::gloveReadings(Side side) const {
  return impl_->human.gloveReadings(side);
}
const SimulatedHuman& StationSimulator::human() const {
  return impl_->human;
}
const Vector6d& StationSimulator::trueSensorWrench(Side side) const {
  return impl_->arms[static_cast<int>(side)].true_sensor_wrench;
}
Eigen::Vector3d StationSimulator::handContactForceInWorld(Side side) const {
  return impl_->arms[static_cast<int>(side)].hand_contact_force;
}
Eigen::Vector3d StationSimulator::armLinkContactForceInWorld(Side side) const {
  return impl_->arms[static_cast<int>(side)].link_contact_force;
}
double StationSimulator::endEffectorMassKg(Side side) const {
  return impl_->arms[static_cast<int>(side)].end_effector.mass_kg;
}
Eigen::Vector3d StationSimulator::endEffectorComInSensor(Side side) const {
  return impl_->arms[static_cast<int>(side)].end_effector.com_in_body;
}
Eigen::Isometry3d StationSimulator::poseBaseHand(Side side) const {
  return armState(side).pose_base_hand;
}
Eigen::Isometry3d StationSimulator::poseBaseSensor(Side side) const {
  const ArmSim& arm = impl_->arms[static_cast<int>(side)];
  const State& s = impl_->integrator->getState();
  return fromSimTK(~arm.X_world_base *
                   impl_->matter.getMobilizedBody(arm.distal).getBodyTransform(s));
}
Eigen::Isometry3d StationSimulator::poseWorldBase(Side side) const {
  return fromSimTK(impl_->arms[static_cast<int>(side)].X_world_base);
}
Eigen::Isometry3d StationSimulator::poseWorldTorso() const {
  return impl_->X_world_torso;
}
Vector7d StationSimulator::jointAccelerations(Side side) const {
  return impl_->arms[static_cast<int>(side)].qdd;
}
Matrix7d StationSimulator::armMassMatrix(Side side) const {
  Matrix7d m;
  impl_->computeMassMatrix(impl_->integrator->getState(), static_cast<int>(side), m);
  return m;
}
std::vector<StationSimulator::ContactRecord> StationSimulator::activeContacts() const {
  std::vector<ContactRecord> out;
  const World& w = *impl_;
  if (w.tracker.getNumSurfaces() == 0)
    return out;
  const State& s = w.integrator->getState();
  w.system.realize(s, SimTK::Stage::Dynamics);
  auto name = [&](const SurfaceRole& r) -> std::string {
    const std::string side = r.side >= 0 ? std::string(toString(static_cast<Side>(r.side))) + "/" : "";
    switch (r.part) {
      case Part::kArmLink:
        return side + (r.link == 8 ? std::string("ft_sensor") : "link" + std::to_string(r.link));
      case Part::kPalm:
        return side + "palm";
      case Part::kFinger:
        return side + (r.thumb ? std::string("thumb") : "finger" + std::to_string(r.finger));
      case Part::kObject:
        return r.object >= 0 ? objectName(r.object) : std::string("object");
      case Part::kTable:
        return "table";
      case Part::kNone:
        break;
    }
    return "other";
  };
  const SimTK::ContactSnapshot& snapshot = w.tracker.getActiveContacts(s);
  const int n = w.contact.getNumContactForces(s);
  for (int i = 0; i < n; ++i) {
    const SimTK::ContactForce& cf = w.contact.getContactForce(s, i);
    const SimTK::Contact& c = snapshot.getContactById(cf.getContactId());
    ContactRecord r;
    r.first = name(w.roles[c.getSurface1()]);
    r.second = name(w.roles[c.getSurface2()]);
    r.force_on_first_world = -toEigen(cf.getForceOnSurface2()[1]);
    out.push_back(r);
  }
  return out;
}
std::string StationSimulator::contactSummary(double min_force_n) const {
  std::vector<std::pair<std::string, Eigen::Vector3d>> pairs;  // first-second, summed force
  for (const ContactRecord& r : activeContacts()) {
    const std::string key = r.first + "-" + r.second;
    auto it = std::find_if(pairs.begin(), pairs.end(),
                           [&](const std::pair<std::string, Eigen::Vector3d>& p) {
                             return p.first == key;
                           });
    if (it == pairs.end())
      pairs.emplace_back(key, r.force_on_first_world);
    else
      it->second += r.force_on_first_world;
  }
  std::string out;
  for (const auto& p : pairs) {
    if (p.second.norm() < min_force_n)
      continue;
    char force[32];
    std::snprintf(force, sizeof(force), " %.1f N", p.second.norm());
    out += (out.empty() ? "" : ", ") + p.first + force;
  }
  return out.empty() ? std::string("none") : out;
}
int StationSimulator::contactSurfaceCount() const {
  return impl_->tracker.getNumSurfaces();
}
StationSimulator::IntegratorStatistics StationSimulator::integratorStatistics() const {
  IntegratorStatistics st;
  st.steps_taken = impl_->integrator->getNumStepsTaken();
  st.steps_attempted = impl_->integrator->getNumStepsAttempted();
  st.force_evaluations = impl_->force_evaluations;
  return st;
}
int StationSimulator::objectCount() const {
  return static_cast<int>(impl_->objects.size());
}
const std::string& StationSimulator::objectName(int index) const {
  return impl_->config.objects.at(static_cast<std::size_t>(index)).name;
}
Eigen::Isometry3d StationSimulator::objectPoseInWorld(int index) const {
  return fromSimTK(
      impl_->matter.getMobilizedBody(impl_->objects.at(static_cast<std::size_t>(index)))
          .getBodyTransform(impl_->integrator->getState()));
}
int StationSimulator::objectGraspedBy(int index) const {
  const Grasp& g = impl_->grasps.at(static_cast<std::size_t>(index));
  return g.active ? g.side : -1;
}
std::vector<StationSimulator::FingerTip> StationSimulator::fingerTipsInWorld(Side side) const {
  const Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  std::vector<FingerTip> tips;
  for (int i = 0; i < static_cast<int>(sim.roles.size()); ++i) {
    const SurfaceRole& role = sim.roles[static_cast<std::size_t>(i)];
    if (role.part != Part::kFinger || role.side != static_cast<int>(side))
      continue;
    const SimTK::ContactSurfaceIndex index(i);
    const SimTK::ContactGeometry& geometry = sim.tracker.getContactSurface(index).getShape();
    if (!SimTK::ContactGeometry::Sphere::isInstance(geometry))
      continue;
    const SimTK::MobilizedBody& body = sim.tracker.getMobilizedBody(index);
    const SimTK::Vec3 centre =
        body.getBodyTransform(s) * sim.tracker.getContactSurfaceTransform(index).p();
    FingerTip tip;
    tip.channel = role.finger;
    tip.thumb = role.thumb;
    tip.centre_world = Eigen::Vector3d(centre[0], centre[1], centre[2]);
    tip.radius_m = SimTK::ContactGeometry::Sphere::getAs(geometry).getRadius();
    tips.push_back(tip);
  }
  return tips;
}
std::vector<StationSimulator::CoupledJoint> StationSimulator::coupledJoints(Side side) const {
  const Impl& sim = *impl_;
  const State& s = sim.integrator->getState();
  std::vector<CoupledJoint> out;
  for (const auto& c : sim.arms[static_cast<int>(side)].coupled) {
    CoupledJoint j;
    j.name = c.name;
    j.q_rad = sim.matter.getMobilizedBody(c.body).getOneQ(s, SimTK::MobilizerQIndex(0));
    j.q_line_rad =
        c.multiplier *
            sim.matter.getMobilizedBody(c.channel_body).getOneQ(s, SimTK::MobilizerQIndex(0)) +
        c.offset;
    out.push_back(j);
  }
  return out;
}
Eigen::Isometry3d StationSimulator::humanHandPoseInWorld(Side side) const {
  const ArmSim& arm = impl_->arms[static_cast<int>(side)];
  if (!arm.human.isValid())
    return Eigen::Isometry3d::Identity();
  return fromSimTK(
      impl_->matter.getMobilizedBody(arm.human).getBodyTransform(impl_->integrator->getState()));
}

void StationSimulator::setObjectPoseInWorld(int index,
                                            const Eigen::Isometry3d& pose,
                                            const Vector6d& velocity_world) {
  if (!pose.matrix().allFinite() || !velocity_world.allFinite())
    throw std::invalid_argument(
        "StationSimulator::setObjectPoseInWorld: non-finite pose or velocity");
  Impl& sim = *impl_;
  const WorldObject& object = sim.config.objects.at(static_cast<std::size_t>(index));
  if (object.fixed)
    throw std::invalid_argument("StationSimulator::setObjectPoseInWorld: '" + object.name +
                                "' is fixed where the world was built");
  State& s = sim.integrator->updAdvancedState();
  const MobilizedBody& body =
      sim.matter.getMobilizedBody(sim.objects.at(static_cast<std::size_t>(index)));
  body.setQToFitTransform(s, toSimTK(pose));
  body.setUToFitVelocity(s,
                         SpatialVec(Vec3(velocity_world[3], velocity_world[4], velocity_world[5]),
                                    Vec3(velocity_world[0], velocity_world[1], velocity_world[2])));
  sim.integrator->reinitialize(Stage::Position, false);
  sim.system.realize(sim.integrator->getState(), Stage::Acceleration);
  sim.measureKinematics(sim.integrator->getState(), false);
  sim.measureDynamics(sim.integrator->getState());
}

void StationSimulator::resetArms(const std::array<Vector7d, kNumSides>& q) {
  Impl& sim = *impl_;
  State& s = sim.integrator->updAdvancedState();
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    for (int i = 0; i < kArmDof; ++i) {
      const MobilizedBody& joint = sim.matter.getMobilizedBody(arm.joints[i]);
      joint.setOneQ(s, 0, q[side][i]);
      joint.setOneU(s, 0, 0.0);
    }
    arm.tau_motor.setZero();
  }
  sim.system.realize(s, Stage::Position);
  std::array<Transform, kNumSides> X_G_glove_hand;
  for (int side = 0; side < kNumSides; ++side)
    X_G_glove_hand[side] = sim.matter.getMobilizedBody(sim.arms[side].distal).getBodyTransform(s) *
                           sim.arms[side].X_sensor_hand;
  for (int side = 0; side < kNumSides; ++side) {
    ArmSim& arm = sim.arms[side];
    if (arm.human.isValid()) {
      const MobilizedBody& hand = sim.matter.getMobilizedBody(arm.human);
      hand.setQToFitTransform(s, X_G_glove_hand[side]);
      hand.setUToFitVelocity(s, SpatialVec(Vec3(0), Vec3(0)));
      arm.intended = SimulatedHuman::Kinematics();
      arm.intended.pose = fromSimTK(X_G_glove_hand[side]);
    }
  }
  sim.integrator->reinitialize(Stage::Position, false);
  const State& after = sim.integrator->getState();
  sim.system.realize(after, Stage::Acceleration);
  sim.measureKinematics(after, false);
  sim.measureDynamics(after);
  for (int side = 0; side < kNumSides; ++side)
    sim.arms[side].ft->reset();
}

}  // namespace plant
}  // namespace avatar_telemanip
