// `texture learn MESH -o CONCEPT` as a function (METHOD.md s5): the textured mesh's data set
// (transfer/dataset.h), the trainer (nn/training/trainer.h) over it, and the concept's training
// record (losses.json, contact sheet, report.html). The CLI and the library's learn() run this.
#pragma once

#include <string>

#include "core/method_config.h"
#include "io/mesh_io.h"
#include "nn/training/trainer.h"

namespace texture {

struct MeshLearnRequest {
  std::string mesh;  // textured: OBJ+MTL with map_Kd, or GLB with a base-colour texture
  MeshLoadOptions load{"y", true, false};
  MethodConfig config;      // transfer.* (data set, optimiser, steps by default)
  std::int64_t steps = -1;  // total steps (counting resumed ones); < 0: transfer.max_train_steps
  TrainerOptions trainer;   // the depth model, the concept folder, seed, dtype, resume, hooks
};

struct MeshLearnOutcome {
  TrainReport report;
  int images = 0, images_per_direction = 0;  // the data set
};

// The mesh is loaded first: an untextured mesh fails before seconds of model loading. Prints the
// data set and the tokens on stderr unless request.trainer.quiet.
MeshLearnOutcome learn_from_mesh(const MeshLearnRequest& request);

}  // namespace texture
