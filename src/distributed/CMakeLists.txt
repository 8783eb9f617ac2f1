# distributed: the world of a data-parallel run (torchrun's environment variables) and the
# collectives on LibTorch's c10d (Gloo on CPU, NCCL on CUDA). Only process_group.cpp
# includes torch.
add_library(lidarpr_distributed STATIC
  launcher.cpp
  process_group.cpp
  world.cpp)
target_link_libraries(lidarpr_distributed
  PUBLIC lidarpr::core
  PRIVATE torch)
lidarpr_set_warnings(lidarpr_distributed)
if(NOT LIDARPR_WITH_GLOO)
  target_compile_options(lidarpr_distributed PRIVATE -UUSE_C10D_GLOO)
endif()
add_library(lidarpr::distributed ALIAS lidarpr_distributed)
