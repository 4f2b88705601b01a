#pragma once
// The gaze target vision_pc streams for one processed frame (docs/perception.md "Gaze in the base
// frame"). No I/O: perception's result and the head pose in, the base-frame target out.
#include <map>
#include <optional>

#include "panohead/geometry/rig.hpp"
#include "panohead/perception/pipeline.hpp"
#include "panohead/vision/neck_client.hpp"

namespace panohead::vision {

// Tracks live in rig coordinates, which turn with the head. A target observed in this frame is
// converted with the head pose at the image time (rig_to_base_gaze). A target that is coasting
// (not observed in this frame) has only its rig direction from when it was last seen: it is sent
// as the base-frame gaze computed then (with that image's stamp), never as that stale rig
// direction put through the current pose — which would steer the neck by its own motion.
class TargetGaze {
 public:
  // Nothing: no target, a target without a usable depth, or a coasting target never converted.
  std::optional<GazeOut> update(const geometry::Rig& rig, const perception::FrameResult& result, const perception::JointSample& head,
                                std::int64_t stamp_ns);

 private:
  std::map<int, GazeOut> last_seen_;  // per live track id: its gaze when last observed
};

}  // namespace panohead::vision
