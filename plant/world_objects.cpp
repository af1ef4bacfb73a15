// The avatar world's objects: the paper's objects with their default places on the table, a
// scenario's placement of them, and their rigid bodies in the Simbody world (contact spheres of
// their own material, and the weld that holds one when it is grasped).
#include "station_world.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace avatar_telemanip {
namespace plant {

namespace {

// Heights: the table top lies 0.35 m below the avatar torso (1.10 m shoulders, 0.75 m top).
constexpr double kTableTop = -0.35;

/// A pose in the avatar torso frame: at (x, y, z), turned by yaw about z.
Eigen::Isometry3d torsoPose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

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

/// An object of that mass, centre of mass [m] and inertia about it [kg m^2], without spheres.
WorldObject rigidObject(const std::string& name,
                        double mass_kg,
                        const Eigen::Vector3d& com_in_object,
                        const Eigen::Vector3d& inertia_diagonal_kg_m2) {
  WorldObject o;
  o.name = name;
  o.mass_kg = mass_kg;
  o.com_in_object = com_in_object;
  o.inertia_diagonal_kg_m2 = inertia_diagonal_kg_m2;
  return o;
}

/// `count` spheres of sphere_radius evenly on a horizontal circle of ring_radius at height z
/// about the object's z axis, the first `phase` spacings from its x axis.
void addRing(WorldObject& o,
             int count,
             double phase,
             double ring_radius,
             double z,
             double sphere_radius) {
  for (int i = 0; i < count; ++i) {
    const double a = 2 * M_PI / count * (i + phase);
    o.spheres.push_back(
        {Eigen::Vector3d(ring_radius * std::cos(a), ring_radius * std::sin(a), z), sphere_radius});
  }
}

// Metal vase: 1.0 kg, 0.22 m tall, a 0.05 m radius body on a foot ring; frame at the foot.
WorldObject defaultVase() {
  WorldObject vase = rigidObject("vase", 1.0, Eigen::Vector3d(0, 0, 0.09),
                                 Eigen::Vector3d(4.6e-3, 4.6e-3, 1.8e-3));
  addRing(vase, 4, 0.0, 0.04, 0.008, 0.008);
  vase.spheres.push_back({Eigen::Vector3d(0, 0, 0.08), 0.05});
  vase.spheres.push_back({Eigen::Vector3d(0, 0, 0.17), 0.04});
  // Where the vase tasks place it, clear of the resting hands (at 0.50 m, 0.25 m right it stood
  // under the right hand at its home: 1 kN of contact at start-up, the vase thrown 0.28 m).
  vase.pose_torso_object = torsoPose(0.58, -0.27, kTableTop, 0.0);
  return vase;
}

// Aluminium bar (peg): 20 x 20 x 150 mm, 0.16 kg, lying along its x; frame at its centre.
// Its square section is four rows of spheres along the edges (a 20 mm square with 5.5 mm
// round edges), nine to a row, so it lies on a face and cannot roll as a cylinder would;
// its corners reach 11.9 mm from the axis, inside the part's 12 mm hole.
WorldObject defaultPegBar() {
  WorldObject bar =
      rigidObject("peg", 0.16, Eigen::Vector3d::Zero(), Eigen::Vector3d(1.1e-5, 3.0e-4, 3.0e-4));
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
  bar.pose_torso_object = torsoPose(0.45, -0.10, kTableTop + 0.010, 0.0);
  return bar;
}

// Printed part with a hole: a block 96 mm across and 28 mm high with a 24 mm bore along its z
// (for the 20 mm bar), 0.12 kg. The bore's wall is two rings of eight spheres (8 mm, touching
// their neighbours) at 8 and 20 mm height, so the bore is 24 mm wide over most of the depth;
// the outside a ring of eight 14 mm spheres. A single ring of six 14 mm spheres narrowed the
// bore to 24 mm only at mid-height and opened it to 52 mm at the top: a bar released 3 deg
// from upright fell over that rounded lip to 31 deg, tipping the part.
WorldObject defaultHolePart() {
  WorldObject part = rigidObject("hole_part", 0.12, Eigen::Vector3d(0, 0, 0.014),
                                 Eigen::Vector3d(6.6e-5, 6.6e-5, 1.2e-4));
  giveLightObjectMaterial(part);
  part.static_friction = 0.35;
  part.dynamic_friction = 0.3;
  for (double z : {0.008, 0.020})
    addRing(part, 8, 0.0, 0.020, z, 0.008);
  addRing(part, 8, 0.5, 0.034, 0.014, 0.014);
  part.pose_torso_object = torsoPose(0.45, 0.15, kTableTop, 0.0);
  return part;
}

// A stand for the bar (optional: peg-in-hole), standing on the table: a 48 mm high tube
// with a weighted foot (0.8 kg), two rings of six spheres, whose 28 mm bore holds the bar
// upright with play (it leans at most about 5 deg) to be picked from above. A bore as tight
// as the part's (0.1 mm of play) made the ring and the light bar ring against each other on
// the 1 ms step. Free, not welded to the table: the hour-long run parks it out of reach in
// the other tasks (welded where peg_in_hole wants it, the puzzle's fingers met it carrying
// the first piece, a joint-6 torque stop every cycle).
WorldObject defaultBarStand() {
  WorldObject stand = rigidObject("bar_stand", 0.8, Eigen::Vector3d(0, 0, 0.012),
                                  Eigen::Vector3d(4.2e-4, 4.2e-4, 6.8e-4));
  for (double z : {0.012, 0.036})
    addRing(stand, 6, 0.0, 0.026, z, 0.012);
  giveLightObjectMaterial(stand);
  stand.pose_torso_object = torsoPose(0.42, -0.17, kTableTop, 0.0);
  stand.optional = true;
  return stand;
}

// Puzzle pieces: 60 x 60 x 15 mm, 0.05 kg; three spheres of the half thickness each.
WorldObject defaultPuzzlePiece(int k) {
  WorldObject piece = rigidObject("puzzle_" + std::to_string(k), 0.05, Eigen::Vector3d::Zero(),
                                  Eigen::Vector3d(1.6e-5, 1.6e-5, 3.0e-5));
  giveLightObjectMaterial(piece);
  addRing(piece, 3, 0.0, 0.022, 0.0075, 0.0075);
  piece.pose_torso_object = torsoPose(0.60, 0.05 + 0.09 * k, kTableTop, 0.3 * k);
  return piece;
}

// A partner's hand for the high five and the handshake: a palm-sized sphere held still.
WorldObject defaultPartnerHand() {
  WorldObject hand =
      rigidObject("partner_hand", 0.5, Eigen::Vector3d::Zero(), Eigen::Vector3d(5e-4, 5e-4, 5e-4));
  hand.spheres.push_back({Eigen::Vector3d::Zero(), 0.05});
  hand.pose_torso_object = torsoPose(0.70, -0.25, 0.15, 0.0);
  hand.fixed = true;
  hand.optional = true;
  return hand;
}

}  // namespace

std::vector<WorldObject> defaultWorldObjects() {
  std::vector<WorldObject> objects;
  objects.push_back(defaultVase());
  objects.push_back(defaultPegBar());
  objects.push_back(defaultHolePart());
  objects.push_back(defaultBarStand());
  for (int k = 0; k < 3; ++k)
    objects.push_back(defaultPuzzlePiece(k));
  objects.push_back(defaultPartnerHand());
  return objects;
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

namespace station_world {

void World::addObjects() {
  const ContactParameters& cp = config.contact;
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
    const SimTK::ContactMaterial object_material = objectMaterial(w, cp);
    for (const WorldObject::Sphere& sph : w.spheres)
      addContactSphere(objects.back(), sph.centre_in_object, sph.radius_m, clique, role,
                       object_material);
    grasps.push_back(graspFor(w, cp));
  }
  finger_contacts.assign(objects.size(), {0, 0});
  thumb_contacts.assign(objects.size(), {false, false});
  finger_contact_mask.assign(objects.size(), {0u, 0u});
}

void World::placeObjects(State& state) {
  const Transform X_world_torso_sim = toSimTK(X_world_torso);
  for (std::size_t o = 0; o < objects.size(); ++o)
    if (!config.objects[o].fixed)
      matter.getMobilizedBody(objects[o])
          .setQToFitTransform(state,
                              X_world_torso_sim * toSimTK(config.objects[o].pose_torso_object));
}

}  // namespace station_world
}  // namespace plant
}  // namespace avatar_telemanip
