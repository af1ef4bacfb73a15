// A machine-speed reference for the Simbody benchmarks: a bare 7-body pin chain under gravity,
// one 1 ms SemiExplicitEuler step (one dynamics evaluation) per call. Its time moves with the
// machine (about 14-15 us on an idle 2.1 GHz core of this VM, up to 22 us when the host is
// busy), so a figure divided by it compares across runs on a machine whose speed varies.
#pragma once

#include <memory>

#include <Simbody.h>

namespace avatar_telemanip {
namespace bench {

class ReferencePinChain {
 public:
  ReferencePinChain() : matter_(system_), forces_(system_) {
    SimTK::Force::Gravity(forces_, matter_, SimTK::UnitVec3(0, 0, -1), 9.81);
    const SimTK::Body::Rigid body(SimTK::MassProperties(
        2.0, SimTK::Vec3(0, 0, 0.1),
        SimTK::Inertia(SimTK::Vec3(0, 0, 0.1), 2.0) + SimTK::Inertia(0.01)));
    SimTK::MobilizedBody parent = matter_.Ground();
    for (int i = 0; i < 7; ++i) {
      SimTK::MobilizedBody::Pin pin(
          parent,
          SimTK::Transform(SimTK::Rotation(SimTK::Pi / 2 * (i % 2), SimTK::XAxis),
                           SimTK::Vec3(0, 0, 0.2)),
          body, SimTK::Transform());
      parent = pin;
    }
    system_.realizeTopology();
    SimTK::State s = system_.getDefaultState();
    for (int i = 1; i <= 7; ++i)
      matter_.getMobilizedBody(SimTK::MobilizedBodyIndex(i)).setOneQ(s, 0, 0.1 * i);
    integrator_ = std::make_unique<SimTK::SemiExplicitEulerIntegrator>(system_, 0.001);
    integrator_->setAllowInterpolation(false);
    integrator_->initialize(s);
  }
  /// One 1 ms step; returns a joint angle (for DoNotOptimize).
  double step() {
    t_ += 0.001;
    integrator_->stepTo(t_);
    return integrator_->getState().getQ()[0];
  }

 private:
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  std::unique_ptr<SimTK::SemiExplicitEulerIntegrator> integrator_;
  double t_ = 0.0;
};

}  // namespace bench
}  // namespace avatar_telemanip
