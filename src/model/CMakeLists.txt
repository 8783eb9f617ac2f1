# model: the DINOv3 TorchScript backbone (LibTorch), LoRA, descriptor heads, the place
# model and its checkpoints. It links torch publicly; of the other modules, train,
# describe (model_describer.cpp, sequence_describer.cpp), recognition
# (model_scan_describer.cpp) and distributed (process_group.cpp) include torch in those
# sources only: their headers stay torch-free.
add_library(lidarpr_model STATIC
  backbone.cpp
  boq_head.cpp
  checkpoint.cpp
  compute_threads.cpp
  head_layers.cpp
  heads.cpp
  kmeans.cpp
  lora.cpp
  mixvpr_head.cpp
  place_model.cpp
  reduced_precision.cpp
  salad_head.cpp
  seeded_tensors.cpp)
target_link_libraries(lidarpr_model
  PUBLIC lidarpr::core torch
  PRIVATE nlohmann_json::nlohmann_json)
lidarpr_set_warnings(lidarpr_model)
add_library(lidarpr::model ALIAS lidarpr_model)
# Header-only part others include without linking model: model_config.h (head names), torch_compat.h (for sources that include torch themselves).
lidarpr_headers(model DEPENDS lidarpr::core)
