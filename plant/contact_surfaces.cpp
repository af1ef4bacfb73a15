// Contact between hands, lower arms, objects and table: the spheres that stand for URDF
// collision shapes, the Hunt-Crossley materials, the surfaces with their roles (what each one
// belongs to), and the contact forces of a tick summed by role.
#include "station_world.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

void ContactParameters::validate() const {
  auto require = [](bool ok, const std::string& name, double v, const std::string& range) {
    station_world::requireInRange(ok, "ContactParameters", name, v, range);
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

namespace station_world {

// ---------------------------------------------------------------- spheres and materials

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

SimTK::ContactMaterial stationMaterial(const ContactParameters& cp) {
  return SimTK::ContactMaterial(cp.stiffness_pa, cp.dissipation_s_per_m, cp.static_friction,
                                cp.dynamic_friction, cp.viscous_friction);
}

SimTK::ContactMaterial objectMaterial(const WorldObject& w, const ContactParameters& cp) {
  auto own = [](double value, double station) { return value >= 0.0 ? value : station; };
  return SimTK::ContactMaterial(own(w.stiffness_pa, cp.stiffness_pa),
                                own(w.dissipation_s_per_m, cp.dissipation_s_per_m),
                                own(w.static_friction, cp.static_friction),
                                own(w.dynamic_friction, cp.dynamic_friction), cp.viscous_friction);
}

// ---------------------------------------------------------------- surfaces and their roles

void World::addContactSphere(MobilizedBodyIndex body,
                             const Eigen::Vector3d& centre,
                             double radius,
                             SimTK::ContactCliqueId clique,
                             const SurfaceRole& role,
                             const SimTK::ContactMaterial& sphere_material) {
  SimTK::ContactSurface surface(SimTK::ContactGeometry::Sphere(radius), sphere_material);
  if (clique.isValid())
    surface.joinClique(clique);
  const int ordinal =
      matter.updMobilizedBody(body).updBody().addContactSurface(Transform(toVec3(centre)), surface);
  pending_roles.push_back({{body, ordinal}, role});
}

void World::addTable(const SimTK::ContactMaterial& material) {
  // The table top as a half-space (solid on its +x side, turned to face up).
  const int ordinal = matter.updGround().updBody().addContactSurface(
      Transform(SimTK::Rotation(SimTK::Pi / 2, SimTK::YAxis), toVec3(config.table_top_centre)),
      SimTK::ContactSurface(SimTK::ContactGeometry::HalfSpace(), material));
  SurfaceRole role;
  role.part = Part::kTable;
  pending_roles.push_back({{SimTK::GroundIndex, ordinal}, role});
}

void World::addArmLinkSurfaces(int side,
                               const urdf::ModelInterface& model,
                               const UrdfChain& chain,
                               SimTK::ContactCliqueId clique,
                               const SimTK::ContactMaterial& material) {
  const ArmSim& arm = arms[side];
  const std::string sp = armPrefix(side);
  SurfaceRole link_role;
  link_role.part = Part::kArmLink;
  link_role.side = side;
  std::vector<SphereShape> spheres;
  for (std::size_t li = 0; li < chain.links.size(); ++li) {
    const std::string& name = chain.links[li].name;
    int link_number = -1;
    const std::string stem = sp + "link";
    if (name.compare(0, stem.size(), stem) == 0)
      link_number = std::atoi(name.c_str() + stem.size());
    const bool is_sensor = name == sp + "ft_sensor";
    if (!is_sensor && link_number < config.contact.first_contact_link)
      continue;
    link_role.link = is_sensor ? 8 : link_number;
    urdf::LinkConstSharedPtr link = model.getLink(name);
    spheres.clear();
    collisionSpheres(*link, fromSimTK(arm.chain.link_frames[li]), false, spheres);
    for (const SphereShape& sph : spheres)
      addContactSphere(arm.chain.link_bodies[li], sph.centre, sph.radius, clique, link_role,
                       material);
  }
}

void World::resolveSurfaceRoles() {
  roles.assign(static_cast<std::size_t>(tracker.getNumSurfaces()), SurfaceRole());
  for (const auto& pr : pending_roles)
    roles[tracker.getContactSurfaceIndex(pr.first.first, pr.first.second)] = pr.second;
}

std::string World::surfaceName(const SurfaceRole& r) const {
  const std::string side =
      r.side >= 0 ? std::string(toString(static_cast<Side>(r.side))) + "/" : "";
  switch (r.part) {
    case Part::kArmLink:
      return side + (r.link == 8 ? std::string("ft_sensor") : "link" + std::to_string(r.link));
    case Part::kPalm:
      return side + "palm";
    case Part::kFinger:
      return side + (r.thumb ? std::string("thumb") : "finger" + std::to_string(r.finger));
    case Part::kObject:
      return r.object >= 0 ? config.objects.at(static_cast<std::size_t>(r.object)).name
                           : std::string("object");
    case Part::kTable:
      return "table";
    case Part::kNone:
      break;
  }
  return "other";
}

// ---------------------------------------------------------------- forces by role

void World::accountContactForces(const State& s) {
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

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
