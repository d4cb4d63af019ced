// World::shake: the bin jerked so a pile with no safe pick rearranges (the loop's last resort).
#include "world_impl.hpp"

#include <cmath>

namespace binpick::sim {

SettleReport World::shake(Rng& rng, double speed) {
  impl_->at_rest = false;
  // Per-object directions rather than one for the whole bin: a common push only slides the pile
  // against one wall, where it is no easier to grasp. The hop (a quarter of the speed, ~3 mm at
  // 0.3 m/s) frees parts from the friction that would hold them in place.
  for (auto& b : impl_->bodies) {
    if (!b.rigid) continue;
    const double heading = 2 * M_PI * uniform01(rng);
    b.rigid->setLinearVelocity(btVector3(speed * std::cos(heading), speed * std::sin(heading), 0.25 * speed));
    b.rigid->activate(true);
  }
  return impl_->settle();
}

}  // namespace binpick::sim
