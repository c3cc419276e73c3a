// What the explorer tests share: a session configuration on the bundled
// models and the small planner sizes that keep episodes short.
#pragma once

#include "explorer/explorer_session.h"
#include "slgp/render/assets.h"

namespace slgp::explorer::test_support {

// Small planner sizes so that episodes take a fraction of a second.
inline constexpr const char* kFastSettings[] = {"set samples 60", "set elites 6", "set iterations 3",
                                                "set horizon 20"};

inline ExplorerConfig bundled_config() {
  ExplorerConfig c;
  c.wm_dir = render::find_asset("models/wm/world_model.ckpt").parent_path().string();
  c.clf_dir = render::find_asset("models/clf/safety_classifier.ckpt").parent_path().string();
  c.calib_dir = render::find_asset("models/calib/threshold.json").parent_path().string();
  c.aligner_path = render::find_asset("models/lang/aligner.ckpt").string();
  return c;
}

}  // namespace slgp::explorer::test_support
