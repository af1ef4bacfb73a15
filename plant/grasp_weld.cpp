// The grasp: when the thumb and another finger press an object, a stiff spring-damper (a soft
// weld) holds the object at the pose it had in the hand then; it lets go after fewer than two
// fingers touched it for grasp_release_ticks.
#include "station_world.h"

#include <cmath>

namespace avatar_telemanip {
namespace plant {
namespace station_world {

namespace {

/// Rotation vector of R_b R_a^T (world axes): the rotation that takes frame a onto frame b.
Eigen::Vector3d rotationVector(const Eigen::Matrix3d& r_a, const Eigen::Matrix3d& r_b) {
  const Eigen::AngleAxisd aa(r_b * r_a.transpose());
  return aa.axis() * aa.angle();
}

}  // namespace

Grasp graspFor(const WorldObject& w, const ContactParameters& cp) {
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
  return g;
}

void World::applyGraspWelds(const State& s, SimTK::Vector_<SpatialVec>& body_forces) const {
  for (std::size_t o = 0; o < grasps.size(); ++o) {
    const Grasp& g = grasps[o];
    if (!g.active)
      continue;
    const MobilizedBody& palm = matter.getMobilizedBody(arms[g.side].distal);
    const MobilizedBody& object = matter.getMobilizedBody(objects[o]);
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

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
