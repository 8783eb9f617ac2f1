# distributed: the world of a data-parallel run (torchrun's environment variables) and the
# collectives on LibTorch's c10d (Gloo on CPU, NCCL on CUDA). Only process_group.cpp
# includes torch.
add_library(lidarpr_distributed STATIC
  launcher.cpp
  process_group.cpp
  world.cpp)
target_link_libraries(lidarpr_distributed
  PUBLIC lidarpr::core
  PRIVATE torch lidarpr::model_headers)  # model/torch_compat.h: LibTorch 2.x differences
lidarpr_set_warnings(lidarpr_distributed)
if(NOT LIDARPR_WITH_GLOO)
  target_compile_options(lidarpr_distributed PRIVATE -UUSE_C10D_GLOO)
endif()
add_library(lidarpr::distributed ALIAS lidarpr_distributed)
# Header-only part others include without linking distributed: world.h, process_group.h (the backend names train_config.h uses).
lidarpr_headers(distributed DEPENDS lidarpr::core)
